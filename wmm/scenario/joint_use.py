"""How hard a run drove each actuated joint: its peak rate and effort against the URDF's
limits, read from the recorded trajectory and the model alone (not from what the planner
or the controller meant to do)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["RATE_TOLERANCE", "JointUse", "joint_use"]

#: [-] a recorded rate may exceed its URDF limit by this fraction: the samples of the
#: closed loop are exact, the limit is a datasheet figure (at most 2 %).
RATE_TOLERANCE = 0.02


@dataclass(frozen=True)
class JointUse:
    """One actuated joint over a run (a wheel or an arm joint).

    Attributes:
        rate_unit: ``"rad/s"`` or ``"m/s"``; effort_unit: ``"N m"`` or ``"N"``.
        peak_rate: the largest |rate| recorded [rate_unit].
        rate_limit: the URDF's velocity limit, or None where it gives none.
        rate_ratio: peak_rate / rate_limit, or None.
        peak_effort: the largest |torque| (or force) commanded [effort_unit].
        effort_limit: the URDF's effort limit, or None where it gives none.
        effort_ratio: peak_effort / effort_limit, or None.
    """

    rate_unit: str
    effort_unit: str
    peak_rate: float
    rate_limit: float | None
    rate_ratio: float | None
    peak_effort: float
    effort_limit: float | None
    effort_ratio: float | None

    @property
    def over_rate(self) -> bool:
        """The peak rate exceeds the limit by more than :data:`RATE_TOLERANCE`."""
        return self.rate_ratio is not None and self.rate_ratio > 1.0 + RATE_TOLERANCE

    @property
    def over_effort(self) -> bool:
        """The peak effort exceeds the limit (by more than round-off)."""
        return self.effort_ratio is not None and self.effort_ratio > 1.0 + 1e-9


def _limit(value: float) -> float | None:
    """A URDF limit, or None for "not given" (0, or Pinocchio's infinite default)."""
    return float(value) if math.isfinite(value) and 0.0 < value < 1e10 else None


def joint_use(robot, v: np.ndarray, tau: np.ndarray) -> dict[str, JointUse]:
    """Per actuated joint (the two wheels, then the arm's), its :class:`JointUse` from the
    recorded rates ``v`` (N, nv) and torques ``tau`` (N, nv) of a run."""
    v, tau = np.asarray(v, dtype=float), np.asarray(tau, dtype=float)
    names = [robot.drive.right_joint, robot.drive.left_joint, *robot.arm_joint_names]
    model = robot.model
    out = {}
    for k, name in enumerate(names):
        prismatic = model.joints[model.getJointId(name)].shortname().startswith("JointModelP")
        peak_rate = float(np.abs(v[:, k]).max()) if len(v) else 0.0
        peak_effort = float(np.abs(tau[:, k]).max()) if len(tau) else 0.0
        rate_limit = _limit(robot.velocity_limit[k])
        effort_limit = _limit(robot.effort_limit[k])
        out[name] = JointUse(
            rate_unit="m/s" if prismatic else "rad/s",
            effort_unit="N" if prismatic else "N m",
            peak_rate=peak_rate,
            rate_limit=rate_limit,
            rate_ratio=None if rate_limit is None else peak_rate / rate_limit,
            peak_effort=peak_effort,
            effort_limit=effort_limit,
            effort_ratio=None if effort_limit is None else peak_effort / effort_limit,
        )
    return out
