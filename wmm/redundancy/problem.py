r"""The redundancy-resolution problem of Section 3 as a pymoo problem.

Decision variables: a reduced configuration ``x = [x_c, y_c, phi, arm joints]``
(platform placement and heading, arm posture), within bounds: the platform in
a square of half-size ``placement_radius`` around the end-effector target, the
heading within half a turn of the current one, the arm joints within their
URDF limits less ``joint_margin`` (item II).

**The heading the robot will have.** Only the platform's position of the GA's
answer is handed on (the temporary target of Eq. 13); the heading is not
commanded: the platform's heading follows from the way it drives (Eq. 5).
When the caller knows the heading the robot will have at the placement (the
route's tangent there, :mod:`wmm.planning.generator`), ``heading`` fixes it
(bounds ``heading +- 1e-6`` rad), so that the posture the constraints are
checked on, joint limits included, is the one the robot will take there, not
one at a heading it will not have (for the paper's robot,
:math:`\theta_1 = \angle(p_e - p_c) - \varphi`: a free heading let the GA keep
joint 1 inside its limits at a heading 1-3 rad away from the robot's).

Objectives, both minimised (items II and III), with ``dq = x - q_now``
(heading wrapped to (-pi, pi]):

.. math::

    f_1 = \tfrac12\, \Delta q^T M_q(q_{now}) \Delta q \quad\text{[J s}^2\text{]},\qquad
    f_2 = \sum_i |\Delta\theta_i| \quad\text{[rad]},

``f_1`` the inertia-weighted displacement (the kinetic energy of making the
move in one second along a straight line in ``q``; ``M_q`` from
:meth:`~wmm.model.robot.Robot.configuration_inertia`), ``f_2`` the arm's joint
travel. Both are zero for ``x = q_now``: a posture that already satisfies the
constraints is kept (item III).

Constraints, ``g <= 0``:

* ``g_1 = |p_e(x) - p_target| - ee_tolerance`` (item I);
* ``g_2 = w_min - w(x)``, ``w`` Yoshikawa's manipulability of the arm's
  position Jacobian (singularity avoidance);
* ``g_3 = clearance_margin - clearance(x)`` from the FCL scene (item IV);
* ``g_4 = (p_c(x) - p_target,xy) . u + trail`` when a direction of travel
  ``u`` is given: the platform stays at least ``trail`` behind the end-effector
  along the way it is going (item IV: "the proposed displacement must consider
  the environment properties such as obstacle and target position"), so that
  the platform never has to overtake the end-effector it carries;
* ``g_5 = ground_margin - ground(x)`` when a ground function is given: the
  height of the arm's lowest point above the floor, with its own, smaller
  margin (a target near the floor stays placeable).

A Lamarckian repair pulls each candidate's end-effector onto the target with
a few damped Newton steps (the arm joints first; the platform coordinates are
``repair_platform_weight`` times stiffer) and writes the result back, so
that item I's tolerance is met in the first generations wherever the target is
reachable.

The problem is evaluated for the whole population at once: objectives and
constraints are array operations over the population; the kinematics are one
Pinocchio pass per candidate (Pinocchio has no batched API), and the
clearances one batched FCL query.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pymoo.core.problem import Problem
from pymoo.core.repair import Repair

from ..model.dls import damped_least_squares
from ..model.kernel import RobotKernel
from ..model.measures import svd_measures
from ..model.robot import Robot, ee_configuration_jacobian_from
from ..params import GAParams

__all__ = ["ClearanceFn", "PlacementProblem", "PlacementRepair", "wrap_angle"]

#: Batched clearance: ``(N, nq)`` configurations -> ``(N,)`` distances [m] (<= 0 in collision).
ClearanceFn = Callable[[np.ndarray], np.ndarray]


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


class PlacementProblem(Problem):
    """pymoo problem: place the platform and pose the arm to reach ``target``.

    Args:
        robot: the robot.
        q_now: (nq,) current configuration (the origin of the displacement).
        target: (3,) end-effector target [m].
        params: GA parameters (tolerances, thresholds, bounds).
        clearance: batched clearance function, or ``None`` for no obstacles.
        travel: (2,) direction the end-effector is travelling in (unit), or
            ``None`` (no g_4).
        ground: batched height of the arm's lowest point above the ground
            ``(N, nq) -> (N,)`` [m], or ``None`` (no g_5).
        heading: [rad] the heading the robot will have at the placement (module
            docstring), within half a turn of ``q_now``'s, or ``None`` (free).
    """

    def __init__(
        self,
        robot: Robot,
        q_now: np.ndarray,
        target: np.ndarray,
        params: GAParams,
        clearance: ClearanceFn | None = None,
        travel: np.ndarray | None = None,
        ground: ClearanceFn | None = None,
        heading: float | None = None,
    ) -> None:
        self.robot = robot
        self.ground_fn = ground
        self.q_now = np.array(q_now, dtype=float)
        self.target = np.array(target, dtype=float)
        self.params = params
        self.clearance_fn = clearance
        if travel is not None:
            travel = np.asarray(travel, dtype=float)
            norm = float(np.linalg.norm(travel))
            travel = travel / norm if norm > 1e-9 else None
        self.travel = travel
        #: ``kin(x) -> (p_e (3,), J_arm (3, n_arm))`` of one configuration (fast, unchecked).
        self.kin = RobotKernel(robot).ee_point
        r = params.placement_radius
        m = params.joint_margin
        arm_lo, arm_hi = robot.arm_lower + m, robot.arm_upper - m
        arm_lo, arm_hi = np.minimum(arm_lo, arm_hi), np.maximum(arm_lo, arm_hi)
        lo = np.concatenate([self.target[:2] - r, [self.q_now[2] - np.pi], arm_lo])
        hi = np.concatenate([self.target[:2] + r, [self.q_now[2] + np.pi], arm_hi])
        # A continuous joint has no limits: one turn either way of where it is.
        cont = np.concatenate([[False, False, False], robot.arm_continuous])
        lo = np.where(cont, self.q_now - np.pi, lo)
        hi = np.where(cont, self.q_now + np.pi, hi)
        lo = np.where(np.isfinite(lo), lo, -np.pi)
        hi = np.where(np.isfinite(hi), hi, np.pi)
        if heading is not None:  # pymoo's operators divide by xu - xl: not exactly zero
            lo[2], hi[2] = float(heading) - 1e-6, float(heading) + 1e-6
        self.heading = heading
        self.Mq = robot.configuration_inertia(self.q_now)
        self.evaluations = 0
        n_constr = 2 + (clearance is not None) + (self.travel is not None) + (ground is not None)
        super().__init__(n_var=robot.nq, n_obj=2, n_ieq_constr=n_constr, xl=lo, xu=hi)

    def displacement(self, X: np.ndarray) -> np.ndarray:
        """(N, nq) ``x - q_now`` with the heading wrapped."""
        D = np.atleast_2d(X) - self.q_now
        D[:, 2] = wrap_angle(D[:, 2])
        return D

    def objectives(self, X: np.ndarray) -> np.ndarray:
        """(N, 2) ``[f_1, f_2]`` of the module docstring."""
        D = self.displacement(X)
        f1 = 0.5 * np.einsum("ni,ij,nj->n", D, self.Mq, D)
        f2 = np.abs(D[:, 3:]).sum(axis=1)
        return np.column_stack([f1, f2])

    def kinematics(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(ee_error (N,), manipulability (N,))`` of each row of ``X``."""
        X = np.atleast_2d(X)
        err = np.empty(len(X))
        manip = np.empty(len(X))
        for i, x in enumerate(X):
            p, J = self.kin(x)
            err[i] = np.linalg.norm(p - self.target)
            manip[i] = svd_measures(J).manipulability
        return err, manip

    def constraints(self, X: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """``(G (N, n_constr), measures)`` with ``measures`` the raw values by name."""
        X = np.atleast_2d(X)
        err, manip = self.kinematics(X)
        p = self.params
        cols = [err - p.ee_tolerance, p.manipulability_threshold - manip]
        measures = {"ee_error": err, "manipulability": manip}
        if self.clearance_fn is not None:
            clear = np.asarray(self.clearance_fn(X), dtype=float)
            cols.append(p.clearance_margin - clear)
            measures["clearance"] = clear
        if self.travel is not None:
            ahead = (X[:, :2] - self.target[:2]) @ self.travel
            cols.append(ahead + p.trail)
            measures["platform_ahead"] = ahead
        if self.ground_fn is not None:
            height = np.asarray(self.ground_fn(X), dtype=float)
            cols.append(p.ground_margin - height)
            measures["ground_clearance"] = height
        return np.column_stack(cols), measures

    def _evaluate(self, X, out, *args, **kwargs):
        out["F"] = self.objectives(X)
        out["G"], _ = self.constraints(X)
        self.evaluations += len(X)


class PlacementRepair(Repair):
    """Damped Newton steps that move each candidate's end-effector onto the target."""

    def __init__(self, tolerance_fraction: float = 0.25, damping: float = 0.01) -> None:
        super().__init__()
        self.tolerance_fraction = tolerance_fraction
        self.damping = damping

    def _do(self, problem: PlacementProblem, X, **kwargs):
        return self.apply(problem, X)

    def apply(self, problem: PlacementProblem, X: np.ndarray) -> np.ndarray:
        """(N, nq) the candidates ``X`` repaired (a copy)."""
        X = np.array(X, dtype=float)
        p = problem.params
        tol = self.tolerance_fraction * p.ee_tolerance
        w_inv = np.ones(problem.n_var)
        w_inv[:3] = 1.0 / p.repair_platform_weight
        lam2 = self.damping**2
        for i in range(len(X)):
            x = X[i]
            for _ in range(p.repair_iterations):
                pe, J_arm = problem.kin(x)
                e = problem.target - pe
                if float(e @ e) < tol * tol:
                    break
                Jq = ee_configuration_jacobian_from(x, pe, J_arm)
                step = damped_least_squares(Jq, e, lam2, weights=w_inv)
                x = np.clip(x + step, problem.xl, problem.xu)
            X[i] = x
        return X
