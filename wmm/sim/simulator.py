r"""Closed-loop simulation: computed-torque control on the reduced dynamics.

The state is ``(q, theta_w, v)``: the reduced configuration, the two wheel
angles and the independent velocities. Its rate is

.. math:: \dot q = H(q) v,\quad \dot\theta_w = [w_r, w_l],\quad
          \dot v = M^{-1}(B\tau - h)\ \text{(Eq. 11)},

integrated in the reduced coordinates (a plain ODE in R^n, so a method keeps its
order) by one of two integrators (``SimParams.integrator``):

* ``reference``: the classical fourth-order Runge-Kutta method at a fixed step
  ``dt``; the controller runs every ``1 / control_rate`` and its torque is held
  over the period (zero-order hold). At a control update the first RK4 stage
  reuses the controller's ``M`` and ``h``. The stored results of the shipped
  scenarios are this scheme's, bit for bit.
* ``adaptive`` (the default): the control law evaluated at every stage of an
  error-controlled Dormand-Prince 5(4) step, the reference source still sampled at
  ``control_rate`` (:mod:`wmm.sim.adaptive`). It needs a controller with a
  ``torque(q, v, ref, terms)`` method (the computed-torque and zero-torque
  controllers have one) and the reduced plant; otherwise the run uses ``reference``.

Another plant can take the reduced model's place (:mod:`wmm.sim.plant`: ``plant=``,
or ``SimParams.plant``): the simulator then hands it the held torque once per ``dt``
and takes the state it returns (MuJoCo's, read back into ``(q, theta_w, v)``);
controller, references and recording are the same.

A run ends when its duration is over (``completed``), when the reference or a
callback raises :class:`StopSimulation` (``stopped``), or when it cannot go on
(``diverged``: a non-finite state, a mass matrix that is not positive
definite, a task error past ``max_task_error``, a controller failure). It never
raises for those: the :class:`~wmm.sim.trajectory.Trajectory` says why.
"""

from __future__ import annotations

import contextlib
import logging
import math
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..control.computed_torque import ComputedTorqueController
from ..errors import ControlError, SimulationError
from ..model.kernel import RobotKernel
from ..model.measures import svd_measures
from ..model.robot import Robot
from ..params import SimParams
from ..signals import StopSimulation
from ..task import TASK_DIM, Controller, ControlOutput, ReferenceSource, TaskReference
from .adaptive import AdaptiveStats, Diverged, run_adaptive
from .plant import Plant, make_plant
from .trajectory import RunStatus, Trajectory

__all__ = ["Callback", "Simulator"]

log = logging.getLogger(__name__)


#: Signature of the per-sample callback: ``(t, q, v, control_output)``.
Callback = Callable[[float, np.ndarray, np.ndarray, ControlOutput], None]


class Simulator:
    """Simulates a robot under a computed-torque controller.

    Args:
        robot: the robot.
        controller: a :class:`~wmm.task.Controller` built for ``robot``; default a
            :class:`~wmm.control.ComputedTorqueController` with default parameters.
        params: step, control rate, duration, error bound, recording.
        dynamics: ``"kkt"`` (default) or ``"reduced"`` forward dynamics
            (:mod:`wmm.model.kernel`); both solve Eq. (11).
        plant: what the controller acts on (:mod:`wmm.sim.plant`): ``None`` takes
            ``params.plant``; ``"reduced"`` is this simulator's RK4 of Eq. (11),
            ``"mujoco"`` a :class:`~wmm.sim.mujoco_plant.MujocoPlant`; or any
            :class:`~wmm.sim.plant.Plant`.
    """

    def __init__(
        self,
        robot: Robot,
        controller: Controller | None = None,
        params: SimParams | None = None,
        dynamics: str = "kkt",
        plant: Plant | str | None = None,
    ) -> None:
        self.robot = robot
        self.controller = controller or ComputedTorqueController(robot)
        if self.controller.robot is not robot:
            raise SimulationError("the controller was built for another Robot instance")
        self.params = params or SimParams()
        self.kernel = RobotKernel(robot, dynamics=dynamics)
        self.model = robot.model
        self._nq, self._nv = robot.nq, robot.nv
        self._drive = robot.drive
        plant = self.params.plant if plant is None else plant
        #: The plant stepped instead of :meth:`step` (``None``: the reduced model).
        self.plant: Plant | None = make_plant(plant, robot) if isinstance(plant, str) else plant

    # ------------------------------------------------------------------ rates
    def rate(
        self, y: np.ndarray, tau_joint: np.ndarray, v_dot: np.ndarray | None = None
    ) -> np.ndarray:
        """Rate of the flat state ``y = [q, theta_w, v]``: ``[H(q) v, v[:2], v_dot]``, with
        ``v_dot`` the forward dynamics for the joint torques ``tau_joint`` unless given."""
        nq, nv = self._nq, self._nv
        q = y[:nq]
        v = y[nq + 2 :]
        if v_dot is None:
            v_dot = self.kernel.forward_dynamics_full(q, v, tau_joint, y[nq : nq + 2])
        yd = np.empty(nq + 2 + nv)
        wr, wl = v[0], v[1]
        yd[0], yd[1], yd[2] = self._drive.platform_rates(q[2], wr, wl)  # Eq. (6)
        yd[3:nq] = v[2:]
        yd[nq] = wr
        yd[nq + 1] = wl
        yd[nq + 2 :] = v_dot
        return yd

    def step(self, y: np.ndarray, tau: np.ndarray, v_dot0: np.ndarray | None = None) -> np.ndarray:
        """One classical RK4 step of ``dt`` from the flat state ``y = [q, theta_w, v]``
        with the torque ``tau`` held (zero-order hold).

        Args:
            y: (nq + 2 + nv,) state.
            tau: (nv,) torques [N m].
            v_dot0: the acceleration at ``y`` if known (the controller's ``M``
                and ``h`` give it at a control update).
        """
        dt = self.params.dt
        tj = self.kernel.joint_torque(tau)
        k1 = self.rate(y, tj, v_dot0)
        k2 = self.rate(y + (0.5 * dt) * k1, tj)
        k3 = self.rate(y + (0.5 * dt) * k2, tj)
        k4 = self.rate(y + dt * k3, tj)
        return y + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)

    # -------------------------------------------------------------------- run
    def run(
        self,
        reference: ReferenceSource,
        q0: np.ndarray,
        v0: np.ndarray | None = None,
        wheel_angles0: np.ndarray | None = None,
        duration: float | None = None,
        callback: Callback | None = None,
    ) -> Trajectory:
        """Simulate from ``(q0, v0)`` for ``duration`` [s] (default ``params.duration``)."""
        robot, p = self.robot, self.params
        nq = robot.nq
        q = robot.check_q(q0, "q0")
        v = np.zeros(robot.nv) if v0 is None else robot.check_v(v0, "v0")
        w = np.zeros(2) if wheel_angles0 is None else np.array(wheel_angles0, dtype=float)
        y = np.concatenate([q, w, v])
        duration = p.duration if duration is None else float(duration)
        if not (math.isfinite(duration) and duration >= 0):
            raise SimulationError(f"duration must be finite and >= 0, got {duration}")
        dt = p.dt
        n_steps = round(duration / dt)
        spc = p.steps_per_control
        n_records = n_steps // (spc * p.record_every) + 1
        rec = _Recorder(n_records, robot.nq, robot.nv)
        plant = self.plant
        if plant is not None:
            y = plant.start(y, dt)
        kernel, ctrl, drive = self.kernel, self.controller, self._drive
        data = kernel.data
        ctrl.reset()
        thr = ctrl.params.sigma_threshold
        max_err = p.max_task_error
        status = RunStatus.COMPLETED
        reason = f"reached the end of the run at t = {n_steps * dt:.6g} s"
        last: ControlOutput | None = None
        tau = np.zeros(robot.nv)
        t0_wall = time.perf_counter()
        k = 0

        def record(t, q, w, v, out, ref, terms, final: bool = False) -> None:
            twist = terms.platform_twist
            residual = drive.constraint_residual(q[2], twist[0], twist[1], twist[2])  # Eq. (5)
            energy = 0.5 * float(v @ terms.M @ v) + pin.computePotentialEnergy(
                self.model, data, kernel.full_q(q, w)
            )
            # The arm's position Jacobian: the task Jacobian's end-effector rows, arm columns.
            arm_manip = svd_measures(terms.J[:3, 2:]).manipulability
            rec.add(t, q, w, v, out, ref, arm_manip, residual, energy)
            if callback is not None:
                # A final sample ends the run for its own reason (a stop, a divergence, the
                # end): the callback sees it but cannot change why the run ends.
                with contextlib.suppress(StopSimulation) if final else contextlib.nullcontext():
                    callback(t, q, v, out)

        def record_final(t, q, w, v, terms) -> None:
            """The state at the run's end, between references: the last one held."""
            if ref is None:  # the first step is a control update: it always sets one
                raise RuntimeError("a final sample before the first reference")
            record(t, q, w, v, ctrl.compute(q, v, ref, w, t, terms), ref, terms, final=True)

        def record_final_with(t, q, w, v, ref_held, terms) -> None:
            record(t, q, w, v, ctrl.compute(q, v, ref_held, w, t, terms), ref_held, terms, True)

        adaptive = self.integrator == "adaptive"
        if p.integrator == "adaptive" and not adaptive:
            log.info(
                "integrator 'adaptive' needs the reduced plant and a controller with torque(): "
                "this run uses 'reference' (RK4 at dt = %g s, the torque held at %g Hz)",
                dt,
                p.control_rate,
            )
        stats = AdaptiveStats() if adaptive else None
        ref = None
        try:
            if stats is not None:  # the adaptive integrator
                run_adaptive(self, reference, y, n_steps, record, record_final_with, stats)
            while not adaptive:
                t = k * dt
                q, w, v = y[:nq], y[nq : nq + 2], y[nq + 2 :]
                v_dot0 = None
                if k % spc == 0:
                    terms = kernel.task_terms(q, v, w)
                    try:
                        ref = reference(t, q, v, last)
                    except StopSimulation:
                        # The run ends here: the final state is always a sample (with the
                        # last reference held, or, stopped at its first call, the state
                        # itself at rest as the reference), whatever record_every.
                        if ref is None:
                            ref = TaskReference(
                                terms.X.copy(), np.zeros(TASK_DIM), np.zeros(TASK_DIM)
                            )
                        record_final(t, q, w, v, terms)
                        raise
                    out = ctrl.compute(q, v, ref, w, t, terms)
                    tau = out.tau
                    last = out
                    err = float(np.linalg.norm(out.e))
                    diverging = not err <= max_err
                    if diverging or k >= n_steps:
                        record(t, q, w, v, out, ref, terms, final=True)
                    elif (k // spc) % p.record_every == 0:
                        record(t, q, w, v, out, ref, terms)
                    if diverging:
                        raise Diverged(
                            f"task error |X_d - X| = {err:.4g} m exceeded max_task_error = {max_err:g} m at t = {t:.4g} s"
                        )
                    if k >= n_steps:
                        break
                    v_dot0 = kernel.solve_reduced(terms.M, terms.h, kernel.input_torque(tau))
                elif k >= n_steps:
                    # The run ends between control updates (duration not a whole number of
                    # control periods): the final state, with the reference held, is a sample.
                    record_final(t, q, w, v, kernel.task_terms(q, v, w))
                    break
                y = self.step(y, tau, v_dot0) if plant is None else plant.step(y, tau, v_dot0)
                k += 1
                if not math.isfinite(float(y @ y)):  # one check for NaN, Inf and overflow
                    bad = np.flatnonzero(~np.isfinite(y)).tolist()
                    raise Diverged(
                        f"non-finite state at t = {k * dt:.4g} s (entries {bad} of [q, wheel angles, v])"
                    )
        except StopSimulation as stop:
            status = RunStatus.DIVERGED if stop.diverged else RunStatus.STOPPED
            reason = stop.reason
        except Diverged as exc:
            status, reason = RunStatus.DIVERGED, str(exc)
        except ControlError as exc:
            status, reason = (
                RunStatus.DIVERGED,
                f"controller failed at t = {self._now(k, stats):.4g} s: {exc}",
            )
        except SimulationError as exc:
            status, reason = (
                RunStatus.DIVERGED,
                f"dynamics failed at t = {self._now(k, stats):.4g} s: {exc}",
            )
        except (RuntimeError, ValueError) as exc:  # Pinocchio's exceptions are RuntimeErrors
            status, reason = (
                RunStatus.DIVERGED,
                f"Pinocchio failed at t = {self._now(k, stats):.4g} s ({type(exc).__name__}: {exc})",
            )
        wall = time.perf_counter() - t0_wall
        if status is not RunStatus.COMPLETED:
            log.info("simulation %s: %s", status, reason)
        # Adaptive: the run's length in steps of dt, as the reference integrator counts it.
        if stats is not None:
            k = round(max(rec.last_t() if rec.n else 0.0, stats.t) / dt)
        return rec.finish(
            sigma_threshold=thr,
            status=status,
            reason=reason,
            steps=k,
            wall_time=wall,
            dt=dt,
            control_period=spc * dt,
            extras=stats.as_dict() if stats is not None else {"integrator": "reference"},
        )

    def _now(self, k: int, stats: AdaptiveStats | None) -> float:
        """[s] the time a run has reached: step ``k`` (reference) or the adaptive clock."""
        return k * self.params.dt if stats is None else stats.t

    @property
    def integrator(self) -> str:
        """The integrator a run uses: ``params.integrator``, unless that is ``adaptive`` and the
        plant is not the reduced model or the controller has no ``torque`` method (then
        ``reference``: the zero-order hold at ``control_rate``, RK4 or the plant at ``dt``)."""
        if self.params.integrator == "adaptive" and self.plant is None:
            if callable(getattr(self.controller, "torque", None)):
                return "adaptive"
        return "reference"


class _Recorder:
    """Arrays for a :class:`Trajectory`, grown by doubling (a long duration that ends early at
    the goal does not allocate the whole of it up front)."""

    _FIELDS = (
        ("t", (), float),
        ("q", ("nq",), float),
        ("wheel_angles", (2,), float),
        ("v", ("nv",), float),
        ("tau", ("nv",), float),
        ("X", (TASK_DIM,), float),
        ("X_d", (TASK_DIM,), float),
        ("Xd_dot", (TASK_DIM,), float),
        ("e", (TASK_DIM,), float),
        ("e_dot", (TASK_DIM,), float),
        ("manipulability", (), float),
        ("arm_manipulability", (), float),
        ("sigma_min", (), float),
        ("damped", (), bool),
        ("saturated", (), bool),
        ("constraint_residual", (), float),
        ("energy", (), float),
    )

    def __init__(self, n: int, nq: int, nv: int) -> None:
        self.n = 0
        self._dims = {"nq": nq, "nv": nv}
        self._cap = max(1, min(n, 16384))
        self._arrays = {
            name: self._alloc(self._cap, shape, dtype) for name, shape, dtype in self._FIELDS
        }

    def _alloc(self, n, shape, dtype):
        return np.empty((n, *(self._dims.get(d, d) for d in shape)), dtype=dtype)

    def _grow(self) -> None:
        self._cap *= 2
        for name, shape, dtype in self._FIELDS:
            new = self._alloc(self._cap, shape, dtype)
            new[: self.n] = self._arrays[name][: self.n]
            self._arrays[name] = new

    def add(
        self, t, q, w, v, out: ControlOutput, ref: TaskReference, arm_manip, residual, energy
    ) -> None:
        if self.n >= self._cap:
            self._grow()
        i, a = self.n, self._arrays
        a["t"][i] = t
        a["q"][i] = q
        a["wheel_angles"][i] = w
        a["v"][i] = v
        a["tau"][i] = out.tau
        a["X"][i] = out.X
        a["X_d"][i] = ref.X_d
        a["Xd_dot"][i] = ref.Xd_dot
        a["e"][i] = out.e
        a["e_dot"][i] = out.e_dot
        a["manipulability"][i] = out.manipulability
        a["arm_manipulability"][i] = arm_manip
        a["sigma_min"][i] = out.sigma_min
        a["damped"][i] = out.damped
        a["saturated"][i] = out.saturated
        a["constraint_residual"][i] = residual
        a["energy"][i] = energy
        self.n = i + 1

    def last_t(self) -> float:
        """[s] time of the last sample."""
        return float(self._arrays["t"][self.n - 1])

    def finish(self, **kwargs) -> Trajectory:
        n = self.n
        return Trajectory(**{name: a[:n].copy() for name, a in self._arrays.items()}, **kwargs)
