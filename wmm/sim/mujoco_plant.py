r"""MuJoCo as the plant: the robot's URDF on a floor, its wheels rolling by friction.

wmm's reduced model *assumes* that the wheels roll without slipping (Eq. 5) and
that the platform stays flat on the floor. :class:`MujocoPlant` drops both
assumptions: MuJoCo loads the same URDF with its own parser, the platform gets a
free joint (6 DOF) on a floor plane, the drive wheels touch the floor with
sliding friction (``MujocoParams.wheel_friction``; at one point each, through a
ball of their radius, or along their URDF cylinders: ``MujocoParams.wheel_contact``),
every other body touches it without friction (the casters are frictionless
balls: ``<gazebo>`` mu = 0 in ``urdf/wmm.urdf``), and MuJoCo's soft contacts
decide how the robot moves.
The controller's torques are applied to the wheel and arm joints
(``qfrc_applied``), held over the simulator's step ``dt`` while MuJoCo takes
``dt / MujocoParams.timestep`` steps of its own.

The reduced state is read back from MuJoCo's after each simulator step:

.. math::

    \varphi = \operatorname{atan2}(R_{21}, R_{11})\ \text{(unwrapped)},\quad
    P_c = p_O + R\, p_c,\quad
    \theta_w = s_w \theta^{mj}_w,\quad
    v = [s_r \dot\theta^{mj}_r,\ s_l \dot\theta^{mj}_l,\ \dot\theta_{arm}],

with ``R``, ``p_O`` the platform frame's rotation and origin, ``p_c`` the offset
of P_c in it, and ``s_w`` the wheels' signs (docs/model.md). The platform's
height, roll and pitch, and its velocity across the wheels, have no place in the
reduced state: they are what the plant measures as **slip** (:class:`SlipLog`):

* the lateral velocity of the axle centre P, :math:`y_b \cdot v_P` [m/s],
  which Eq. (5) says is zero;
* the gap between MuJoCo's real twist of P, :math:`(x_b \cdot v_P, \omega_z)`,
  and the wheel-odometry twist :math:`(R/2\,(w_r + w_l),\ R/(2b)\,(w_r - w_l))`
  from its own wheel rates;
* the drift of dead reckoning from those wheel rates against the real pose.

What the plant changes besides the URDF, so that it differs from the reduced
model only where the contact does: joint limits, damping and friction are
removed (the reduced model has none; ``MujocoParams.joint_limits`` keeps the
limits), self-collisions are off (the reduced model has none: the paper's start
posture puts the end-effector inside link 1's column), and the URDF text MuJoCo
parses is prepared by :func:`~wmm.sim.mujoco_urdf.urdf_for_mujoco` (explicit
zero inertials, impossible inertias replaced, Collada meshes converted).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ..errors import ConfigurationError, ModelError, SimulationError
from ..model.kernel import RobotKernel
from ..model.robot import Robot
from ..params import MujocoParams
from .mujoco_urdf import urdf_for_mujoco

__all__ = [
    "MujocoPlant",
    "SlipLog",
    "import_mujoco",
    "mujoco_available",
]

log = logging.getLogger(__name__)

#: Name of the free joint the plant gives the platform.
ROOT_JOINT = "wmm_root"
#: Name of the site at the end-effector frame.
EE_SITE = "wmm_ee"

_INSTALL_HINT = 'pip install "wmm[mujoco]" (or pip install mujoco)'


def mujoco_available() -> bool:
    """True if the ``mujoco`` package can be imported."""
    try:
        import_mujoco()
    except ConfigurationError:
        return False
    return True


def import_mujoco():
    """The ``mujoco`` module.

    Raises:
        ConfigurationError: it is not installed (with the command that installs it).
    """
    from ..interrupt import latch

    try:
        with latch.deferred():  # a compiled module: no Ctrl-C inside its initialisation
            import mujoco
    except ImportError as exc:
        raise ConfigurationError(
            f"the MuJoCo plant needs the mujoco package, which is not installed: {_INSTALL_HINT}"
        ) from exc
    return mujoco


class SlipLog(NamedTuple):
    """What the reduced model cannot see, once per simulator step (read-only (N,) arrays).

    Attributes:
        t: time [s].
        lateral: velocity of the axle centre P across the platform, ``y_b . v_P`` [m/s]
            (Eq. 5 says zero).
        speed_gap: MuJoCo's forward speed of P, ``x_b . v_P``, minus the odometry's
            ``R/2 (w_r + w_l)`` [m/s].
        yaw_rate_gap: MuJoCo's yaw rate minus the odometry's ``R/(2b) (w_r - w_l)`` [rad/s].
        tilt: angle of the platform's z axis from the vertical [rad].
        height: height of the platform frame's origin above the floor [m] (its sink
            into the soft contact, negative).
        ee_gap: distance between MuJoCo's end-effector and the reduced model's at the
            state read back [m] (what the height and tilt move it by).
        axle_x: x of P in the world [m].
        axle_y: y of P in the world [m].
        heading: the platform's heading phi (unwrapped) [rad].
        odometry_speed: ``R/2 (w_r + w_l)`` from MuJoCo's wheel rates [m/s].
        odometry_yaw_rate: ``R/(2b) (w_r - w_l)`` [rad/s].
    """

    t: np.ndarray
    lateral: np.ndarray
    speed_gap: np.ndarray
    yaw_rate_gap: np.ndarray
    tilt: np.ndarray
    height: np.ndarray
    ee_gap: np.ndarray
    axle_x: np.ndarray
    axle_y: np.ndarray
    heading: np.ndarray
    odometry_speed: np.ndarray
    odometry_yaw_rate: np.ndarray

    def odometry_drift(self, after: float = 0.0) -> float:
        """[m] how far dead reckoning ends from MuJoCo's P: the odometry twist integrated
        (midpoint rule) from MuJoCo's pose at the first sample at or after ``after`` [s]."""
        i = int(np.searchsorted(self.t, after))
        if i >= len(self.t) - 1:
            return 0.0
        dt = np.diff(self.t[i:])
        u, w = self.odometry_speed[i:-1], self.odometry_yaw_rate[i:-1]
        heading = self.heading[i] + np.concatenate(([0.0], np.cumsum(w * dt)))
        mid = heading[:-1] + 0.5 * w * dt
        x = self.axle_x[i] + float(np.sum(u * np.cos(mid) * dt))
        y = self.axle_y[i] + float(np.sum(u * np.sin(mid) * dt))
        return float(np.hypot(x - self.axle_x[-1], y - self.axle_y[-1]))


_SLIP_FIELDS = SlipLog._fields


@dataclass
class _Indices:
    root_q: int
    root_v: int
    wheel_q: np.ndarray
    wheel_v: np.ndarray
    arm_q: np.ndarray
    arm_v: np.ndarray
    ee_site: int
    root_body: int


class MujocoPlant:
    """MuJoCo's model of ``robot``'s URDF as the simulator's plant (:class:`~wmm.sim.plant.Plant`).

    Args:
        robot: the robot (its URDF is loaded again, by MuJoCo).
        params: MuJoCo's step, integrator, wheel friction (:class:`~wmm.params.MujocoParams`).

    Raises:
        ConfigurationError: the mujoco package is not installed.
        ModelError: MuJoCo cannot load the URDF, or loads a model whose joints or
            mass differ from Pinocchio's.
    """

    name = "mujoco"

    def __init__(self, robot: Robot, params: MujocoParams | None = None) -> None:
        self._mj = mj = import_mujoco()
        self.robot = robot
        self.params = params or MujocoParams()
        self.urdf = urdf_for_mujoco(robot.urdf)
        for link in self.urdf.repaired:
            log.info(
                "%s: MuJoCo plant: the inertia of link %r is replaced by an isotropic one",
                robot.urdf.path,
                link,
            )
        self.spec = self._build_spec()
        try:
            self.model = self.spec.compile()
        except ValueError as exc:
            raise ModelError(f"{robot.urdf.path}: MuJoCo cannot compile this robot: {exc}") from exc
        self.data = mj.MjData(self.model)
        self._ix = self._indices()
        # Views into MuJoCo's buffers, taken once (each attribute access makes a new one).
        d = self.data
        self._qpos, self._qvel, self._qfrc = d.qpos, d.qvel, d.qfrc_applied
        self._xmat_root = d.xmat[self._ix.root_body]
        self._ee_xpos = d.site_xpos[self._ix.ee_site]
        self._check_against_pinocchio()
        self._kernel = RobotKernel(robot)
        drive = robot.drive
        self._signs = np.array([drive.right_sign, drive.left_sign])
        self._pc_in_base = np.array([*drive.platform_point_in_base, 0.0])
        wheel_ids = [robot.model.getJointId(n) for n in (drive.right_joint, drive.left_joint)]
        centres = [robot.model.jointPlacements[j].translation for j in wheel_ids]
        self._axle_in_base = 0.5 * (centres[0] + centres[1])
        self._k_u = drive.wheel_radius / 2.0
        self._k_w = drive.wheel_radius / (2.0 * drive.half_track)
        self._local_twist = drive.local_twist_matrix()
        self._substeps = 0
        self._dt = 0.0
        self._t = 0.0
        self._phi = 0.0
        self._log: tuple[list[float], ...] = tuple([] for _ in _SLIP_FIELDS)

    # ----------------------------------------------------------------- model
    def _build_spec(self):
        mj, p, robot = self._mj, self.params, self.robot
        try:
            spec = mj.MjSpec.from_string(self.urdf.xml, assets=self.urdf.assets)
        except ValueError as exc:
            raise ModelError(f"{robot.urdf.path}: MuJoCo cannot parse this URDF: {exc}") from exc
        children = {j.child for j in robot.urdf.urdf.robot.joints}
        root_link = next(lk for lk in robot.urdf.link_names if lk not in children)
        base = spec.body(root_link)
        if base is None:  # pragma: no cover - MuJoCo keeps every URDF link as a body
            raise ModelError(f"{robot.urdf.path}: MuJoCo's model has no body {root_link!r}")
        base.add_freejoint(name=ROOT_JOINT)
        for joint in spec.joints:
            if joint.name == ROOT_JOINT:
                continue
            if not p.joint_limits:
                joint.limited = mj.mjtLimited.mjLIMITED_FALSE
            joint.damping = np.zeros_like(np.atleast_1d(joint.damping))
            joint.frictionloss = 0.0
            joint.armature = 0.0
        wheel_links = {robot.urdf.child_link(robot.drive.right_joint)}
        wheel_links.add(robot.urdf.child_link(robot.drive.left_joint))
        for geom in spec.geoms:
            # No self-collision (the reduced model has none), contact with the floor only.
            geom.contype, geom.conaffinity = 0, 1
            if geom.parent.name in wheel_links:
                geom.priority, geom.condim = 1, 3
                geom.friction = [p.wheel_friction, 0.0, 0.0]
                if p.wheel_contact == "point":
                    geom.type = mj.mjtGeom.mjGEOM_SPHERE
                    geom.size = [robot.drive.wheel_radius, 0.0, 0.0]
                    geom.pos, geom.quat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
            else:
                geom.priority, geom.condim = 0, 1
                geom.friction = [0.0, 0.0, 0.0]
        spec.worldbody.add_geom(
            name="floor",
            type=mj.mjtGeom.mjGEOM_PLANE,
            size=[0.0, 0.0, 1.0],
            contype=1,
            conaffinity=0,
            condim=1,
            friction=[0.0, 0.0, 0.0],
        )
        ee = robot.model.frames[robot.ee_frame_id]
        ee_body = spec.body(robot.urdf.child_link(robot.model.names[ee.parentJoint]))
        quat = np.empty(4)
        mj.mju_mat2Quat(quat, np.ascontiguousarray(ee.placement.rotation).reshape(9))
        ee_body.add_site(name=EE_SITE, pos=ee.placement.translation.copy(), quat=quat)
        opt = spec.option
        opt.timestep = p.timestep
        opt.integrator = {
            "euler": mj.mjtIntegrator.mjINT_EULER,
            "implicitfast": mj.mjtIntegrator.mjINT_IMPLICITFAST,
            "implicit": mj.mjtIntegrator.mjINT_IMPLICIT,
            "rk4": mj.mjtIntegrator.mjINT_RK4,
        }[p.integrator]
        opt.noslip_iterations = p.noslip_iterations
        # A failed step ends the run (SimulationError), never a silent reset of the state.
        opt.disableflags |= int(mj.mjtDisableBit.mjDSBL_AUTORESET)
        opt.gravity = np.array(robot.model.gravity.linear, dtype=float)
        return spec

    def _indices(self) -> _Indices:
        mj, m, robot = self._mj, self.model, self.robot
        names = [mj.mj_id2name(m, mj.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
        expected = {ROOT_JOINT, robot.drive.right_joint, robot.drive.left_joint}
        expected.update(robot.arm_joint_names)
        if set(names) != expected:
            raise ModelError(
                f"{robot.urdf.path}: MuJoCo's joints {sorted(names)} are not Pinocchio's "
                f"{sorted(expected)}"
            )

        def joint(name: str) -> int:
            return names.index(name)

        def adr(joint_names, table) -> np.ndarray:
            return np.array([int(table[joint(n)]) for n in joint_names], dtype=int)

        wheels = (robot.drive.right_joint, robot.drive.left_joint)
        root = joint(ROOT_JOINT)
        return _Indices(
            root_q=int(m.jnt_qposadr[root]),
            root_v=int(m.jnt_dofadr[root]),
            wheel_q=adr(wheels, m.jnt_qposadr),
            wheel_v=adr(wheels, m.jnt_dofadr),
            arm_q=adr(robot.arm_joint_names, m.jnt_qposadr),
            arm_v=adr(robot.arm_joint_names, m.jnt_dofadr),
            ee_site=mj.mj_name2id(m, mj.mjtObj.mjOBJ_SITE, EE_SITE),
            root_body=int(m.jnt_bodyid[root]),
        )

    def _check_against_pinocchio(self) -> None:
        import pinocchio as pin

        robot = self.robot
        mass_pin = float(pin.computeTotalMass(robot.model))
        mass_mj = float(self.model.body_mass.sum())
        if abs(mass_mj - mass_pin) > 1e-9 * max(mass_pin, 1.0):
            raise ModelError(
                f"{robot.urdf.path}: MuJoCo's model weighs {mass_mj:.9g} kg, Pinocchio's "
                f"{mass_pin:.9g} kg"
            )

    # ----------------------------------------------------------------- state
    def _read(self) -> np.ndarray:
        """The reduced state ``y = [q, theta_w, v]`` from MuJoCo's (module docstring), and one
        row of the slip log. Needs MuJoCo's positions (``xmat``, ``site_xpos``) at ``qpos``."""
        ix, robot = self._ix, self.robot
        qpos, qvel = self._qpos, self._qvel
        a, b = ix.root_q, ix.root_v
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._xmat_root.tolist()
        yaw = math.atan2(r10, r00)
        phi = self._phi + math.remainder(yaw - self._phi, 2.0 * math.pi)
        self._phi = phi
        ox, oy, oz = qpos[a : a + 3].tolist()
        px, py, pz = self._pc_in_base
        q = np.empty(robot.nq)
        q[0] = ox + r00 * px + r01 * py + r02 * pz
        q[1] = oy + r10 * px + r11 * py + r12 * pz
        q[2] = phi
        q[3:] = qpos[ix.arm_q]
        w = self._signs * qpos[ix.wheel_q]
        v = np.empty(robot.nv)
        v[:2] = self._signs * qvel[ix.wheel_v]
        v[2:] = qvel[ix.arm_v]
        # Slip: the velocity of P from the free joint's twist (linear in the world, angular
        # in the body frame).
        vx, vy, vz, wlx, wly, wlz = qvel[b : b + 6].tolist()
        wx = r00 * wlx + r01 * wly + r02 * wlz
        wy = r10 * wlx + r11 * wly + r12 * wlz
        wz = r20 * wlx + r21 * wly + r22 * wlz
        ax, ay, az = self._axle_in_base
        rx = r00 * ax + r01 * ay + r02 * az
        ry = r10 * ax + r11 * ay + r12 * az
        rz = r20 * ax + r21 * ay + r22 * az
        vpx, vpy, vpz = vx + wy * rz - wz * ry, vy + wz * rx - wx * rz, vz + wx * ry - wy * rx
        u_odo = self._k_u * (v[0] + v[1])
        om_odo = self._k_w * (v[0] - v[1])
        ee = self._kernel.task_position(q)
        e0, e1, e2 = (self._ee_xpos - ee[:3]).tolist()
        row = (
            self._t,
            r01 * vpx + r11 * vpy + r21 * vpz,
            r00 * vpx + r10 * vpy + r20 * vpz - u_odo,
            wz - om_odo,
            math.acos(max(-1.0, min(1.0, r22))),
            oz,
            math.sqrt(e0 * e0 + e1 * e1 + e2 * e2),
            ox + rx,
            oy + ry,
            phi,
            u_odo,
            om_odo,
        )
        for column, value in zip(self._log, row, strict=True):
            column.append(value)
        return np.concatenate((q, w, v))

    def start(self, y0: np.ndarray, dt: float) -> np.ndarray:
        """Place the robot at ``y0`` standing on the floor (platform frame at z = 0, upright).

        Raises:
            SimulationError: ``MujocoParams.timestep`` does not divide ``dt``.
        """
        mj, robot, ix, d = self._mj, self.robot, self._ix, self.data
        ratio = dt / self.params.timestep
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise SimulationError(
                f"MujocoParams.timestep ({self.params.timestep:g} s) must divide the simulator's "
                f"dt ({dt:g} s)"
            )
        self._substeps, self._dt = round(ratio), float(dt)
        y0 = np.asarray(y0, dtype=float)
        nq = robot.nq
        q, w, v = y0[:nq], y0[nq : nq + 2], y0[nq + 2 :]
        mj.mj_resetData(self.model, d)
        phi = float(q[2])
        c, s = math.cos(phi), math.sin(phi)
        px, py = self._pc_in_base[:2]
        a, b = ix.root_q, ix.root_v
        d.qpos[a : a + 3] = [q[0] - (c * px - s * py), q[1] - (s * px + c * py), 0.0]
        d.qpos[a + 3 : a + 7] = [math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2)]
        d.qpos[ix.arm_q] = q[3:]
        d.qpos[ix.wheel_q] = self._signs * w
        vx, vy, omega = self._local_twist @ v[:2]
        d.qvel[b : b + 3] = [c * vx - s * vy, s * vx + c * vy, 0.0]
        d.qvel[b + 3 : b + 6] = [0.0, 0.0, omega]  # body frame (MuJoCo's free joint)
        d.qvel[ix.wheel_v] = self._signs * v[:2]
        d.qvel[ix.arm_v] = v[2:]
        mj.mj_forward(self.model, d)
        self._t, self._phi = 0.0, phi
        self._log = tuple([] for _ in _SLIP_FIELDS)
        return self._read()

    def step(self, y: np.ndarray, tau: np.ndarray, v_dot0: np.ndarray | None = None) -> np.ndarray:
        """``dt / timestep`` MuJoCo steps with ``tau`` on the joints; the reduced state after them.

        ``y`` and ``v_dot0`` are not used: MuJoCo's own state is the plant's.

        Raises:
            SimulationError: MuJoCo's accelerations went bad, or the platform tipped over
                (``MujocoParams.max_tilt``).
        """
        mj, ix, m, d = self._mj, self._ix, self.model, self.data
        if self._substeps == 0:
            raise SimulationError("MujocoPlant.step before start")
        f = self._qfrc
        f[ix.wheel_v] = self._signs * tau[:2]
        f[ix.arm_v] = tau[2:]
        mj.mj_step(m, d, nstep=self._substeps)
        self._t += self._dt
        if d.warning[mj.mjtWarning.mjWARN_BADQACC].number:
            raise SimulationError(
                f"MuJoCo's accelerations became unstable at t = {self._t:.4g} s (mjWARN_BADQACC)"
            )
        mj.mj_kinematics(m, d)  # positions at the new qpos (mj_step leaves the old ones)
        y_new = self._read()
        tilt = self._log[4][-1]
        if not tilt <= self.params.max_tilt:
            raise SimulationError(
                f"the platform tipped over in MuJoCo at t = {self._t:.4g} s: tilted "
                f"{tilt:.3g} rad from upright, more than MujocoParams.max_tilt = "
                f"{self.params.max_tilt:g} rad"
            )
        return y_new

    # --------------------------------------------------------------- results
    @property
    def slip(self) -> SlipLog:
        """The slip measured so far in this run (one row per simulator step, and the start)."""
        arrays = []
        for column in self._log:
            a = np.array(column, dtype=float)
            a.setflags(write=False)
            arrays.append(a)
        return SlipLog(*arrays)

    def summary(self, after: float = 0.0) -> dict[str, Any]:
        """The run's slip as summary.json's ``plant`` entry (SI units); ``after`` [s] is the
        end of the start transient (maxima after it are reported separately)."""
        s = self.slip
        late = s.t >= after

        def peak(a: np.ndarray, mask: np.ndarray | None = None) -> float | None:
            a = a if mask is None else a[mask]
            return float(np.abs(a).max()) if len(a) else None

        return {
            "name": self.name,
            "mujoco_version": self._mj.__version__,
            "timestep_s": self.params.timestep,
            "integrator": self.params.integrator,
            "wheel_friction": self.params.wheel_friction,
            "wheel_contact": self.params.wheel_contact,
            "max_lateral_slip_m_s": peak(s.lateral),
            "max_lateral_slip_after_transient_m_s": peak(s.lateral, late),
            "max_speed_gap_m_s": peak(s.speed_gap),
            "max_speed_gap_after_transient_m_s": peak(s.speed_gap, late),
            "max_yaw_rate_gap_rad_s": peak(s.yaw_rate_gap),
            "max_yaw_rate_gap_after_transient_rad_s": peak(s.yaw_rate_gap, late),
            "odometry_drift_m": s.odometry_drift(),
            "odometry_drift_after_transient_m": s.odometry_drift(after),
            "max_tilt_rad": peak(s.tilt),
            "max_sink_m": peak(np.minimum(s.height, 0.0)),
            "max_ee_gap_m": peak(s.ee_gap),
        }

    def __repr__(self) -> str:
        return (
            f"MujocoPlant({self.robot.name!r}, mujoco {self._mj.__version__}, "
            f"timestep={self.params.timestep:g} s, {self.params.integrator})"
        )
