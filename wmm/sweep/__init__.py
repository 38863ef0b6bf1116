"""Sweeps: scenarios x methods x seeds as independent runs, locally or on a Dask cluster,
and their report (docs/benchmark.md)."""

from .execute import (
    RUN_FUNCTION,
    SweepProgress,
    default_workers,
    finished_records,
    read_runs,
    run_sweep,
    sweep_folder,
)
from .pool import Attempt, Task, TaskResult, run_tasks
from .report import REPORT_FILES, failure_cause, runs_table, wilson_interval, write_report
from .spec import MAX_RUNS, Run, SweepFile, SweepSpec, load_sweep, run_key, sweep_fingerprint

__all__ = [
    "MAX_RUNS",
    "REPORT_FILES",
    "RUN_FUNCTION",
    "Attempt",
    "Run",
    "SweepFile",
    "SweepProgress",
    "SweepSpec",
    "Task",
    "TaskResult",
    "default_workers",
    "failure_cause",
    "finished_records",
    "load_sweep",
    "read_runs",
    "run_key",
    "run_sweep",
    "run_tasks",
    "runs_table",
    "sweep_fingerprint",
    "sweep_folder",
    "wilson_interval",
    "write_report",
]
