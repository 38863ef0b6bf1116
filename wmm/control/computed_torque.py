r"""Task-space computed-torque control, Eqs. (21)-(24).

With the task error :math:`e = X_d - X` and the commanded task acceleration

.. math:: a_x = \ddot X_d + k_v \dot e + k_p e,

the resolved acceleration of Eq. (21) is :math:`\dot v = J^{-1}(a_x - \dot J v)`
and the torque is Eq. (11) solved for :math:`\tau`:

.. math:: \tau = B^{-1} (M \dot v + h)
         = M_x (\ddot X_d + k_v \dot e + k_p e) + C_x + G_x,

with :math:`M_x = B^{-1} M J^{-1}`, :math:`C_x = B^{-1}(C - M J^{-1}\dot J v)`,
:math:`G_x = B^{-1} G` of Eq. (22): Eq. (24). On the exact model the closed
loop is :math:`\ddot e + k_v \dot e + k_p e = 0`, Eq. (23).

**Which inverse.** ``J^#`` is the damped least-squares inverse
:math:`J^T (J J^T + \lambda^2 I)^{-1}`, with :math:`\lambda = 0` away from
singularities, where it is the exact :math:`J^{-1}` for a square J (the paper's
robot) and the minimum-norm pseudo-inverse for a wide J (TIAGo, 5 x 12).
When the smallest singular value :math:`\sigma_{min}` of J falls below
``sigma_threshold``, the damping grows continuously,
:math:`\lambda^2 = \lambda_{max}^2 (1 - (\sigma_{min}/\sigma_{thr})^2)`
(Maciejewski & Klein's variable damping), which bounds
:math:`\|J^\#\| \le \max(1/\sigma_{thr}, 1/(2\lambda_{max}))` (with the defaults,
:math:`\lambda_{max} = \sigma_{thr}`, the gain along the weakest direction is
:math:`\sigma/\sigma_{thr}^2`: at most :math:`1/\sigma_{thr}` = 100 rad/m, and
continuous) and so the torques; the controller logs when
damping engages and releases. The damping acts on the singular values of J, so
:math:`\lambda` is in J's units (m/rad), which is why the inverse is not
inertia-weighted: the torque is still dynamically exact for the chosen
:math:`\dot v`, only the choice of :math:`\dot v` among those that realise
:math:`a_x` is kinematic. The solve and the damping schedule are
:func:`~wmm.model.dls.damped_least_squares` (Cholesky) and
:func:`~wmm.model.dls.variable_damping`; away from singularities a square J is
solved directly (LU).

**Redundancy.** For a wide J the null space is used for posture damping and
joint-limit avoidance: :math:`\dot v \mathrel{+}= (I - J^\# J)\,\dot v_0`,
:math:`\dot v_0 = -k_d v - k_p^{null} (q_{arm} - q_{rest}) - k_{lim} (q_{arm} - \mathrm{clip}(q_{arm}))`
on the arm joints (the rate damping also on the wheels), the clip being to the
limits less ``limit_margin``; so self-motions (TIAGo's head and elbow) do not
drift and the spare joints keep away from their limits. A robot without
redundancy (the paper's: 5 inputs, 5 task coordinates) has no null space: its
posture follows from the task, and the planner keeps it (docs/planning.md).
"""

from __future__ import annotations

import logging
import math

import numpy as np
from scipy.linalg import lapack

from ..errors import ConfigurationError, ControlError
from ..model.dls import damped_least_squares, variable_damping
from ..model.kernel import RobotKernel, TaskTerms
from ..model.measures import SvdMeasures, svd_measures
from ..model.robot import Robot
from ..params import ControlParams
from ..task import TASK_DIM, ControlOutput, TaskReference
from .gains import TaskGains

__all__ = ["ComputedTorqueController", "ZeroTorqueController"]

log = logging.getLogger(__name__)


def _task_measures(J: np.ndarray, q: np.ndarray) -> SvdMeasures:
    """:func:`~wmm.model.measures.svd_measures` of the task Jacobian, its failure a ControlError."""
    try:
        return svd_measures(J)
    except ConfigurationError as exc:
        raise ControlError(
            f"the SVD of the task Jacobian failed (non-finite J at q = {q})"
        ) from exc


class ComputedTorqueController:
    """Computed-torque control of the task ``X = [x_e, y_e, z_e, x_c, y_c]``.

    Args:
        robot: the robot.
        params: gains and thresholds (:class:`~wmm.params.ControlParams`).
        gains: explicit gains; default critically damped from ``params``.
        rest_posture: (n_arm,) arm posture the null-space term pulls towards
            (redundant robots); default: the posture at the first call.
        torque_limit: (nv,) [N m] limits used when ``params.torque_limits``;
            default the URDF's effort limits (a joint with ``effort="0"``
            has none).
    """

    def __init__(
        self,
        robot: Robot,
        params: ControlParams | None = None,
        gains: TaskGains | None = None,
        rest_posture: np.ndarray | None = None,
        torque_limit: np.ndarray | None = None,
    ) -> None:
        self.robot = robot
        self.params = params or ControlParams()
        self.gains = gains or TaskGains.from_params(self.params)
        self.kernel = RobotKernel(robot)
        self.nv = robot.nv
        self.redundant = robot.nv > TASK_DIM
        if robot.nv < TASK_DIM:
            raise ControlError(
                f"{robot.name} has {robot.nv} inputs for {TASK_DIM} task coordinates; task-space control needs nv >= {TASK_DIM}"
            )
        self.rest_posture = (
            None if rest_posture is None else robot.check_q(np.r_[0, 0, 0, rest_posture])[3:]
        )
        if torque_limit is None:
            # URDFs often write effort="0" for "not given": no limit on that joint.
            limit = np.where(robot.effort_limit > 0.0, robot.effort_limit, np.inf)
        else:
            limit = np.asarray(torque_limit, dtype=float)
            if limit.shape != (robot.nv,) or np.any(~(limit > 0)):
                raise ControlError(
                    f"torque_limit must be ({robot.nv},) values > 0 [N m] (inf: no limit), got {limit}"
                )
        self.torque_limit = np.array(limit, dtype=float)
        B = robot.input_matrix
        self._B_inv = None if np.array_equal(B, np.eye(robot.nv)) else np.linalg.inv(B)
        # The band the limit spring leaves free: the URDF limits less the margin, never
        # narrower than the joint's mid-point; continuous joints have none.
        m = self.params.limit_margin
        mid = 0.5 * (robot.arm_lower + robot.arm_upper)
        cont = robot.arm_continuous
        self._limit_lo = np.where(cont, -np.inf, np.minimum(robot.arm_lower + m, mid))
        self._limit_hi = np.where(cont, np.inf, np.maximum(robot.arm_upper - m, mid))
        self._kp = self.gains.kp
        self._kv = self.gains.kv
        self._thr = self.params.sigma_threshold
        self._lam_max2 = self.params.damping_max**2
        self._damped_prev = False
        self._saturated_prev = False
        #: The joints held at their limits by the last compute(): (held mask, side +1 upper
        #: / -1 lower), which torque() keeps (see _bound_by_limits); None: none decided yet.
        self._held: tuple[np.ndarray, np.ndarray] | None = None

    def _bound_by_limits(self, q, v, J, rhs, lam2, v0, v_dot, decide: bool) -> np.ndarray:
        r"""The task solved with the arm joints that would pass a limit held to it.

        A velocity damper per joint: the speed towards a URDF limit may be at most
        :math:`k_v (d - s)` (``d`` the distance to the limit, ``s`` = 0.01 rad or m,
        :math:`k_v = \omega_n`), reached with the acceleration bound
        :math:`a \le k_a (w_{max} - w)`, :math:`k_a = 4 \omega_n`. A joint whose solved
        acceleration breaks its bound is given the bound, its column is taken out of
        the task Jacobian, and the task (and the null-space motion of the others) is
        solved again for the rest; repeated until no free joint breaks its bound. The
        task is then met as far as the remaining joints can (least squares).

        ``decide`` (:meth:`compute`, at every control update and step end): choose the
        held joints so, and keep them. Otherwise (:meth:`torque`, at an integrator's
        stages) the joints the last :meth:`compute` held stay held, each at the bound of
        the side it broke, and no other is: within an integration step the law is then a
        smooth function of the state (deciding again at every stage switched it on and
        off, and the adaptive step collapsed where a held joint stayed at its bound).
        With the ``reference`` integrator (only :meth:`compute`) this changes nothing.
        """
        last = self._held
        if not decide and (last is None or not last[0].any()):
            return v_dot  # an integrator's stage with no joint held: nothing to compute
        robot = self.robot
        kv, ka, s = self.params.omega_n, 4.0 * self.params.omega_n, 0.01
        arm, w = q[3:], v[2:]
        cont = robot.arm_continuous
        lo = np.where(cont, -np.inf, robot.arm_lower)
        hi = np.where(cont, np.inf, robot.arm_upper)
        a_hi = ka * (kv * (hi - s - arm) - w)
        a_lo = ka * (-kv * (arm - lo - s) - w)
        if not decide and last is not None:  # not None: else it returned above
            held, side = last
            return self._solve_held(J, rhs, lam2, v0, held, np.where(side > 0, a_hi, a_lo)[held])
        held = np.zeros(robot.n_arm, dtype=bool)
        side = np.zeros(robot.n_arm)
        for _ in range(robot.n_arm):
            acc = v_dot[2:]
            over = ~held & ((acc > a_hi) | (acc < a_lo))
            if not over.any():
                break
            held |= over
            side[over] = np.where(acc[over] > a_hi[over], 1.0, -1.0)
            v_dot = self._solve_held(J, rhs, lam2, v0, held, np.clip(acc, a_lo, a_hi)[held])
        self._held = (held, side)
        return v_dot

    @staticmethod
    def _solve_held(J, rhs, lam2, v0, held, fixed) -> np.ndarray:
        """The task on the arm joints not ``held``, the held ones at the accelerations
        ``fixed`` (least squares if the free ones cannot meet it)."""
        cols = 2 + np.flatnonzero(held)
        J_free = J.copy()
        J_free[:, cols] = 0.0
        v0_free = v0.copy()
        v0_free[cols] = 0.0
        v_dot = damped_least_squares(
            J_free, rhs - J[:, cols] @ fixed, lam2 + 1e-9, null=v0_free, method="cholesky"
        )
        v_dot[cols] = fixed
        return v_dot

    def reset(self) -> None:
        """Forget the logged damping/saturation state and the held joints (the rest posture
        is kept)."""
        self._damped_prev = False
        self._saturated_prev = False
        self._held = None

    def compute(
        self,
        q: np.ndarray,
        v: np.ndarray,
        ref: TaskReference,
        wheel_angles: np.ndarray | None = None,
        t: float | None = None,
        terms: TaskTerms | None = None,
    ) -> ControlOutput:
        """Torques of Eq. (24) at state ``(q, v)`` for the reference ``ref``.

        Args:
            q, v: state (reduced configuration and independent velocities).
            ref: desired task motion.
            wheel_angles: (2,) [rad], for the exact inertia of robots whose
                wheels are not axisymmetric.
            t: [s] time, only for log messages.
            terms: the kinematic and dynamic terms at ``(q, v)`` if the caller
                has them already (the simulator does).

        Raises:
            ControlError: the torque came out non-finite (a NaN state or
                reference); the message names the entries.
        """
        if terms is None:
            terms = self.kernel.task_terms(q, v, wheel_angles)
        tau, X_dot, e, e_dot, v_dot, sigma_min, manip, lam2, damped, saturated = self._law(
            q, v, ref, terms
        )
        self._log_transitions(damped, saturated, sigma_min, tau, t)
        lam = math.sqrt(lam2)
        return ControlOutput(
            tau, terms.X, X_dot, e, e_dot, v_dot, sigma_min, manip, lam, damped, saturated
        )

    def torque(
        self, q: np.ndarray, v: np.ndarray, ref: TaskReference, terms: TaskTerms
    ) -> np.ndarray:
        """(nv,) the torques of :meth:`compute` [N m], and nothing else: no log, no state.

        The control law as a function of the state, which an integrator may evaluate at
        any stage of a step (:mod:`wmm.sim.adaptive`); ``terms`` are the model's terms at
        ``(q, v)``. The rest posture must have been set (a first :meth:`compute` does).

        Raises:
            ControlError: as :meth:`compute`.
        """
        return self._law(q, v, ref, terms, measured=False)[0]

    def _law(self, q, v, ref: TaskReference, terms: TaskTerms, measured: bool = True) -> tuple:
        """Eqs. (21)-(24) at one state: ``(tau, X_dot, e, e_dot, v_dot, sigma_min,
        manipulability, lambda^2, damped, saturated)``.

        ``measured=False`` (:meth:`torque`) skips the SVD where it can: ``sigma_min >=
        sigma_threshold`` exactly when ``J J^T - sigma_threshold^2 I`` is positive
        definite (one Cholesky factorisation), and then no damping is needed; the
        measures come back as NaN."""
        J, M, h = terms.J, terms.M, terms.h
        X_dot = J @ v
        e = ref.X_d - terms.X
        e_dot = ref.Xd_dot - X_dot
        rhs = ref.Xd_ddot + self._kv * e_dot + self._kp * e - terms.drift

        if measured or not self._well_conditioned(J):
            manip, sigma_min, _ = _task_measures(J, q)
            lam2 = variable_damping(sigma_min, self._thr, self._lam_max2)
        else:
            manip = sigma_min = math.nan
            lam2 = 0.0
        damped = lam2 > 0.0

        if not self.redundant and not damped:
            # A square J away from singularities: v_dot = J^-1 rhs.
            _, _, v_dot, info = lapack.dgesv(J, rhs)
            if info != 0:  # exactly singular: fall back to the damped inverse
                damped, lam2 = True, self._lam_max2
        if self.redundant or damped:
            v0 = None
            if self.redundant:
                rest = self.rest_posture
                if rest is None:
                    rest = self.rest_posture = np.array(q[3:], dtype=float)
                v0 = -self.params.null_damping * v
                v0[2:] -= self.params.null_stiffness * (q[3:] - rest)
                # Joint limits: a stiff spring back into [lower + margin, upper - margin].
                arm = q[3:]
                v0[2:] -= self.params.limit_stiffness * (
                    arm - np.clip(arm, self._limit_lo, self._limit_hi)
                )
            try:
                v_dot = damped_least_squares(J, rhs, lam2, null=v0, method="cholesky")
            except ConfigurationError as exc:
                raise ControlError(
                    f"J J^T + lambda^2 I is not positive definite (sigma_min = {sigma_min:.3g})"
                ) from exc
            if self.redundant and self.params.hard_limits:
                v_dot = self._bound_by_limits(q, v, J, rhs, lam2, v0, v_dot, decide=measured)

        tau = M @ v_dot + h
        if self._B_inv is not None:
            tau = self._B_inv @ tau
        saturated = False
        if self.params.torque_limits:
            lim = self.torque_limit
            if (np.abs(tau) > lim).any():
                saturated = True
                tau = np.clip(tau, -lim, lim)
        if not math.isfinite(float(tau @ tau)):
            bad = np.flatnonzero(~np.isfinite(tau)).tolist()
            raise ControlError(
                f"non-finite torque in entries {bad} (sigma_min = {sigma_min:.3g}); check the state and reference"
            )
        return tau, X_dot, e, e_dot, v_dot, sigma_min, manip, lam2, damped, saturated

    def _well_conditioned(self, J: np.ndarray) -> bool:
        """``sigma_min(J) > sigma_threshold``, by a Cholesky factorisation of
        ``J J^T - sigma_threshold^2 I`` (positive definite exactly then)."""
        G = J @ J.T
        G.flat[:: G.shape[0] + 1] -= self._thr * self._thr
        return lapack.dpotrf(G, lower=0, clean=0)[1] == 0

    def _log_transitions(
        self, damped: bool, saturated: bool, sigma_min: float, tau: np.ndarray, t: float | None
    ) -> None:
        when = "" if t is None else f" at t = {t:.3f} s"
        if damped != self._damped_prev:
            if damped:
                log.info(
                    "damped inverse engaged%s: sigma_min = %.3g < %.3g m/rad",
                    when,
                    sigma_min,
                    self._thr,
                )
            else:
                log.info("damped inverse released%s: sigma_min = %.3g m/rad", when, sigma_min)
            self._damped_prev = damped
        if saturated != self._saturated_prev:
            if saturated:
                log.info("torque saturation%s: |tau| = %s", when, np.round(np.abs(tau), 3))
            else:
                log.info("torque saturation released%s", when)
            self._saturated_prev = saturated


class ZeroTorqueController:
    """ "Controller off": zero torques, with the errors still measured (for free-motion runs).

    A :class:`~wmm.task.Controller` like :class:`ComputedTorqueController`, so that the
    simulator can run passive dynamics, e.g. to check energy conservation.
    """

    def __init__(self, robot: Robot, params: ControlParams | None = None) -> None:
        self.robot = robot
        self.params = params or ControlParams()
        self.kernel = RobotKernel(robot)

    def reset(self) -> None:
        """Nothing to reset."""

    def compute(
        self,
        q: np.ndarray,
        v: np.ndarray,
        ref: TaskReference,
        wheel_angles: np.ndarray | None = None,
        t: float | None = None,
        terms: TaskTerms | None = None,
    ) -> ControlOutput:
        """Zero torque; errors, rates and measures as :meth:`ComputedTorqueController.compute`."""
        if terms is None:
            terms = self.kernel.task_terms(q, v, wheel_angles)
        X_dot = terms.J @ v
        manip, sigma_min, _ = _task_measures(terms.J, q)
        zero = np.zeros(self.robot.nv)
        return ControlOutput(
            zero,
            terms.X,
            X_dot,
            ref.X_d - terms.X,
            ref.Xd_dot - X_dot,
            zero.copy(),
            sigma_min,
            manip,
            0.0,
            False,
            False,
        )

    def torque(
        self, q: np.ndarray, v: np.ndarray, ref: TaskReference, terms: TaskTerms
    ) -> np.ndarray:
        """(nv,) zero torques (:meth:`ComputedTorqueController.torque`)."""
        return np.zeros(self.robot.nv)
