"""Writing a run's results: all or nothing.

Everything goes into a new hidden folder beside the output folder; only when
every file is written is it renamed into place (an existing output folder is
replaced in the same way). An interrupted or failed run leaves the previous
results as they were and no half-written file.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from ..errors import WmmError

__all__ = [
    "RESULT_MARKERS",
    "atomic_output_dir",
    "check_output_dir",
    "read_trajectory_csv",
    "trajectory_columns",
    "write_json",
    "write_trajectory_csv",
]


#: The files that make a folder a results folder of ``wmm run``: only such a
#: folder (or an empty one) is replaced by a new run.
RESULT_MARKERS = ("summary.json", "scenario.json")


def check_output_dir(out: str | Path) -> Path:
    """Check, before any work, that ``out`` can receive a run's results.

    ``out`` may not exist yet (its nearest existing parent must be a writable
    folder), be empty, or be an earlier results folder (it holds
    :data:`RESULT_MARKERS`); anything else is refused, so that a run never
    deletes files it did not write.

    Raises:
        WmmError: naming the folder and the problem.
    """
    out = Path(out).resolve()
    if out.exists():
        if not out.is_dir():
            raise WmmError(f"the output path {out} exists and is not a folder")
        entries = sorted(p.name for p in out.iterdir())
        if entries and not all((out / m).is_file() for m in RESULT_MARKERS):
            shown = ", ".join(entries[:5]) + (" ..." if len(entries) > 5 else "")
            raise WmmError(
                f"refusing to replace {out}: it is not empty and not a wmm results folder (it holds {shown}); "
                "choose another --out folder"
            )
    parent = out.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise WmmError(f"cannot write the results: {parent} is not a writable folder")
    probe_writable(parent, f"cannot write the results into {out}")
    return out


def probe_writable(folder: Path, what: str) -> None:
    """Create and remove a file in ``folder``: permissions alone miss read-only and
    virtual file systems (``/proc``). Raises a WmmError starting with ``what``."""
    try:
        fd, name = tempfile.mkstemp(prefix=".wmm-probe-", dir=folder)
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise WmmError(
            f"{what}: {folder} does not take new files ({exc.strerror or exc})"
        ) from None


@contextlib.contextmanager
def atomic_output_dir(out: str | Path) -> Iterator[Path]:
    """Yield a temporary folder; on success it becomes ``out`` (replacing it), else it is removed.

    ``out`` must pass :func:`check_output_dir`: an existing folder is replaced only
    when it is empty or an earlier results folder.
    """
    out = check_output_dir(out)
    parent = out.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise WmmError(f"cannot create the output folder {parent}: {exc}") from exc
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
    except OSError as exc:
        raise WmmError(f"cannot write the results into {out}: {exc.strerror or exc}") from None
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private; results are ordinary files
    try:
        yield tmp
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=parent))
            os.replace(out, old / out.name)
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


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
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in cols:  # non-finite values (no obstacles, no arm bodies): empty cells
            w.writerow([f"{x:.9g}" if math.isfinite(x) else "" for x in row])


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


def write_all(out: str | Path, writers: list[tuple[str, Callable[[Path], None]]]) -> Path:
    """Run each ``(file name, write(path))`` into a temporary folder, then move it to ``out``."""
    with atomic_output_dir(out) as tmp:
        for name, write in writers:
            write(tmp / name)
    return Path(out).resolve()
