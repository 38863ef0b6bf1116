"""One run of a sweep, in a worker process (local or a Dask worker): what it computes and
returns (the caller writes the files).

:func:`run_one` takes a run's payload (its resolved scenario as
:meth:`~wmm.scenario.Scenario.to_record`), runs it as ``wmm run`` would (the same
checks, the same summary) and returns the summary and a few measures a comparison of
methods needs that summary.json does not hold: the paths' lengths and the scene's
obstacle density. A scenario the run refuses (no route, a target out of reach) is a
result too: ``{"refused": message}``.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..errors import WmmError
from ..logrelay import captured

__all__ = ["obstacle_density", "run_one"]


def obstacle_density(sc) -> float:
    """[-] The fraction of the start-target rectangle (widened by 3 m) that the obstacles'
    footprints cover: the sum of their footprint areas over the rectangle's area."""
    pts = [np.array(sc.start.platform, float), np.array(sc.target.ee[:2], float)]
    lo, hi = np.minimum(*pts) - 3.0, np.maximum(*pts) + 3.0
    area = float(np.prod(hi - lo))
    covered = 0.0
    for ob in sc.obstacles:
        kind = type(ob).__name__
        if kind == "Cylinder":
            covered += math.pi * ob.radius**2
        elif kind == "Sphere":
            covered += math.pi * ob.radius**2
        elif kind == "Box":
            covered += ob.size[0] * ob.size[1]
        else:  # a mesh: the horizontal bounding box of its convex hull
            xy = np.asarray(ob.hull.vertices, float)[:, :2]
            covered += float(np.prod(xy.max(axis=0) - xy.min(axis=0)))
    return covered / area if area > 0 else math.nan


def _path_length(points: np.ndarray) -> float:
    if len(points) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def run_one(payload: dict[str, Any]) -> dict[str, Any]:
    """Run one sweep run (module docstring).

    Args:
        payload: ``{"scenario": record}``.

    Returns:
        ``{"summary": summary.json's content, "measures": {...}, "log": [...]}``, or
        ``{"refused": message, "measures": {...}, "log": [...]}`` for a scenario refused
        before the run; ``log``: what wmm logged at ``WARNING`` or above meanwhile
        (:mod:`wmm.logrelay`: the caller shows it, once).
    """
    with captured() as log:
        value = _run_one(payload)
    value["log"] = log
    return value


def _run_one(payload: dict[str, Any]) -> dict[str, Any]:
    from ..scenario import Scenario, run_scenario

    t0 = time.perf_counter()
    sc = Scenario.from_record(payload["scenario"])
    measures = {"obstacles": len(sc.obstacles), "obstacle_density": obstacle_density(sc)}
    try:
        outcome = run_scenario(sc)
    except WmmError as exc:
        measures["wall_time_s"] = time.perf_counter() - t0
        return {"refused": str(exc), "measures": measures}
    traj = outcome.trajectory
    measures.update(
        ee_path_m=_path_length(traj.X[:, :3]),
        platform_path_m=_path_length(traj.X[:, 3:]),
        wall_time_s=time.perf_counter() - t0,
    )
    return {"summary": outcome.summary.to_json(), "measures": measures}
