r"""Joint limits on the planned motion of a robot without redundancy.

A robot with as many inputs as task coordinates (the paper's: 5 for
``X = [z_e, z_c]``) has no null space: its arm posture follows from the task
and the heading, so the only way to keep a joint inside its URDF limits is to
keep the *planned motion* from asking for it. :class:`LimitGuard` bounds the
planner's command :math:`u = \dot Z_p` of Eqs. (16), (19) by a velocity damper
per joint limit (Faverjon & Tournassoud 1987; Kanoun, Lamiraux & Wieber 2011):

* the joint angles the robot will have at the planner's point, to first order,
  :math:`\hat\theta = \theta(q) + A\,(Z_p - X(q))`, with
  :math:`A = [J^{-1}]_{arm}` the arm rows of the inverse task Jacobian
  (:math:`v = J^{-1}\dot X`; damped as the controller damps it where
  :math:`\sigma_{min} < \sigma_{thr}`);
* for a joint whose predicted distance :math:`d` to a limit is below the
  influence distance :math:`d_i` (``limit_zone``), the rate towards the limit is
  bounded, :math:`\pm a_j^T u \le \dot\theta_{max}\,(d - d_s)/(d_i - d_s)`
  (:math:`d_s` = ``limit_stop``, :math:`\dot\theta_{max}` = ``limit_rate``): the
  joint slows to rest before :math:`d_s` and is pushed back inside it;
* the command is the nearest one that meets every active bound,
  :math:`\min \|u' - u\|^2` s.t. :math:`G u' \le h`, a small QP (qpsolvers,
  quadprog). The rest of the command, along the route and away from the limit,
  is left as it was.

With ``singular_zone`` set (``planner.singularity_guard``), one more damper keeps the
arm out of its singularities the same way: the arm's manipulability the robot will have
at the planner's point, :math:`\hat w = w(\hat\theta)`
(:math:`w = \sqrt{\det(J_{arm} J_{arm}^T)}` depends on the arm's joints alone; its
gradient :math:`\nabla_\theta w(\hat\theta)` by central differences, and
:math:`\dot{\hat w} = \nabla_\theta w^T A\,u`), may fall at most at :math:`\dot w_{max}\,(\hat w - w_s)/(w_i - w_s)` below :math:`w_i`
(``singular_zone``, :math:`w_s` = ``singular_stop``, :math:`\dot w_{max}` =
``singular_rate``): :math:`-\nabla_\theta w^T A\,u \le` that bound (outside the zone, the
fall that reaches its edge within one planner period, so a steep fall is caught before
the zone, not inside it), never negative (a
posture below :math:`w_s`, as at a singular start, is not pushed out by the planner; the
GA's placements do that). Where the joint dampers and this one cannot all be met, the
joints' are kept.

The reference filter follows :math:`Z_p` without overshoot (critically damped),
so holding :math:`\hat\theta` holds the robot's joint. Where the guard holds a
joint the planner's GA trigger fires ("joint limit"), so that a new placement
takes the posture away from the limit instead of the robot standing at it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import ConfigurationError
from ..model.measures import svd_measures
from ..model.robot import Robot
from ..task import TASK_DIM

__all__ = ["GuardResult", "LimitGuard"]


class GuardResult(NamedTuple):
    """One application of :class:`LimitGuard`.

    Attributes:
        command: (5,) the bounded command [m/s].
        predicted: (n_arm,) the arm joints the robot will have at the planner's point
            [rad or m].
        near: (n_arm,) bool, the joints within ``limit_zone`` of a limit (predicted).
        held: whether a bound changed the command.
        manipulability: [-] the arm's manipulability predicted at the planner's point
            (NaN where the singularity damper is off or its zone far).
    """

    command: np.ndarray
    predicted: np.ndarray
    near: np.ndarray
    held: bool
    manipulability: float = float("nan")


class LimitGuard:
    """The velocity dampers of the module docstring on the planner's command.

    Args:
        robot: a robot with ``nv == 5`` (no null space).
        zone: [rad or m] influence distance ``d_i``.
        stop: [rad or m] ``d_s``, the distance at which the joint comes to rest (< zone).
        rate: [rad/s or m/s] the largest rate towards a limit at the zone's edge.
        sigma_threshold: [m/rad] below this smallest singular value of J the inverse
            is damped (the controller's threshold).
        singular_zone: [-] the singularity damper's ``w_i`` (None: no such damper).
        singular_stop: [-] its ``w_s`` (< ``singular_zone``).
        singular_rate: [1/s] its largest rate of decrease at the zone's edge.
        period: [s] the planner's period (its command is held that long): outside the
            zone the manipulability may fall at most to the zone's edge within it.
    """

    #: [rad] the step of the manipulability's central differences.
    GRADIENT_STEP = 1e-6
    #: Newton steps after the first-order one to the configuration at the planner's point.
    NEWTON_STEPS = 2

    def __init__(
        self,
        robot: Robot,
        zone: float,
        stop: float,
        rate: float,
        sigma_threshold: float,
        singular_zone: float | None = None,
        singular_stop: float = 0.0,
        singular_rate: float = 0.0,
        period: float = 0.0,
    ) -> None:
        self.robot = robot
        self.zone, self.stop, self.rate = float(zone), float(stop), float(rate)
        self.sigma_threshold = float(sigma_threshold)
        self.singular_zone = None if singular_zone is None else float(singular_zone)
        self.singular_stop, self.singular_rate = float(singular_stop), float(singular_rate)
        self.period = float(period)
        limited = ~robot.arm_continuous
        self._lo = np.where(limited, robot.arm_lower, -np.inf)
        self._hi = np.where(limited, robot.arm_upper, np.inf)
        #: ``(q.tobytes(), sigma_threshold) -> (X, J^{-1})`` of the call at hand's
        #: configurations.
        self._known: dict[tuple[bytes, float], tuple[np.ndarray, np.ndarray]] = {}

    def _terms(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(X(q), J^{-1}(q))``: the task position and the (5, 5) inverse task Jacobian,
        damped where J nears a singularity; from one kinematics pass
        (:meth:`Robot.task_position_and_jacobian <wmm.Robot.task_position_and_jacobian>`)
        and kept for the call at hand, which asks for some configurations more than once."""
        key = (q.tobytes(), self.sigma_threshold)
        known = self._known.get(key)
        if known is None:
            X, J = self.robot.task_position_and_jacobian(q)
            U, s, Vt = np.linalg.svd(J)
            thr = self.sigma_threshold
            lam2 = thr * thr * max(0.0, 1.0 - (s[-1] / thr) ** 2) if s[-1] < thr else 0.0
            known = X, (Vt.T * (s / (s * s + lam2))) @ U.T
            self._remember(key, known)
        return known

    def _remember(self, key: tuple[bytes, float], terms: tuple[np.ndarray, np.ndarray]) -> None:
        """Keep ``(X, J^{-1})`` of a configuration for the call at hand (``_known``; a caller
        of configuration_at alone clears it at 16 entries)."""
        if len(self._known) >= 16:
            self._known.clear()
        self._known[key] = terms

    def _inverse(self, q: np.ndarray) -> np.ndarray:
        """(5, 5) ``J^{-1}``, damped where J nears a singularity."""
        return self._terms(q)[1]

    def _inverse_arm_rows(self, q: np.ndarray) -> np.ndarray:
        """(n_arm, 5) ``[J^{-1}]_arm``, damped where J nears a singularity."""
        return self._inverse(q)[2:]

    def configuration_at(self, q: np.ndarray, Z_p: np.ndarray, first: np.ndarray) -> np.ndarray:
        """The configuration the robot will have at the planner's point ``Z_p``: from ``q``
        with the arm at ``first`` (the first-order step), :attr:`NEWTON_STEPS` more steps
        ``q += H(q) J^{-1} (Z_p - X(q))``, each kept only if it brings ``X(q)`` nearer
        (a long move across a singularity can overshoot). Near the stretched arm's
        singularity the manipulability is steep and curved, and the first-order joints
        overestimate it."""
        robot = self.robot
        q = robot.check_q(q)
        Z_p, first = np.asarray(Z_p, dtype=float), np.asarray(first, dtype=float)
        if Z_p.shape != (TASK_DIM,) or first.shape != (robot.n_arm,):
            raise ConfigurationError(
                f"configuration_at: Z_p must be ({TASK_DIM},) and first ({robot.n_arm},), got "
                f"{Z_p.shape} and {first.shape}"
            )
        if not (np.isfinite(Z_p).all() and np.isfinite(first).all()):
            raise ConfigurationError(f"configuration_at: non-finite Z_p {Z_p} or first {first}")
        X, inverse = self._terms(q)
        q_hat = q + robot.velocity_map_unchecked(q) @ (inverse @ (Z_p - X))
        q_hat[3:] = first
        residual = Z_p - self._terms(q_hat)[0]
        for _ in range(self.NEWTON_STEPS):
            trial = q_hat + robot.velocity_map_unchecked(q_hat) @ (self._inverse(q_hat) @ residual)
            r_trial = Z_p - self._terms(trial)[0]
            if not r_trial @ r_trial < residual @ residual:  # a step across a singularity
                break
            q_hat, residual = trial, r_trial
        return q_hat

    def manipulability_gradient(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """``(w, dw/dtheta)`` of the arm at ``q``: the manipulability and its gradient over
        the arm joints (central differences, step :attr:`GRADIENT_STEP`)."""
        robot, h = self.robot, self.GRADIENT_STEP
        q = robot.check_q(q)
        n = len(q) - 3
        jacobian = robot.arm_position_jacobian_unchecked  # the rows below are q's: finite

        def w_at(q_: np.ndarray) -> float:
            return svd_measures(jacobian(q_)).manipulability  # manipulability(), unchecked

        w = w_at(q)
        grad = np.empty(n)
        for j in range(n):
            qp, qm = q.copy(), q.copy()
            qp[3 + j] += h
            qm[3 + j] -= h
            grad[j] = (w_at(qp) - w_at(qm)) / (2.0 * h)
        return w, grad

    def __call__(self, q: np.ndarray, Z_p: np.ndarray, u: np.ndarray) -> GuardResult:
        """Bound the command ``u`` (5,) [m/s] at the robot's ``q`` and the planner's ``Z_p`` (5,)."""
        q = self.robot.check_q(q)
        self._known.clear()  # the kinematics of this call's configurations (_terms)
        X, inverse = self._terms(q)
        A = inverse[2:]
        move = Z_p - X
        predicted = q[3:] + A @ move
        d_hi = self._hi - predicted
        d_lo = predicted - self._lo
        near = (d_hi < self.zone) | (d_lo < self.zone)
        span = self.zone - self.stop
        rows, bounds = [], []
        for j in np.flatnonzero(d_hi < self.zone):
            rows.append(A[j])
            bounds.append(self.rate * (d_hi[j] - self.stop) / span)
        for j in np.flatnonzero(d_lo < self.zone):
            rows.append(-A[j])
            bounds.append(self.rate * (d_lo[j] - self.stop) / span)
        singular_row = None
        w_hat = float("nan")
        if self.singular_zone is not None:
            q_hat = self.configuration_at(q, Z_p, predicted)
            w_hat, grad = self.manipulability_gradient(q_hat)
            g = grad @ self._inverse_arm_rows(q_hat)  # dw/dX at the planner's point
            zone, stop, rate = self.singular_zone, self.singular_stop, self.singular_rate
            if w_hat < zone:
                bound = rate * max(0.0, w_hat - stop) / (zone - stop)
            else:  # outside the zone: enter it within one period at most at the edge's rate
                bound = rate + (w_hat - zone) / self.period if self.period > 0.0 else math.inf
            if -(g @ u) > bound:
                singular_row = (-g, bound)
        if not rows and singular_row is None:
            return GuardResult(u, predicted, near, False, w_hat)
        if singular_row is not None:
            rows.append(singular_row[0])
            bounds.append(singular_row[1])
        G, h = np.array(rows), np.array(bounds)
        if np.all(G @ u <= h + 1e-12):
            return GuardResult(u, predicted, near, False, w_hat)
        bounded = _nearest(u, G, h)
        if bounded is None and singular_row is not None:  # the joints' dampers first
            bounded = _nearest(u, G[:-1], h[:-1]) if len(G) > 1 else u
        if bounded is None:  # pragma: no cover - the joints' rows have full rank: feasible
            bounded = np.zeros(TASK_DIM)
        return GuardResult(bounded, predicted, near, True, w_hat)


def _nearest(u: np.ndarray, G: np.ndarray, h: np.ndarray) -> np.ndarray | None:
    """``argmin |u' - u|^2`` s.t. ``G u' <= h`` (quadprog), or None where infeasible."""
    scale = np.linalg.norm(G, axis=1)  # rows in rad/m or 1/m: scaled to unit norm for the QP
    keep = scale > 0.0
    G, h = G[keep] / scale[keep, None], h[keep] / scale[keep]
    if len(G) == 0:
        return u
    from ..interrupt import latch

    with latch.deferred():  # qpsolvers imports its compiled backends: no Ctrl-C inside them
        import qpsolvers  # where a QP is solved: 43 ms of import (and scipy.sparse) a run without

    return qpsolvers.solve_qp(
        np.eye(TASK_DIM), -np.asarray(u, dtype=float), G, h, solver="quadprog"
    )
