"""Timing helpers for ``wmm bench``: ratios measured in the same run.

Each figure is the minimum over several batches of the mean time per call in a
batch (the minimum is the least noisy estimator on a shared machine). A wmm
call and the bare Pinocchio calls it makes are timed in alternating batches, so
that both see the same machine state and their ratio is meaningful even where
the absolute times are not.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

__all__ = ["BenchResult", "time_call", "time_pair"]


@dataclass(frozen=True)
class BenchResult:
    """One row of ``wmm bench``.

    Attributes:
        section: benchmark group (``model``, ``control``, ...).
        robot: robot name.
        name: what was timed.
        value: the measured figure (``unit`` says what it is).
        unit: ``us`` per call, ``1/s``, ``x`` (a ratio), ...
        baseline: the same figure for the bare calls, or ``None``.
        ratio: ``value / baseline`` when there is a baseline, else ``None``.
        note: what the baseline is, or what bounds the figure.
    """

    section: str
    robot: str
    name: str
    value: float
    unit: str
    baseline: float | None = None
    ratio: float | None = None
    note: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


def time_call(fn: Callable[[], object], number: int, repeat: int = 7) -> float:
    """Seconds per call of ``fn``: minimum over ``repeat`` batches of ``number`` calls."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def time_pair(
    fn: Callable[[], object], bare: Callable[[], object], number: int, repeat: int = 7
) -> tuple[float, float]:
    """Seconds per call of ``fn`` and of ``bare``, timed in alternating batches."""
    best_fn = best_bare = float("inf")
    for _ in range(repeat):
        best_fn = min(best_fn, time_call(fn, number, 1))
        best_bare = min(best_bare, time_call(bare, number, 1))
    return best_fn, best_bare
