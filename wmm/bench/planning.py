"""Benchmarks of the planning layer: one planning step against the number of obstacles,
and the route guide's joint guard.

A planning step is one evaluation of the potential field at the planner's
point (:meth:`~wmm.planning.PotentialField.evaluate` with ``X_plan``): the
bodies placed and translated, the FCL query within rho_0, Eqs. (13)-(14) and
their gradients. The fields are those of :mod:`wmm.bench.collision` (constant
density), so only the broad phase sees the obstacle count grow.

The guard (:class:`~wmm.planning.limits.LimitGuard`, robots without a null space) is
timed on its own: it is a large part of a route-guided run on such a robot.
"""

from __future__ import annotations

import numpy as np

from ..collision import RobotGeometry, Scene
from ..model import Robot
from ..params import ControlParams, PlannerParams, PotentialParams
from ..planning import PotentialField
from ..planning.limits import LimitGuard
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
    if robot.nv == 5:
        rows.append(_guard_row(robot, quick))
    return rows


def _guard_row(robot: Robot, quick: bool) -> BenchResult:
    """One call of the route guide's joint guard with the default planner and control
    parameters (the singularity damper on)."""
    p, c = PlannerParams(), ControlParams()
    guard = LimitGuard(
        robot, p.limit_zone, p.limit_stop, p.limit_rate, c.sigma_threshold,
        p.singular_zone if p.singularity_guard else None, p.singular_stop, p.singular_rate,
        1.0 / p.rate,
    )  # fmt: skip
    rng = np.random.default_rng(2)
    cases = []
    for _ in range(20):
        q = robot.random_configuration(rng, platform_box=1.0)
        Z = robot.task_position(q) + rng.normal(scale=0.01, size=5)  # a planner's lead
        cases.append((q, Z, rng.normal(scale=0.2, size=5)))

    def batch():
        for q, Z, u in cases:
            guard(q, Z, u)

    number, repeat = (5, 3) if quick else (25, 7)
    t = time_call(batch, number, repeat) / len(cases)
    return BenchResult(
        "planning", robot.name, "joint guard call (route guide)", t * 1e6, "us",
        note="20 random configurations with a planner's lead and a command",
    )  # fmt: skip
