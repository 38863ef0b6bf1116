"""Your own robot: load a URDF, look at its model, and run it in a scenario built in Python.

    python examples/own_urdf.py                  # TIAGo from example-robot-data
    python examples/own_urdf.py --duration 5

Any differential-drive mobile manipulator works: a URDF file (or a path inside
example-robot-data, ``example-robot-data:<path below robots/>``), its two wheel
joints (right, left) and its end-effector frame. wmm adds a planar root joint and
projects the nonholonomic constraint itself (docs/model.md).
"""

from __future__ import annotations

import argparse

import numpy as np

import wmm
from wmm.scenario import parse_scenario, run_scenario

URDF = "example-robot-data:tiago_description/robots/tiago_no_hand.urdf"
WHEELS = ("wheel_right_joint", "wheel_left_joint")
EE_FRAME = "arm_tool_link"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=30.0, help="simulated time [s]")
    args = parser.parse_args(argv)

    robot = wmm.Robot.from_urdf(URDF, wheels=WHEELS, ee_frame=EE_FRAME)
    q = robot.neutral_configuration()  # [x_c, y_c, phi, arm joints...]
    print(f"configuration: {robot.nq} coordinates, {robot.nv} velocities (two are the wheels')")
    print(f"arm joints: {', '.join(robot.arm_joint_names)}")
    print(f"wheel radius {robot.wheel_radius:.4f} m, half track {robot.half_track:.4f} m")
    print(f"task Jacobian at the neutral posture: {robot.task_jacobian(q).shape}")
    print(f"end-effector at the neutral posture: {np.round(robot.ee_position(q), 3)} m")

    sc = parse_scenario(
        {
            "name": "own_urdf",
            "robot": {"urdf": URDF, "wheels": list(WHEELS), "ee_frame": EE_FRAME},
            "start": {"platform": [0.0, 0.0], "ee": [0.4, 0.0, 0.8]},
            "target": {"ee": [2.0, 1.0, 0.8]},
            "simulation": {"duration": args.duration},
        }
    )
    s = run_scenario(sc).summary
    print(f"run: {'success' if s.success else 'FAILED'}: {s.reason}")
    return 0 if s.success else 1


if __name__ == "__main__":
    raise SystemExit(main())
