"""Benchmarks of the planning layer: one planning step against the number of obstacles.

A planning step is one evaluation of the potential field at the planner's
point (:meth:`~wmm.planning.PotentialField.evaluate` with ``X_plan``): the
bodies placed and translated, the FCL query within rho_0, Eqs. (13)-(14) and
their gradients. The fields are those of :mod:`wmm.bench.collision` (constant
density), so only the broad phase sees the obstacle count grow.
"""

from __future__ import annotations

import numpy as np

from ..collision import RobotGeometry, Scene
from ..model import Robot
from ..params import PotentialParams
from ..planning import PotentialField
from .collision import OBSTACLE_COUNTS, cylinder_field, field_half_width
from .timing import BenchResult, time_call

__all__ = ["bench_planning"]


def bench_planning(robot: Robot, quick: bool = False) -> list[BenchResult]:
    """Cost of one planning step for 4, 16, 64 and 256 obstacles."""
    rng = np.random.default_rng(1)
    geometry = RobotGeometry(robot)
    rows = []
    per_field = 5 if quick else 20
    for n in OBSTACLE_COUNTS:
        scene = Scene(cylinder_field(n, rng))
        field = PotentialField(robot, scene, geometry, PotentialParams())
        half = field_half_width(n)
        cases = []
        for _ in range(per_field):
            q = robot.random_configuration(rng, platform_box=0.5 * half)
            while scene.clearance(geometry, q) <= 0.0:
                q = robot.random_configuration(rng, platform_box=0.5 * half)
            X = robot.task_position(q)
            goal = X + np.array([5.0, 3.0, 0.0, 5.0, 3.0])
            cases.append((q, goal, X + 0.05))
        pairs = np.mean([len(field.evaluate(q, g, None, Xp).distances.pairs) for q, g, Xp in cases])
        it = iter(range(10**9))

        def step(field=field, cases=cases, it=it):
            q, g, Xp = cases[next(it) % len(cases)]
            field.evaluate(q, g, None, Xp)

        t = time_call(step, number=len(cases) * (2 if quick else 5), repeat=3 if quick else 5)
        rows.append(
            BenchResult(
                "planning",
                robot.name,
                f"planning step, {n} obstacles",
                t * 1e6,
                "us",
                note=f"{pairs:.1f} body-obstacle pairs within rho_0 = 1 m on average",
            )
        )
    return rows
