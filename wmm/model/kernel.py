r"""The hot path of the control loop: what a controller and an integrator evaluate each step.

:class:`RobotKernel` wraps a :class:`~wmm.model.robot.Robot` with its own
Pinocchio ``Data`` and preallocated buffers, and skips the input checks of the
public :class:`Robot` methods (its callers, the controller and the simulator,
hold arrays of the right shape). It computes the same quantities; the tests
check that against the public methods.

Forward dynamics, ``v_dot = M^{-1} (B tau - h)`` of Eq. (11), is evaluated one of
two ways, which give the same result to round-off (tested):

* ``"kkt"`` (default): Pinocchio's constrained forward dynamics on the full
  model, ``M_full a + nle = S tau + A^T lambda``, ``A a = 0``, where the rows of
  ``A`` span the constraints ``v_pin = H_l v`` (``A H_l = 0``; ``A`` is constant,
  so the drift ``-A_dot v_pin`` is zero). Projecting with ``H_l^T`` removes
  ``lambda`` and leaves Eq. (11) with ``a = H_l v_dot``; Pinocchio solves the
  KKT system in C++, one call per evaluation.
* ``"reduced"``: ``M = H_l^T M_full H_l``, ``h = H_l^T nle`` from CRBA and RNEA,
  then a Cholesky solve (LAPACK ``dposv``), as Eq. (11) is written.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from ..errors import ConfigurationError, SimulationError
from .robot import TASK_DIM, Robot

__all__ = ["DYNAMICS_METHODS", "RobotKernel", "TaskTerms"]

DYNAMICS_METHODS = ("kkt", "reduced")


class TaskTerms(NamedTuple):
    """Everything task-space control needs at one state.

    Attributes:
        X: (5,) task position ``[x_e, y_e, z_e, x_c, y_c]`` [m].
        J: (5, nv) task Jacobian.
        drift: (5,) ``J_dot v`` [m/s^2].
        M: (nv, nv) reduced inertia of Eq. (11).
        h: (nv,) reduced nonlinear effects of Eq. (11).
        platform_twist: (3,) ``[x_c', y_c', phi']`` of P_c from Pinocchio's
            kinematics (world axes) [m/s, rad/s]: Eq. (5) must hold for it
            (``None`` when :meth:`RobotKernel.task_terms` was asked not to compute it).
    """

    X: np.ndarray
    J: np.ndarray
    drift: np.ndarray
    M: np.ndarray
    h: np.ndarray
    platform_twist: np.ndarray | None


class RobotKernel:
    """Fast, unchecked evaluation of a robot's kinematics and dynamics.

    Args:
        robot: the robot.
        dynamics: ``"kkt"`` or ``"reduced"`` (module docstring).
    """

    def __init__(self, robot: Robot, dynamics: str = "kkt") -> None:
        if dynamics not in DYNAMICS_METHODS:
            raise ConfigurationError(
                f"unknown dynamics method {dynamics!r}; choose one of {', '.join(DYNAMICS_METHODS)}"
            )
        self.robot = robot
        self.dynamics = dynamics
        model = robot.model
        self.model = model
        self.data = model.createData()
        self.nq, self.nv = robot.nq, robot.nv
        H = np.array(robot.local_velocity_map)
        self.H = H
        self.Ht = np.ascontiguousarray(H.T)
        drive = robot.drive
        self._signs = (drive.right_sign, drive.left_sign)
        idx = robot.indices
        # v_dot from a = H_l v_dot: the wheel and arm rows of H_l are +-1 and 1.
        rows = np.array([*idx.wheel_idx_v, *idx.arm_idx_v], dtype=int)
        self._v_rows = rows
        self._v_signs = np.array([*self._signs, *np.ones(robot.n_arm)])
        # a = H_l v_dot has a unique solution: v_dot = H_l^+ a (exact, H_l has full column rank).
        self.H_pinv = np.linalg.pinv(H)
        # Constraint matrix A (3 x nv_pin): v_root - H_root [w_r, w_l] = 0.
        iv0 = idx.root_idx_v
        A = np.zeros((3, model.nv))
        A[:, iv0 : iv0 + 3] = np.eye(3)
        A[:, idx.wheel_idx_v[0]] = -H[iv0 : iv0 + 3, 0] * self._signs[0]
        A[:, idx.wheel_idx_v[1]] = -H[iv0 : iv0 + 3, 1] * self._signs[1]
        if np.abs(A @ H).max() > 1e-12:  # pragma: no cover - a construction error
            raise SimulationError("internal: constraint matrix does not annihilate H_l")
        self.A = A
        self._gamma = np.zeros(3)
        # Torques on Pinocchio's joints: tau_pin = S tau.
        self._B = np.array(robot.input_matrix)
        self._B_is_identity = bool(np.array_equal(self._B, np.eye(self.nv)))
        self._qf = pin.neutral(model)
        self._ee, self._pc = robot.ee_frame_id, robot.platform_frame_id
        self._arm_iv = idx.arm_idx_v
        self._lwa = pin.LOCAL_WORLD_ALIGNED

    # ------------------------------------------------------------ configuration
    def full_q(self, q: np.ndarray, wheel_angles: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio configuration for the reduced ``q`` (a buffer reused by the next call)."""
        return self.robot.full_configuration_unchecked(q, wheel_angles, self._qf)

    # --------------------------------------------------------------- kinematics
    def task_terms(
        self,
        q: np.ndarray,
        v: np.ndarray,
        wheel_angles: np.ndarray | None = None,
        twist: bool = True,
    ) -> TaskTerms:
        """:class:`TaskTerms` at ``(q, v)``: one ``computeAllTerms`` pass (CRBA, RNEA at zero
        joint acceleration, Jacobians), then frame queries; ``twist=False`` leaves
        ``platform_twist`` out (``None``: a controller does not need it, an integrator's
        inner stage does not record it)."""
        model, data = self.model, self.data
        qf = self.full_q(q, wheel_angles)
        vf = self.H @ v
        pin.computeAllTerms(model, data, qf, vf)
        lwa, ee, pc = self._lwa, self._ee, self._pc
        J = (
            np.concatenate(
                (
                    pin.getFrameJacobian(model, data, ee, lwa)[:3],
                    pin.getFrameJacobian(model, data, pc, lwa)[:2],
                )
            )
            @ self.H
        )
        M = self.Ht @ data.M @ self.H
        h = self.Ht @ data.nle
        # computeAllTerms ran RNEA at zero joint acceleration: data.v and data.a are what the
        # frames' classical accelerations (J_dot v) need; no second kinematics pass.
        X = np.concatenate(
            (
                pin.updateFramePlacement(model, data, ee).translation,
                pin.updateFramePlacement(model, data, pc).translation[:2],
            )
        )
        drift = np.concatenate(
            (
                pin.getFrameClassicalAcceleration(model, data, ee, lwa).linear,
                pin.getFrameClassicalAcceleration(model, data, pc, lwa).linear[:2],
            )
        )
        if not twist:
            return TaskTerms(X, J, drift, M, h, None)
        vel = pin.getFrameVelocity(model, data, pc, lwa)
        return TaskTerms(X, J, drift, M, h, np.concatenate((vel.linear[:2], vel.angular[2:])))

    def task_position(self, q: np.ndarray) -> np.ndarray:
        """(5,) task vector ``X`` at ``q``."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, self.full_q(q))
        X = np.empty(TASK_DIM)
        X[:3] = pin.updateFramePlacement(model, data, self._ee).translation
        X[3:] = pin.updateFramePlacement(model, data, self._pc).translation[:2]
        return X

    def ee_point(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(p_e (3,), J_arm (3, n_arm))``: the end-effector position [m] and the arm's
        position Jacobian at ``q`` (:meth:`Robot.arm_position_jacobian`), from one
        Jacobian pass; the genetic algorithm evaluates them for every candidate."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, self.full_q(q))
        p = pin.updateFramePlacement(model, data, self._ee).translation.copy()
        J = pin.getFrameJacobian(model, data, self._ee, self._lwa)[:3, self._arm_iv]
        return p, J

    # ----------------------------------------------------------------- dynamics
    @staticmethod
    def solve_reduced(M: np.ndarray, h: np.ndarray, Btau: np.ndarray) -> np.ndarray:
        """``v_dot = M^{-1} (B tau - h)`` for given ``M`` and ``h`` (Cholesky, LAPACK ``dposv``).

        Raises:
            SimulationError: ``M`` is not positive definite.
        """
        _, x, info = lapack.dposv(M, Btau - h)
        if info != 0:
            raise SimulationError(
                f"the reduced mass matrix is not positive definite (LAPACK dposv info={info})"
            )
        return x

    def input_torque(self, tau: np.ndarray) -> np.ndarray:
        """``B tau`` (nv,)."""
        return tau if self._B_is_identity else self._B @ tau

    def joint_torque(self, tau: np.ndarray) -> np.ndarray:
        """``S tau`` (model.nv,): the torques on Pinocchio's wheel and arm joints (a new array)."""
        tf = np.zeros(self.model.nv)
        tf[self._v_rows] = self._v_signs * tau
        return tf

    def forward_dynamics_full(
        self,
        q: np.ndarray,
        v: np.ndarray,
        tau_joint: np.ndarray,
        wheel_angles: np.ndarray | None = None,
    ) -> np.ndarray:
        """:meth:`forward_dynamics` with ``tau_joint = joint_torque(tau)`` given (the
        integrator holds it over a step)."""
        model, data = self.model, self.data
        qf = self.full_q(q, wheel_angles)
        if self.dynamics == "kkt":
            a = pin.forwardDynamics(model, data, qf, self.H @ v, tau_joint, self.A, self._gamma)
            return self.H_pinv @ a
        M_full = pin.crba(model, data, qf)
        nle = pin.nonLinearEffects(model, data, qf, self.H @ v)
        return self.solve_reduced(self.Ht @ M_full @ self.H, self.Ht @ nle, self.Ht @ tau_joint)

    def forward_dynamics(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, wheel_angles: np.ndarray | None = None
    ) -> np.ndarray:
        """``v_dot`` (nv,) of Eq. (11) for torques ``tau`` (nv,).

        Raises:
            SimulationError: the mass matrix is singular (the Cholesky solve failed).
        """
        model, data = self.model, self.data
        qf = self.full_q(q, wheel_angles)
        vf = self.H @ v
        if self.dynamics == "kkt":
            a = pin.forwardDynamics(
                model, data, qf, vf, self.joint_torque(tau), self.A, self._gamma
            )
            return self.H_pinv @ a
        M_full = pin.crba(model, data, qf)
        nle = pin.nonLinearEffects(model, data, qf, vf)
        return self.solve_reduced(self.Ht @ M_full @ self.H, self.Ht @ nle, self.input_torque(tau))

    def reduced_dynamics(
        self, q: np.ndarray, v: np.ndarray, wheel_angles: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(M, h)`` of Eq. (11) (unchecked counterpart of :meth:`Robot.reduced_dynamics`)."""
        model, data = self.model, self.data
        qf = self.full_q(q, wheel_angles)
        vf = self.H @ v
        M_full = pin.crba(model, data, qf)
        nle = pin.nonLinearEffects(model, data, qf, vf)
        return self.Ht @ M_full @ self.H, self.Ht @ nle
