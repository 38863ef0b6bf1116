r"""The path generator of Eqs. (15)-(20): from the potential field to ``X_d, Xd_dot, Xd_ddot``.

The planner keeps its own point :math:`Z_p` in the task space (the paper's
:math:`z = [z_e, z_c]`) and moves it down the potential, Eqs. (16) and (19):

.. math:: \dot Z_p = -\alpha(\tilde Z)\, K_f\, \nabla_X U_{total}(Z_p),\qquad
          \alpha(\tilde Z) = \frac{1}{k_\beta\, \beta(\tilde Z) + 1/K},\qquad
          \beta(\tilde Z) = \tilde Z^T \tilde Z

(Eqs. 17, 18, 20; :math:`\tilde Z = Z_d - Z` the controller's task error, the
motion feedback; :math:`k_\beta` is the weight the paper also calls
:math:`K_f`). The field is evaluated at the planning rate with the robot's
measured posture, its bodies translated to :math:`Z_p`
(:meth:`PotentialField.place_bodies`): the planner's own point, not the robot's
lagging one, so that the tracking lag is not inside the planner's loop. The
command is scaled so that neither the end-effector's nor the platform's part
exceeds its speed limit (one factor for both, so the two stay coordinated).

The reference handed to the controller is :math:`Z_p` through a critically
damped second-order filter of natural frequency :math:`\omega_f`,

.. math:: \ddot X_d = \omega_f^2 (Z_p - X_d) - 2\omega_f \dot X_d,

integrated at every control update, so that :math:`X_d`, :math:`\dot X_d`
and :math:`\ddot X_d` are continuous (computed-torque control needs
:math:`\ddot X_d`). The desired heading follows from the nonholonomic
constraint, Eq. (5):
:math:`\dot\varphi_d = (\dot y_{cd}\cos\varphi_d - \dot x_{cd}\sin\varphi_d)/d`.

**The genetic algorithm** (Section 3) runs at the start and whenever the arm's
manipulability at the measured configuration falls below ``ga_trigger`` or a
joint comes within half of the GA's joint margin of a limit (not more often than
``ga_cooldown``, doubling while a trigger of either kind persists). Its platform placement becomes the
temporary target ``q_GA`` of Eq. (13), kept *relative to the end-effector it
was computed for*: ``q_GA(t) = z_e,xy(t) + delta``, ``delta = q_GA - z_e,xy``
at the GA's time, so that the platform keeps the well-conditioned placement
the GA chose while the end-effector travels (a fixed point would hold the
platform back as the end-effector moves on). Within ``D`` of the end-effector
target, ``delta`` becomes the goal's own offset (platform target minus
end-effector target, the GA's solution at the target).

**Record.** :meth:`PathGenerator.record` returns what the planner did as data, a
frozen :class:`PlannerRecord` (arrays at the planning rate, the GA's runs, whether
the goal was reached, the stall report), for the results of a run.

**Ends.** When the robot's end-effector has been within ``goal_tolerance`` of
its target and slow for ``goal_hold`` seconds, the generator raises
:class:`~wmm.sim.StopSimulation` ("goal reached"). Where the gradient vanishes
away from the target (a local minimum) or the distance to the goal has not
fallen by ``stall_progress`` within ``stall_window`` (oscillation or a creep),
it stops with a :class:`StallReport` saying where and what the forces were,
instead of hanging or wandering.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

from ..errors import PlanningError
from ..model.measures import manipulability
from ..params import PlannerParams
from ..signals import EndOfRun
from ..task import TASK_DIM, ControlOutput, TaskReference
from .field import FieldEvaluation, PotentialField
from .limits import GuardResult, LimitGuard
from .potentials import vector_length

if TYPE_CHECKING:  # the route package is imported only where the route guide is used
    from .route.result import Route

__all__ = [
    "GAEvent",
    "PathGenerator",
    "PlannerLog",
    "PlannerRecord",
    "PlanningStop",
    "StallReport",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class StallReport:
    """Where and why the planned motion stalled.

    Attributes:
        t: [s] time of the stall.
        kind: ``"local minimum"`` (the gradient vanished) or ``"no progress"``
            (oscillating or creeping).
        X: (5,) task position [m].
        distance_to_goal: [m] |X - X_goal| in the 5-D task space (end-effector
            and platform point together).
        ee_distance_to_goal: [m] end-effector distance to its target.
        attractive_force: (5,) -grad U_att [J/m].
        repulsive_force: (5,) -grad U_rep [J/m].
        nearest_obstacle: index of the nearest obstacle within rho_0, or None.
        clearance: [m] smallest robot-obstacle distance within rho_0 (inf if none).
    """

    t: float
    kind: str
    X: np.ndarray
    distance_to_goal: float
    ee_distance_to_goal: float
    attractive_force: np.ndarray
    repulsive_force: np.ndarray
    nearest_obstacle: int | None
    clearance: float

    def describe(self) -> str:
        """One line naming the place and the forces."""
        f = np.round
        return (
            f"planner stalled ({self.kind}) at t = {self.t:.2f} s: end-effector at {f(self.X[:3], 3).tolist()}, "
            f"{self.ee_distance_to_goal:.3f} m from its target; platform at {f(self.X[3:], 3).tolist()} "
            f"(task-space distance to the goal {self.distance_to_goal:.3f} m); "
            f"attractive force {f(self.attractive_force, 3).tolist()}, repulsive force "
            f"{f(self.repulsive_force, 3).tolist()} J/m"
            + (
                f"; nearest obstacle #{self.nearest_obstacle} at {self.clearance:.3f} m"
                if self.nearest_obstacle is not None
                else ""
            )
        )


class PlanningStop(EndOfRun):
    """The planner's end of a run (:class:`~wmm.signals.EndOfRun`): ``stall`` is its
    :class:`StallReport`, or None."""

    stall: StallReport | None


@dataclass(frozen=True)
class GAEvent:
    """One run of the genetic algorithm during planning.

    Attributes:
        t: [s] when it ran.
        trigger: ``"start"``, ``"target"`` or ``"singularity"``.
        target: (3,) the end-effector position it was given [m].
        success: it found a feasible placement.
        q_ga: (2,) the platform placement [m] (the temporary target, if used).
        q: (nq,) the whole configuration it chose.
        reason: its stopping reason.
        wall_time: [s].
    """

    t: float
    trigger: str
    target: np.ndarray
    success: bool
    q_ga: np.ndarray
    q: np.ndarray
    reason: str
    wall_time: float


_NO_ROUTE = "the route guide has no route"


class SolverResult(Protocol):
    """What the planner reads of a GA run (a :class:`~wmm.redundancy.RedundancyResult`)."""

    @property
    def success(self) -> bool: ...
    @property
    def q_ga(self) -> np.ndarray: ...
    @property
    def q(self) -> np.ndarray: ...
    @property
    def reason(self) -> str: ...
    @property
    def wall_time(self) -> float: ...


#: ``solve(q_now, ee_target, travel[, heading=]) -> SolverResult``; ``travel`` is the (2,)
#: direction the end-effector is heading in (or None), ``heading`` [rad] the robot's at the
#: placement.
Solver = Callable[..., SolverResult]


@dataclass
class _FilterState:
    Z_p: np.ndarray
    X_d: np.ndarray
    Xd_dot: np.ndarray
    Xd_ddot: np.ndarray
    phi_d: float


@dataclass
class PlannerLog:
    """What the planner did, growing while it runs (lists, one entry per planning update);
    :meth:`PathGenerator.record` gives it as data, a :class:`PlannerRecord`."""

    t: list = field(default_factory=list)
    Z_p: list = field(default_factory=list)
    alpha: list = field(default_factory=list)
    command: list = field(default_factory=list)
    grad_att: list = field(default_factory=list)
    grad_rep: list = field(default_factory=list)
    clearance: list = field(default_factory=list)
    phi_d: list = field(default_factory=list)
    ga_events: list = field(default_factory=list)


@dataclass(frozen=True)
class PlannerRecord:
    """What the planner did, as data (:meth:`PathGenerator.record`); arrays are read-only,
    one row per planning update.

    Attributes:
        t: (N,) update times [s].
        Z_p: (N, 5) the planner's point, Eq. (16) [m].
        alpha: (N,) the motion-feedback gain of Eq. (20) [-] (``alpha_max`` when
            tracking is perfect).
        command: (N, 5) the speed-limited ``Z_p`` rate held until the next update [m/s].
        grad_att: (N, 5) gradient of the attractive potential at ``Z_p`` [J/m].
        grad_rep: (N, 5) gradient of the repulsive potential at ``Z_p`` [J/m].
        clearance: (N,) smallest robot-obstacle distance within rho_0 (inf if none) [m].
        phi_d: (N,) desired heading, Eq. (5) [rad].
        ga_events: the genetic algorithm's runs, in time order.
        goal_reached: the planner reported the goal.
        stall: where and why it stalled, or None.
        route: the route the field followed last (``planner.guide: route``), or None.
        route_events: the route's re-plans, ``(t [s], why, new length [m])`` each.
    """

    t: np.ndarray
    Z_p: np.ndarray
    alpha: np.ndarray
    command: np.ndarray
    grad_att: np.ndarray
    grad_rep: np.ndarray
    clearance: np.ndarray
    phi_d: np.ndarray
    ga_events: tuple[GAEvent, ...]
    goal_reached: bool
    stall: StallReport | None
    route: Route | None = None
    route_events: tuple[tuple[float, str, float], ...] = ()

    def __post_init__(self) -> None:
        for value in self.__dict__.values():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    @classmethod
    def empty(cls, goal_reached: bool = False, stall=None) -> PlannerRecord:
        """The record of a run without this planner (a baseline): no updates, no GA runs."""
        none, rows = np.zeros(0), np.zeros((0, 5))
        return cls(none, rows, none, rows, rows, rows, none, none, (), goal_reached, stall)


class PathGenerator:
    """A reference source (``ref(t, q, v, last) -> TaskReference``) driven by the potential field.

    Args:
        field: the potential field (robot, obstacles, potential parameters).
        goal: (5,) ``[end-effector target (3), platform target (2)]`` [m].
        X_start: (5,) where the desired trajectory starts (the paper's
            "desired start") [m].
        phi_start: [rad] desired heading at the start.
        params: planner parameters.
        solver: the genetic algorithm, ``solver(q_now, ee_target)``, or None.
        ga_offset: (2,) an initial temporary-target offset ``delta`` [m] (for
            runs without a solver); ``None``: no temporary target until the GA runs.
    """

    def __init__(
        self,
        field: PotentialField,
        goal: np.ndarray,
        X_start: np.ndarray,
        phi_start: float,
        params: PlannerParams | None = None,
        solver: Solver | None = None,
        ga_offset: np.ndarray | None = None,
        route: Route | None = None,
        replan: Callable | None = None,
        guard: LimitGuard | None = None,
    ) -> None:
        self.field = field
        self.robot = field.robot
        self.params = params or PlannerParams()
        self.goal = _vec5(goal, "goal")
        X_start = _vec5(X_start, "X_start")
        self.solver = solver
        #: [rad or m] the GA's joint margin (set by the caller; the trigger uses half of it).
        self.joint_margin = 0.1
        self.ga_offset = None if ga_offset is None else np.array(ga_offset, dtype=float)
        self._goal_offset = self.goal[3:] - self.goal[:2]
        self._state = _FilterState(
            X_start.copy(),
            X_start.copy(),
            np.zeros(TASK_DIM),
            np.zeros(TASK_DIM),
            float(phi_start),
        )
        self._u = np.zeros(TASK_DIM)
        self._t_prev: float | None = None
        self._t_next = 0.0
        self._period = 1.0 / self.params.rate
        self._progress: deque[tuple[float, float]] = deque()  # (t, distance) in the window
        self._progress_min: deque[tuple[float, float]] = deque()  # its running minimum
        self._small_grad_since: float | None = None
        self._goal_since: float | None = None
        self._last_ga = -math.inf
        self._ga_backoff = 1.0
        self._band: tuple | None = None  # _limit_band, by joint_margin
        self.log = PlannerLog()
        self.last_eval: FieldEvaluation | None = None
        self.stall: StallReport | None = None
        self.goal_reached = False
        self._started = False
        # The route guide (docs/planning.md): the route, the planner's platform point's arc
        # length on it, the GA's offset in the route's tangent frame, the re-plans.
        self.route = route if self.params.guide == "route" else None
        self.replan = replan
        self._s = 0.0
        self._delta_local: np.ndarray | None = None
        self._lateral_max = math.inf  # [m] the passage's bound on the offset's lateral part
        self.route_events: list[tuple[float, str, float]] = []  # (t, why, new route length)
        self._stall_replans = 0
        self._last_stray = -math.inf
        if self.route is not None and self.ga_offset is not None:
            self._delta_local = self._to_route_frame(self.ga_offset, 0.0)
        # Joint limits on the planned motion (robots without redundancy, wmm.planning.limits).
        self.guard = guard
        self._guarded: GuardResult | None = None

    # ----------------------------------------------------------------- state
    @property
    def heading(self) -> float:
        """[rad] desired heading (Eq. 5)."""
        return self._state.phi_d

    def reference(self) -> TaskReference:
        """The current desired task motion."""
        s = self._state
        return TaskReference(s.X_d.copy(), s.Xd_dot.copy(), s.Xd_ddot.copy())

    def record(self) -> PlannerRecord:
        """What the planner has done so far, as a frozen :class:`PlannerRecord` (copies)."""
        lg = self.log

        def rows(values: list) -> np.ndarray:
            return np.array(values, dtype=float).reshape(len(values), TASK_DIM)

        return PlannerRecord(
            np.array(lg.t, dtype=float),
            rows(lg.Z_p),
            np.array(lg.alpha, dtype=float),
            rows(lg.command),
            rows(lg.grad_att),
            rows(lg.grad_rep),
            np.array(lg.clearance, dtype=float),
            np.array(lg.phi_d, dtype=float),
            tuple(lg.ga_events),
            self.goal_reached,
            self.stall,
            self.route,
            tuple(self.route_events),
        )

    # ------------------------------------------------------------------ GA
    def run_ga(
        self, t: float, q: np.ndarray, ee_target: np.ndarray, trigger: str
    ) -> GAEvent | None:
        """Run the solver and make its placement the temporary target."""
        if self.solver is None:
            return None
        travel = self.goal[:2] - np.asarray(ee_target, dtype=float)[:2]
        heading = None
        if self.route is not None and not self._final():
            h = self.route.at(self._s).heading  # the way the robot goes is along the route
            travel = np.array([math.cos(h), math.sin(h)])
            # The heading the robot will have at the placement: the route's, turned the
            # short way from the robot's own (so the GA poses the arm as the robot will).
            heading = float(q[2] + math.remainder(h - q[2], 2.0 * math.pi))
        travel = travel if np.linalg.norm(travel) > 1e-6 else None
        if heading is None:
            res = self.solver(q, ee_target, travel)
        else:
            res = self.solver(q, ee_target, travel, heading=heading)
        self._last_ga = t
        event = GAEvent(
            t,
            trigger,
            np.array(ee_target, float),
            bool(res.success),
            np.array(res.q_ga),
            np.array(res.q),
            res.reason,
            res.wall_time,
        )
        self.log.ga_events.append(event)
        log.info(
            "GA (%s) at t = %.2f s: %s, q_GA = %s (%s)",
            trigger,
            t,
            "ok" if res.success else "failed",
            np.round(res.q_ga, 3),
            res.reason,
        )
        if res.success:
            self.ga_offset = (
                np.array(res.q_ga, dtype=float) - np.asarray(ee_target, dtype=float)[:2]
            )
            if self.route is not None:
                self._delta_local = self._to_route_frame(self.ga_offset, self._s)
        return event

    # ----------------------------------------------------------- route guide
    def _to_route_frame(self, delta: np.ndarray, s: float) -> np.ndarray:
        route = self.route
        if route is None:  # only the route guide calls this, and it has a route
            raise RuntimeError(_NO_ROUTE)
        h = route.at(s).heading
        c, sn = math.cos(h), math.sin(h)
        return np.array([c * delta[0] + sn * delta[1], -sn * delta[0] + c * delta[1]])

    def _from_route_frame(self, local: np.ndarray, s: float) -> np.ndarray:
        route = self.route
        if route is None:  # only the route guide calls this, and it has a route
            raise RuntimeError(_NO_ROUTE)
        h = route.at(s).heading
        c, sn = math.cos(h), math.sin(h)
        return np.array([c * local[0] - sn * local[1], sn * local[0] + c * local[1]])

    def _final(self) -> bool:
        """The route's end is within the lookahead: the field pulls to the goal itself."""
        route = self.route
        if route is None:  # only the route guide calls this, and it has a route
            raise RuntimeError(_NO_ROUTE)
        return self._s + self.params.lookahead >= route.length

    def _follow(self, t: float, Z_p: np.ndarray) -> tuple[np.ndarray, float]:
        """``(the point the field pulls to (5,), the influence distance)`` of the route guide.

        The platform's subgoal is the route's point ``lookahead`` ahead of the planner's
        platform point's projection; the end-effector's is that point less the GA's offset
        turned with the route's tangent there (so the arm keeps its posture relative to a
        platform that follows the route), at the target's height. The influence distance
        is the route's smallest clearance ``c`` from 1 m behind to 1 m beyond the subgoal,
        less ``min(passage_slack, (c - required) / 2)`` (at most rho_0): on the route, and
        within the slack of it, no obstacle repels; farther off it the nearer obstacle does.
        """
        route = self.route
        if route is None:  # only the route guide calls this, and it has a route
            raise RuntimeError(_NO_ROUTE)
        p = self.params
        here = route.project(Z_p[3:], self._s - 1.0, self._s + 3.0)
        if here.distance > p.stray_distance and t - self._last_stray >= p.ga_cooldown:
            self._last_stray = t
            self._replan(t, Z_p, "strayed", avoid=())
            if self.route is None:  # a re-plan replaces the route, never drops it
                raise RuntimeError(_NO_ROUTE)
            route = self.route
            here = route.project(Z_p[3:])
        self._s = here.s
        lo, hi = np.searchsorted(route.s, [here.s - 1.0, here.s + p.lookahead + 1.0])
        window = route.clearance[max(lo - 1, 0) : max(hi + 1, lo + 1)]
        c = float(window.min())
        # The slack is at most half the clearance above the required: at the narrowest doors a
        # full slack left an influence zone a few centimetres deep (docs/planning.md).
        slack = min(p.passage_slack, 0.5 * max(c - route.required, 0.0))
        rho_0 = min(max(c - slack, route.required), self.field.params.rho_0)  # np.clip's
        # Passages: the arm beside the platform must fit where the platform fits.
        self._lateral_max = max(c + 0.5 * route.width - rho_0 - p.passage_margin, 0.0)
        if self._final():
            return self.goal, rho_0
        ahead = route.at(here.s + p.lookahead)
        delta = (
            self._from_route_frame(self._offset_local(), ahead.s)
            if self._delta_local is not None
            else self._goal_offset
        )
        sub = np.concatenate([ahead.point - delta, [self.goal[2]], ahead.point])
        return sub, rho_0

    def _offset_local(self) -> np.ndarray:
        """(2,) the GA's offset in the route's frame ``[along, lateral]``, its lateral part
        at most the passage's bound (``_lateral_max``, set by :meth:`_follow`).

        Where the bound binds, the offset is turned about the platform point to the
        bound, its length (so the arm's reach, and its posture but for joint 1) kept: the
        end-effector comes in line with the platform, ahead of it or behind it as it
        was (ahead if it was abreast), and swings back out once the passage widens.
        """
        d = self._delta_local
        if d is None:  # the route guide calls this only with the GA's offset set
            raise RuntimeError("no GA offset in the route's frame")
        if abs(d[1]) <= self._lateral_max:
            return d
        lat = math.copysign(self._lateral_max, d[1])
        along = math.sqrt(max(float(d @ d) - lat * lat, 0.0))
        return np.array([math.copysign(along, d[0]) if d[0] != 0.0 else -along, lat])

    def _replan(self, t: float, Z_p: np.ndarray, why: str, avoid) -> bool:
        """Plan the route again from the planner's platform point; False if there is none."""
        if self.replan is None:
            return False
        try:
            route = self.replan(Z_p[3:].copy(), avoid)
        except PlanningError as exc:
            log.info("route re-plan (%s) at t = %.2f s failed: %s", why, t, exc)
            self.route_events.append((t, f"{why}: no route", math.nan))
            return False
        if self._delta_local is not None:  # keep the offset's world direction at the switch
            world = self._from_route_frame(self._delta_local, self._s)
        self.route, self._s = route, 0.0
        if self._delta_local is not None:
            self._delta_local = self._to_route_frame(world, 0.0)
        self.route_events.append((t, why, route.length))
        log.info("route re-planned (%s) at t = %.2f s: %.1f m", why, t, route.length)
        return True

    def remaining(self, X: np.ndarray) -> float:
        """[m] the progress measure of the stall check: the distance in task space to the
        goal (the paper's rho_RT), or with the route guide the route's length still ahead
        plus the end-effector's distance to its target."""
        if self.route is None:
            return float(np.linalg.norm(X - self.goal))
        return (self.route.length - self._s) + float(np.linalg.norm(X[:3] - self.goal[:3]))

    def _ga_trigger(self, q: np.ndarray, v: np.ndarray | None) -> str | None:
        """``"singularity"``, ``"joint limit"`` or None: why the GA should run at ``q``.

        "joint limit": an arm joint is within half of the GA's joint margin of a limit;
        with the route guide also when it will be after ``limit_horizon`` at its measured
        rate (``v``), or the joint guard predicts it within ``limit_zone`` at the
        planner's point: before the limit. (``guide: none`` is the paper's trigger.)
        """
        if self._arm_manipulability(q) < self.params.ga_trigger:
            return "singularity"
        lo, hi, limited = self._limit_band()
        arm = q[3:]
        near = (arm < lo) | (arm > hi)
        if v is not None and self.params.guide == "route" and self.params.limit_horizon > 0.0:
            soon = arm + self.params.limit_horizon * np.asarray(v)[2:]
            near |= (soon < lo) | (soon > hi)
        if self._guarded is not None:
            near |= self._guarded.near
        if (near & limited).any():
            return "joint limit"
        return None

    def _limit_band(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(lower, upper, limited)``: the arm's limits moved in by half the GA's joint
        margin, and which joints have limits (not continuous); kept while ``joint_margin``
        is the same (it is set after construction, wmm.scenario.runner)."""
        margin = 0.5 * self.joint_margin
        band = self._band
        if band is None or band[0] != margin:
            robot = self.robot
            band = (
                margin,
                robot.arm_lower + margin,
                robot.arm_upper - margin,
                ~robot.arm_continuous,
            )
            self._band = band
        return band[1], band[2], band[3]

    def _arm_manipulability(self, q: np.ndarray) -> float:
        """The arm's manipulability at ``q`` (the trigger's measure):
        :func:`~wmm.model.measures.manipulability` of
        :meth:`Robot.arm_position_jacobian <wmm.Robot.arm_position_jacobian>`."""
        return manipulability(self.robot.arm_position_jacobian(q))

    def temporary_offset(self, X: np.ndarray) -> np.ndarray | None:
        """(2,) delta of ``q_GA = z_e,xy + delta`` at the task position ``X`` (or None).

        The offset is the GA's last one, fixed in the world frame; within D of
        the target it is the goal's own. (Turning it with the desired heading
        was tried: with the platform beside or ahead of the end-effector,
        farther than d, the turned target drew the platform sideways, which
        turned the heading further, and the robot circled; see docs/planning.md.)
        """
        if vector_length(X[:3] - self.goal[:3]) < self.field.params.D:
            return self._goal_offset
        if self.route is not None and self._delta_local is not None and not self._final():
            return self._from_route_frame(self._offset_local(), self._s)
        return self.ga_offset

    # --------------------------------------------------------------- update
    def _update(
        self, t: float, q: np.ndarray, last: ControlOutput | None, v: np.ndarray | None = None
    ) -> None:
        p = self.params
        if not self._started:
            self._started = True
            if self.solver is not None:
                self.run_ga(t, q, self._state.X_d[:3], "start")
        Z_p = self._state.Z_p
        if self.route is None:
            ev = self.field.evaluate(q, self.goal, self.temporary_offset(Z_p), X_plan=Z_p)
        else:
            pull, rho_0 = self._follow(t, Z_p)
            ev = self.field.evaluate(q, pull, self.temporary_offset(Z_p), X_plan=Z_p, rho_0=rho_0)
        self.last_eval = ev
        grad = ev.grad
        z_err = np.zeros(TASK_DIM) if last is None else np.asarray(last.e)
        beta = float(z_err @ z_err)  # Eq. (18)
        alpha = 1.0 / (p.feedback_gain * beta + 1.0 / p.alpha_max)  # Eq. (20)
        u = -alpha * p.gradient_gain * grad  # Eqs. (16), (19)
        s_e = vector_length(u[:3]) / p.speed_ee
        s_c = vector_length(u[3:]) / p.speed_platform
        scale = max(s_e, s_c, 1.0)
        self._u = u / scale
        if self.guard is not None:  # joint limits on the planned motion
            self._guarded = self.guard(q, Z_p, self._u)
            self._u = self._guarded.command
        clearance = ev.distances.min_distance
        lg = self.log
        lg.t.append(t)
        lg.Z_p.append(Z_p.copy())
        lg.alpha.append(alpha)
        lg.command.append(self._u.copy())
        lg.grad_att.append(ev.grad_att.copy())
        lg.grad_rep.append(ev.grad_rep.copy())
        lg.clearance.append(clearance)
        lg.phi_d.append(self._state.phi_d)
        # GA when the arm nears a singularity or a joint limit. While a trigger (of either kind)
        # persists, each new run waits twice as long as the last (a placement that did not
        # cure it is not tried again at every cooldown).
        if self.solver is not None:
            trigger = self._ga_trigger(q, v)
            if trigger is None:
                self._ga_backoff = 1.0
            elif t - self._last_ga >= p.ga_cooldown * self._ga_backoff:
                self.run_ga(t, q, self._state.X_d[:3], trigger)
                self._ga_backoff *= 2.0
        # The robot's end-effector: from the controller's last output (one control period old).
        if last is not None:
            ee, ee_speed = np.asarray(last.X[:3]), float(np.linalg.norm(last.X_dot[:3]))
        else:
            ee, ee_speed = self.robot.ee_position(q), float(np.linalg.norm(self._state.Xd_dot[:3]))
        self._check_end(t, ev, grad, ee, ee_speed)

    def _check_end(
        self, t: float, ev: FieldEvaluation, grad: np.ndarray, ee: np.ndarray, ee_speed: float
    ) -> None:
        p = self.params
        ee_dist = vector_length(ee - self.goal[:3])
        rho = ev.rho_rt if self.route is None else self.remaining(ev.X)
        # Goal: the robot's end-effector within tolerance and slow (< 1 cm/s), for goal_hold.
        slow = ee_speed < 0.01
        if ee_dist < p.goal_tolerance and slow:
            if self._goal_since is None:
                self._goal_since = t
            if t - self._goal_since >= p.goal_hold:
                self.goal_reached = True
                raise PlanningStop(
                    f"goal reached at t = {t:.2f} s: end-effector {ee_dist * 1000:.1f} mm from the target",
                    goal_reached=True,
                )
        else:
            self._goal_since = None
        if vector_length(ev.X[:3] - self.goal[:3]) < p.goal_tolerance:
            return  # the planner's point has arrived; the robot is catching up
        # Local minimum: the total force vanishes away from the target.
        if vector_length(grad) < p.stall_force:
            if self._small_grad_since is None:
                self._small_grad_since = t
            if t - self._small_grad_since >= 1.0:
                self._stall(t, ev, "local minimum")
        else:
            self._small_grad_since = None
        # No progress: the distance to the goal must fall within the window.
        window, mins = self._progress, self._progress_min
        window.append((t, rho))
        while mins and mins[-1][1] >= rho:  # a monotonic deque: its front is the window's minimum
            mins.pop()
        mins.append((t, rho))
        while window[0][0] < t - p.stall_window:
            window.popleft()
        while mins[0][0] < t - p.stall_window:
            mins.popleft()
        t0, rho0 = window[0]
        if t - t0 >= p.stall_window - self._period and rho0 - mins[0][1] < p.stall_progress:
            self._stall(t, ev, "no progress")

    def _stall(self, t: float, ev: FieldEvaluation, kind: str) -> None:
        if self.route is not None and self._stall_replans < self.params.replans:
            self._stall_replans += 1
            # Plan again, round the place of the stall if there is another way.
            if self._replan(t, ev.X, f"stalled ({kind})", avoid=[(ev.X[3:].copy(), 1.5)]):
                self._progress.clear()
                self._progress_min.clear()
                self._small_grad_since = None
                return
        rep = ev.distances
        report = StallReport(
            t,
            kind,
            ev.X.copy(),
            ev.rho_rt if self.route is None else float(np.linalg.norm(ev.X - self.goal)),
            float(np.linalg.norm(ev.X[:3] - self.goal[:3])),
            -ev.grad_att,
            -ev.grad_rep,
            rep.nearest_obstacle,
            rep.min_distance,
        )
        self.stall = report
        raise PlanningStop(report.describe(), stall=report)

    # ------------------------------------------------------------ reference
    def __call__(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray | None = None,
        last: ControlOutput | None = None,
    ) -> TaskReference:
        """The desired motion at time ``t`` (a :class:`~wmm.task.ReferenceSource`)."""
        s = self._state
        if self._t_prev is not None:
            dt = t - self._t_prev
            if dt < 0:
                raise PlanningError(f"time went backwards: {self._t_prev} -> {t}")
            self._integrate((dt,))
        self._t_prev = t
        if t >= self._t_next - 1e-12:
            self._update(t, q, last, v)
            self._t_next = t + self._period
        return TaskReference(s.X_d.copy(), s.Xd_dot.copy(), s.Xd_ddot.copy())

    def state_free_until(self) -> float:
        """[s] the calls before this time need no state (no planning update is due): the
        filter alone moves, and :meth:`advance` may stand for them. An integrator that
        samples the reference at every control tick uses it to skip what only an update
        would read (``q``, ``v``, ``last``); ``-inf`` before the first call."""
        return -math.inf if self._t_prev is None else self._t_next - 1e-12

    def advance(self, times) -> None:
        """Move the reference filter through ``times`` [s] (increasing, each before
        :meth:`state_free_until`) exactly as calls at those times would, without making
        their references: the same sub-steps, the same numbers to the last bit."""
        if not times:
            return
        if self._t_prev is None or times[-1] >= self.state_free_until():
            raise PlanningError(
                f"advance: {times[-1]} s needs a planning update (due at {self._t_next} s); call the planner"
            )
        prev, dts = self._t_prev, []
        for t in times:
            if t < prev:
                raise PlanningError(f"time went backwards: {prev} -> {t}")
            dts.append(t - prev)
            prev = t
        self._integrate(dts)
        self._t_prev = prev

    def _integrate(self, dts) -> None:
        """Advance Z_p (held command), the reference filter and the heading by each of ``dts``.

        Semi-implicit Euler sub-steps with ``w h <= 0.05`` whatever the caller's period, on
        Python floats (five components): the same operations, in the same order, as on
        arrays, so the same numbers to the last bit, at a third of the cost of numpy's
        calls on 5-vectors."""
        w = self.params.smoothing
        d = self.robot.offset
        s = self._state
        u = self._u.tolist()
        z, x, xd, phi = s.Z_p.tolist(), s.X_d.tolist(), s.Xd_dot.tolist(), s.phi_d
        ww, w2 = w * w, 2.0 * w
        moved = False
        for dt in dts:
            if dt == 0.0:
                continue
            moved = True
            n = max(1, math.ceil(dt * w / 0.05))
            h = dt / n
            hh = 0.5 * h
            for _ in range(n):
                z = [zi + h * ui for zi, ui in zip(z, u, strict=True)]
                a = [ww * (zi - xi) - w2 * vi for zi, xi, vi in zip(z, x, xd, strict=True)]
                xd_new = [vi + h * ai for vi, ai in zip(xd, a, strict=True)]
                x = [xi + hh * (vi + vn) for xi, vi, vn in zip(x, xd, xd_new, strict=True)]
                # Eq. (5) with the sub-step's mean velocity (the one X_d moved with) and a
                # midpoint heading: second order, like the X_d update.
                vx = 0.5 * (xd[3] + xd_new[3])
                vy = 0.5 * (xd[4] + xd_new[4])
                xd = xd_new
                half = phi + 0.5 * h * (vy * math.cos(phi) - vx * math.sin(phi)) / d
                phi += h * (vy * math.cos(half) - vx * math.sin(half)) / d
        if not moved:
            return
        s.Z_p, s.X_d, s.Xd_dot, s.phi_d = np.array(z), np.array(x), np.array(xd), phi
        s.Xd_ddot = np.array(
            [ww * (zi - xi) - w2 * vi for zi, xi, vi in zip(z, x, xd, strict=True)]
        )


def _vec5(x, name: str) -> np.ndarray:
    a = np.array(x, dtype=float)
    if a.shape != (TASK_DIM,) or not np.all(np.isfinite(a)):
        raise PlanningError(
            f"{name} must be {TASK_DIM} finite numbers [x_e, y_e, z_e, x_c, y_c], got {x!r}"
        )
    return a
