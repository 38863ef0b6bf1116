"""Benchmarks of the control loop: one closed-loop step, and the real-time factor."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..control import CircleLineReference, ComputedTorqueController
from ..model import Robot
from ..params import SimParams
from ..sim import Simulator
from .timing import BenchResult, time_pair

__all__ = ["bench_control", "tracking_start"]


def tracking_start(robot: Robot) -> np.ndarray:
    """A regular start configuration: the paper's robot with the elbow bent, TIAGo mid-range."""
    q0 = robot.neutral_configuration()
    if robot.n_arm == 3:
        q0[3:] = [0.0, 0.3, -1.2]
    else:
        q0[3:] = 0.5 * (robot.arm_lower + robot.arm_upper)
    return q0


def bench_control(robot: Robot, quick: bool = False) -> list[BenchResult]:
    """Closed-loop step (controller + RK4) against its bare Pinocchio calls; real-time factor."""
    number, repeat = (200, 3) if quick else (1000, 7)
    q0 = tracking_start(robot)
    X0 = robot.task_position(q0)
    ref = CircleLineReference.through(X0, heading=q0[2])
    sim = Simulator(robot, ComputedTorqueController(robot), SimParams(duration=10.0))
    kernel, ctrl = sim.kernel, sim.controller
    rng = np.random.default_rng(0)
    v = 0.1 * rng.normal(size=robot.nv)
    w = np.zeros(2)
    y = np.concatenate([q0, w, v])
    r0 = ref(0.5)

    def closed_loop_step():
        q, w_, v_ = y[: robot.nq], y[robot.nq : robot.nq + 2], y[robot.nq + 2 :]
        terms = kernel.task_terms(q, v_, w_)
        out = ctrl.compute(q, v_, r0, w_, None, terms)
        v_dot0 = kernel.solve_reduced(terms.M, terms.h, kernel.input_torque(out.tau))
        sim.step(y, out.tau, v_dot0)

    model, data = robot.model, robot.model.createData()
    qf = kernel.full_q(q0, w).copy()
    vf = kernel.H @ v
    tf = kernel.joint_torque(np.ones(robot.nv))
    A, gamma = kernel.A, np.zeros(3)
    lwa, ee, pc = pin.LOCAL_WORLD_ALIGNED, robot.ee_frame_id, robot.platform_frame_id

    def bare():
        pin.computeAllTerms(model, data, qf, vf)
        pin.getFrameJacobian(model, data, ee, lwa)
        pin.getFrameJacobian(model, data, pc, lwa)
        pin.updateFramePlacement(model, data, ee)
        pin.updateFramePlacement(model, data, pc)
        pin.getFrameClassicalAcceleration(model, data, ee, lwa)
        pin.getFrameClassicalAcceleration(model, data, pc, lwa)
        pin.getFrameVelocity(model, data, pc, lwa)
        for _ in range(3):
            pin.forwardDynamics(model, data, qf, vf, tf, A, gamma)

    t, tb = time_pair(closed_loop_step, bare, number, repeat)
    rows = [
        BenchResult(
            "control",
            robot.name,
            "closed-loop step (controller + RK4)",
            t * 1e6,
            "us",
            tb * 1e6,
            t / tb,
            "bare: computeAllTerms, 2 frame Jacobians, frame placements, accelerations and velocity, 3 constrained forwardDynamics",
        )
    ]
    duration = 2.0 if quick else 10.0
    best = 0.0
    for _ in range(1 if quick else 2):
        tr = sim.run(ref, q0, duration=duration)
        best = max(best, tr.real_time_factor)
    rows.append(
        BenchResult(
            "control",
            robot.name,
            f"real-time factor, {duration:g} s tracking at 1 kHz",
            best,
            "x",
            note=f"simulated s per wall s; {1e6 / (best * 1000):.0f} us per 1 ms step incl. reference and recording",
        )
    )
    return rows
