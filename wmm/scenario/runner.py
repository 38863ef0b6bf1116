"""Run a scenario: redundancy resolution, planning, control and simulation, then measure it."""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..collision import ground_bodies, ground_clearances
from ..control import ComputedTorqueController
from ..planning import PathGenerator, PlannerRecord, PotentialField
from ..planning.limits import LimitGuard
from ..redundancy import RedundancyResolver, RedundancyResult
from ..sim import Simulator, Trajectory
from .build import Built, build
from .evaluate import summarise_run
from .schema import Scenario
from .summary import RunSummary

# The route's module (scipy.ndimage and scipy.sparse) is loaded where a run plans a route.
if TYPE_CHECKING:
    from ..planning.route import RoutePlanner

__all__ = ["RunOutcome", "ScenarioCheck", "check_scenario", "run_scenario"]

log = logging.getLogger(__name__)

#: ``progress(t, duration)`` [s].
ProgressFn = Callable[[float, float], None]


class ScenarioCheck(NamedTuple):
    """What :func:`check_scenario` found: the assembled scenario and the GA's placement at
    the target (``None`` when ``target.platform`` is given)."""

    built: Built
    target_ga: RedundancyResult | None


@dataclass(frozen=True)
class RunOutcome:
    """A finished scenario run.

    Attributes:
        scenario: the scenario.
        built: robot, start, scene.
        trajectory: the simulation's result.
        planner: what the planner did, as data (its log at the planning rate, its GA
            events, goal reached, stall).
        target_ga: the GA's result at the target (None if the platform target was given).
        goal: (5,) ``[end-effector target, platform target]``.
        clearance: (N,) smallest distance of any robot body to any obstacle at each sample [m]
            (``inf`` without obstacles).
        ground_clearance: (N,) height above the ground of the lowest point of the bodies
            the arm moves up and down, at each sample [m] (``inf`` if there are none).
        summary: what the run did, measured (summary.json).
    """

    scenario: Scenario
    built: Built
    trajectory: Trajectory
    planner: PlannerRecord
    target_ga: RedundancyResult | None
    goal: np.ndarray
    clearance: np.ndarray
    ground_clearance: np.ndarray
    summary: RunSummary


def _target_placement(sc: Scenario, b: Built, resolver: RedundancyResolver) -> RedundancyResult:
    """The GA at the target, from the start posture carried over to the target."""
    target = np.array(sc.target.ee)
    q_ref = b.q0.copy()
    q_ref[:2] += target[:2] - b.robot.ee_position(b.q0)[:2]
    # The platform arrives behind the end-effector, along the way from the desired start.
    travel = target[:2] - b.X_start[:2]
    res = resolver.solve(q_ref, target, travel=travel if np.linalg.norm(travel) > 1e-6 else None)
    if not res.success:
        raise sc.error(
            "target.ee",
            f"{target.tolist()} is out of reach: the GA at the target found no placement: {res.reason}",
        )
    rho_g = sc.potential.ground_rho_0
    if res.ground_clearance < rho_g:
        # Within the ground's influence at the target, its repulsion balances the attraction
        # short of it (measured: 38 mm short for a target at z = 0.1 m with rho_g = 0.1 m).
        raise sc.error(
            "target.ee",
            f"{target.tolist()} puts the arm's lowest point {res.ground_clearance:.3f} m above the "
            f"ground, inside potential.ground_rho_0 = {rho_g:g} m: the ground's repulsion would "
            f"hold the end-effector short of the target; set potential.ground_rho_0 below "
            f"{res.ground_clearance:.3f} (0 turns the ground off)",
        )
    return res


def _resolver(sc: Scenario, b: Built) -> RedundancyResolver:
    """The GA of a run, with the scene's clearance and the ground as constraints."""
    # The GA only needs to know whether a candidate keeps its margin: capping the query lets the
    # broad phase skip every obstacle farther than 1 m beyond it (a GA result's clearance is capped too).
    cap = sc.ga.clearance_margin + 1.0
    low_bodies = ground_bodies(b.geometry)  # the bodies the arm moves up and down

    def clearance_fn(Q):
        return b.scene.clearances(b.geometry, Q, max_distance=cap)

    def ground_fn(Q):
        return ground_clearances(b.geometry, Q, low_bodies)

    return RedundancyResolver(
        b.robot,
        sc.ga,
        clearance=clearance_fn if sc.obstacles else None,
        ground=ground_fn if sc.potential.ground_rho_0 > 0.0 and low_bodies.any() else None,
    )


class _WarmStartedGA:
    """The GA as the planner calls it: ``solve(q, x, travel)``, warm-started from the last
    successful result."""

    def __init__(self, resolver: RedundancyResolver) -> None:
        self.resolver = resolver
        self.previous: RedundancyResult | None = None

    def __call__(self, q, x, travel=None, heading=None) -> RedundancyResult:
        res = self.resolver.solve(q, x, previous=self.previous, travel=travel, heading=heading)
        if res.success:
            self.previous = res
        return res


def _route_planner(sc: Scenario, b: Built) -> RoutePlanner:
    from ..planning.route import RouteParams, RoutePlanner

    return RoutePlanner(b.robot, b.scene, RouteParams(preferred=sc.potential.rho_0))


def _plan_route(sc: Scenario, b: Built, planner: RoutePlanner, goal_platform: np.ndarray):
    """The route from the desired start's platform point to its goal placement;
    ``ScenarioError`` (exit 2) where there is none."""
    from ..planning.route import NoRouteError

    try:
        return planner.plan(b.X_start[3:], goal_platform)
    except NoRouteError as exc:
        key = "target.platform" if sc.target.platform is not None else "target.ee"
        raise sc.error(key, f"{exc} (planner.guide: route)") from exc


def check_scenario(sc: Scenario, built: Built | None = None) -> ScenarioCheck:
    """Every check :func:`run_scenario` makes before it simulates: :func:`~wmm.scenario.build`
    (unless ``built`` is given) and, when ``target.platform`` is not given, the GA's placement
    for the target (``None`` when it is given). What ``wmm validate`` runs.

    Raises:
        ScenarioError: as :func:`run_scenario`.
    """
    b = build(sc) if built is None else built
    if sc.method == "reactive_qp":
        return ScenarioCheck(b, None)
    ga = None if sc.target.platform is not None else _target_placement(sc, b, _resolver(sc, b))
    if sc.planner.guide == "route":
        goal = np.array(sc.target.platform) if ga is None else np.array(ga.q_ga)
        _plan_route(sc, b, _route_planner(sc, b), goal)
    return ScenarioCheck(b, ga)


def run_scenario(
    sc: Scenario,
    progress: ProgressFn | None = None,
    callback: Callable | None = None,
    duration: float | None = None,
    built: Built | None = None,
) -> RunOutcome:
    """Run ``sc`` and measure the result (no files are written; see :mod:`wmm.results`).

    Args:
        sc: the scenario.
        progress: called with ``(t, duration)`` as the simulation goes.
        callback: extra per-sample callback ``(t, q, v, out)`` (the live view).
        duration: [s] overrides ``simulation.duration``.
        built: the scenario's :func:`~wmm.scenario.build` if the caller made it already
            (the live view did): the robot, the scene and the geometry are shared.

    Raises:
        ScenarioError: the scenario does not fit the robot, or the target is out of reach.
    """
    t_wall = time.perf_counter()
    b = build(sc) if built is None else built
    run_duration = sc.simulation.duration if duration is None else duration

    def on_sample(t, q, v, out):
        if progress is not None:
            progress(t, run_duration)
        if callback is not None:
            callback(t, q, v, out)

    if sc.method == "reactive_qp":
        return _run_reactive_qp(sc, b, on_sample, progress, run_duration, t_wall)
    robot = b.robot
    resolver = _resolver(sc, b)
    target_ga = None
    if sc.target.platform is None:
        target_ga = _target_placement(sc, b, resolver)
        platform_target = np.array(target_ga.q_ga)
    else:
        platform_target = np.array(sc.target.platform)
    goal = np.concatenate([np.array(sc.target.ee), platform_target])
    field = PotentialField(robot, b.scene, b.geometry, sc.potential)
    # Without the GA, the platform keeps the target's placement relative to the end-effector.
    offset = None if sc.ga_enabled else goal[3:] - goal[:2]
    route, replan = None, None
    if sc.planner.guide == "route":
        route_planner = _route_planner(sc, b)
        route = _plan_route(sc, b, route_planner, goal[3:])

        def replan(start, avoid=()):
            return route_planner.plan(start, goal[3:], avoid)

    guard = None
    if sc.planner.guide == "route" and sc.planner.joint_guard and robot.nv == len(goal):
        # No null space: the joint limits are kept on the planned motion (wmm.planning.limits).
        p = sc.planner
        guard = LimitGuard(
            robot,
            p.limit_zone,
            p.limit_stop,
            p.limit_rate,
            sc.control.sigma_threshold,
            p.singular_zone if p.singularity_guard else None,
            p.singular_stop,
            p.singular_rate,
            1.0 / p.rate,
        )
    planner = PathGenerator(
        field,
        goal,
        b.X_start,
        b.phi_start,
        sc.planner,
        _WarmStartedGA(resolver) if sc.ga_enabled else None,
        offset,
        route=route,
        replan=replan,
        guard=guard,
    )
    planner.joint_margin = sc.ga.joint_margin
    sim = Simulator(robot, ComputedTorqueController(robot, sc.control), sc.simulation)

    traj = sim.run(planner, b.q0, duration=run_duration, callback=on_sample)
    if progress is not None:
        progress(traj.t[-1] if len(traj.t) else 0.0, run_duration)
    clearance, ground_clearance = _clearances(sc, b, traj)
    record = planner.record()
    summary = summarise_run(
        sc,
        robot,
        traj,
        goal=goal,
        goal_reached=record.goal_reached,
        stall=None if record.stall is None else record.stall.describe(),
        ga_events=record.ga_events,
        ga_calls=resolver.calls,
        target_ga=target_ga,
        clearance=clearance,
        ground=ground_clearance,
        wall_time=time.perf_counter() - t_wall,
    )
    if record.route is not None:
        summary = dataclasses.replace(
            summary,
            route={
                "length_m": record.route.length,
                "min_clearance_m": record.route.min_clearance,
                "events": [
                    {"t_s": t, "why": why, "length_m": length}
                    for t, why, length in record.route_events
                ],
            },
        )
    if sim.plant is not None:  # another plant than the reduced model: its own measures
        summary = dataclasses.replace(summary, plant=sim.plant.summary(summary.start_transient_s))
    return RunOutcome(sc, b, traj, record, target_ga, goal, clearance, ground_clearance, summary)


def _clearances(sc: Scenario, b: Built, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Clearance of every body (also those left out of the potential) at every sample, and
    the height above the ground of the bodies the arm moves up and down."""
    clearance = (
        b.scene.clearances(b.all_geometry, traj.q, path=True)
        if sc.obstacles
        else np.full(len(traj.t), math.inf)
    )
    return clearance, ground_clearances(b.all_geometry, traj.q)


def _run_reactive_qp(sc, b: Built, on_sample, progress, run_duration, t_wall) -> RunOutcome:
    """``method: reactive_qp``: the baseline of docs/baselines.md on the same robot, scene,
    simulator and checks; no GA, no planner (its record is empty), no platform target."""
    from ..baselines import reactive_qp_setup

    target = np.array(sc.target.ee)
    qp = reactive_qp_setup(
        b.robot,
        b.q0,
        target,
        scene=b.scene if sc.obstacles else None,
        geometry=b.all_geometry,
        params=sc.reactive_qp,
        control=sc.control,
        planner=sc.planner,
        sim=sc.simulation,
    )
    sim = Simulator(b.robot, qp.controller, qp.sim_params)
    traj = sim.run(qp.reference, b.q0, duration=run_duration, callback=on_sample)
    if progress is not None:
        progress(traj.t[-1] if len(traj.t) else 0.0, run_duration)
    clearance, ground = _clearances(sc, b, traj)
    goal = np.concatenate([target, [math.nan, math.nan]])  # no platform target
    record = PlannerRecord.empty(goal_reached=qp.reference.goal_reached, stall=qp.reference.stall)
    summary = summarise_run(
        sc,
        b.robot,
        traj,
        goal=goal,
        goal_reached=record.goal_reached,
        stall=None if record.stall is None else record.stall.describe(),
        ga_events=(),
        ga_calls=0,
        target_ga=None,
        clearance=clearance,
        ground=ground,
        wall_time=time.perf_counter() - t_wall,
        tracking=False,
    )
    return RunOutcome(sc, b, traj, record, None, goal, clearance, ground, summary)
