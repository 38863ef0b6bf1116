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
from ..params import MAX_SAMPLES
from ..validation import clip

__all__ = [
    "MAX_COLUMNS",
    "MAX_LINE",
    "MAX_ROWS",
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


#: Most rows of a trajectory.csv read back: 1 % more than the samples a run records at
#: most (:data:`wmm.params.MAX_SAMPLES`); a longer file is not one wmm wrote.
MAX_ROWS = MAX_SAMPLES + MAX_SAMPLES // 100
#: Most columns of a trajectory.csv read back (a robot of 64 joints has about 230).
MAX_COLUMNS = 1000
#: [characters] longest line of a trajectory.csv read back (a row of MAX_COLUMNS numbers
#: of "%.9g" is at most 17,000).
MAX_LINE = 1 << 20


def _lines(f, path: Path):
    """The lines of ``f``, none longer than :data:`MAX_LINE` characters (a file of one
    endless line is refused before it is held in memory)."""
    number = 0
    while True:
        line = f.readline(MAX_LINE + 1)
        if not line:
            return
        number += 1
        if len(line) > MAX_LINE:
            raise WmmError(
                f"{path}:{number}: a line longer than {MAX_LINE} characters: not a "
                "trajectory.csv of wmm"
            )
        yield line


def read_trajectory_csv(path: str | Path, max_rows: int | None = None) -> dict[str, np.ndarray]:
    """trajectory.csv back as ``{column: (N,) array}``, read a line at a time.

    Args:
        path: the file.
        max_rows: keep at most this many rows (>= 2), evenly spaced through the file:
            every ``k``-th row from the first, ``k`` a power of two, and the last row
            (the viewer draws a long run from a few thousand samples); a file of fewer
            rows is read whole. Memory then stays
            below ``max_rows x columns x 8`` bytes and one line, whatever the file's
            length; the rows between those kept are checked for their number of cells,
            not parsed. None: every row.

    Raises:
        WmmError: the file is missing, has no header, a row that is not ``len(header)``
            numbers or has a quoted cell (naming the line), more than :data:`MAX_ROWS`
            rows, more than :data:`MAX_COLUMNS` columns, or a line longer than
            :data:`MAX_LINE`.
    """
    path = Path(path)
    if max_rows is not None and max_rows < 2:
        raise WmmError(f"read_trajectory_csv: max_rows must be >= 2, got {max_rows}")
    if not path.is_file():
        raise WmmError(f"no trajectory file {path}")
    with path.open(newline="", encoding="utf-8") as f:
        lines = _lines(f, path)
        try:
            header = next(csv.reader([next(lines)]))
        except StopIteration:
            raise WmmError(f"{path} is empty") from None
        except (csv.Error, UnicodeDecodeError) as exc:
            raise WmmError(f"{path}:1: not a CSV header ({exc})") from None
        n_cols = len(header)
        if n_cols > MAX_COLUMNS:
            raise WmmError(
                f"{path}:1: {n_cols} columns; at most {MAX_COLUMNS}: not a trajectory.csv of wmm"
            )
        # Every stride-th row is kept; when the buffer is full, every other kept row is
        # dropped and the stride doubles: the kept rows stay evenly spaced.
        full = MAX_ROWS if max_rows is None else max_rows - 1  # the last row comes on top
        buf = np.empty((min(full, 1024), n_cols))
        kept, stride, index = 0, 1, -1
        last: tuple[str, int] | None = None
        try:
            for line, text in enumerate(lines, start=2):
                body = text.rstrip("\r\n")
                if not body:  # a blank line (one at the end, say)
                    continue
                # wmm writes numbers and empty cells, never a quoted cell: a row is its
                # cells split at the commas (a count of the commas, for a row not kept).
                if '"' in body:
                    raise WmmError(
                        f"{path}:{line}: a quoted cell: not a trajectory.csv of wmm (numbers "
                        "and empty cells only)"
                    )
                cells = body.count(",") + 1
                if cells != n_cols:
                    raise WmmError(
                        f"{path}:{line}: {cells} cells, the header has {n_cols} "
                        "(a damaged or cut-off file?)"
                    )
                index += 1
                if index >= MAX_ROWS:
                    raise WmmError(
                        f"{path}: more than {MAX_ROWS} rows: not a trajectory.csv of wmm (a "
                        f"run records at most {MAX_SAMPLES} samples)"
                    )
                last = (body, line)
                if index % stride:
                    continue
                if kept == full:
                    half = buf[0:kept:2]
                    kept = len(half)
                    buf[:kept] = half
                    stride *= 2
                    if index % stride:
                        continue
                if kept == len(buf):
                    buf = np.resize(buf, (min(full, 2 * len(buf)), n_cols))
                buf[kept] = _numbers(body, path, line)
                kept += 1
        except UnicodeDecodeError as exc:  # decoded a block at a time: no line to name
            raise WmmError(f"{path}: not UTF-8 text ({exc})") from None
    data = buf[:kept]
    if last is not None and index % stride:  # the last row, when the stride passed it
        data = np.vstack([data, _numbers(last[0], path, last[1])])
    data = np.array(data, dtype=float).reshape(len(data), n_cols)
    return {name: data[:, i] for i, name in enumerate(header)}


def _numbers(body: str, path: Path, line: int) -> list[float]:
    """The numbers of a row's text (an empty cell or ``nan``: NaN), or a WmmError naming
    the cell."""
    cells = body.split(",")
    try:
        return [float(x) if x not in ("", "nan") else math.nan for x in cells]
    except ValueError:
        bad = next(x for x in cells if x not in ("", "nan") and not _is_number(x))
        raise WmmError(f"{path}:{line}: {clip(repr(bad))} is not a number") from None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
