r"""The compiled stage evaluation of the closed loop (the optional ``wmm-accel`` package).

One stage of the ``adaptive`` integrator (:mod:`wmm.sim.adaptive`) evaluates, at a
state :math:`y = [q, \theta_w, v]` and the reference held to second order from the
last sample:

1. the model's terms, :meth:`RobotKernel.task_terms <wmm.model.kernel.RobotKernel.task_terms>`
   (one ``computeAllTerms``, the frame Jacobians, placements and classical
   accelerations, the reduction by ``H``);
2. the control law of :meth:`ComputedTorqueController.torque
   <wmm.control.ComputedTorqueController.torque>`, Eqs. (21)-(24), away from
   singularities: :math:`J^{-1}` by LU for a square J (the paper's robot); for a wide one
   (TIAGo) the minimum-norm solve with the null-space motion and the joints the
   controller holds at their limits; the clip to the torque limits;
3. Eq. (11) by Cholesky, :math:`\dot v = M^{-1}(B\tau - h)`, and Eq. (6) for the
   platform's rates (:meth:`Simulator.rate <wmm.sim.Simulator.rate>`).

In Python that is 26 us (the paper's robot) to 70 us (TIAGo) of interpreter around
2.5-5 us of Pinocchio (docs/performance.md); ``wmm_accel.StageKernel`` does the same
operations in one compiled call against Pinocchio's headers (4.1 and 8.7 us). Where the
Python law would take another branch (:math:`\sigma_{min}` below ``sigma_threshold``:
the damped inverse; a non-finite torque; a mass matrix that is not positive definite; a
redundant robot's rest posture not set yet), the call returns ``False`` and the caller
evaluates the Python path, so the compiled path never decides what the Python path would
decide differently; a controller that changes the law has no compiled kernel
(:meth:`ComputedTorqueController.compiled_stage
<wmm.control.ComputedTorqueController.compiled_stage>` returns ``None``). The results
agree with the Python path's to round-off (``tests/model/test_compiled.py``), not to
the last bit: a run with it is recorded as such (``AdaptiveStats.kernel``).

``WMM_COMPILED=0`` (or ``off``, ``false``, ``no``) in the environment selects the
Python path; by default the compiled kernel is used where it is installed and built
against the Pinocchio that runs (:func:`status` says why not otherwise).
"""

from __future__ import annotations

import logging
import os
import weakref
from functools import lru_cache

import numpy as np

__all__ = ["ENV", "advance_filter", "arm_kernel", "build", "field_kernel_class", "status"]

log = logging.getLogger(__name__)

#: The environment variable that selects the Python path (``0``, ``off``, ``false``, ``no``).
ENV = "WMM_COMPILED"
_OFF = ("0", "off", "false", "no")


@lru_cache(maxsize=1)
def _module():
    """``(wmm_accel or None, why not)``: the compiled module if it can serve this process."""
    import pinocchio as pin  # first: the module finds Pinocchio's libraries loaded

    try:
        import wmm_accel
    except ImportError as exc:
        from importlib import metadata

        try:
            metadata.version("wmm-accel")
        except metadata.PackageNotFoundError:
            return None, (
                "wmm-accel is not installed (python3 -m pip install ./accel, with a C++17 "
                "compiler, builds it)"
            )
        return None, (
            f"wmm-accel is installed without its compiled module ({exc}): it was installed "
            "where no C++ compiler was found; reinstall ./accel with one"
        )
    if wmm_accel.PINOCCHIO_VERSION != pin.__version__:
        return None, (
            f"wmm_accel was compiled against Pinocchio {wmm_accel.PINOCCHIO_VERSION}, this "
            f"process runs {pin.__version__}: reinstall ./accel"
        )
    return wmm_accel, ""


#: ``status()`` by the raw value of ``ENV`` (None: unset): the planner asks several times an
#: update, and tests switch ``ENV`` between calls in one process.
_STATUS: dict[str | None, tuple[bool, str]] = {}


def status() -> tuple[bool, str]:
    """``(available, reason)``: whether a compiled kernel is to be used in
    this process (``reason`` says why not, or ``"compiled (wmm_accel <version>)"``)."""
    raw = os.environ.get(ENV)
    known = _STATUS.get(raw)
    if known is not None:
        return known
    if (raw or "").strip().lower() in _OFF:
        known = (False, f"the Python path ({ENV}={raw})")
    else:
        mod, why = _module()
        known = (False, why) if mod is None else (True, f"compiled (wmm_accel {mod.__version__})")
    _STATUS[raw] = known
    return known


def advance_filter():
    """``wmm_accel.advance_filter`` (the planner's reference filter, bit for bit the Python
    floats' operations: :meth:`PathGenerator._integrate
    <wmm.planning.PathGenerator>`), or ``None`` for the Python path."""
    if not status()[0]:
        return None
    return _module()[0].advance_filter


def field_kernel_class():
    """``wmm_accel.FieldKernel`` (the potential field's terms around its FCL queries:
    :meth:`PotentialField.evaluate <wmm.planning.PotentialField.evaluate>`), or ``None`` for
    the Python path (also with a wmm-accel older than 0.2.0, which has none)."""
    if not status()[0]:
        return None
    return getattr(_module()[0], "FieldKernel", None)


#: The kernel of each robot for the arm's kinematics (``kinematics``, ``repair``).
_ARM_KERNELS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def arm_kernel(robot):
    """A ``StageKernel`` for ``robot`` with its arm columns set, shared by the callers of
    ``kinematics`` and ``repair`` (the GA's candidates, :class:`PlacementProblem
    <wmm.redundancy.problem.PlacementProblem>`; the planner's singularity trigger), or
    ``None`` for the Python path."""
    if not status()[0]:
        return None
    k = _ARM_KERNELS.get(robot)
    if k is None:
        k = build(robot)
        k.set_arm_columns([int(i) for i in robot.indices.arm_idx_v])
        _ARM_KERNELS[robot] = k
    return k


def build(robot):
    """A ``wmm_accel.StageKernel`` for ``robot``, whatever :func:`status` says of the
    environment variable: ``terms``, ``last_terms`` and ``rate_held`` serve at once; ``rate``
    returns ``False`` until a controller sets its law
    (:meth:`ComputedTorqueController.compiled_stage
    <wmm.control.ComputedTorqueController.compiled_stage>`).

    The kernel holds a copy of the model (through Pinocchio's text archive).

    Raises:
        ConfigurationError: the compiled module cannot serve this process (the reason).
    """
    from ..errors import ConfigurationError

    mod, why = _module()
    if mod is None:
        raise ConfigurationError(f"no compiled stage evaluation: {why}")
    drive, idx = robot.drive, robot.indices
    pc_x, pc_y = drive.platform_point_in_base
    return mod.StageKernel(
        robot.model.saveToString(),
        np.asfortranarray(robot.local_velocity_map, dtype=float),
        int(robot.ee_frame_id),
        int(robot.platform_frame_id),
        int(idx.root_idx_q),
        float(pc_x),
        float(pc_y),
        [int(i) for i in idx.arm_idx_q],
        [bool(c) for c in idx.arm_continuous],
        int(idx.wheel_idx_q[0]),
        int(idx.wheel_idx_q[1]),
        float(drive.right_sign),
        float(drive.left_sign),
        float(drive.wheel_radius),
        float(drive.half_track),
        float(drive.offset),
    )
