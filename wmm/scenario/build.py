"""From a :class:`~wmm.scenario.schema.Scenario` to the objects that run it, with the checks
that need the robot: the start pose, the start clearance, the target's reach."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, cast

import numpy as np
import pinocchio as pin

from ..collision import RobotGeometry, Scene, ground_bodies, ground_heights
from ..errors import ModelError
from ..model.ik import solve_arm_ik
from ..model.robot import Robot
from .schema import Scenario

__all__ = ["Built", "ReachEnvelope", "build", "reach_envelope"]


class ReachEnvelope(NamedTuple):
    """The end-effector's sampled reach, the platform at the origin [m]."""

    z_min: float
    z_max: float
    horizontal: float


@dataclass(frozen=True)
class Built:
    """A scenario assembled once: what the runner, the checks and the viewer share.

    Attributes:
        robot: the robot (the URDF loaded once); q0: (nq,) start configuration;
        scene: the obstacles; geometry: the robot's collision bodies for the potential
        field (``robot.collision_exclude`` left out); all_geometry: every collision
        body (the clearance and collision checks; ``geometry`` itself when nothing is
        excluded); X_start: (5,) desired start; phi_start: desired start heading [rad];
        reach: the end-effector's sampled reach.
    """

    robot: Robot
    q0: np.ndarray
    scene: Scene
    geometry: RobotGeometry
    all_geometry: RobotGeometry
    X_start: np.ndarray
    phi_start: float
    reach: ReachEnvelope


def reach_envelope(robot: Robot, samples: int = 4000, seed: int = 0) -> ReachEnvelope:
    """The end-effector's height range and horizontal reach [m] over random arm postures
    (the platform at the origin): a quick, sampled bound for "target out of reach"."""
    rng = np.random.default_rng(seed)
    # All postures in one draw: the same numbers as one row at a time, in the same order.
    arms = rng.uniform(robot.arm_lower, robot.arm_upper, size=(samples, robot.n_arm))
    z = np.empty(samples)
    r = np.empty(samples)
    q = robot.neutral_configuration()
    # Robot.ee_position's calls without its checks of each q (finite: the joint limits are),
    # 4,000 of them: 0.13 -> 0.03 s a build.
    model, data, frame = robot.model, robot.data, robot.ee_frame_id
    qf = np.empty(model.nq)
    for i in range(samples):
        q[3:] = arms[i]
        pin.framesForwardKinematics(model, data, robot.full_configuration_unchecked(q, None, qf))
        p = data.oMf[frame].translation
        z[i] = p[2]
        r[i] = math.hypot(p[0], p[1])
    return ReachEnvelope(float(z.min()), float(z.max()), float(r.max()))


#: [m] height at which a platform target is tested against the obstacles (a wheel centre).
_PLATFORM_HEIGHT = 0.1


def _check_free(
    sc: Scenario, scene: Scene, geometry: RobotGeometry, q: np.ndarray, key: str, what: str
) -> None:
    report = scene.distances(geometry, q, max_distance=1e-9)
    if report.collision:
        pair = min(report.pairs, key=lambda p: p.distance)
        raise sc.error(
            key,
            f"{what} obstacles[{pair.obstacle_index}]: its {pair.body} penetrates it by {-pair.distance:.3f} m",
        )


def _check_above_floor(sc: Scenario, geometry: RobotGeometry, q: np.ndarray, key: str) -> None:
    """Refuse a start posture that puts a body the arm moves up and down below the floor
    (z = 0), naming it: the run would count every sample of it as a ground contact and fail
    only after the whole simulation."""
    low = ground_bodies(geometry)
    if not low.any():
        return
    R, p, _ = geometry.element_poses_and_task(q)
    heights = np.where(low, ground_heights(geometry, R, p), np.inf)
    k = int(np.argmin(heights))
    if heights[k] < 0.0:
        raise sc.error(
            key,
            f"the start posture puts {geometry.body_names[k]} {-heights[k]:.3f} m below the "
            "floor (z = 0)",
        )


def _robot(sc: Scenario) -> Robot:
    spec = sc.robot
    try:
        return Robot.from_urdf(
            spec.urdf, wheels=spec.wheels, ee_frame=spec.ee_frame, lookahead=spec.lookahead
        )
    except ModelError as exc:
        text = str(exc)
        key = "robot.urdf"
        if "wheel" in text and spec.wheels is not None:
            key = "robot.wheels"
        elif "end-effector frame" in text:
            key = "robot.ee_frame"
        raise sc.error(key, text) from exc


def build(sc: Scenario) -> Built:
    """Load the robot and check the scenario against it.

    Raises:
        ScenarioError: the URDF does not load as a mobile manipulator; the
            start arm has the wrong length or leaves the joint limits; the start
            end-effector cannot be reached; the robot starts inside an obstacle;
            the target is out of reach or inside an obstacle.
    """
    robot = _robot(sc)
    st = sc.start
    names = ", ".join(robot.arm_joint_names)
    platform = np.array([st.platform[0], st.platform[1], st.heading])
    if st.arm is not None:
        arm = np.array(st.arm)
        if arm.shape != (robot.n_arm,):
            raise sc.error(
                "start.arm",
                f"must have {robot.n_arm} entries, one per arm joint ({names}), got {len(arm)}",
            )
        for i, (a, lo, hi) in enumerate(zip(arm, robot.arm_lower, robot.arm_upper, strict=True)):
            if not lo - 1e-9 <= a <= hi + 1e-9:
                raise sc.error(
                    f"start.arm[{i}]",
                    f"{a:g} is outside the limits [{lo:g}, {hi:g}] of {robot.arm_joint_names[i]}",
                )
        q0 = np.concatenate([platform, arm])
    else:
        ee = cast("tuple[float, float, float]", st.ee)  # StartSpec holds one of arm and ee
        seed = None if st.arm_seed is None else np.array(st.arm_seed)
        if seed is not None and seed.shape != (robot.n_arm,):
            raise sc.error(
                "start.arm_seed", f"must have {robot.n_arm} entries ({names}), got {len(seed)}"
            )
        ik = solve_arm_ik(robot, platform, np.array(ee), seed, tolerance=1e-6)
        if not ik.success:
            raise sc.error(
                "start.ee",
                f"the arm cannot put the end-effector at {list(ee)} with the platform at {list(st.platform)}: "
                f"{ik.error:.3g} m short after {ik.iterations} inverse-kinematics steps",
            )
        q0 = ik.q
    scene = Scene(sc.obstacles)
    # Collisions are checked on every body, also those left out of the potential field. A
    # body's geometry that cannot be read is the URDF's fault; a name to leave out that the
    # robot does not have is collision_exclude's.
    try:
        every_body = RobotGeometry(robot)
    except ModelError as exc:
        raise sc.error("robot.urdf", str(exc)) from exc
    geometry = every_body
    if sc.robot.collision_exclude:
        try:
            geometry = RobotGeometry(robot, exclude=sc.robot.collision_exclude)
        except ModelError as exc:
            raise sc.error("robot.collision_exclude", str(exc)) from exc
    _check_above_floor(sc, every_body, q0, "start.arm" if st.arm is not None else "start.ee")
    ds = sc.desired_start
    X0 = robot.task_position(q0)
    X_start = np.concatenate(
        [
            X0[:3] if ds.ee is None else np.array(ds.ee),
            X0[3:] if ds.platform is None else np.array(ds.platform),
        ]
    )
    phi_start = float(q0[2] if ds.heading is None else ds.heading)
    if sc.obstacles:
        _check_free(sc, scene, every_body, q0, "start", "the robot starts inside")
        if ds.platform is not None or ds.heading is not None:
            q_ds = np.concatenate([X_start[3:], [phi_start], q0[3:]])
            _check_free(
                sc,
                scene,
                every_body,
                q_ds,
                "desired_start.platform" if ds.platform is not None else "desired_start.heading",
                "the desired start (the start posture at the desired platform and heading) puts the robot inside",
            )
        for k, obstacle in enumerate(sc.obstacles):
            if ds.ee is not None and obstacle.distance_to_point(np.array(ds.ee)) <= 0.0:
                raise sc.error("desired_start.ee", f"{list(ds.ee)} is inside obstacles[{k}]")
            if sc.target.platform is not None:
                p = np.array([*sc.target.platform, _PLATFORM_HEIGHT])
                if obstacle.distance_to_point(p) <= 0.0:
                    raise sc.error(
                        "target.platform", f"{list(sc.target.platform)} is inside obstacles[{k}]"
                    )
    # Target: within the sampled reach of the arm, and not inside an obstacle.
    target = np.array(sc.target.ee)
    envelope = reach_envelope(robot)
    z_lo, z_hi, reach = envelope
    if not z_lo - 1e-3 <= target[2] <= z_hi + 1e-3:
        raise sc.error(
            "target.ee",
            f"z = {target[2]:g} m is out of reach: the end-effector of {robot.name} reaches heights "
            f"{z_lo:.3f} to {z_hi:.3f} m",
        )
    for k, obstacle in enumerate(sc.obstacles):
        if obstacle.distance_to_point(target) <= 0.0:
            raise sc.error("target.ee", f"{target.tolist()} is inside obstacles[{k}]")
    e0 = float(np.linalg.norm(X_start - X0))
    limit = sc.simulation.max_task_error
    if e0 > limit:
        if "simulation.max_task_error" in sc.lines:
            key, value = "simulation.max_task_error", f"{limit:g} m"
        else:  # the default: point at what the user wrote
            key = "desired_start" if "desired_start" in sc.lines else "start"
            value = f"simulation.max_task_error = {limit:g} m (the default)"
        raise sc.error(
            key,
            f"the task error at the start, {e0:.4g} m (the desired start minus the start), "
            f"exceeds {value}: the run would stop at t = 0; bring the desired start closer "
            "or raise simulation.max_task_error",
        )
    if sc.target.platform is not None:
        p = np.array(sc.target.platform)
        if float(np.linalg.norm(p - target[:2])) > reach + 1e-6:
            raise sc.error(
                "target.platform",
                f"is {np.linalg.norm(p - target[:2]):.3f} m from the end-effector target, beyond the arm's reach ({reach:.3f} m)",
            )
    return Built(robot, q0, scene, geometry, every_body, X_start, phi_start, envelope)
