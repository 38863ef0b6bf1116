"""A plain-data summary of a :class:`~wmm.model.robot.Robot` (for ``wmm info``)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from .measures import robot_measures
from .robot import Robot

__all__ = ["model_summary"]


def model_summary(robot: Robot) -> dict[str, Any]:
    """Everything ``wmm info`` prints, as JSON-ready data (SI units)."""
    model = robot.model
    q0 = robot.neutral_configuration()
    meas = robot_measures(robot, q0)
    arm = []
    for name, lo, hi, eff, vel in zip(
        robot.arm_joint_names,
        robot.arm_lower,
        robot.arm_upper,
        robot.effort_limit[2:],
        robot.velocity_limit[2:],
        strict=True,
    ):
        j = model.getJointId(name)
        arm.append(
            {
                "name": name,
                "type": robot.urdf.joint_type(name),
                "lower": float(lo),
                "upper": float(hi),
                "effort_limit": float(eff),
                "velocity_limit": float(vel),
                "body_mass_kg": float(model.inertias[j].mass),
            }
        )
    links = {}
    for link in robot.urdf.link_names:
        shapes = robot.urdf.shapes(link, collision=True)
        if shapes:
            links[link] = [s.kind for s in shapes]
    return {
        "name": robot.name,
        "urdf": str(robot.urdf.path),
        "pinocchio_version": pin.__version__,
        "nq": robot.nq,
        "nv": robot.nv,
        "q": ["x_c", "y_c", "phi", *robot.arm_joint_names],
        "v": ["w_r", "w_l", *(f"{n}_rate" for n in robot.arm_joint_names)],
        "task": ["x_e", "y_e", "z_e", "x_c", "y_c"],
        "drive": {
            "right_wheel": robot.drive.right_joint,
            "left_wheel": robot.drive.left_joint,
            "wheel_radius_R_m": robot.wheel_radius,
            "half_track_b_m": robot.half_track,
            "offset_d_m": robot.offset,
            "axle_centre_in_platform_m": [robot.drive.axle_x, robot.drive.axle_y],
        },
        "platform_mass_kg": float(model.inertias[1].mass),
        "total_mass_kg": float(pin.computeTotalMass(model)),
        "end_effector_frame": robot.ee_frame,
        "arm_joints": arm,
        "collision_geometry": links,
        "at_neutral": {
            "q": [float(x) for x in q0],
            "ee_position_m": [float(x) for x in robot.ee_position(q0)],
            "task_manipulability": meas.task.manipulability,
            "task_sigma_min": meas.task.sigma_min,
            "arm_manipulability": meas.arm.manipulability,
            "task_det": None if np.isnan(meas.task.det) else meas.task.det,
        },
    }
