r"""A wheeled mobile manipulator: URDF -> Pinocchio, nonholonomic projection, task Jacobian.

Conventions (the paper's, Section 2):

* reduced configuration ``q = [x_c, y_c, phi, arm joints...]``: the platform
  point P_c [m], the heading [rad] and the arm joint positions [rad or m];
* independent velocities ``v = [w_r, w_l, arm joint rates...]``: the right and
  left wheel rates [rad/s] (positive rolls forwards) and the arm rates;
* ``q_dot = H(q) v`` with ``H = blockdiag(S(phi), I)``, Eq. (6);
* task vector ``X = [x_e, y_e, z_e, x_c, y_c]``: end-effector position and
  platform point, ``X_dot = J(q) v``, Eq. (9).

Pinocchio's model has a planar root joint at the origin O of the URDF's root
link (the platform frame) and keeps the wheel joints, so its inertia includes
the wheels. Its planar-joint velocity is expressed in the platform frame, in
which the nonholonomic map is a *constant* matrix ``H_l``:
``v_pin = H_l v`` (see :mod:`wmm.model.drive`). Hence ``dH_l/dt = 0`` and the
reduced dynamics of Eq. (11) are ``M = H_l^T M_pin H_l`` and
``h = H_l^T nle(q_pin, H_l v)``. Wheel angles change neither the kinematics nor
the (axisymmetric) inertia; they are carried only where a caller passes them.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import ConfigurationError, ModelError
from ..resources import paper_urdf, resolve_robot_path
from .drive import DifferentialDrive
from .loading import DEFAULT_LOOKAHEAD, MIN_OFFSET, find_drive, frame_id, pick_ee_frame
from .urdf_check import captured_stderr, check_urdf_file
from .urdf_info import UrdfInfo

__all__ = [
    "DEFAULT_LOOKAHEAD",
    "MIN_OFFSET",
    "TASK_DIM",
    "DynamicsTerms",
    "Robot",
    "RobotIndices",
    "ee_configuration_jacobian_from",
]

log = logging.getLogger(__name__)

_PLATFORM_FRAME = "wmm_platform_point"

#: Dimension of the task vector ``X = [x_e, y_e, z_e, x_c, y_c]`` (Section 2): the rows of
#: the task Jacobian, Eq. (9).
TASK_DIM = 5


class DynamicsTerms(NamedTuple):
    r"""Terms of the reduced equations of motion, Eq. (11): ``M v_dot + h = B tau``.

    Attributes:
        M: (nv, nv) reduced inertia ``H^T M_full H`` [kg m^2 in wheel/arm units].
        h: (nv,) ``H^T M_full H_dot v + H^T (C + G)``: Coriolis, centrifugal and
            gravity terms [N m].
        B: (nv, nv) input matrix mapping ``tau = [tau_r, tau_l, arm torques]``.
    """

    M: np.ndarray
    h: np.ndarray
    B: np.ndarray


class RobotIndices(NamedTuple):
    """Where the reduced coordinates live in Pinocchio's model (:attr:`Robot.indices`).

    Pinocchio's configuration has ``model.nq`` entries and its velocity ``model.nv``;
    the planar root joint takes 4 and 3 (``[x, y, cos phi, sin phi]``,
    ``[v_x, v_y, omega]`` in the platform frame), a wheel or continuous arm joint 2
    and 1 (``[cos, sin]``, rate), a revolute or prismatic arm joint 1 and 1. The
    arrays are read-only.

    Attributes:
        root_joint: Pinocchio joint id of the planar root joint.
        wheel_joints: ``(right, left)`` wheel joint ids.
        arm_joints: the arm's joint ids, in the order of ``q[3:]`` and ``v[2:]``.
        root_idx_q: first index of the root joint in Pinocchio's q.
        root_idx_v: first index of the root joint in Pinocchio's v.
        wheel_idx_q: ``(right, left)`` first indices of the wheels in q.
        wheel_idx_v: ``(right, left)`` indices of the wheel rates in v.
        arm_idx_q: (n_arm,) first index of each arm joint in q.
        arm_idx_v: (n_arm,) index of each arm joint's rate in v.
        arm_continuous: (n_arm,) True for continuous arm joints (two entries in q).
    """

    root_joint: int
    wheel_joints: tuple[int, int]
    arm_joints: tuple[int, ...]
    root_idx_q: int
    root_idx_v: int
    wheel_idx_q: tuple[int, int]
    wheel_idx_v: tuple[int, int]
    arm_idx_q: np.ndarray
    arm_idx_v: np.ndarray
    arm_continuous: np.ndarray


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def ee_configuration_jacobian_from(q: np.ndarray, p_e: np.ndarray, J_arm: np.ndarray) -> np.ndarray:
    r"""(3, nq) derivative of the end-effector position w.r.t. the reduced ``q``, assembled
    from the end-effector position ``p_e`` (3,) [m] and the arm's position Jacobian
    ``J_arm`` (3, n_arm) at ``q`` (unchecked; :meth:`Robot.ee_configuration_jacobian`
    evaluates them, the genetic algorithm's repair has them already).

    The columns treat ``q`` as free coordinates (no nonholonomic constraint):
    ``e_x``, ``e_y``, :math:`\hat z \times (p_e - p_c)` (a turn about the vertical
    through P_c), then ``J_arm``.
    """
    out = np.zeros((3, len(q)))
    out[0, 0] = 1.0
    out[1, 1] = 1.0
    out[0, 2] = -(p_e[1] - q[1])
    out[1, 2] = p_e[0] - q[0]
    out[:, 3:] = J_arm
    return out


class Robot:
    """A differential-drive platform carrying an arm, on Pinocchio.

    Build one with :meth:`from_urdf`. Every method takes the reduced
    configuration ``q`` (length :attr:`nq`) and, where needed, the independent
    velocities ``v`` (length :attr:`nv`) of the module docstring.
    """

    def __init__(
        self,
        model: pin.Model,
        drive: DifferentialDrive,
        ee_frame: str,
        urdf: UrdfInfo,
        name: str | None = None,
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.drive = drive
        self.urdf = urdf
        self.name = name or model.name
        self.ee_frame = ee_frame
        self.ee_frame_id = frame_id(model, ee_frame)

        self._root = 1
        self._wheel_ids = (model.getJointId(drive.right_joint), model.getJointId(drive.left_joint))
        arm_ids = [
            j
            for j in range(2, model.njoints)
            if j not in self._wheel_ids and model.joints[j].nv > 0
        ]
        for j in arm_ids:
            jm = model.joints[j]
            if jm.nv != 1 or jm.nq not in (1, 2):
                raise ModelError(
                    f"joint {model.names[j]!r} ({jm.shortname()}) is not a 1-DOF joint; "
                    "wmm supports revolute, continuous and prismatic arm joints"
                )
        self._arm_ids = tuple(arm_ids)
        self.arm_joint_names: tuple[str, ...] = tuple(model.names[j] for j in arm_ids)
        self.n_arm = len(arm_ids)
        #: Length of the reduced configuration ``q = [x_c, y_c, phi, arm...]``.
        self.nq = 3 + self.n_arm
        #: Length of the independent velocities ``v = [w_r, w_l, arm rates...]``.
        self.nv = 2 + self.n_arm

        # Index maps into Pinocchio's q and v.
        self._root_iq = model.joints[self._root].idx_q
        self._root_iv = model.joints[self._root].idx_v
        self._wheel_iq = tuple(model.joints[j].idx_q for j in self._wheel_ids)
        self._wheel_iv = tuple(model.joints[j].idx_v for j in self._wheel_ids)
        self._arm_iq = np.array([model.joints[j].idx_q for j in arm_ids], dtype=int)
        self._arm_iv = np.array([model.joints[j].idx_v for j in arm_ids], dtype=int)
        self._arm_cont = np.array([model.joints[j].nq == 2 for j in arm_ids], dtype=bool)
        iq = self._arm_iq
        contiguous = (
            len(iq) > 0
            and not self._arm_cont.any()
            and np.array_equal(iq, np.arange(iq[0], iq[0] + len(iq)))
        )
        self._arm_slice = slice(int(iq[0]), int(iq[0]) + len(iq)) if contiguous else None
        self._indices = RobotIndices(
            self._root,
            self._wheel_ids,
            self._arm_ids,
            self._root_iq,
            self._root_iv,
            self._wheel_iq,
            self._wheel_iv,
            _readonly(self._arm_iq.copy()),
            _readonly(self._arm_iv.copy()),
            _readonly(self._arm_cont.copy()),
        )

        # Platform point P_c as a Pinocchio frame on the platform body.
        offset_xy = drive.platform_point_in_base
        self._pc_in_base = np.array([offset_xy[0], offset_xy[1], 0.0])
        self._pc_xy = (float(offset_xy[0]), float(offset_xy[1]))
        if model.existFrame(_PLATFORM_FRAME):
            self.platform_frame_id = model.getFrameId(_PLATFORM_FRAME)
        else:
            base_frame = next(
                i
                for i, f in enumerate(model.frames)
                if f.parentJoint == self._root and f.type == pin.BODY
            )
            self.platform_frame_id = model.addFrame(
                pin.Frame(
                    _PLATFORM_FRAME,
                    self._root,
                    base_frame,
                    pin.SE3(np.eye(3), self._pc_in_base),
                    pin.OP_FRAME,
                )
            )
            self.data = model.createData()

        self._H_local = self._build_local_map()
        self._H_local.setflags(write=False)
        self._B = self._build_input_matrix()
        self._B.setflags(write=False)
        self._zero_full_v = np.zeros(model.nv)
        self._arm_limits = self._limits()

    # ------------------------------------------------------------------ build
    @classmethod
    def from_urdf(
        cls,
        path: str | Path | None = None,
        *,
        wheels: Sequence[str] | None = None,
        ee_frame: str | None = None,
        lookahead: float | None = None,
        wheel_radius: float | None = None,
        package_dirs: Sequence[str] | None = None,
    ) -> Robot:
        """Load a differential-drive mobile manipulator from a URDF.

        Args:
            path: URDF file, or ``example-robot-data:<path below robots/>``;
                ``None`` loads the paper's robot, ``urdf/wmm.urdf``.
            wheels: ``(right, left)`` wheel joint names; ``None`` finds the two
                continuous joints on the platform whose axes are lateral.
            ee_frame: Name of the end-effector frame; ``None`` takes ``ee_link``
                or ``ee`` when the model has one.
            lookahead: Distance d [m] of the platform point P_c ahead of the
                axle. ``None``: the platform frame's origin when it lies ahead
                of the axle (the paper's robot, d = 0.2 m), else
                :data:`DEFAULT_LOOKAHEAD`.
            wheel_radius: R [m]; ``None`` reads it from the wheels' collision
                cylinders (or spheres).
            package_dirs: Folders for ``package://`` URIs (meshes); the
                example-robot-data share folder is always added.

        Raises:
            ModelError: the file is missing or malformed, there are not exactly
                two lateral wheels, or the end-effector frame does not exist.
        """
        urdf_path = paper_urdf() if path is None else resolve_robot_path(path)
        check_urdf_file(urdf_path)
        dirs = None if package_dirs is None else tuple(package_dirs)
        info = UrdfInfo.load(urdf_path, package_dirs=dirs)
        error: RuntimeError | ValueError | None
        with captured_stderr() as printed:  # urdfdom prints its complaints on fd 2
            try:
                model = pin.buildModelFromUrdf(str(urdf_path), pin.JointModelPlanar(), "root_joint")
            except (RuntimeError, ValueError) as exc:
                error = exc
            else:
                error = None
        said = printed.text.strip()
        if error is not None:
            detail = f" ({' | '.join(said.splitlines())[:300]})" if said else ""
            raise ModelError(
                f"{urdf_path}: Pinocchio cannot load this URDF: {error}{detail}"
            ) from error
        if said:
            log.debug("urdfdom on %s: %s", urdf_path, said)
        drive = find_drive(model, info, wheels, lookahead, wheel_radius)
        ee = pick_ee_frame(model, ee_frame, urdf_path)
        return cls(model, drive, ee, info, name=info.name)

    def _build_local_map(self) -> np.ndarray:
        """(nv_pin, nv) constant ``H_l`` with ``v_pin = H_l v``."""
        model, drive = self.model, self.drive
        H = np.zeros((model.nv, self.nv))
        H[self._root_iv : self._root_iv + 3, 0:2] = drive.local_twist_matrix()
        H[self._wheel_iv[0], 0] = drive.right_sign
        H[self._wheel_iv[1], 1] = drive.left_sign
        H[self._arm_iv, 2 + np.arange(self.n_arm)] = 1.0
        return H

    def _build_input_matrix(self) -> np.ndarray:
        """(nv, nv) ``B = H_l^T S`` with ``S`` placing ``tau`` on the actuated joints."""
        S = np.zeros((self.model.nv, self.nv))
        S[self._wheel_iv[0], 0] = self.drive.right_sign
        S[self._wheel_iv[1], 1] = self.drive.left_sign
        S[self._arm_iv, 2 + np.arange(self.n_arm)] = 1.0
        return self._H_local.T @ S

    # ------------------------------------------------------------- properties
    @property
    def wheel_radius(self) -> float:
        """R [m]."""
        return self.drive.wheel_radius

    @property
    def half_track(self) -> float:
        """b [m]."""
        return self.drive.half_track

    @property
    def offset(self) -> float:
        """d [m]: distance of P_c ahead of the axle centre P."""
        return self.drive.offset

    @property
    def indices(self) -> RobotIndices:
        """Where ``q`` and ``v`` sit in Pinocchio's configuration and velocity (read-only)."""
        return self._indices

    @property
    def local_velocity_map(self) -> np.ndarray:
        """(nv_pin, nv) read-only constant ``H_l``: Pinocchio velocity ``= H_l v``."""
        return self._H_local

    @property
    def input_matrix(self) -> np.ndarray:
        """(nv, nv) read-only ``B`` of Eq. (11)."""
        return self._B

    @property
    def arm_lower(self) -> np.ndarray:
        """(n_arm,) read-only lower arm joint limits from the URDF [rad or m] (-pi for continuous)."""
        return self._arm_limits[0]

    @property
    def arm_upper(self) -> np.ndarray:
        """(n_arm,) read-only upper arm joint limits from the URDF [rad or m] (+pi for continuous)."""
        return self._arm_limits[1]

    @property
    def arm_continuous(self) -> np.ndarray:
        """(n_arm,) read-only, True for continuous arm joints (no limits; their
        ``arm_lower``/``arm_upper`` of -pi/+pi are only the range of one turn)."""
        return _readonly(self._arm_cont.copy())

    def _limits(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.where(self._arm_cont, -np.pi, self.model.lowerPositionLimit[self._arm_iq])
        hi = np.where(self._arm_cont, np.pi, self.model.upperPositionLimit[self._arm_iq])
        return _readonly(np.array(lo, dtype=float)), _readonly(np.array(hi, dtype=float))

    @property
    def effort_limit(self) -> np.ndarray:
        """(nv,) actuator torque limits ``[tau_r, tau_l, arm...]`` from the URDF [N m or N]."""
        lim = self.model.effortLimit
        out = np.concatenate(
            [[lim[self._wheel_iv[0]], lim[self._wheel_iv[1]]], lim[self._arm_iv]]
        ).astype(float)
        return _readonly(out)

    @property
    def velocity_limit(self) -> np.ndarray:
        """(nv,) rate limits ``[w_r, w_l, arm...]`` from the URDF [rad/s or m/s]."""
        lim = self.model.velocityLimit
        out = np.concatenate(
            [[lim[self._wheel_iv[0]], lim[self._wheel_iv[1]]], lim[self._arm_iv]]
        ).astype(float)
        return _readonly(out)

    # ---------------------------------------------------------- conversions
    def check_q(self, q: np.ndarray, name: str = "q") -> np.ndarray:
        """Return ``q`` as a float array after checking its shape and finiteness."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise ConfigurationError(
                f"{name} must have shape ({self.nq},) = [x_c, y_c, phi, "
                f"{', '.join(self.arm_joint_names)}], got shape {q.shape}"
            )
        if not np.isfinite(q).all():
            raise ConfigurationError(f"{name} has non-finite entries: {q}")
        return q

    def check_v(self, v: np.ndarray, name: str = "v") -> np.ndarray:
        """Return ``v`` as a float array after checking its shape and finiteness."""
        v = np.asarray(v, dtype=float)
        if v.shape != (self.nv,):
            raise ConfigurationError(
                f"{name} must have shape ({self.nv},) = [w_r, w_l, "
                f"{', '.join(n + '_rate' for n in self.arm_joint_names)}], got shape {v.shape}"
            )
        if not np.isfinite(v).all():
            raise ConfigurationError(f"{name} has non-finite entries: {v}")
        return v

    def full_configuration(
        self, q: np.ndarray, wheel_angles: np.ndarray | None = None
    ) -> np.ndarray:
        """Pinocchio configuration (model.nq,) for the reduced ``q``.

        Args:
            q: (nq,) reduced configuration.
            wheel_angles: (2,) ``[theta_r, theta_l]`` [rad], forward-rolling
                positive; zero when ``None``.
        """
        q = self.check_q(q)
        return self.full_configuration_unchecked(q, wheel_angles)

    def full_configuration_unchecked(
        self, q: np.ndarray, wheel_angles: np.ndarray | None = None, out: np.ndarray | None = None
    ) -> np.ndarray:
        """:meth:`full_configuration` without the checks of ``q``, written into ``out``
        (model.nq,) when given: the control loop's fast path (its callers hold arrays of
        the right shape)."""
        qf = np.empty(self.model.nq) if out is None else out
        c, s = math.cos(q[2]), math.sin(q[2])
        px, py = self._pc_xy
        i = self._root_iq
        # Platform origin O = P_c - R(phi) p_c, p_c the offset of P_c in the platform frame.
        qf[i] = q[0] - (c * px - s * py)
        qf[i + 1] = q[1] - (s * px + c * py)
        qf[i + 2] = c
        qf[i + 3] = s
        if self._arm_slice is not None:
            qf[self._arm_slice] = q[3:]
        else:
            cont, iq, arm = self._arm_cont, self._arm_iq, q[3:]
            qf[iq[~cont]] = arm[~cont]
            qf[iq[cont]] = np.cos(arm[cont])
            qf[iq[cont] + 1] = np.sin(arm[cont])
        ir, il = self._wheel_iq
        if wheel_angles is None:
            qf[ir], qf[ir + 1], qf[il], qf[il + 1] = 1.0, 0.0, 1.0, 0.0
        else:
            ar = self.drive.right_sign * wheel_angles[0]
            al = self.drive.left_sign * wheel_angles[1]
            qf[ir], qf[ir + 1] = math.cos(ar), math.sin(ar)
            qf[il], qf[il + 1] = math.cos(al), math.sin(al)
        return qf

    def reduced_configuration(self, q_full: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of :meth:`full_configuration`: ``(q, wheel_angles)`` from a Pinocchio q."""
        q_full = np.asarray(q_full, dtype=float)
        if q_full.shape != (self.model.nq,):
            raise ConfigurationError(
                f"q_full must have shape ({self.model.nq},), got {q_full.shape}"
            )
        i = self._root_iq
        c, s = q_full[i + 2], q_full[i + 3]
        phi = np.arctan2(s, c)
        px, py = self._pc_in_base[0], self._pc_in_base[1]
        xc = q_full[i] + np.cos(phi) * px - np.sin(phi) * py
        yc = q_full[i + 1] + np.sin(phi) * px + np.cos(phi) * py
        arm = np.empty(self.n_arm)
        for k, (iq, cont) in enumerate(zip(self._arm_iq, self._arm_cont, strict=True)):
            arm[k] = np.arctan2(q_full[iq + 1], q_full[iq]) if cont else q_full[iq]
        wheels = np.array(
            [
                sign * np.arctan2(q_full[iq + 1], q_full[iq])
                for iq, sign in zip(
                    self._wheel_iq, (self.drive.right_sign, self.drive.left_sign), strict=True
                )
            ]
        )
        return np.concatenate([[xc, yc, phi], arm]), wheels

    def full_velocity(self, v: np.ndarray) -> np.ndarray:
        """Pinocchio velocity ``H_l v`` (model.nv,) for independent velocities ``v``."""
        return self._H_local @ self.check_v(v)

    # ------------------------------------------------------------ kinematics
    def velocity_map(self, q: np.ndarray) -> np.ndarray:
        """(nq, nv) ``H(q)`` with ``q_dot = H(q) v``: Eq. (6) for the platform block."""
        return self.velocity_map_unchecked(self.check_q(q))

    def velocity_map_unchecked(self, q: np.ndarray) -> np.ndarray:
        """:meth:`velocity_map` without the checks of ``q`` (a float (nq,) array)."""
        H = np.zeros((self.nq, self.nv))
        H[0:3, 0:2] = self.drive.platform_matrix(q[2])
        H[3:, 2:] = np.eye(self.n_arm)
        return H

    def constraint_residual(self, q: np.ndarray, q_dot: np.ndarray) -> float:
        """Residual of the nonholonomic constraint Eq. (5) [m/s] for ``q_dot`` (nq,)."""
        q = self.check_q(q)
        q_dot = np.asarray(q_dot, dtype=float)
        return self.drive.constraint_residual(q[2], q_dot[0], q_dot[1], q_dot[2])

    def forward_kinematics(self, q: np.ndarray, wheel_angles: np.ndarray | None = None) -> None:
        """Update ``self.data`` (joint and frame placements) at ``q``."""
        qf = self.full_configuration(q, wheel_angles)
        pin.framesForwardKinematics(self.model, self.data, qf)

    def ee_position(self, q: np.ndarray) -> np.ndarray:
        """(3,) end-effector position ``[x_e, y_e, z_e]`` in the world [m], Eq. (7)."""
        self.forward_kinematics(q)
        return self.data.oMf[self.ee_frame_id].translation.copy()

    def platform_point(self, q: np.ndarray) -> np.ndarray:
        """(2,) world position of P_c from Pinocchio's kinematics [m] (equals ``q[:2]``)."""
        self.forward_kinematics(q)
        return self.data.oMf[self.platform_frame_id].translation[:2].copy()

    def task_position(self, q: np.ndarray) -> np.ndarray:
        """(5,) task vector ``X = [x_e, y_e, z_e, x_c, y_c]`` [m]."""
        self.forward_kinematics(q)
        return self._placed_task_position()

    def _placed_task_position(self) -> np.ndarray:
        """(5,) ``X`` from the frame placements in ``self.data``."""
        oMf = self.data.oMf
        return np.concatenate(
            [oMf[self.ee_frame_id].translation, oMf[self.platform_frame_id].translation[:2]]
        )

    def task_position_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(X, J)``: :meth:`task_position` and :meth:`task_jacobian` at ``q`` from one
        kinematics pass (the same numbers, to the last bit: the Jacobians' pass places the
        frames as ``framesForwardKinematics`` does; tests/model/test_kinematics.py)."""
        J_ee, J_pc = self._frame_jacobians(self.full_configuration(q))
        return self._placed_task_position(), self._task_rows(J_ee, J_pc)

    def _task_rows(self, J_ee: np.ndarray, J_pc: np.ndarray) -> np.ndarray:
        """(5, nv) ``J``: the frames' rows stacked, times ``H_l``."""
        return np.vstack([J_ee, J_pc]) @ self._H_local

    def _frame_jacobians(self, qf: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, qf)
        pin.updateFramePlacements(model, data)
        lwa = pin.LOCAL_WORLD_ALIGNED
        J_ee = pin.getFrameJacobian(model, data, self.ee_frame_id, lwa)[:3]
        J_pc = pin.getFrameJacobian(model, data, self.platform_frame_id, lwa)[:2]
        return J_ee, J_pc

    def task_jacobian(self, q: np.ndarray) -> np.ndarray:
        """(5, nv) task Jacobian ``J(q)`` with ``X_dot = J v``, Eq. (9) and Appendix I.

        Rows: end-effector linear velocity (3) and platform-point velocity (2),
        from Pinocchio's frame Jacobians in world-aligned axes times ``H_l``.
        """
        J_ee, J_pc = self._frame_jacobians(self.full_configuration(q))
        return self._task_rows(J_ee, J_pc)

    def task_jacobian_and_drift(
        self, q: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        r"""``(J, J_dot v)``: the task Jacobian and the task acceleration at ``v_dot = 0``.

        :math:`\dot J v` is the frames' classical acceleration with the
        Pinocchio velocity ``H_l v`` and zero joint acceleration; ``H_l`` is
        constant, so there is no ``J H_dot v`` term (Eq. 21 needs this).
        """
        qf = self.full_configuration(q)
        vf = self._H_local @ self.check_v(v)
        J_ee, J_pc = self._frame_jacobians(qf)
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, qf, vf, self._zero_full_v)
        lwa = pin.LOCAL_WORLD_ALIGNED
        a_ee = pin.getFrameClassicalAcceleration(model, data, self.ee_frame_id, lwa).linear
        a_pc = pin.getFrameClassicalAcceleration(model, data, self.platform_frame_id, lwa).linear
        drift = np.concatenate([a_ee, a_pc[:2]])
        return self._task_rows(J_ee, J_pc), drift

    def arm_position_jacobian(self, q: np.ndarray) -> np.ndarray:
        """(3, n_arm) Jacobian of the end-effector position w.r.t. the arm joints alone.

        Columns are the arm's; the platform is held still. This is the
        fixed-base arm's position Jacobian (world-aligned axes) whose
        manipulability the paper's singularity avoidance is about.
        """
        return self.arm_position_jacobian_unchecked(self.check_q(q))

    def arm_position_jacobian_unchecked(self, q: np.ndarray) -> np.ndarray:
        """:meth:`arm_position_jacobian` without the checks of ``q`` (a float (nq,) array)."""
        J_ee, _ = self._frame_jacobians(self.full_configuration_unchecked(q))
        return J_ee[:, self._arm_iv]

    def ee_configuration_jacobian(self, q: np.ndarray) -> np.ndarray:
        r"""(3, nq) derivative of the end-effector position w.r.t. the reduced ``q``.

        Unlike :meth:`task_jacobian`, this treats ``q`` as free coordinates
        (no nonholonomic constraint): columns ``e_x``, ``e_y``,
        :math:`\hat z \times (p_e - p_c)` (a turn about the vertical through
        P_c), then the arm's position Jacobian. It is what a placement search
        (the genetic algorithm's repair step) needs.
        """
        q = self.check_q(q)
        J_ee, _ = self._frame_jacobians(self.full_configuration_unchecked(q))
        p_e = self.data.oMf[self.ee_frame_id].translation
        return ee_configuration_jacobian_from(q, p_e, J_ee[:, self._arm_iv])

    def configuration_inertia(self, q: np.ndarray) -> np.ndarray:
        r"""(nq, nq) inertia in the reduced coordinates, wheels not spinning.

        :math:`M_q = T^T M_{full} T` with :math:`T` the map from
        :math:`\dot q = [\dot x_c, \dot y_c, \dot\varphi, \dot\theta]` (free
        coordinates) to Pinocchio's velocity; :math:`\tfrac12 \Delta q^T M_q
        \Delta q` is the kinetic energy of moving by :math:`\Delta q` in 1 s
        along a straight line in ``q``, the genetic algorithm's energy measure.
        """
        q = self.check_q(q)
        qf = self.full_configuration_unchecked(q)
        c, s = np.cos(q[2]), np.sin(q[2])
        R = np.array([[c, -s], [s, c]])
        pcb = R @ self._pc_in_base[:2]
        T = np.zeros((self.model.nv, self.nq))
        i = self._root_iv
        # O = P_c - R p_cb: O_dot = P_c_dot - phi_dot z x (R p_cb); local = R^T O_dot.
        T[i : i + 2, 0:2] = R.T
        T[i : i + 2, 2] = R.T @ np.array([pcb[1], -pcb[0]])
        T[i + 2, 2] = 1.0
        T[self._arm_iv, 3 + np.arange(self.n_arm)] = 1.0
        M_full = pin.crba(self.model, self.data, qf)
        return T.T @ M_full @ T

    # -------------------------------------------------------------- dynamics
    def reduced_dynamics(
        self, q: np.ndarray, v: np.ndarray, wheel_angles: np.ndarray | None = None
    ) -> DynamicsTerms:
        r"""Terms ``(M, h, B)`` of the reduced equations of motion, Eq. (11).

        .. math:: M(q)\,\dot v + h(q, v) = B\,\tau,\quad
                  M = H^T M_{full} H,\quad h = H^T M_{full}\dot H v + H^T (C + G)

        with ``M_full`` from Pinocchio's CRBA and ``C + G`` from its RNEA
        (``nonLinearEffects``) on the full model, wheels included. In
        Pinocchio's velocity coordinates ``H = H_l`` is constant, so the
        ``H_dot`` term is zero and ``h = H_l^T nle(q, H_l v)``.
        """
        qf = self.full_configuration_unchecked(self.check_q(q), wheel_angles)
        vf = self._H_local @ self.check_v(v)
        model, data = self.model, self.data
        M_full = pin.crba(model, data, qf)
        nle = pin.nonLinearEffects(model, data, qf, vf)
        H = self._H_local
        return DynamicsTerms(H.T @ M_full @ H, H.T @ nle, self._B.copy())

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """(nv,) reduced gravity term ``H^T G(q)`` [N m]."""
        qf = self.full_configuration(q)
        return self._H_local.T @ pin.computeGeneralizedGravity(self.model, self.data, qf)

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic energy [J] of the whole robot, wheels included, at ``(q, v)``."""
        qf = self.full_configuration(q)
        vf = self.full_velocity(v)
        return float(pin.computeKineticEnergy(self.model, self.data, qf, vf))

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy [J] (zero at ground level)."""
        qf = self.full_configuration(q)
        return float(pin.computePotentialEnergy(self.model, self.data, qf))

    # ------------------------------------------------------------------ misc
    def random_configuration(
        self, rng: np.random.Generator, platform_box: float = 5.0
    ) -> np.ndarray:
        """A random ``q``: platform uniform in ``[-box, box]^2`` [m] and heading in
        ``[-pi, pi)``, arm joints uniform within their limits."""
        lo, hi = self.arm_lower, self.arm_upper
        arm = rng.uniform(lo, hi)
        base = np.array(
            [
                rng.uniform(-platform_box, platform_box),
                rng.uniform(-platform_box, platform_box),
                rng.uniform(-np.pi, np.pi),
            ]
        )
        return np.concatenate([base, arm])

    def neutral_configuration(self) -> np.ndarray:
        """``q`` at the origin, heading 0, arm joints at 0 clipped into their limits."""
        arm = np.clip(np.zeros(self.n_arm), self.arm_lower, self.arm_upper)
        return np.concatenate([[0.0, 0.0, 0.0], arm])

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, R={self.wheel_radius:g}, "
            f"b={self.half_track:g}, d={self.offset:g}, ee={self.ee_frame!r})"
        )
