r"""The total potential of Eq. (12) on the task vector, from FCL distances.

The planner's coordinates are the task vector :math:`X = [z_e, z_c]`
(end-effector, platform point), as in Eqs. (15)-(17). :class:`PotentialField`
evaluates, at the robot's measured configuration ``q`` (Fig. 2: the
configuration feeds the potential field):

* the attractive potential of Eq. (13) for :math:`z_e` (3-D, towards the
  end-effector target) and for :math:`z_c` (2-D, towards the platform target,
  plus the GA's temporary target within D). The temporary target is kept
  relative to the end-effector, :math:`q_{GA} = z_{e,xy} + \delta` (the GA's
  placement relative to the end-effector position it was computed for), so
  its term :math:`\tfrac12 \xi_2 \|z_{e,xy} + \delta - z_c\|^{m_2}` is a
  function of both points: it pulls the platform to the placement and holds the
  end-effector back when the platform is held up, which keeps the arm within
  reach around obstacles;
* the repulsive potential of Eq. (14), summed over every (robot body,
  obstacle) pair closer than :math:`\rho_0`, with :math:`\rho_{Ro}` the FCL
  distance of the pair and :math:`\rho_{RT} = \|X - X_{goal}\|` the distance of
  the task vector to its goal.

**Which point a body's repulsion moves.** The paper applies the potentials to
two points, the end-effector and the platform (Eq. 16); wmm measures the
distances of the robot's real bodies and attaches each body to those points:
a body carried by the platform alone (its Pinocchio parent is the planar root
joint or a wheel joint) moves with :math:`z_c`; an arm body moves with
:math:`w_b z_e + (1 - w_b) z_c`, where :math:`w_b \in [0, 1]` is the
horizontal distance of the body's centre from P_c divided by the
end-effector's (1 for the end-effector, about 1/2 for a link in the middle of
the arm, 0 for a column on the joint-1 axis). With the unit normal :math:`n`
of a pair (from the obstacle to the body, FCL's nearest points) the chain rule
gives

.. math::
    \frac{\partial U}{\partial z_e} \mathrel{+}= w_b\, \frac{\partial U}{\partial\rho}\, n,\qquad
    \frac{\partial U}{\partial z_c} \mathrel{+}= (1 - w_b)\, \frac{\partial U}{\partial\rho}\, n_{xy},

plus :math:`\partial U/\partial\rho_{RT}\,(X - X_{goal})/\rho_{RT}` from the
:math:`\rho_{RT}^n` factor. This is the exact gradient of :math:`U_{rep}` when
the bodies translate with their points (the tests check it against finite
differences of FCL distances of translated bodies); it needs no inverse of the
Jacobian, so it stays bounded near singular postures, where the arm's
kinematics would amplify a virtual-work mapping.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..collision import (
    DistanceReport,
    RobotGeometry,
    Scene,
    ground_bodies,
    ground_heights,
    platform_bodies,
)
from ..errors import PlanningError
from ..model.robot import Robot
from ..params import PotentialParams
from ..task import TASK_DIM
from .potentials import attractive, repulsive, vector_length

__all__ = ["FieldEvaluation", "PotentialField"]


class FieldEvaluation(NamedTuple):
    """The field at one configuration.

    Attributes:
        X: (5,) task position at ``q`` [m].
        U_att: attractive potential [J].
        U_rep: repulsive potential [J].
        grad_att: (5,) its gradient w.r.t. X [J/m].
        grad_rep: (5,) the repulsive gradient w.r.t. X [J/m].
        distances: the FCL report (pairs within rho_0).
        ga_active: the temporary target's term of Eq. (13) is active.
        rho_rt: [m] distance of X to the goal.
        ground_clearance: [m] height of the arm's lowest point above the ground
            plane (``inf`` when the ground is off or the robot has no arm body).
    """

    X: np.ndarray
    U_att: float
    U_rep: float
    grad_att: np.ndarray
    grad_rep: np.ndarray
    distances: DistanceReport
    ga_active: bool
    rho_rt: float
    ground_clearance: float = float("inf")

    @property
    def grad(self) -> np.ndarray:
        """(5,) total gradient of Eq. (12)."""
        return self.grad_att + self.grad_rep

    @property
    def U(self) -> float:
        """Total potential of Eq. (12) [J]."""
        return self.U_att + self.U_rep


class PotentialField:
    """Eq. (12) for a robot among obstacles.

    Args:
        robot: the robot.
        scene: the obstacles.
        geometry: the robot's collision bodies (default: all of them).
        params: potential parameters.
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        geometry: RobotGeometry | None = None,
        params: PotentialParams | None = None,
    ) -> None:
        self.robot = robot
        self.scene = scene
        self.geometry = geometry or RobotGeometry(robot)
        if self.geometry.robot is not robot:
            raise PlanningError("the robot geometry was built for another Robot instance")
        self.params = params or PotentialParams()
        self._on_platform = platform_bodies(self.geometry)
        self._elements_per_body = np.bincount(
            self.geometry.body_of_element, minlength=self.geometry.n_bodies
        ).astype(float)
        # One element per body: a body's centre is its element's position (0 + x / 1 = x).
        self._one_each = bool(np.all(self._elements_per_body == 1.0))
        self._arm_bodies = ground_bodies(self.geometry)  # the bodies the ground repels
        self._placed: tuple[np.ndarray, np.ndarray] | None = None

    # ----------------------------------------------------------- attraction
    def attraction(
        self, X: np.ndarray, goal: np.ndarray, ga_offset: np.ndarray | None = None
    ) -> tuple[float, np.ndarray, bool]:
        """Eq. (13) for both points: ``(U_att, grad (5,), temporary term active)``.

        ``ga_offset`` is delta of ``q_GA = z_e,xy + delta`` (module docstring), or None.
        """
        p = self.params
        ee = attractive(X[:3], goal[:3], p.xi, p.m1)
        pc = attractive(X[3:], goal[3:], p.xi, p.m1)
        U = ee.value + pc.value
        grad = np.concatenate([ee.grad, pc.grad])
        active = False
        if ga_offset is not None:
            q_ga = X[:2] + np.asarray(ga_offset, dtype=float)
            if vector_length(q_ga - X[3:]) < p.D:
                ga = attractive(X[3:], q_ga, p.xi_ga, p.m2)
                U += ga.value
                grad[3:] += ga.grad  # d/dz_c
                grad[:2] -= ga.grad  # d/dz_e,xy: the term depends on z_c - z_e,xy
                active = True
        return U, grad, active

    # ------------------------------------------------------------ repulsion
    def attachment_weights(self, q: np.ndarray) -> np.ndarray:
        """(n_bodies,) weight ``w_b`` of each body on the end-effector point at ``q`` (module
        docstring); places the bodies at ``q``."""
        _, w = self.place_bodies(q, None)
        return w

    def _weights(self, translations: np.ndarray, X: np.ndarray) -> np.ndarray:
        geom = self.geometry
        centres = np.zeros((geom.n_bodies, 3))
        if self._one_each:
            centres[geom.body_of_element] = translations
        else:
            np.add.at(centres, geom.body_of_element, translations)
            centres /= self._elements_per_body[:, None]
        reach = max(vector_length(X[:2] - X[3:]), 1e-3)
        w = np.clip(np.linalg.norm(centres[:, :2] - X[3:], axis=1) / reach, 0.0, 1.0)
        w[self._on_platform] = 0.0
        return w

    def repulsion(
        self,
        q: np.ndarray | None,
        X: np.ndarray,
        goal: np.ndarray,
        weights: np.ndarray | None = None,
        rho_0: float | None = None,
    ) -> tuple[float, np.ndarray, DistanceReport, float]:
        """Eq. (14) summed over the pairs within rho_0: ``(U_rep, grad (5,), report, rho_RT)``.

        Args:
            q: configuration to place the bodies at (``None``: keep their placement,
                and ``weights`` must be given).
            X: (5,) task position the bodies are attached to.
            goal: (5,) the task goal.
            weights: attachment weights (default: :meth:`attachment_weights` at ``q``).
            rho_0: [m] influence distance for this call (default ``params.rho_0``;
                the route guide narrows it where the route is narrow).
        """
        p = self.params
        rho_0 = p.rho_0 if rho_0 is None else float(rho_0)
        if weights is None:
            if q is None:
                raise PlanningError("repulsion() needs q or the attachment weights")
            weights = self.attachment_weights(q)  # also places the bodies at q
        return self._repulsion_terms(
            self.scene.distances(self.geometry, None, rho_0), X, goal, weights
        )

    def _repulsion_terms(
        self, report: DistanceReport, X: np.ndarray, goal: np.ndarray, w: np.ndarray
    ) -> tuple[float, np.ndarray, DistanceReport, float]:
        """Eq. (14) summed over the pairs of ``report`` (its ``max_distance`` is rho_0):
        :meth:`repulsion`'s result."""
        p = self.params
        rho_0 = report.max_distance
        diff = X - goal
        rho_rt = vector_length(diff)
        grad = np.zeros(TASK_DIM)
        if not report.pairs:
            return 0.0, grad, report, rho_rt
        n = p.rt_exponent
        U = 0.0
        c_rt = 0.0
        for pair in report.pairs:
            term = repulsive(pair.distance, rho_rt, p.eta, rho_0, n)
            U += term.value
            normal = np.asarray(pair.normal)
            wb = w[pair.body_index]
            grad[:3] += wb * term.d_rho * normal
            grad[3:] += (1.0 - wb) * term.d_rho * normal[:2]
            c_rt += term.d_rho_rt
        if rho_rt > 0.0 and c_rt != 0.0:
            grad += c_rt * diff / rho_rt
        return U, grad, report, rho_rt

    def ground_repulsion(
        self, X: np.ndarray, goal: np.ndarray, weights: np.ndarray
    ) -> tuple[float, np.ndarray, float]:
        """Eq. (14) with the ground plane as the obstacle, for the arm's bodies as placed:
        ``(U, grad (5,), smallest ground clearance)``. The normal is ``+z``, so the
        distance term moves z_e only; the rho_RT^n term, as for every obstacle,
        pulls all five coordinates towards the goal."""
        p = self.params
        if p.ground_rho_0 <= 0.0 or not self._arm_bodies.any():
            return 0.0, np.zeros(TASK_DIM), float("inf")
        placed = self._placed
        if placed is None:  # evaluate() places the robot before it asks for this term
            raise RuntimeError("the ground term before the robot was placed")
        R, t = placed
        ground = ground_heights(self.geometry, R, t)
        diff = X - goal
        rho_rt = vector_length(diff)
        U, grad, c_rt = 0.0, np.zeros(TASK_DIM), 0.0
        for b in np.flatnonzero(self._arm_bodies):
            term = repulsive(float(ground[b]), rho_rt, p.eta, p.ground_rho_0, p.rt_exponent)
            U += term.value
            grad[2] += weights[b] * term.d_rho
            c_rt += term.d_rho_rt
        if rho_rt > 0.0 and c_rt != 0.0:
            grad += c_rt * diff / rho_rt
        return U, grad, float(ground[self._arm_bodies].min())

    # ----------------------------------------------------------------- total
    def place_bodies(
        self, q: np.ndarray, X_plan: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Place the bodies at ``q``, then translate each with its point to ``X_plan``.

        One forward-kinematics pass; the FCL objects are placed when a query needs them
        (:meth:`RobotGeometry.defer_element_poses
        <wmm.collision.RobotGeometry.defer_element_poses>`: where the collision screen
        shows every body beyond rho_0, none is, and python-fcl's setters are most of a
        placement's cost). Returns ``(X at which the bodies now are, attachment weights)``: the
        weights are computed at ``q`` (unshifted) and are what
        :meth:`repulsion` must use for its gradient to be exact.
        """
        geom = self.geometry
        R, p, X_q = geom.element_poses_and_task(q)
        w = self._weights(p, X_q)
        X = X_q
        if X_plan is not None:
            X = np.array(X_plan, dtype=float)
            d_e = X[:3] - X_q[:3]
            d_c = np.array([X[3] - X_q[3], X[4] - X_q[4], 0.0])
            we = w[geom.body_of_element][:, None]
            p = p + we * d_e + (1.0 - we) * d_c
        geom.defer_element_poses(R, p)
        self._placed = (R, p)
        return X, w

    def evaluate(
        self,
        q: np.ndarray,
        goal: np.ndarray,
        ga_offset: np.ndarray | None = None,
        X_plan: np.ndarray | None = None,
        rho_0: float | None = None,
    ) -> FieldEvaluation:
        """The field for the task goal ``goal`` (5,) ``[end-effector target, platform target]``
        and the temporary target ``q_GA = z_e,xy + ga_offset``.

        Args:
            q: (nq,) the robot's configuration (its posture and placement).
            goal: (5,) the task goal [m].
            ga_offset: (2,) delta of the GA's temporary target [m], or None.
            X_plan: (5,) the planner's point; the bodies are translated with
                their points from ``X(q)`` to it (module docstring). ``None``:
                evaluate at ``X(q)``.
            rho_0: [m] the obstacles' influence distance for this evaluation
                (default ``params.rho_0``).
        """
        robot = self.robot
        q = robot.check_q(q)
        goal = np.asarray(goal, dtype=float)
        if goal.shape != (TASK_DIM,) or not np.isfinite(goal).all():
            raise PlanningError(
                f"goal must be {TASK_DIM} finite numbers [x_e, y_e, z_e, x_c, y_c], got {goal!r}"
            )
        X, w = self.place_bodies(q, None if X_plan is None else np.asarray(X_plan, dtype=float))
        U_att, g_att, active = self.attraction(X, goal, ga_offset)
        U_rep, g_rep, report, rho_rt = self.repulsion(None, X, goal, w, rho_0)
        U_gnd, g_gnd, ground = self.ground_repulsion(X, goal, w)
        U_rep += U_gnd
        g_rep = g_rep + g_gnd
        if not (math.isfinite(U_att) and math.isfinite(U_rep)):
            raise PlanningError(
                f"the potential is not finite at q = {q} (U_att = {U_att}, U_rep = {U_rep})"
            )
        return FieldEvaluation(X, U_att, U_rep, g_att, g_rep, report, active, rho_rt, ground)

    def potential(
        self,
        q: np.ndarray,
        goal: np.ndarray,
        ga_offset: np.ndarray | None = None,
        X_plan: np.ndarray | None = None,
    ) -> float:
        """U of Eq. (12) (for finite-difference checks and plots)."""
        return self.evaluate(q, goal, ga_offset, X_plan).U
