"""Benchmarks of the model layer: ``task_jacobian`` and ``reduced_dynamics``."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model import Robot
from .timing import BenchResult, time_pair

__all__ = ["bench_model"]


def bench_model(robot: Robot, number: int = 2000, repeat: int = 7) -> list[BenchResult]:
    """Time ``task_jacobian`` and ``reduced_dynamics`` against the Pinocchio calls they make."""
    rng = np.random.default_rng(0)
    q = robot.random_configuration(rng)
    v = rng.normal(size=robot.nv)
    model, data = robot.model, robot.model.createData()
    qf = robot.full_configuration(q)
    vf = robot.full_velocity(v)
    lwa = pin.LOCAL_WORLD_ALIGNED
    ee, pc = robot.ee_frame_id, robot.platform_frame_id

    def bare_jacobian():
        pin.computeJointJacobians(model, data, qf)
        pin.updateFramePlacements(model, data)
        pin.getFrameJacobian(model, data, ee, lwa)
        pin.getFrameJacobian(model, data, pc, lwa)

    def bare_dynamics():
        pin.crba(model, data, qf)
        pin.nonLinearEffects(model, data, qf, vf)

    out = []
    for name, fn, bare, what in (
        (
            "task_jacobian",
            lambda: robot.task_jacobian(q),
            bare_jacobian,
            "computeJointJacobians + updateFramePlacements + 2 getFrameJacobian",
        ),
        (
            "reduced_dynamics",
            lambda: robot.reduced_dynamics(q, v),
            bare_dynamics,
            "crba + nonLinearEffects",
        ),
    ):
        t, tb = time_pair(fn, bare, number, repeat)
        out.append(
            BenchResult("model", robot.name, name, t * 1e6, "us", tb * 1e6, t / tb, f"bare: {what}")
        )
    return out
