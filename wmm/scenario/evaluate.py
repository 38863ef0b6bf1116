"""Measure a finished scenario run: the checks of docs/cli.md, as a :class:`RunSummary`.

The start transient ends when the robot first tracks its reference (task error
< 2 cm) in a posture the GA would accept (arm manipulability >= the GA's
threshold); joint-limit excess and the manipulability floor are judged after it.
A run succeeds when the goal was reached, the simulation did not diverge, no
sample was in collision or had an arm body in the ground, the transient ended,
no joint was beyond its limits after it, and the manipulability after it stayed
at or above ``planner.manipulability_floor``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .. import __version__
from ..sim import Trajectory
from .joint_use import joint_use
from .summary import GAEventSummary, JointLimitExcess, RunSummary, TargetPlacement

__all__ = ["TRANSIENT_TRACKING_ERROR", "joint_limit_excess", "summarise_run"]

#: [m] task error below which the start transient may end.
TRANSIENT_TRACKING_ERROR = 0.02


def joint_limit_excess(robot, traj: Trajectory, after: np.ndarray) -> dict[str, JointLimitExcess]:
    """Per arm joint that leaves its URDF limits: the largest excess, the time outside [s]
    and the largest excess where ``after`` (the samples after the start transient) holds
    (None if there are none). Continuous joints have no limits."""
    out = {}
    dt = float(traj.t[1] - traj.t[0]) if len(traj.t) > 1 else 0.0
    for k, (name, lo, hi, cont) in enumerate(
        zip(
            robot.arm_joint_names,
            robot.arm_lower,
            robot.arm_upper,
            robot.arm_continuous,
            strict=True,
        )
    ):
        if cont:
            continue
        x = traj.q[:, 3 + k]
        excess = np.maximum(x - hi, lo - x)
        outside = excess > 1e-9
        if outside.any():
            kind = robot.model.joints[robot.model.getJointId(name)].shortname()
            out[name] = JointLimitExcess(
                unit="m" if kind.startswith("JointModelP") else "rad",
                max_excess=float(excess.max()),
                time_outside_s=float(outside.sum() * dt),
                max_excess_after_transient=float(np.maximum(excess[after], 0.0).max())
                if after.any()
                else None,
            )
    return out


def summarise_run(
    sc,
    robot,
    traj: Trajectory,
    *,
    goal: np.ndarray,
    goal_reached: bool,
    stall: str | None,
    ga_events: Sequence,
    ga_calls: int,
    target_ga,
    clearance: np.ndarray,
    ground: np.ndarray,
    wall_time: float,
    tracking: bool = True,
) -> RunSummary:
    """The :class:`RunSummary` of a run of scenario ``sc``.

    Args:
        sc: the scenario (its thresholds: ``ga.manipulability_threshold``,
            ``planner.manipulability_floor``).
        robot: the robot; traj: the simulation's trajectory.
        goal: (5,) ``[end-effector target, platform target]`` [m].
        goal_reached: the planner ended the run at the goal.
        stall: the planner's stall report in words, or None.
        ga_events: the planner's GA events (``t``, ``trigger``, ``success``, ``q_ga``,
            ``wall_time``); ga_calls: calls of the GA, the target's included.
        target_ga: the GA's result at the target, or None (platform target given).
        clearance: (N,) smallest robot-obstacle distance per sample [m].
        ground: (N,) lowest arm point above the ground per sample [m].
        wall_time: [s] of the whole run.
        tracking: the method tracks a planned reference (the paper's); without one (the
            reactive QP servoes to the goal: its task error is the distance to the goal)
            the start transient ends at the first posture the GA accepts.
    """
    floor = sc.planner.manipulability_floor
    w = traj.arm_manipulability
    settled = w >= sc.ga.manipulability_threshold
    if tracking:
        settled &= np.linalg.norm(traj.e, axis=1) < TRANSIENT_TRACKING_ERROR
    above = np.flatnonzero(settled)
    transient_end = float(traj.t[above[0]]) if len(above) else math.inf
    after_mask = traj.t >= transient_end
    after = w[after_mask]
    final_ee = traj.X[-1, :3]
    final_error = float(np.linalg.norm(final_ee - goal[:3]))
    collisions = int(np.count_nonzero(clearance <= 0.0))
    ground_contacts = int(np.count_nonzero(ground <= 0.0))
    limits = joint_limit_excess(robot, traj, after_mask)
    late = {k: v for k, v in limits.items() if (v.max_excess_after_transient or 0.0) > 0.0}
    problems = []
    if collisions:
        problems.append(
            f"{collisions} samples in collision with an obstacle (smallest clearance {clearance.min():.3f} m)"
        )
    if ground_contacts:
        problems.append(
            f"{ground_contacts} samples with the arm in the ground (lowest point {ground.min():.3f} m)"
        )
    if late:
        worst = max(late, key=lambda k: late[k].max_excess_after_transient or 0.0)
        problems.append(
            f"{len(late)} joint(s) beyond their URDF limits after the start transient "
            f"({worst} by {late[worst].max_excess_after_transient:.3f} {late[worst].unit})"
        )
    if len(after) and after.min() < floor:
        problems.append(
            f"the arm's manipulability fell to {after.min():.4f}, below the floor {floor:g}"
        )
    if not len(after):
        problems.append(
            "the start transient never ended (no posture the GA accepts, tracked to 2 cm)"
        )
    goal_reached = bool(goal_reached)
    success = goal_reached and not problems and traj.status != "diverged"
    return RunSummary(
        scenario=sc.name,
        wmm_version=__version__,
        robot=robot.name,
        success=success,
        reason="; ".join([traj.reason, *problems]),  # why the run ended, then what went wrong
        status=traj.status,
        goal_reached=goal_reached,
        final_ee_error_m=final_error,
        final_ee_position_m=tuple(float(x) for x in final_ee),
        final_platform_position_m=tuple(float(x) for x in traj.X[-1, 3:]),
        target_ee_m=tuple(float(x) for x in goal[:3]),
        target_platform_m=tuple(float(x) for x in goal[3:]),
        min_clearance_m=float(clearance.min()) if len(clearance) else math.inf,
        collisions=collisions,
        min_ground_clearance_m=float(ground.min()) if len(ground) else math.inf,
        ground_contacts=ground_contacts,
        joint_limit_violations=limits,
        min_manipulability=float(w.min()),
        manipulability_floor=floor,
        start_transient_s=transient_end,
        min_manipulability_after_transient=float(after.min()) if len(after) else None,
        max_tracking_error_after_transient_m=float(
            np.linalg.norm(traj.e[traj.t >= transient_end], axis=1).max()
        )
        if len(above)
        else None,
        max_abs_torque=tuple(float(x) for x in np.abs(traj.tau).max(axis=0)),
        damped_fraction=float(traj.damped.mean()),
        ga_calls=ga_calls,
        ga_events=tuple(
            GAEventSummary(
                t_s=e.t,
                trigger=e.trigger,
                success=e.success,
                q_ga_m=tuple(float(x) for x in e.q_ga),
                wall_time_s=e.wall_time,
            )
            for e in ga_events
        ),
        target_ga=None
        if target_ga is None
        else TargetPlacement(
            q=tuple(float(x) for x in target_ga.q),
            manipulability=target_ga.manipulability,
            clearance_m=target_ga.clearance,
            ground_clearance_m=target_ga.ground_clearance,
            generations=target_ga.generations,
            wall_time_s=target_ga.wall_time,
        ),
        stall=stall,
        sim_time_s=traj.sim_time,
        wall_time_s=wall_time,
        real_time_factor=traj.real_time_factor,
        steps=traj.steps,
        samples=len(traj.t),
        joint_use=joint_use(robot, traj.v, traj.tau),
    )
