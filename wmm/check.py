r"""Everything to know about a robot before running it: ``wmm check URDF``.

Each check is a :class:`Check` with a status: ``pass``, ``warn`` (the robot loads and runs,
but something will bite: a joint without a velocity limit, an inertia no rigid body has,
a posture whose arm passes through itself) or ``fail`` (its model is wrong: a Jacobian
that disagrees with the kinematics, a constraint residual). What cannot be loaded at
all is a :class:`~wmm.errors.ModelError` (bad input, ``wmm check`` exits 2).

The physics checks are invariants and finite differences, not the formulas again:

* the task Jacobian against central differences of the task position along
  :math:`\dot q = H(q) v`, Eq. (9);
* Eq. (5), the nonholonomic constraint, on the platform point's velocity computed by
  Pinocchio's kinematics from the wheel rates (the drive's geometry read off the URDF);
* passivity: :math:`\dot M - 2C` is skew-symmetric, with :math:`\dot M` by central
  differences of Pinocchio's CRBA along the motion and :math:`C` its Coriolis matrix.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .collision.self_collision import SelfCollision
from .model.loading import ranked_ee_candidates
from .model.robot import Robot

__all__ = ["Check", "CheckReport", "check_robot"]

#: [-] relative tolerance of the finite-difference checks (central differences of step
#: 1e-6 are good to about 1e-9 relative on these models; 1e-6 leaves room for scale).
FD_RTOL = 1e-6
#: [m/s] largest accepted residual of Eq. (5) for wheel rates of 1 rad/s.
EQ5_TOL = 1e-9
#: Seeded configurations the physics checks are made at.
SAMPLES = 5


@dataclass(frozen=True)
class Check:
    """One check: ``name``, ``status`` (``pass``, ``warn``, ``fail``) and what was found."""

    name: str
    status: str
    detail: str


@dataclass
class CheckReport:
    """What :func:`check_robot` found, and the robot's facts (SI units)."""

    robot: str
    urdf: str
    checks: list[Check] = field(default_factory=list)
    facts: dict[str, Any] = field(default_factory=dict)

    @property
    def status(self) -> str:
        """The worst status: ``fail`` > ``warn`` > ``pass``."""
        kinds = {c.status for c in self.checks}
        return "fail" if "fail" in kinds else "warn" if "warn" in kinds else "pass"

    def as_dict(self) -> dict[str, Any]:
        return {
            "robot": self.robot,
            "urdf": self.urdf,
            "status": self.status,
            "checks": [asdict(c) for c in self.checks],
            "facts": self.facts,
        }

    def text(self) -> str:
        lines = [f"robot {self.robot} ({self.urdf})"]
        for c in self.checks:
            lines.append(f"  {c.status.upper():<4} {c.name}: {c.detail}")
        lines.append(f"  => {self.status}")
        return "\n".join(lines)


def _add(report: CheckReport, name: str, ok: bool, detail: str, fail: bool = False) -> None:
    report.checks.append(Check(name, "pass" if ok else "fail" if fail else "warn", detail))


def _limits(robot: Robot) -> tuple[list[str], list[str], list[str]]:
    """Joints without a position, velocity or effort limit in the URDF (wheels included
    for the rates and efforts; a continuous joint has no position limit by definition)."""
    model = robot.model
    names = [robot.drive.right_joint, robot.drive.left_joint, *robot.arm_joint_names]
    no_pos, no_vel, no_eff = [], [], []
    for name in names:
        jm = model.joints[model.getJointId(name)]
        v, e = model.velocityLimit[jm.idx_v], model.effortLimit[jm.idx_v]
        if not (math.isfinite(v) and 0.0 < v < 1e10):
            no_vel.append(name)
        if not (math.isfinite(e) and 0.0 < e < 1e10):
            no_eff.append(name)
        if name in robot.arm_joint_names and jm.nq == 1:
            lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi and hi - lo < 1e10):
                no_pos.append(name)
    return no_pos, no_vel, no_eff


def _task_jacobian_error(robot: Robot, q: np.ndarray, v: np.ndarray) -> float:
    """Relative error of ``J v`` against central differences of X along ``H(q) v``."""
    eps = 1e-6
    qd = robot.velocity_map(q) @ v
    fd = (robot.task_position(q + eps * qd) - robot.task_position(q - eps * qd)) / (2 * eps)
    Jv = robot.task_jacobian(q) @ v
    return float(np.linalg.norm(fd - Jv) / max(np.linalg.norm(Jv), 1e-12))


def _eq5_residual(robot: Robot, q: np.ndarray, v: np.ndarray) -> float:
    """Eq. (5) on the platform point's velocity from Pinocchio's kinematics [m/s]."""
    model, data = robot.model, robot.model.createData()
    qf, vf = robot.full_configuration(q), robot.full_velocity(v)
    pin.forwardKinematics(model, data, qf, vf)
    pin.updateFramePlacements(model, data)
    twist = pin.getFrameVelocity(model, data, robot.platform_frame_id, pin.LOCAL_WORLD_ALIGNED)
    x_dot, y_dot, phi_dot = twist.linear[0], twist.linear[1], twist.angular[2]
    return float(abs(robot.drive.constraint_residual(q[2], x_dot, y_dot, phi_dot)))


def _passivity_error(robot: Robot, q: np.ndarray, v: np.ndarray) -> float:
    """Relative size of the symmetric part of ``M_dot - 2 C`` on the full model."""
    model, data = robot.model, robot.model.createData()
    qf, vf = robot.full_configuration(q), robot.full_velocity(v)
    eps = 1e-6
    M_plus = pin.crba(model, data, pin.integrate(model, qf, eps * vf)).copy()
    M_minus = pin.crba(model, data, pin.integrate(model, qf, -eps * vf)).copy()
    for M in (M_plus, M_minus):  # crba fills the upper triangle
        M[np.tril_indices_from(M, -1)] = M.T[np.tril_indices_from(M, -1)]
    M_dot = (M_plus - M_minus) / (2 * eps)
    C = pin.computeCoriolisMatrix(model, data, qf, vf).copy()
    N = M_dot - 2.0 * C
    return float(np.linalg.norm(N + N.T) / max(np.linalg.norm(N), np.linalg.norm(C), 1e-12))


def check_robot(robot: Robot, srdf: str | Path | None = None, seed: int = 0) -> CheckReport:
    """Run every check on ``robot`` (module docstring); ``srdf`` names pairs that never
    collide and named postures (checked for self-collision too).

    Raises:
        ModelError: the collision geometry or the SRDF cannot be read.
    """
    report = CheckReport(robot.name, str(robot.urdf.path))
    model = robot.model
    d = robot.drive
    _add(
        report,
        "drive",
        True,
        f"differential drive: wheels {d.right_joint} (right) and {d.left_joint} (left), "
        f"R = {d.wheel_radius:.4g} m, b = {d.half_track:.4g} m, d = {d.offset:.4g} m",
    )
    candidates = ranked_ee_candidates(model)
    _add(
        report,
        "end-effector",
        True,
        f"{robot.ee_frame} (likeliest candidates: {', '.join(candidates[:5])})",
    )
    no_pos, no_vel, no_eff = _limits(robot)
    for what, names in (("position", no_pos), ("velocity", no_vel), ("effort", no_eff)):
        _add(
            report,
            f"{what} limits",
            not names,
            "every joint has one" if not names else f"missing for {', '.join(names)}",
        )
    problems = robot.urdf.inertia_problems()
    _add(
        report,
        "inertias",
        not problems,
        "every link's inertia is one a rigid body can have"
        if not problems
        else "; ".join(f"{p.link}: {p.reason}" for p in problems),
    )

    rng = np.random.default_rng(seed)
    jac, eq5, passive = [], [], []
    for _ in range(SAMPLES):
        q = robot.random_configuration(rng)
        v = rng.uniform(-1.0, 1.0, robot.nv)
        jac.append(_task_jacobian_error(robot, q, v))
        eq5.append(_eq5_residual(robot, q, v))
        passive.append(_passivity_error(robot, q, v))
    _add(
        report,
        "task Jacobian",
        max(jac) < FD_RTOL,
        f"J v against central differences of X: worst relative error {max(jac):.2g} "
        f"(tolerance {FD_RTOL:g}) at {SAMPLES} random configurations",
        fail=True,
    )
    _add(
        report,
        "Eq. (5)",
        max(eq5) < EQ5_TOL,
        f"nonholonomic constraint on P_c's velocity from Pinocchio: worst residual "
        f"{max(eq5):.2g} m/s (tolerance {EQ5_TOL:g})",
        fail=True,
    )
    _add(
        report,
        "passivity",
        max(passive) < FD_RTOL,
        f"M_dot - 2C skew-symmetric: worst relative symmetric part {max(passive):.2g} "
        f"(tolerance {FD_RTOL:g})",
        fail=True,
    )

    selfc = SelfCollision(robot, srdf)
    postures = {"neutral": robot.neutral_configuration()}
    if srdf is not None:
        named = pin.Model(model)  # the robot's own model is shared: read the states into a copy
        try:
            pin.loadReferenceConfigurations(named, str(srdf))
        except (RuntimeError, ValueError):
            pass  # SelfCollision has read the file: an SRDF without named states is fine
        for entry in named.referenceConfigurations:
            qr, _ = robot.reduced_configuration(np.asarray(entry.data(), dtype=float))
            postures[str(entry.key())] = qr
    for name, q in postures.items():
        contacts = selfc.contacts(q)
        _add(
            report,
            f"self-collision ({name})",
            not contacts,
            f"{len(selfc.pairs)} link pairs checked, none in contact"
            if not contacts
            else "in contact: "
            + ", ".join(
                f"{c.link_a} and {c.link_b} ({abs(c.distance) * 1e3:.1f} mm deep)" for c in contacts
            ),
        )
    q0 = robot.neutral_configuration()
    data = model.createData()
    com = pin.centerOfMass(model, data, robot.full_configuration(q0))
    report.facts = {
        "nq": robot.nq,
        "nv": robot.nv,
        "arm_joints": list(robot.arm_joint_names),
        "total_mass_kg": float(pin.computeTotalMass(model)),
        "com_height_at_neutral_m": float(com[2]),
        "self_collision_pairs": len(selfc.pairs),
    }
    _add(
        report,
        "mass",
        True,
        f"total {report.facts['total_mass_kg']:.4g} kg, centre of mass "
        f"{report.facts['com_height_at_neutral_m']:.3f} m above the floor at the neutral posture",
    )
    return report
