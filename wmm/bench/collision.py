"""Benchmarks of the collision layer: distance queries against the obstacle count, batched clearance.

Obstacles are random vertical cylinders (radius 0.2-0.5 m, height 2 m) at a
constant density of 0.25 per m^2, in a square field whose side grows with the
square root of their number N. Each figure is the mean over several seeded
fields and, in each, robot configurations with the platform anywhere in the
central half of the field and a random arm, so that the expected number of
obstacles within rho_0 of the robot is the same for every N and only the
broad phase sees N grow. The rows' notes give the mean number of pairs within
rho_0, of narrow-phase calls, and of configurations in collision.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from ..collision import Cylinder, RobotGeometry, Scene
from ..model import Robot
from .timing import BenchResult, time_call

__all__ = ["DENSITY", "OBSTACLE_COUNTS", "POPULATION", "RHO_0", "bench_collision", "cylinder_field"]

#: Influence distance rho_0 [m] of the timed queries.
RHO_0 = 1.0
#: Obstacle counts of the scaling rows.
OBSTACLE_COUNTS = (4, 16, 64, 256)
#: Obstacles per m^2 of the random fields.
DENSITY = 0.25
#: Candidates per GA generation (the batched clearance row).
POPULATION = 60


def field_half_width(n: int, density: float = DENSITY) -> float:
    """Half the side [m] of the square holding ``n`` obstacles at ``density`` [1/m^2]."""
    return 0.5 * math.sqrt(n / density)


def cylinder_field(n: int, rng: np.random.Generator, density: float = DENSITY) -> list[Cylinder]:
    """``n`` random cylinders in a square of area ``n / density`` [m^2] centred on the origin."""
    half = field_half_width(n, density)
    xy = rng.uniform(-half, half, size=(n, 2))
    radii = rng.uniform(0.2, 0.5, size=n)
    return [Cylinder(float(x), float(y), float(r)) for (x, y), r in zip(xy, radii, strict=True)]


def _queries(
    robot: Robot, n: int, n_fields: int, per_field: int, seed: int
) -> list[tuple[Scene, np.ndarray]]:
    rng = np.random.default_rng(seed)
    half = field_half_width(n)
    out = []
    for _ in range(n_fields):
        scene = Scene(cylinder_field(n, rng))
        for _ in range(per_field):
            q = robot.random_configuration(rng, platform_box=0.5 * half)
            out.append((scene, q))
    return out


def _cycling(fn: Callable, items: list) -> Callable[[], object]:
    """A no-argument callable calling ``fn(*item)`` on ``items`` in turn."""
    it = itertools.cycle(items)
    return lambda: fn(*next(it))


def bench_collision(robot: Robot, quick: bool = False) -> list[BenchResult]:
    """Time ``Scene.distances`` (with the robot update) for 4-256 obstacles, and ``clearances``.

    Rows: ``update`` (placing the bodies alone, us); per obstacle count N,
    ``distances N=..`` (us per query: ``update(q)`` plus every body-obstacle
    distance within rho_0, with the brute force over all pairs as the
    baseline) and ``distance queries/s N=..``; then ``clearances per config``
    (``Scene.clearances`` over a GA population of 60, us per configuration,
    against the update alone).
    """
    number, repeat, n_fields, per_field = (16, 3, 2, 8) if quick else (64, 5, 4, 16)
    geometry = RobotGeometry(robot)
    n_el = len(geometry.elements)
    rows = []

    configs = [(q,) for _, q in _queries(robot, 4, 1, per_field, seed=1)]
    t_update = time_call(_cycling(geometry.update, configs), 4 * number, repeat)
    rows.append(
        BenchResult(
            "collision",
            robot.name,
            "update",
            t_update * 1e6,
            "us",
            note=f"RobotGeometry.update: Pinocchio FK + {n_el} FCL placements",
        )
    )

    def query(scene: Scene, q: np.ndarray, broad_phase: bool = True):
        return scene.distances(geometry, q, RHO_0, broad_phase=broad_phase)

    for n in OBSTACLE_COUNTS:
        items = _queries(robot, n, n_fields, per_field, seed=n)
        reports = [query(scene, q) for scene, q in items]
        pairs = np.mean([len(r.pairs) for r in reports])
        calls = np.mean([r.narrow_phase_calls for r in reports])
        colliding = np.mean([r.collision for r in reports])
        t_fast = time_call(_cycling(query, items), number, repeat)
        t_brute = None
        if not (quick and n > 64):
            brute = _cycling(lambda scene, q: query(scene, q, broad_phase=False), items)
            t_brute = time_call(brute, max(2, 4 * number // n), repeat)
        rows.append(
            BenchResult(
                "collision",
                robot.name,
                f"distances N={n}",
                t_fast * 1e6,
                "us",
                None if t_brute is None else t_brute * 1e6,
                None if t_brute is None else t_fast / t_brute,
                f"update + pairs within rho_0={RHO_0:g} m: {pairs:.1f} pairs, {calls:.1f} "
                f"narrow-phase calls, {100 * colliding:.0f}% in collision; "
                f"baseline: brute force over {n_el}x{n} pairs",
            )
        )
        rows.append(
            BenchResult(
                "collision",
                robot.name,
                f"distance queries/s N={n}",
                1.0 / t_fast,
                "1/s",
                note="Scene.distances(geometry, q, rho_0) including the update",
            )
        )

    items = _queries(robot, 64, 1, POPULATION, seed=2024)
    scene = items[0][0]
    population = np.array([q for _, q in items])
    t_batch = time_call(lambda: scene.clearances(geometry, population), max(1, number // 8), repeat)
    in_collision = int(np.sum(scene.clearances(geometry, population) <= 0.0))
    rows.append(
        BenchResult(
            "collision",
            robot.name,
            "clearances per config",
            t_batch / POPULATION * 1e6,
            "us",
            t_update * 1e6,
            t_batch / POPULATION / t_update,
            f"Scene.clearances over {POPULATION} configurations, N=64, {in_collision} in "
            "collision; baseline: update alone",
        )
    )
    return rows
