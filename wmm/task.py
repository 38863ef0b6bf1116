r"""The task and what passes between a reference source, a controller and a simulator.

The task of Section 2 is the vector :math:`X = [x_e, y_e, z_e, x_c, y_c]` (the
end-effector position and the platform point, :data:`TASK_DIM` = 5 coordinates) with
:math:`\dot X = J(q) v`, Eq. (9). Three kinds of object exchange it:

* a **reference source** (:class:`ReferenceSource`: the planner of
  :mod:`wmm.planning`, the analytic references of :mod:`wmm.control.references`)
  gives the desired motion, a :class:`TaskReference`;
* a **controller** (:class:`Controller`: :mod:`wmm.control`) turns it into torques,
  a :class:`ControlOutput`, which the planner reads back for its motion feedback;
* a **simulator** (:mod:`wmm.sim`) calls both.

These types live here, above the model (whose :class:`~wmm.model.kernel.TaskTerms`
a controller reads) and below the control, planning and simulation layers, so that
none of those imports another for them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np

from .model.robot import TASK_DIM

if TYPE_CHECKING:
    from .model.kernel import TaskTerms
    from .model.robot import Robot
    from .params import ControlParams

__all__ = ["TASK_DIM", "ControlOutput", "Controller", "ReferenceSource", "TaskReference"]


class TaskReference(NamedTuple):
    """Desired task motion at one instant.

    Attributes:
        X_d: (5,) desired ``[x_e, y_e, z_e, x_c, y_c]`` [m].
        Xd_dot: (5,) its rate [m/s].
        Xd_ddot: (5,) its acceleration [m/s^2].
    """

    X_d: np.ndarray
    Xd_dot: np.ndarray
    Xd_ddot: np.ndarray


class ControlOutput(NamedTuple):
    """One evaluation of a controller.

    Attributes:
        tau: (nv,) torques ``[tau_r, tau_l, arm...]`` [N m] (after saturation).
        X: (5,) task position [m].
        X_dot: (5,) task rate ``J v`` [m/s].
        e: (5,) task error ``X_d - X`` [m].
        e_dot: (5,) task rate error [m/s].
        v_dot: (nv,) resolved acceleration, Eq. (21).
        sigma_min: smallest singular value of J [m/rad].
        manipulability: Yoshikawa's ``sqrt(det(J J^T))`` of J.
        damping: lambda of the damped inverse (0 when not damped) [m/rad].
        damped: the damped inverse was active.
        saturated: at least one torque was clipped to its limit.
    """

    tau: np.ndarray
    X: np.ndarray
    X_dot: np.ndarray
    e: np.ndarray
    e_dot: np.ndarray
    v_dot: np.ndarray
    sigma_min: float
    manipulability: float
    damping: float
    damped: bool
    saturated: bool


class ReferenceSource(Protocol):
    """Anything that gives the desired task motion at time ``t`` [s].

    ``last`` is the controller's previous output (``None`` at the start): a
    planner uses its errors for motion feedback. Raising
    :class:`~wmm.signals.StopSimulation` ends the run.

    Optional, for speed (the planner, :class:`~wmm.planning.PathGenerator`, has both): a
    ``state_free_until() -> float`` [s] before which a call would read neither ``q``, ``v``
    nor ``last``, and ``advance(times)`` that moves the source through those times exactly
    as calls would; the adaptive integrator then skips the dense output at the control
    ticks that are neither recorded nor the last of a step.
    """

    def __call__(
        self, t: float, q: np.ndarray, v: np.ndarray, last: ControlOutput | None
    ) -> TaskReference: ...


class Controller(Protocol):
    """What a simulator needs from a controller (:class:`~wmm.control.ComputedTorqueController`,
    :class:`~wmm.control.ZeroTorqueController`).

    Attributes:
        robot: the robot it was built for.
        params: its parameters; the simulator reads ``sigma_threshold`` for the
            trajectory's singular-value margin.
    """

    robot: Robot
    params: ControlParams

    def reset(self) -> None:
        """Forget the state of a previous run."""
        ...

    def compute(
        self,
        q: np.ndarray,
        v: np.ndarray,
        ref: TaskReference,
        wheel_angles: np.ndarray | None = None,
        t: float | None = None,
        terms: TaskTerms | None = None,
    ) -> ControlOutput:
        """Torques and measured task quantities at the state ``(q, v)`` for ``ref``;
        ``terms`` are the model's terms at that state when the caller has them.

        Raises:
            ControlError: the torque cannot be computed (the simulator makes this a
                ``diverged`` run).
        """
        ...
