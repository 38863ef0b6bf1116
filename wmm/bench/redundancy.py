"""Benchmarks of the genetic algorithm: one call cold and warm-started, evaluations per second.

Cold: a fresh search from the paper's singular start for the end-effector
position of the desired start (what the planner does at t = 0). Warm: the same
search for a target 5 cm away, seeded with the cold result (what the planner
does when it runs the GA again during the motion). TIAGo: the same from its
mid-range posture. Obstacles: the paper's four cylinders (the clearance
constraint is evaluated by FCL for every candidate, the query capped at
``clearance_margin + 1 m`` as in a run). The warm call is also timed with the collision
screen off (``Scene.screen``, wmm/collision/screen.py), in the same run: the same
placements, the difference is the screen's.
"""

from __future__ import annotations

import time

import numpy as np

from ..collision import Cylinder, RobotGeometry, Scene
from ..model import Robot
from ..params import GAParams
from ..redundancy import RedundancyResolver
from .control import bare_step, tracking_start
from .timing import BenchResult, time_call

__all__ = ["bench_redundancy"]

#: The aim for a warm call, in bare 1 kHz steps: 20 ms on a machine whose bare step takes
#: 15.6 us (a GA call should cost no more than a few hundredths of a second of simulation),
#: counted in steps so that machines compare.
AIM_STEPS = 20e-3 / 15.6e-6

TABLE_III = [
    Cylinder(5.5, -1.0, 2.0),
    Cylinder(-3.0, 7.0, 3.0),
    Cylinder(5.5, 10.0, 2.0),
    Cylinder(16.0, 10.0, 3.0),
]


def _case(robot: Robot):
    if robot.n_arm == 3:
        q = np.array([-2.2, -4.5, 0.0, 0.0, -np.arcsin(0.1), -np.pi + 2 * np.arcsin(0.1)])
        return q, np.array([-2.0, -4.0, 0.5]), GAParams()
    q = robot.neutral_configuration()
    q[:2] = [-2.0, -4.0]
    q[3:] = 0.5 * (robot.arm_lower + robot.arm_upper)
    target = robot.ee_position(q) + np.array([0.4, 0.3, 0.2])
    return q, target, GAParams(manipulability_threshold=0.1)


def bench_redundancy(robot: Robot, quick: bool = False) -> list[BenchResult]:
    """GA call cold and warm, and evaluations per second."""
    scene = Scene(TABLE_III)
    geometry = RobotGeometry(robot)
    q, target, params = _case(robot)
    repeats = 1 if quick else 9
    bare = bare_step(
        robot, tracking_start(robot), 0.1 * np.random.default_rng(0).normal(size=robot.nv)
    )
    number, repeat = (200, 3) if quick else (1000, 5)
    step = time_call(bare, number, repeat)  # before and after the calls: the minimum
    cap = params.clearance_margin + 1.0
    cold_t, warm_t, plain_t, evals, wall = [], [], [], 0, 0.0

    def clearance(Q):  # capped as in the runner (wmm.scenario.runner): the GA only needs the margin
        return scene.clearances(geometry, Q, max_distance=cap)

    for k in range(repeats):
        seeded = GAParams(**{**params.__dict__, "seed": k})
        resolver = RedundancyResolver(robot, seeded, clearance=clearance)
        t0 = time.perf_counter()
        cold = resolver.solve(q, target)
        cold_t.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        warm = resolver.solve(q, target + np.array([0.05, 0.0, 0.0]), previous=cold)
        warm_t.append(time.perf_counter() - t0)
        evals += cold.evaluations + warm.evaluations
        wall += cold.wall_time + warm.wall_time
        scene.screen = False
        t0 = time.perf_counter()
        plain = resolver.solve(q, target + np.array([0.05, 0.0, 0.0]), previous=cold)
        plain_t.append(time.perf_counter() - t0)
        scene.screen = True
        if not np.array_equal(plain.q, warm.q):  # pragma: no cover - the screen is exact
            raise RuntimeError("the GA's placement differs with the collision screen off")
    step = min(step, time_call(bare, number, repeat))
    warm_ms = float(np.median(warm_t)) * 1e3

    def ms(name: str, times: list[float], note: str) -> BenchResult:
        return BenchResult("ga", robot.name, name, float(np.median(times)) * 1e3, "ms", note=note)

    return [
        ms(
            "GA call, cold",
            cold_t,
            f"pop {params.pop_size}; median of {repeats} seeds; cold {cold.generations} gen, "
            f"warm {warm.generations} gen",
        ),
        ms(
            "GA call, warm-started",
            warm_t,
            f"= {warm_ms * 1e-3 / step:,.0f} bare 1 kHz steps of {step * 1e6:.1f} us; aim on "
            f"the paper's robot: <= 20 ms = {AIM_STEPS:,.0f} steps of 15.6 us",
        ),
        ms(
            "GA call, warm, collision screen off",
            plain_t,
            "the same placements; Scene.screen = False",
        ),
        BenchResult(
            "ga",
            robot.name,
            "GA evaluations per second",
            evals / wall,
            "1/s",
            note="incl. repair, FCL clearance and the NSGA-II operators",
        ),
    ]
