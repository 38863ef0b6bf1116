"""The result of a simulation: named arrays, one row per recorded control update."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

__all__ = ["STATUSES", "RunStatus", "Trajectory"]


class RunStatus(str, Enum):
    """How a run ended. A ``str``: each member equals its value (``RunStatus.STOPPED ==
    "stopped"``), prints as it and is written to JSON as it.

    ``completed``: ran for the whole duration; ``stopped``: the reference or a
    callback ended the run (goal reached, planner stall: see ``reason``);
    ``diverged``: the simulation could not go on (non-finite state, singular
    mass matrix, task error past its bound, controller failure).
    """

    COMPLETED = "completed"
    STOPPED = "stopped"
    DIVERGED = "diverged"

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:  # the value's, as __str__ (not Enum's name)
        return str.__format__(self, spec)


#: The values of :class:`RunStatus`, in its order.
STATUSES = tuple(s.value for s in RunStatus)


@dataclass(frozen=True)
class Trajectory:
    """A closed-loop run. Arrays have one row per recorded sample (read-only); the
    last row is always the final state (at the end of the run, at a stop, or at the
    control update whose task error exceeded ``max_task_error``).

    Attributes:
        t: (N,) time [s].
        q: (N, nq) reduced configuration ``[x_c, y_c, phi, arm...]``.
        wheel_angles: (N, 2) ``[theta_r, theta_l]`` [rad].
        v: (N, nv) independent velocities ``[w_r, w_l, arm rates...]``.
        tau: (N, nv) torques applied from this sample on (zero-order hold) [N m].
        X: (N, 5) task position ``[x_e, y_e, z_e, x_c, y_c]`` [m].
        X_d: (N, 5) desired task position [m].
        Xd_dot: (N, 5) desired task rate [m/s].
        e: (N, 5) task error ``X_d - X`` [m].
        e_dot: (N, 5) task rate error [m/s].
        manipulability: (N,) Yoshikawa's measure of the task Jacobian.
        arm_manipulability: (N,) the same for the arm's position Jacobian alone.
        sigma_min: (N,) smallest singular value of the task Jacobian [m/rad].
        sigma_threshold: the controller's threshold for damping [m/rad];
            ``sigma_min - sigma_threshold`` is the singular-value margin.
        damped: (N,) the damped inverse was active.
        saturated: (N,) a torque was clipped.
        constraint_residual: (N,) Eq. (5) evaluated on the platform-point
            velocity from Pinocchio's kinematics [m/s].
        energy: (N,) kinetic plus potential energy [J].
        status: how the run ended (:class:`RunStatus`).
        reason: why the run ended, in words naming the quantity at fault.
        steps: the run's length in steps of ``dt``: the reference integrator's steps (the
            adaptive integrator's own, fewer and longer, are in ``extras``).
        wall_time: [s] wall-clock time of the run.
        dt: [s] integrator step.
        control_period: [s] controller period.
    """

    t: np.ndarray
    q: np.ndarray
    wheel_angles: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    X: np.ndarray
    X_d: np.ndarray
    Xd_dot: np.ndarray
    e: np.ndarray
    e_dot: np.ndarray
    manipulability: np.ndarray
    arm_manipulability: np.ndarray
    sigma_min: np.ndarray
    damped: np.ndarray
    saturated: np.ndarray
    constraint_residual: np.ndarray
    energy: np.ndarray
    sigma_threshold: float
    status: RunStatus
    reason: str
    steps: int
    wall_time: float
    dt: float
    control_period: float
    extras: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", RunStatus(self.status))
        for value in self.__dict__.values():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    @property
    def ok(self) -> bool:
        """False if the run diverged."""
        return self.status != RunStatus.DIVERGED

    @property
    def sim_time(self) -> float:
        """[s] simulated time covered (``steps * dt``)."""
        return self.steps * self.dt

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("inf")

    @property
    def ee_error(self) -> np.ndarray:
        """(N,) end-effector position error norm [m]."""
        return np.linalg.norm(self.e[:, :3], axis=1)

    @property
    def platform_error(self) -> np.ndarray:
        """(N,) platform-point position error norm [m]."""
        return np.linalg.norm(self.e[:, 3:], axis=1)

    def __len__(self) -> int:
        return len(self.t)
