r"""The reactive-QP baseline: Haviland & Corke's NEO / holistic controller on the wmm robot model.

At each QP update (``ReactiveQPParams.rate``), over the decision variables
:math:`x = [v; \delta]` (the independent velocities
:math:`v = [w_r, w_l, \dot\theta]` and a task slack :math:`\delta \in R^3`),

.. math::
    \min_x\ \tfrac12 x^T Q x + c^T x \quad\text{s.t.}\quad
    J_e(q)\, v + \delta = \nu,\quad G v \le h,\quad x^- \le x \le x^+

(docs/baselines.md, Eqs. B1-B8), with

* :math:`J_e` the end-effector rows of the task Jacobian (3 x nv): the
  nonholonomic platform enters through ``H(q)``, so no velocity the QP picks
  breaks Eq. (5);
* :math:`\nu = \dot p_d + k\,(p_d - p_e)`, clipped to ``speed_ee`` (Eq. B2);
* :math:`Q = \mathrm{diag}(\lambda_q S^T S / e_t,\ \lambda_q I,\ I / e_t)`:
  the platform's forward speed and turn rate (``S``) weighted as RTB weights
  its base joints, ``lambda_q / e_t``, the arm rates ``lambda_q``, the slack
  ``1 / e_t`` with :math:`e_t = \max(|p_d - p_e|_1, e_{min})` (Eq. B3);
* :math:`c = [-(\lambda_q/e_t) k_\epsilon \sin\theta_\epsilon\,\partial\omega/\partial w;\
  -k_m \partial w/\partial\theta;\ 0]`: face the end-effector (its bearing
  :math:`\theta_\epsilon` in the platform frame), and climb the arm's
  manipulability (Eq. B4, :mod:`wmm.baselines.manipulability`);
* ``G v <= h``: joint-limit, obstacle and ground velocity dampers
  (:mod:`wmm.baselines.dampers`, Eqs. B5-B7) and the platform speed (B8);
* bounds: the URDF's velocity limits, and ``slack_limit`` on the slack.

The QP's velocities :math:`v^*` are tracked at every control update by a
joint-space computed-torque law on the reduced dynamics of Eq. (11),

.. math:: \tau = B^{-1}\big(M(q)\,K (v^* - v) + h(q, v)\big)\qquad\text{(B9)},

with the torque limits of :class:`~wmm.params.ControlParams`. On the exact model
the closed loop is :math:`\dot v = K (v^* - v)`: a first-order lag of 1/K. Where
a torque would pass its limit, the commanded acceleration is scaled (its
direction kept) until every torque fits, rather than each torque clipped on
its own: a clipped wheel torque would leave the arm's share of the coupled
inertia uncompensated and swing the arm away from what the QP chose.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import Any, NamedTuple, cast

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from ..interrupt import latch

with latch.deferred():  # qpsolvers imports its compiled backends: no Ctrl-C inside them
    import qpsolvers

from ..collision import ConvexHull, RobotGeometry, Scene, ground_bodies, ground_distances
from ..errors import ControlError
from ..model.kernel import RobotKernel, TaskTerms
from ..model.robot import Robot
from ..params import ControlParams
from ..task import ControlOutput, TaskReference
from .dampers import DamperRows, distance_rows, joint_limit_rows, point_jacobian, stack_rows
from .manipulability import ManipulabilityGradient, manipulability_gradient
from .params import ReactiveQPParams

__all__ = ["QPProblem", "QPSolution", "QPStats", "ReactiveQPController", "clip_servo"]

log = logging.getLogger(__name__)

#: qpsolvers arguments per backend: proxqp's default tolerance (1e-5) is loosened to nothing
#: here, so that both backends give the same solution to 1e-6 (a test says so).
_BACKEND_OPTIONS: dict[str, dict[str, Any]] = {
    "quadprog": {"solver": "quadprog"},
    "proxqp": {"solver": "proxqp", "eps_abs": 1e-9, "eps_rel": 0.0},
}

#: [rad/s or m/s] bound used for a joint whose URDF gives no velocity limit (0 or missing).
_NO_LIMIT = 1e3


def clip_servo(nu: np.ndarray, speed: float) -> np.ndarray:
    r"""Eq. (B2)'s speed limit, horizontal and vertical apart: each part at most ``speed`` [m/s].

    Scaling the whole vector instead (a norm clip) leaves a height error 20 m
    from the goal corrected at 2 % of the servo's rate: the end-effector sank
    to the ground while the manipulability term turned the arm (measured on
    the paper's scenario). Giving the height all of one budget first stopped
    the travel whenever the height was off by more than ``speed / k``.
    """
    out = np.array(nu, dtype=float)
    out[2] = min(max(out[2], -speed), speed)
    horizontal = math.hypot(out[0], out[1])
    if horizontal > speed:
        out[:2] *= speed / horizontal
    return out


def _body_radius(geometry: RobotGeometry, body: int) -> float:
    """[m] radius about its link frame of a sphere holding every collision element of ``body``."""
    out = 0.0
    for e in geometry.elements:
        if e.body_index != body:
            continue
        o = np.asarray(e.origin.translation, dtype=float)
        R = np.asarray(e.origin.rotation, dtype=float)
        if e.kind == "sphere":
            r = float(np.linalg.norm(o)) + e.size[0]
        elif e.kind == "cylinder":
            r = float(np.linalg.norm(o)) + math.hypot(e.size[0], 0.5 * e.size[1])
        elif e.kind == "box":
            r = float(np.linalg.norm(o)) + 0.5 * float(np.linalg.norm(e.size))
        else:  # convex hull: its vertices placed in the link frame
            hull = cast(ConvexHull, e.hull)  # RobotGeometry sets it on every "convex" element
            r = float(np.linalg.norm(np.asarray(hull.vertices) @ R.T + o, axis=1).max())
        out = max(out, r)
    return out


class QPProblem(NamedTuple):
    """The QP of one update, ``x = [v; slack]``, in qpsolvers' form.

    Attributes:
        P: (n, n) cost matrix Q of Eq. (B3).
        c: (n,) linear cost of Eq. (B4).
        A: (3, n) equality ``[J_e, I]``; b: (3,) its right side nu [m/s].
        G: (m, n) inequality rows (dampers, platform speed); h: (m,) [m/s or rad/s].
        lb, ub: (n,) bounds.
        rows: the dampers' rows in ``v`` alone, with their distances and labels.
        nu: (3,) commanded end-effector velocity [m/s].
        error: e_t [m], the L1 error in the weights (after the floor).
        manipulability: the arm's manipulability and its gradient.
        min_distance: [m] smallest robot-obstacle distance within d_i (inf if none).
        min_ground: [m] lowest height of the bodies the arm moves (inf if none within reach).
    """

    P: np.ndarray
    c: np.ndarray
    A: np.ndarray
    b: np.ndarray
    G: np.ndarray
    h: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    rows: DamperRows
    nu: np.ndarray
    error: float
    manipulability: ManipulabilityGradient
    min_distance: float
    min_ground: float


class QPSolution(NamedTuple):
    """The result of one QP update.

    Attributes:
        v: (nv,) the velocities the torque law tracks (zero if the QP had no solution).
        slack: (3,) task slack [m/s].
        found: the backend found a solution.
        problem: the QP that was solved.
        solve_time: [s] wall time of the backend call (qpsolvers included).
    """

    v: np.ndarray
    slack: np.ndarray
    found: bool
    problem: QPProblem
    solve_time: float


@dataclass
class QPStats:
    """Counters over a run (reset by :meth:`ReactiveQPController.reset`).

    Attributes:
        solves: QP updates.
        infeasible: updates whose QP had no solution (the robot was told to stop).
        solve_time: [s] total backend time.
        build_time: [s] total time assembling the QPs (Jacobians, distances, dampers).
        max_rows: the most inequality rows of one QP.
    """

    solves: int = 0
    infeasible: int = 0
    solve_time: float = 0.0
    build_time: float = 0.0
    max_rows: int = 0


class ReactiveQPController:
    """The reactive QP and its velocity-tracking torque law (module docstring).

    Same interface as :class:`~wmm.control.ComputedTorqueController`:
    ``compute(q, v, ref, wheel_angles, t, terms) -> ControlOutput``, ``reset()``,
    ``.robot``, ``.params`` (the :class:`~wmm.params.ControlParams`: torque limits,
    and the ``sigma_threshold`` the simulator records against).

    Args:
        robot: the robot.
        scene: the obstacles; ``None`` for free space (no obstacle rows).
        geometry: the robot's collision bodies for the obstacle and ground
            dampers; default every body of the URDF (the platform's included).
        params: the QP's parameters.
        control: torque limits (``torque_limits``, and ``torque_limit`` below).
        torque_limit: (nv,) [N m] limits when ``control.torque_limits``; default
            the URDF's effort limits (``effort="0"``: no limit).

    The reference's ``X_d[:3]`` and ``Xd_dot[:3]`` are the end-effector set point
    and its rate (Eq. B2); the platform rows of the reference are not used (the
    holistic controller leaves the platform free).
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene | None = None,
        geometry: RobotGeometry | None = None,
        params: ReactiveQPParams | None = None,
        control: ControlParams | None = None,
        torque_limit: np.ndarray | None = None,
    ) -> None:
        self.robot = robot
        self.qp_params = params or ReactiveQPParams()
        self.params = control or ControlParams()
        self.scene = scene if scene is not None and len(scene) else None
        self.geometry = geometry if geometry is not None else RobotGeometry(robot)
        if self.geometry.robot is not robot:
            raise ControlError("the collision geometry was built for another Robot instance")
        self.kernel = RobotKernel(robot)
        self.model = robot.model
        self.data = robot.model.createData()
        self.nv = robot.nv
        p = self.qp_params
        self.period = 1.0 / p.rate
        if torque_limit is None:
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
        self._H = np.array(robot.local_velocity_map)
        self._arm_iv = np.array(robot.indices.arm_idx_v)
        self._ee = robot.ee_frame_id

        # Platform twist [u, omega] = S [w_r, w_l] (the base "joints" RTB weights).
        R, b = robot.wheel_radius, robot.half_track
        self._S = np.array([[R / 2.0, R / 2.0], [R / (2.0 * b), -R / (2.0 * b)]])
        self._StS = self._S.T @ self._S
        # Joint-limit dampers: revolute and prismatic joints have their own distances.
        prismatic = np.array(
            [
                robot.model.joints[robot.model.getJointId(n)].shortname().startswith("JointModelP")
                for n in robot.arm_joint_names
            ]
        )
        self._limit_influence = np.where(prismatic, p.limit_influence_prismatic, p.limit_influence)
        self._limit_stop = np.where(prismatic, p.limit_stop_prismatic, p.limit_stop)
        self._limited = ~np.array(robot.arm_continuous)
        # Bounds of x = [v; slack].
        vel = np.where(robot.velocity_limit > 0.0, robot.velocity_limit, _NO_LIMIT)
        self._ub = np.concatenate([vel, np.full(3, p.slack_limit)])
        self._lb = -self._ub
        # Platform speed rows (Eq. B8): |u| and |d omega| of the platform point.
        along = np.zeros(robot.nv)
        along[:2] = self._S[0]
        across = np.zeros(robot.nv)
        across[:2] = robot.offset * self._S[1]
        self._speed_G = np.vstack([along, -along, across, -across])
        self._speed_h = np.full(4, p.speed_platform)
        # The ground damper acts on the bodies the arm moves up and down (their own geometry,
        # so that finding their lowest points does not walk the platform's elements).
        low = ground_bodies(self.geometry) if p.ground_influence > 0 else ()
        names = [self.geometry.body_names[i] for i in np.flatnonzero(low)]
        self.ground_geometry = RobotGeometry(robot, bodies=names) if names else None
        self._ground_frames = (
            {e.body_index: e.frame_id for e in self.ground_geometry.elements}
            if self.ground_geometry is not None
            else {}
        )
        # A body is skipped while its frame is higher than its radius (about the frame)
        # plus the influence distance: the exact lowest points are needed only near the floor.
        self._ground_reach = (
            [
                (frame, _body_radius(self.ground_geometry, b))
                for b, frame in sorted(self._ground_frames.items())
            ]
            if self.ground_geometry is not None
            else []
        )
        # The cost matrix of Eq. (B3) without its 1 / e_t factors.
        nx = robot.nv + 3
        self._P_fixed = np.zeros((nx, nx))
        self._P_fixed[2 : robot.nv, 2 : robot.nv] = p.joint_weight * np.eye(robot.nv - 2)
        self._P_base = p.joint_weight * self._StS
        self._eye3 = np.eye(3)
        self.stats = QPStats()
        self.last: QPSolution | None = None
        self._v_qp = np.zeros(robot.nv)
        self._t_next = -math.inf
        self._infeasible_prev = False
        self._saturated_prev = False

    def reset(self) -> None:
        """Forget the last QP solution and the counters (a new run starts)."""
        self.stats = QPStats()
        self.last = None
        self._v_qp = np.zeros(self.nv)
        self._t_next = -math.inf
        self._infeasible_prev = False
        self._saturated_prev = False

    # ---------------------------------------------------------------- the QP
    def problem(self, q: np.ndarray, X: np.ndarray, J: np.ndarray, ref: TaskReference) -> QPProblem:
        """Assemble the QP of Eqs. (B1)-(B8) at ``q`` (task position ``X`` (5,), task Jacobian ``J`` (5, nv))."""
        p = self.qp_params
        model, data, nv = self.model, self.data, self.nv
        qf = self.kernel.full_q(q)
        pin.computeJointJacobians(model, data, qf)
        pin.updateFramePlacements(model, data)

        # Task: nu = p_d' + k (p_d - p_e), clipped (Eq. B2).
        err = np.asarray(ref.X_d[:3], dtype=float) - X[:3]
        nu = clip_servo(np.asarray(ref.Xd_dot[:3], dtype=float) + p.servo_gain * err, p.speed_ee)
        e_t = min(max(float(np.abs(err).sum()), p.error_floor), p.error_ceiling)

        # Cost (Eqs. B3-B4).
        n = nv + 3
        P = self._P_fixed.copy()
        P[:2, :2] = self._P_base / e_t
        P[nv:, nv:] = self._eye3 / e_t
        c = np.zeros(n)
        J6 = pin.getFrameJacobian(model, data, self._ee, pin.LOCAL_WORLD_ALIGNED)[:, self._arm_iv]
        manip = manipulability_gradient(J6[:3], J6[3:])
        c[2:nv] = -p.manipulability_gain * manip.gradient
        dx, dy = X[0] - q[0], X[1] - q[1]
        if p.facing_gain > 0.0 and math.hypot(dx, dy) > p.facing_reach:
            # Bearing theta of the end-effector in the platform frame; the cost
            # (lambda_q / e_t) (omega^2 / 2 - k_eps sin(theta) omega) pulls omega to k_eps sin(theta).
            c_phi, s_phi = math.cos(q[2]), math.sin(q[2])
            sin_theta = (-s_phi * dx + c_phi * dy) / math.hypot(dx, dy)
            c[:2] = -(p.joint_weight / e_t) * p.facing_gain * sin_theta * self._S[1]

        # Dampers (Eqs. B5-B7) and the platform's speed (B8).
        limits = joint_limit_rows(
            q[3:],
            self.robot.arm_lower,
            self.robot.arm_upper,
            self._limited,
            self._limit_influence,
            self._limit_stop,
            p.limit_gain,
            self.robot.arm_joint_names,
            nv,
        )
        obstacles, min_distance = self._obstacle_rows(q)
        ground, min_ground = self._ground_rows(q)
        rows = stack_rows(nv, limits, obstacles, ground)
        G = np.zeros((len(rows.h) + len(self._speed_h), n))
        G[: len(rows.h), :nv] = rows.G
        G[len(rows.h) :, :nv] = self._speed_G
        h = np.concatenate([rows.h, self._speed_h])
        A = np.hstack([J[:3], self._eye3])
        return QPProblem(
            P, c, A, nu, G, h, self._lb, self._ub, rows, nu, e_t, manip, min_distance, min_ground
        )

    def _obstacle_rows(self, q: np.ndarray) -> tuple[DamperRows, float]:
        p = self.qp_params
        if self.scene is None:
            return stack_rows(self.nv), math.inf
        report = self.scene.distances(self.geometry, q, p.obstacle_influence)
        if not report.pairs:
            return stack_rows(self.nv), math.inf
        elements = self.geometry.elements
        rates = np.empty((len(report.pairs), self.nv))
        for i, pair in enumerate(report.pairs):
            frame = elements[pair.element_index].frame_id
            Jp = point_jacobian(self.model, self.data, frame, pair.point_robot, self._H)
            rates[i] = pair.normal @ Jp
        labels = tuple(f"{pair.body} / obstacle {pair.obstacle_index}" for pair in report.pairs)
        distances = np.array([pair.distance for pair in report.pairs])
        rows = distance_rows(
            distances, rates, p.obstacle_influence, p.obstacle_stop, p.obstacle_gain, labels
        )
        return rows, report.min_distance

    def _ground_rows(self, q: np.ndarray) -> tuple[DamperRows, float]:
        p = self.qp_params
        sub = self.ground_geometry
        oMf = self.data.oMf
        if sub is None or all(
            oMf[frame].translation[2] - radius > p.ground_influence
            for frame, radius in self._ground_reach
        ):
            return stack_rows(self.nv), math.inf
        rotations, translations, _ = sub.element_poses(q)
        low = ground_distances(sub, rotations, translations)
        near = np.flatnonzero(low.distance < p.ground_influence)
        if not len(near):
            return stack_rows(self.nv), math.inf
        ez = np.array([0.0, 0.0, 1.0])
        rates = np.array(
            [
                ez
                @ point_jacobian(
                    self.model, self.data, self._ground_frames[int(b)], low.point[b], self._H
                )
                for b in near
            ]
        )
        names = sub.body_names
        rows = distance_rows(
            low.distance[near],
            rates,
            p.ground_influence,
            p.ground_stop,
            p.obstacle_gain,
            tuple(f"{names[b]} / ground" for b in near),
        )
        return rows, float(low.distance[near].min())

    def solve(self, q: np.ndarray, X: np.ndarray, J: np.ndarray, ref: TaskReference) -> QPSolution:
        """Build and solve the QP at ``q``; zero velocities when it has no solution.

        Raises:
            ControlError: the backend rejected the problem (not positive
                definite, non-finite entries): names the backend and its message.
        """
        t0 = time.perf_counter()
        prob = self.problem(q, X, J, ref)
        t1 = time.perf_counter()
        qp = qpsolvers.Problem(prob.P, prob.c, prob.G, prob.h, prob.A, prob.b, prob.lb, prob.ub)
        try:
            result = qpsolvers.solve_problem(qp, **_BACKEND_OPTIONS[self.qp_params.backend])
        except qpsolvers.QPError as exc:
            raise ControlError(
                f"the QP backend {self.qp_params.backend!r} failed at q = {np.round(q, 4).tolist()}: {exc}"
            ) from exc
        t2 = time.perf_counter()
        found = bool(result.found) and result.x is not None and bool(np.all(np.isfinite(result.x)))
        x = np.asarray(result.x, dtype=float) if found else np.zeros(self.nv + 3)
        st = self.stats
        st.solves += 1
        st.infeasible += int(not found)
        st.build_time += t1 - t0
        st.solve_time += t2 - t1
        st.max_rows = max(st.max_rows, len(prob.h))
        return QPSolution(x[: self.nv].copy(), x[self.nv :].copy(), found, prob, t2 - t1)

    # -------------------------------------------------------------- control
    def compute(
        self,
        q: np.ndarray,
        v: np.ndarray,
        ref: TaskReference,
        wheel_angles: np.ndarray | None = None,
        t: float | None = None,
        terms: TaskTerms | None = None,
    ) -> ControlOutput:
        """Torques of Eq. (B9) at ``(q, v)``; the QP is solved again when its period is over.

        Args:
            q, v: state (reduced configuration and independent velocities).
            ref: ``X_d[:3]`` and ``Xd_dot[:3]``, the end-effector set point and its rate.
            wheel_angles: (2,) [rad], for the inertia.
            t: [s] time: the QP runs at ``t >= t_last + 1/rate``; ``None`` solves at every call.
            terms: the kinematic and dynamic terms at ``(q, v)`` if the caller has them.

        Raises:
            ControlError: non-finite torque, or the QP backend failed.
        """
        if terms is None:
            terms = self.kernel.task_terms(q, v, wheel_angles)
        J, M, h = terms.J, terms.M, terms.h
        if t is None or t >= self._t_next - 1e-12:
            sol = self.solve(q, terms.X, J, ref)
            self.last = sol
            self._v_qp = sol.v
            self._t_next = (t if t is not None else 0.0) + self.period
            if sol.found == self._infeasible_prev:
                when = "" if t is None else f" at t = {t:.3f} s"
                if not sol.found:
                    log.info("reactive QP infeasible%s: the robot is told to stop", when)
                else:
                    log.info("reactive QP feasible again%s", when)
                self._infeasible_prev = not sol.found
        v_dot = self.qp_params.tracking_gain * (self._v_qp - v)
        a = M @ v_dot
        if self._B_inv is not None:
            a = self._B_inv @ a
            h = self._B_inv @ h
        tau = a + h
        saturated = False
        if self.params.torque_limits:
            lim = self.torque_limit
            if np.any(np.abs(tau) > lim):
                # Scale the commanded acceleration, keeping its direction, by the largest
                # alpha in [0, 1] with |alpha a + h| <= limit; clip what gravity alone exceeds.
                saturated = True
                with np.errstate(divide="ignore", invalid="ignore"):
                    room = np.where(np.abs(a) > 0.0, (lim - np.sign(a) * h) / np.abs(a), np.inf)
                alpha = min(max(float(room.min()), 0.0), 1.0)
                v_dot = alpha * v_dot
                tau = np.clip(alpha * a + h, -lim, lim)
        if not math.isfinite(float(tau @ tau)):
            bad = np.flatnonzero(~np.isfinite(tau)).tolist()
            raise ControlError(f"non-finite torque in entries {bad}; check the state and reference")
        if saturated != self._saturated_prev:
            when = "" if t is None else f" at t = {t:.3f} s"
            log.info("torque saturation %s%s", "engaged" if saturated else "released", when)
            self._saturated_prev = saturated
        X_dot = J @ v
        _, s, _, info = lapack.dgesdd(J, compute_uv=0)
        sv = s.tolist()
        manip = math.prod(sv) if info == 0 else float("nan")
        sigma_min = sv[-1] if len(sv) == 5 else 0.0
        return ControlOutput(
            tau,
            terms.X,
            X_dot,
            ref.X_d - terms.X,
            ref.Xd_dot - X_dot,
            v_dot,
            sigma_min,
            manip,
            0.0,
            False,
            saturated,
        )
