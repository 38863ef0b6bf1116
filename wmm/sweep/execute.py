"""Run a sweep into its folder: nothing lost, nothing run twice.

``DIR`` holds ``sweep.json`` (the sweep file resolved: what ``--report`` needs),
``runs/<key>.json`` (one file per finished run, written atomically as the run ends,
in the process that runs the sweep), and the report (:mod:`wmm.sweep.report`).
Running the same sweep again skips every run that has its file; a run whose
function raised, or whose worker died, is recorded with its reason after one more
try (:mod:`wmm.sweep.pool`) and counts as finished (``--retry-failed`` runs those
again). Ctrl-C stops the workers; the finished runs stay.

**The folder is wmm's** (:class:`~wmm.atomic.OwnedFolder`, the output rule of
:mod:`wmm.atomic`): its manifest ``.wmm-sweep.json`` lists what wmm wrote there
(``sweep.json``, ``runs``, the report's files), and ``runs/`` holds run records only.
A folder holding anything else (your own ``report.md``, a symbolic link anywhere in it)
is refused before any run, exit 2. While a sweep or ``--report`` writes, it holds the
lock ``.wmm-sweep.lock`` in the folder: a second sweep into it is refused at once,
exit 2, naming the first one's process id, and so never runs a run the first one runs.
A new folder is created only once the runs can start (a ``--cluster`` that does not
answer leaves none behind).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

from ..atomic import OwnedFolder
from ..errors import OutputError
from ..logrelay import replay
from .pool import Task, TaskResult, run_tasks
from .records import validate_record, validate_sweep_json
from .spec import Run, SweepSpec

__all__ = [
    "RUN_FUNCTION",
    "SweepProgress",
    "default_workers",
    "read_runs",
    "run_sweep",
    "sweep_folder",
]

#: What a worker runs (importable wherever the sweep's runs go: wmm is installed there).
RUN_FUNCTION = "wmm.sweep.worker:run_one"
#: The run records' folder inside the sweep folder.
RUNS = "runs"
#: A run record's file name: its key (:func:`~wmm.sweep.spec.run_key`) and ``.json``.
_RECORD = re.compile(r"[0-9a-f]{16}\.json\Z")


def sweep_folder(path: str | Path, option: str = "--out") -> OwnedFolder:
    """A sweep folder under the output rule (module docstring)."""
    return OwnedFolder(
        path,
        "sweep",
        option,
        folders={RUNS: lambda name: _RECORD.match(name) is not None},
        command="wmm sweep",
    )


class SweepProgress(NamedTuple):
    """Where a sweep stands: runs finished (this time and before), failed so far, in all."""

    done: int
    failed: int
    total: int
    skipped: int


def _record(run: Run, result: TaskResult) -> dict[str, Any]:
    value = result.value or {}
    summary = value.get("summary")
    if not result.ok:
        status, reason = "error", result.error
    elif summary is None:
        status, reason = "refused", value.get("refused")
    else:
        status, reason = "done", summary.get("reason")
    return {
        "key": run.key,
        "scenario": run.scenario.name,
        "source": run.source,
        "method": run.method,
        "seed": run.seed,
        "grid": run.grid,
        "status": status,
        "reason": reason,
        "success": bool(summary and summary.get("success")),
        "failures": [f._asdict() for f in result.failures],
        "worker": result.worker,
        "measures": value.get("measures", {}),
        "summary": summary,
    }


def read_runs(folder: str | Path) -> dict[str, dict]:
    """The run records of a sweep folder, by key (unreadable files are skipped: a run whose
    file is damaged is run again)."""
    runs: dict[str, dict] = {}
    d = Path(folder) / RUNS
    if not d.is_dir():
        return runs
    for p in sorted(d.glob("*.json")):
        try:
            rec = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):
            continue
        if validate_record(rec, p) is not None:  # a tampered record is run again
            runs[p.stem] = rec
    return runs


def finished_records(
    out: str | Path, fingerprint: str | None, retry_failed: bool = False
) -> dict[str, dict] | None:
    """The records of the sweep in ``out`` when nothing is left to run for the sweep file
    whose :func:`~wmm.sweep.spec.sweep_fingerprint` is ``fingerprint`` (its sweep.json has
    that fingerprint and every key of it has a record; with ``retry_failed``, none ended in
    an error), else None: the sweep is then loaded and run as usual. Reads only."""
    folder = sweep_folder(out)
    known = folder.path / "sweep.json"
    if fingerprint is None or not folder.exists():
        return None
    with folder.open():  # locked and its manifest read: only what wmm wrote there is read
        if not folder.owns("sweep.json"):
            return None
        try:
            data = validate_sweep_json(json.loads(known.read_text(encoding="utf-8")), known)
        except (OSError, ValueError, RecursionError):
            return None
        if data is None or data.get("fingerprint") != fingerprint:
            return None
        keys = data.get("keys")
        if not isinstance(keys, list):
            return None
        have = read_runs(folder.path)
    if any(k not in have for k in keys):
        return None
    if retry_failed and any(have[k].get("status") == "error" for k in keys):
        return None
    return {k: have[k] for k in keys}


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    workers: int | None = None,
    cluster: str | None = None,
    retry_failed: bool = False,
    progress: Callable[[SweepProgress], None] | None = None,
    report: bool = False,
) -> dict[str, dict]:
    """Run every run of ``spec`` that ``out`` does not hold yet (module docstring); return
    the records of all the sweep's runs (those of earlier invocations included).

    Args:
        report: also write the report (:func:`~wmm.sweep.report.write_report`) while the
            folder is still locked.

    Raises:
        OutputError: ``out`` is a file or a link, holds what wmm did not write there or
            another sweep's records, or another process is writing into it.
        WmmError: the cluster cannot be reached.
        KeyboardInterrupt: Ctrl-C (the finished runs are written).
    """
    folder = sweep_folder(out)
    folder.check()
    existed = folder.exists()
    try:
        if existed:  # locked before its records are read: no other sweep adds any meanwhile
            _start(folder, spec)
        return _run(spec, folder, existed, workers, cluster, retry_failed, progress, report)
    finally:
        folder.close()


def _start(folder: OwnedFolder, spec: SweepSpec, new: bool = False) -> None:
    """Open (and lock) the sweep folder, check it holds this sweep, write sweep.json."""
    folder.open(new=new)
    known = folder.path / "sweep.json"
    if folder.owns("sweep.json") and known.is_file():
        try:
            text = json.loads(known.read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):
            text = None
        # A sweep.json that is not one of wmm's is refused, not overwritten (exit 2).
        other = None if text is None else validate_sweep_json(text, known, strict=True)["name"]
        if other not in (None, spec.name):
            raise OutputError(
                f"--out {folder.path}: holds the sweep {other!r}, not {spec.name!r}; "
                "choose another folder"
            )
    folder.write("sweep.json", json.dumps(spec.record, indent=2) + "\n")


def _run(spec, folder, existed, workers, cluster, retry_failed, progress, report):
    have = read_runs(folder.path) if existed else {}
    wanted = {r.key: r for r in spec.runs}
    todo = [
        r
        for r in spec.runs
        if r.key not in have or (retry_failed and have[r.key].get("status") == "error")
    ]
    skipped = len(spec.runs) - len(todo)
    again = {r.key for r in todo}
    failed = sum(1 for k in wanted if k in have and k not in again and not have[k].get("success"))
    done = [skipped]
    state = {"failed": failed}
    if progress is not None:
        progress(SweepProgress(skipped, failed, len(spec.runs), skipped))

    def ready() -> None:
        # A new folder is made only now, once the workers or the cluster answered, and
        # only if it is still missing: a sweep that made it meanwhile may have run any run.
        if not folder.is_open:
            _start(folder, spec, new=True)

    def finished(result: TaskResult) -> None:
        run = wanted[result.key]
        if isinstance(result.value, dict):
            replay(result.value.get("log"))  # the worker's warnings, once (wmm.logrelay)
        rec = _record(run, result)
        folder.write(f"{RUNS}/{run.key}.json", json.dumps(rec, indent=1) + "\n")
        have[run.key] = rec
        done[0] += 1
        if not rec["success"]:
            state["failed"] += 1
        if progress is not None:
            progress(SweepProgress(done[0], state["failed"], len(spec.runs), skipped))

    tasks = [Task(r.key, {"scenario": r.scenario.to_record()}) for r in todo]
    run_tasks(RUN_FUNCTION, tasks, finished, workers=workers, cluster=cluster, on_ready=ready)
    ready()  # no task to run
    records = {k: have[k] for k in wanted if k in have}
    if report:
        from .report import write_report

        write_report(folder, records)
    return records


def default_workers() -> int:
    """The machine's cores (the ones this process may use)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1
