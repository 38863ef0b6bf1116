"""The files of a run's results: summary.json (JSON with non-finite values as null) and
trajectory.csv (written and read back). Where they are written, all or nothing, is
:mod:`wmm.atomic`."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from ..errors import WmmError

__all__ = [
    "read_trajectory_csv",
    "trajectory_columns",
    "write_json",
    "write_trajectory_csv",
]


def _clean(value):
    """JSON-ready: numpy to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def write_json(path: Path, data: dict) -> None:
    """``data`` as indented JSON (infinities and NaN become null)."""
    path.write_text(json.dumps(_clean(data), indent=2) + "\n", encoding="utf-8")


def trajectory_columns(q_names, v_names) -> list[str]:
    """Header of trajectory.csv."""
    task = ["x_e", "y_e", "z_e", "x_c", "y_c"]
    return [
        "t",
        *(f"q_{n}" for n in q_names),
        *(f"v_{n}" for n in v_names),
        *(f"tau_{n}" for n in v_names),
        *(f"X_{n}" for n in task),
        *(f"Xd_{n}" for n in task),
        *(f"e_{n}" for n in task),
        "manipulability",
        "arm_manipulability",
        "sigma_min",
        "damped",
        "saturated",
        "clearance",
        "ground_clearance",
        "energy",
    ]


def write_trajectory_csv(
    path: Path, robot, traj, clearance: np.ndarray, ground_clearance: np.ndarray | None = None
) -> None:
    """trajectory.csv: one row per sample, with a header (SI units, radians).

    ``clearance`` is the smallest robot-obstacle distance [m], ``ground_clearance``
    the height of the arm's lowest point above the ground [m] (empty cells: none).
    """
    if ground_clearance is None:
        ground_clearance = np.full(len(traj.t), np.inf)
    q_names = ["x_c", "y_c", "phi", *robot.arm_joint_names]
    v_names = ["w_r", "w_l", *robot.arm_joint_names]
    header = trajectory_columns(q_names, v_names)
    cols = np.column_stack(
        [
            traj.t,
            traj.q,
            traj.v,
            traj.tau,
            traj.X,
            traj.X_d,
            traj.e,
            traj.manipulability,
            traj.arm_manipulability,
            traj.sigma_min,
            traj.damped.astype(float),
            traj.saturated.astype(float),
            np.where(np.isfinite(clearance), clearance, np.nan),
            np.where(np.isfinite(ground_clearance), ground_clearance, np.nan),
            traj.energy,
        ]
    )
    fmt = "{:.9g}".format
    # A finite row in one %-formatting ("%.9g" % x is "{:.9g}".format(x), and a quarter less
    # time than a format call a cell: 0.15 -> 0.11 s for the paper's 6,430 rows)
    line = ",".join(["%.9g"] * cols.shape[1]) + "\r\n"
    finite = np.isfinite(cols).all(axis=1)
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        # What csv.writer writes for these cells (numbers need no quoting), a row at a time:
        # non-finite values (no obstacles, no arm bodies) are empty cells.
        f.write(
            "".join(
                line % tuple(row)
                if ok
                else ",".join(fmt(x) if math.isfinite(x) else "" for x in row) + "\r\n"
                for row, ok in zip(cols.tolist(), finite.tolist(), strict=True)
            )
        )


def read_trajectory_csv(path: str | Path) -> dict[str, np.ndarray]:
    """trajectory.csv back as ``{column: (N,) array}``.

    Raises:
        WmmError: the file is missing, has no header, or a row that is not
            ``len(header)`` numbers (naming the line).
    """
    path = Path(path)
    if not path.is_file():
        raise WmmError(f"no trajectory file {path}")
    rows = []
    with path.open(newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise WmmError(f"{path} is empty") from None
        except (csv.Error, UnicodeDecodeError) as exc:
            raise WmmError(f"{path}:1: not a CSV header ({exc})") from None
        try:
            for r in reader:
                line = reader.line_num
                if not r:  # a blank line (one at the end, say)
                    continue
                if len(r) != len(header):
                    raise WmmError(
                        f"{path}:{line}: {len(r)} cells, the header has {len(header)} "
                        "(a damaged or cut-off file?)"
                    )
                try:
                    rows.append([float(x) if x not in ("", "nan") else math.nan for x in r])
                except ValueError:
                    bad = next(x for x in r if x not in ("", "nan") and not _is_number(x))
                    raise WmmError(f"{path}:{line}: {bad!r} is not a number") from None
        except (csv.Error, UnicodeDecodeError) as exc:
            raise WmmError(f"{path}:{reader.line_num}: not CSV ({exc})") from None
    data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    return {name: data[:, i] for i, name in enumerate(header)}


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
