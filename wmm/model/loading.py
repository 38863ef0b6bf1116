"""Reading a differential drive and an end-effector frame off a Pinocchio model and its URDF.

What :meth:`wmm.Robot.from_urdf` needs besides Pinocchio's model: which two
joints are the drive wheels (given, or found: the two continuous joints on the
platform whose axes are lateral), their radius (the wheels' collision
cylinders or spheres), the half track b and the offset d of the platform point
P_c ahead of the axle (DESIGN: d > 0, else the platform rows of J are
singular), and the end-effector frame. Every failure is a
:class:`~wmm.errors.ModelError` naming the URDF and the valid alternatives.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelError, format_choices
from .drive import DifferentialDrive
from .urdf_info import UrdfInfo

__all__ = [
    "DEFAULT_LOOKAHEAD",
    "EE_NAMES",
    "MIN_OFFSET",
    "find_drive",
    "frame_id",
    "pick_ee_frame",
    "ranked_ee_candidates",
]

log = logging.getLogger(__name__)

#: Look-ahead distance d [m] of P_c ahead of the axle, used where the URDF's
#: platform origin lies on the axle (TIAGo): the paper's d (Table 2).
DEFAULT_LOOKAHEAD = 0.2
#: Smallest accepted d [m]. d = 0 makes the platform rows of J singular.
MIN_OFFSET = 1e-3
#: |cos| above which a wheel axis counts as parallel to the platform's y axis.
_AXIS_TOL = 1.0 - 1e-6


def find_drive(
    model: pin.Model,
    info: UrdfInfo,
    wheels: Sequence[str] | None,
    lookahead: float | None,
    wheel_radius: float | None,
) -> DifferentialDrive:
    """Find the two drive wheels and read R, b and d from the model."""
    root = 1
    movable = [model.names[j] for j in range(2, model.njoints)]
    data = model.createData()
    q0 = pin.neutral(model)
    pin.computeJointJacobians(model, data, q0)

    def axis_and_centre(j: int) -> tuple[np.ndarray, np.ndarray]:
        J = pin.getJointJacobian(model, data, j, pin.LOCAL_WORLD_ALIGNED)
        return J[3:, model.joints[j].idx_v], data.oMi[j].translation.copy()

    # Every wheel the platform carries: continuous 1-DOF joints on it with lateral axes.
    candidates = []
    for j in range(2, model.njoints):
        if model.parents[j] != root or model.joints[j].nv != 1:
            continue
        if info.joint_type(model.names[j]) != "continuous":
            continue
        axis, _ = axis_and_centre(j)
        if abs(axis[1]) >= _AXIS_TOL:
            candidates.append(j)
    if len(candidates) > 2:
        # Four driven wheels (a mecanum or omni base, or a skid steer): Eqs. (5)-(6) do not
        # describe it, and taking two of them would make the others arm joints.
        raise ModelError(
            f"{info.path}: the platform has {len(candidates)} wheels "
            f"({format_choices(model.names[j] for j in candidates)}): not a differential "
            "drive; wmm models two driven wheels on one axle with passive casters "
            "(Eqs. 5-6); a holonomic (mecanum or omni) base is not supported"
        )
    if wheels is None:
        if len(candidates) != 2:
            raise ModelError(
                f"{info.path}: expected two drive wheels (continuous joints on the platform "
                f"with lateral axes), found {len(candidates)}: "
                f"{format_choices(model.names[j] for j in candidates)}; pass wheels=(right, left) "
                f"from the movable joints: {format_choices(movable)}"
            )
        ids = candidates
    else:
        if len(wheels) != 2:
            raise ModelError(f"wheels must be (right, left) joint names, got {list(wheels)!r}")
        ids = []
        for name in wheels:
            if not model.existJointName(name):
                raise ModelError(
                    f"{info.path}: wheel joint {name!r} not in the model; joints are: "
                    f"{format_choices(movable)}"
                )
            j = model.getJointId(name)
            if model.parents[j] != root or model.joints[j].nv != 1:
                raise ModelError(
                    f"{info.path}: wheel joint {name!r} must be a 1-DOF joint attached to the platform"
                )
            ids.append(j)

    axes, centres = zip(*(axis_and_centre(j) for j in ids), strict=True)
    for j, axis in zip(ids, axes, strict=True):
        if abs(axis[1]) < _AXIS_TOL:
            raise ModelError(
                f"{info.path}: wheel joint {model.names[j]!r} turns about {np.round(axis, 6)} in the "
                "platform frame; a differential drive needs axes along the platform's y axis"
            )
    if wheels is None:
        # Right wheel: the one at smaller y (the platform's x is the heading, z up).
        order = np.argsort([c[1] for c in centres])
        ids = [ids[k] for k in order]
        axes = [axes[k] for k in order]
        centres = [centres[k] for k in order]
    c_r, c_l = centres
    if c_r[1] >= c_l[1]:
        raise ModelError(
            f"{info.path}: right wheel {model.names[ids[0]]!r} must be at smaller y than left wheel "
            f"{model.names[ids[1]]!r} (y = {c_r[1]:g} and {c_l[1]:g})"
        )
    if abs(c_r[0] - c_l[0]) > 1e-6 or abs(c_r[2] - c_l[2]) > 1e-6:
        raise ModelError(
            f"{info.path}: the wheel centres {np.round(c_r, 6)} and {np.round(c_l, 6)} are not on one "
            "lateral axle (their x and z differ)"
        )
    if wheel_radius is None:
        radii = [info.wheel_radius(model.names[j]) for j in ids]
        if abs(radii[0] - radii[1]) > 1e-9:
            raise ModelError(
                f"{info.path}: the wheels have different radii {radii[0]:g} and {radii[1]:g} m"
            )
        radius = radii[0]
    else:
        radius = float(wheel_radius)
    axle_x = 0.5 * (c_r[0] + c_l[0])
    axle_y = 0.5 * (c_r[1] + c_l[1])
    half_track = 0.5 * (c_l[1] - c_r[1])
    if lookahead is None:
        origin_ahead = -axle_x
        d = origin_ahead if origin_ahead > MIN_OFFSET else DEFAULT_LOOKAHEAD
        if origin_ahead <= MIN_OFFSET:
            log.info(
                "%s: the platform origin is %.3g m ahead of the axle; using the look-ahead point "
                "d = %g m as P_c",
                info.path,
                origin_ahead,
                d,
            )
    else:
        d = float(lookahead)
        if not d > MIN_OFFSET:
            raise ModelError(
                f"lookahead must be > {MIN_OFFSET} m (d = 0 makes the platform rows of J singular), got {d}"
            )
    return DifferentialDrive(
        wheel_radius=float(radius),
        half_track=float(half_track),
        offset=float(d),
        axle_x=float(axle_x),
        axle_y=float(axle_y),
        right_joint=model.names[ids[0]],
        left_joint=model.names[ids[1]],
        right_sign=float(np.sign(axes[0][1])),
        left_sign=float(np.sign(axes[1][1])),
    )


#: Frame names taken as the end-effector when none is named, in this order; then a unique
#: frame whose name ends with ``_`` and one of them (an arm composed with a name prefix).
EE_NAMES = ("ee_link", "ee", "end_effector", "tcp", "tool0")
#: Words that make a frame a likely tool frame (ranked first among the candidates a message
#: lists), a finger (ranked after the arm's links: a gripper's fingers move, its tool frame
#: does not) or part of the platform (last).
_TOOL_WORDS = {"tcp", "tool", "ee", "effector", "grasp", "flange"}
_FINGER_WORDS = {"pad", "tip"}
#: ... and parts of words that make a frame a finger (``leftfinger``, ``jaw``).
_FINGER_PARTS = ("finger", "jaw", "knuckle", "claw")
_PLATFORM_WORDS = {"wheel", "caster", "base", "platform", "footprint", "world"}


def _words(name: str) -> set[str]:
    return {w for w in re.split(r"[^a-z]+", name.lower()) if w}


#: The frame types a name is looked up with, in this order: a name that is both a link's and
#: a fixed joint's (an arm whose mount joint is named like its child link) is the link.
_FRAME_TYPES = (pin.BODY, pin.OP_FRAME, pin.FIXED_JOINT, pin.JOINT, pin.SENSOR)


def frame_id(model: pin.Model, name: str) -> int:
    """The id of the frame ``name``: the link's where several frames have that name.

    Raises:
        ModelError: no frame has that name.
    """
    for kind in _FRAME_TYPES:
        if model.existFrame(name, kind):
            return int(model.getFrameId(name, kind))
    raise ModelError(f"no frame named {name!r}")


def ranked_ee_candidates(model: pin.Model) -> list[str]:
    """Link and operational frames a user may mean as the end-effector, likeliest first:
    tool and TCP frames, then the ends of the longest joint chains, fingers last."""
    frames = [f for f in model.frames if f.type in (pin.BODY, pin.OP_FRAME)]
    frames = [f for f in frames if not f.name.startswith("wmm_") and f.name != "universe"]
    depth = {f.name: len(model.supports[f.parentJoint]) for f in frames}
    deepest = max(depth.values(), default=0)

    def rank(name: str) -> tuple[int, int, str]:
        words = _words(name)
        if words & _PLATFORM_WORDS:
            group = 4
        elif words & _FINGER_WORDS or any(p in name.lower() for p in _FINGER_PARTS):
            group = 3
        elif words & _TOOL_WORDS:
            group = 0
        elif depth[name] == deepest:
            group = 1
        else:
            group = 2
        return group, -depth[name], name

    return sorted(dict.fromkeys(depth), key=rank)


def pick_ee_frame(model: pin.Model, ee_frame: str | None, path: Path) -> str:
    """The end-effector frame's name: ``ee_frame`` exactly, else the one frame whose name
    ends with ``_<ee_frame>``; without a name, the first of :data:`EE_NAMES` there is
    (exactly, else as a unique suffix).

    Raises:
        ModelError: no such frame, or several match a suffix; the message lists the
            likeliest candidates first (tool frames first, fingers last).
    """
    names = list(dict.fromkeys(f.name for f in model.frames))
    ranked = ranked_ee_candidates(model)

    def by_suffix(name: str) -> list[str]:  # links and operational frames, not joints
        return [n for n in ranked if n.endswith("_" + name)]

    if ee_frame is None:
        for candidate in EE_NAMES:
            if candidate in names:
                return candidate
        for candidate in EE_NAMES:
            found = by_suffix(candidate)
            if len(found) == 1:
                log.info("%s: end-effector frame %r (ends with %r)", path, found[0], candidate)
                return found[0]
        raise ModelError(
            f"{path}: no end-effector frame named {', '.join(repr(n) for n in EE_NAMES)} (or "
            "ending with one of them); name one (ee_frame=, --ee, or robot.ee_frame in a "
            f"scenario); the likeliest are {format_choices(ranked[:8])}; all links and frames: "
            f"{format_choices(ranked)}"
        )
    if ee_frame in names:
        return ee_frame
    found = by_suffix(ee_frame)
    if len(found) == 1:
        log.info("%s: end-effector frame %r (ends with %r)", path, found[0], ee_frame)
        return found[0]
    if found:
        raise ModelError(
            f"{path}: end-effector frame {ee_frame!r} is not a frame's name, and "
            f"{len(found)} frames end with it: {format_choices(found)}; name one of them"
        )
    raise ModelError(
        f"{path}: end-effector frame {ee_frame!r} not found; the likeliest are "
        f"{format_choices(ranked[:8])}; frames are: {format_choices(names, 200)}"
    )
