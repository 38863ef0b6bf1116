"""A custom obstacle field: a seeded field of cylinders, boxes and a sphere, built in Python.

    python examples/obstacle_field.py --seed 3 --count 4

The scenario is a plain mapping with the keys of a scenario file (docs/scenarios.md),
validated by ``parse_scenario`` as a file is: a wrong key or value raises a
``ScenarioError`` that names it.
"""

from __future__ import annotations

import argparse

import numpy as np

import wmm
from wmm.scenario import parse_scenario, run_scenario

START = np.array([0.0, 0.0])  # P_c [m]
TARGET_EE = np.array([8.0, 1.0, 0.6])  # [m]


def obstacle_field(rng: np.random.Generator, count: int) -> list[dict]:
    """``count`` cylinders and boxes between start and target, none within 2 m of either."""
    obstacles: list[dict] = []
    while len(obstacles) < count:
        x, y = rng.uniform([2.0, -2.0], [6.0, 4.0])
        if (
            min(np.hypot(x - START[0], y - START[1]), np.hypot(x - TARGET_EE[0], y - TARGET_EE[1]))
            < 2.0
        ):
            continue
        if len(obstacles) % 2:
            size = rng.uniform(0.3, 0.8, 2)
            obstacles.append(
                {
                    "type": "box",
                    "center": [x, y, 0.5],
                    "size": [*size, 1.0],
                    "yaw": rng.uniform(0, np.pi),
                }
            )
        else:
            obstacles.append({"type": "cylinder", "x": x, "y": y, "radius": rng.uniform(0.2, 0.5)})
    obstacles.append({"type": "sphere", "center": [6.0, 6.0, 1.5], "radius": 0.5})  # overhead
    return obstacles


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3, help="the field's random seed")
    parser.add_argument("--count", type=int, default=4, help="how many obstacles on the ground")
    parser.add_argument("--duration", type=float, default=60.0, help="simulated time [s]")
    args = parser.parse_args(argv)

    obstacles = obstacle_field(np.random.default_rng(args.seed), args.count)
    sc = parse_scenario(
        {
            "name": f"field_{args.seed}",
            "robot": {"urdf": str(wmm.paper_urdf())},  # the paper's robot
            "obstacles": obstacles,
            "start": {"platform": START.tolist(), "arm": [0.0, 0.3, -1.2]},
            "target": {"ee": TARGET_EE.tolist()},
            "simulation": {"duration": args.duration},
        }
    )
    print(f"{len(sc.obstacles)} obstacles: " + ", ".join(type(o).__name__ for o in sc.obstacles))
    s = run_scenario(sc).summary
    print(f"{'success' if s.success else 'FAILED'}: {s.reason}")
    print(f"smallest clearance {s.min_clearance_m:.3f} m, collisions {s.collisions}")
    if s.route is not None:
        print(f"route {s.route['length_m']:.2f} m, {len(s.route['events'])} re-plans")
    return 0 if s.success else 1


if __name__ == "__main__":
    raise SystemExit(main())
