r"""The ``adaptive`` integrator: the control law at every stage of an error-controlled step.

The ``reference`` integrator of :class:`~wmm.sim.Simulator` evaluates the
controller at ``control_rate`` and holds its torque over the period (a sampled-data
loop, RK4 at ``dt``). Here the controller is part of the rate,

.. math:: \dot y = f\big(y, \tau(y, X_d(t))\big),\qquad
          \dot v = M^{-1}(B\tau - h)\ \text{(Eq. 11)},

the continuous-time loop that the zero-order hold tends to as its period shrinks,
and the whole is integrated by the Dormand-Prince 5(4) pair
(:mod:`wmm.sim.dormand_prince`) with its step chosen from the local error
estimate (``SimParams.tolerance``, at most ``SimParams.max_step``). At every
stage the model's terms are evaluated once (``computeAllTerms``: the controller's
``M`` and ``h`` are those the forward dynamics needs, ``v_dot`` is one Cholesky
solve), and the controller's :meth:`~wmm.control.ComputedTorqueController.torque`
gives the torque.

**The reference source is sampled as before**, at ``control_rate`` (the
planner's filter and its updates see the same times as with ``reference``), with
the state at each sample time from the step's fourth-order dense output and, as
``last``, the controller's output one sampling period earlier (interpolated
between the step's ends: the ``reference`` integrator gives the output of the
previous control update). Between two samples the reference is held to second
order, :math:`X_d(t_s + s) = X_d + s \dot X_d + \tfrac{s^2}{2}\ddot X_d`. The
controller is evaluated with its logging at every step end and recorded sample.

Samples are recorded every ``record_every`` sampling periods, as with
``reference``; a step ends on a recorded sample when one is near (its terms serve
both), else the sample is taken from the dense output.

**Where the law is not smooth enough to integrate** (a torque limit or a held joint
switching back and forth within steps: the step collapses to tens of microseconds,
half of them rejected), the loop falls back to the sampled-data law of the
``reference`` integrator: after more than :data:`HOLD_AFTER` step attempts within
one sampling period, the torque is computed at each step start (with the
controller's logging) and held over the step, the step at most one sampling
period, until the next recorded sample (twice as long each time the collapse
comes back at once, up to :data:`MAX_HOLD` samples); the plant alone is then
integrated with error control. ``AdaptiveStats.held_steps`` counts those steps (none in the
shipped scenarios, whose results do not change).

A run ends as with ``reference``: at the end of ``duration``, at a
:class:`~wmm.signals.StopSimulation` of the reference or a callback (at a
sample time), or as diverged (a non-finite state, a failed solve, the task error
past ``max_task_error`` at a sample, a step size below :data:`MIN_STEP`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..signals import StopSimulation
from ..task import TASK_DIM, ControlOutput, TaskReference
from . import dormand_prince as dp

__all__ = ["HOLD_AFTER", "MIN_STEP", "AdaptiveStats", "Diverged", "run_adaptive"]

#: [s] a step this short means the rate is not smooth enough to integrate (a run diverges).
MIN_STEP = 1e-9
#: [step attempts] more than this many within one sampling period: the torque is held over
#: the steps until the next recorded sample (module docstring). A smooth run makes one or
#: two a period (7 evaluations each); the shipped scenarios make at most 16 in one period
#: (the paper's scenario in its start transient; TIAGo's 7, the cluttered one 2, measured),
#: a collapsed step about 40 (docs/performance.md): 24 lies between.
HOLD_AFTER = 24
#: [recorded samples] the longest hold: it lasts to the next recorded sample, twice as long
#: each time the law collapses again within two sampling periods of its end, up to this.
MAX_HOLD = 64

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 5.0
_EXPONENT = -1.0 / (dp.ERROR_ORDER + 1)
#: The stage coefficients as a (7, 7) matrix: stage i is at y + h A[i, :i] K[:i].
_A = np.zeros((7, 7))
for _i, _row in enumerate(dp.A):
    _A[_i, : len(_row)] = _row


class Diverged(Exception):
    """The run cannot go on (the simulator ends it as diverged with this message)."""


class AdaptiveStats:
    """Counts of one adaptive run: accepted and rejected steps, model evaluations."""

    def __init__(self) -> None:
        self.accepted = 0
        self.rejected = 0
        self.evaluations = 0
        self.held_steps = 0  # accepted steps with the torque held (HOLD_AFTER)
        self.t = 0.0  # [s] the time reached (for messages)

    def as_dict(self) -> dict:
        return {
            "integrator": "adaptive",
            "accepted_steps": self.accepted,
            "rejected_steps": self.rejected,
            "evaluations": self.evaluations,
            "held_steps": self.held_steps,
        }


def _held(ref: TaskReference, s: float) -> TaskReference:
    """``ref`` carried ``s`` [s] ahead to second order (exactly ``ref`` for s = 0)."""
    if s == 0.0:
        return ref
    a = ref.Xd_ddot
    return TaskReference(ref.X_d + s * ref.Xd_dot + (0.5 * s * s) * a, ref.Xd_dot + s * a, a)


def _between(a: ControlOutput, b_tau, b_X, b_X_dot, b_e, b_e_dot, w: float) -> ControlOutput:
    """``a`` with its torque and task quantities moved a fraction ``w`` towards ``b``'s."""
    if w <= 0.0:
        return a
    u = 1.0 - w
    return a._replace(
        tau=u * a.tau + w * b_tau,
        X=u * a.X + w * b_X,
        X_dot=u * a.X_dot + w * b_X_dot,
        e=u * a.e + w * b_e,
        e_dot=u * a.e_dot + w * b_e_dot,
    )


def run_adaptive(
    sim,
    reference,
    y: np.ndarray,
    n_steps: int,
    record: Callable,
    record_final: Callable,
    stats: AdaptiveStats,
) -> None:
    """Integrate ``sim``'s closed loop from ``y`` for ``n_steps * dt``.

    ``record(t, q, w, v, out, ref, terms, final)`` and ``record_final(t, q, w, v, ref,
    terms)`` are the simulator's recorders. Returns at the end of the run; raises
    :class:`~wmm.signals.StopSimulation` (a stop at a sample, already recorded),
    :class:`Diverged`, or what the model and the controller raise.
    """
    p = sim.params
    kernel, ctrl = sim.kernel, sim.controller
    nq = sim.robot.nq
    iw, iv = nq, nq + 2
    rate = sim.rate
    dt, spc, every = p.dt, p.steps_per_control, p.record_every
    tol, h_max, max_err = p.tolerance, p.max_step, p.max_task_error
    period = spc * dt
    n_ticks = n_steps // spc  # samples after the first
    t_end = n_steps * dt
    ends_off_grid = n_steps % spc != 0

    def tick_time(j: int) -> float:
        return (j * spc) * dt  # the reference integrator's t = k dt at k = j spc

    def evaluate(y_s: np.ndarray, ref: TaskReference, s: float, tau_hold=None) -> np.ndarray:
        """The closed loop's rate at a stage, the reference ``ref`` held ``s`` [s] ahead
        (``tau_hold``: the torque held instead of the law's)."""
        stats.evaluations += 1
        q, w, v = y_s[:iw], y_s[iw:iv], y_s[iv:]
        terms = kernel.task_terms(q, v, w, twist=False)
        tau = ctrl.torque(q, v, _held(ref, s), terms) if tau_hold is None else tau_hold
        return rate(y_s, None, kernel.solve_reduced(terms.M, terms.h, kernel.input_torque(tau)))

    def last_stage(y_s: np.ndarray, ref: TaskReference, s: float, tau_hold) -> tuple:
        """:func:`evaluate` at a step's end, with the terms (platform twist included) and the
        torque there: ``(rate, terms, tau)``."""
        stats.evaluations += 1
        q, w, v = y_s[:iw], y_s[iw:iv], y_s[iv:]
        terms = kernel.task_terms(q, v, w)
        tau = ctrl.torque(q, v, _held(ref, s), terms) if tau_hold is None else tau_hold
        return (
            rate(y_s, None, kernel.solve_reduced(terms.M, terms.h, kernel.input_torque(tau))),
            terms,
            tau,
        )

    def control(t, y_s, ref_s, terms=None):
        """``(terms, output, rate)`` at a sample or step end, with the controller's logging
        (``terms``: the model's terms at ``y_s`` if the caller has them)."""
        q, w, v = y_s[:iw], y_s[iw:iv], y_s[iv:]
        if terms is None:
            stats.evaluations += 1
            terms = kernel.task_terms(q, v, w)
        out = ctrl.compute(q, v, ref_s, w, t, terms)
        v_dot = kernel.solve_reduced(terms.M, terms.h, kernel.input_torque(out.tau))
        return terms, out, rate(y_s, None, v_dot)

    def check(t, y_s, out, ref_s, terms) -> None:
        err = math.sqrt(float(out.e @ out.e))
        if not err <= max_err:
            record(t, y_s[:iw], y_s[iw:iv], y_s[iv:], out, ref_s, terms, True)
            raise Diverged(
                f"task error |X_d - X| = {err:.4g} m exceeded max_task_error = {max_err:g} m at t = {t:.4g} s"
            )

    # ---- the first sample
    t = 0.0
    q, w, v = y[:iw], y[iw:iv], y[iv:]
    stats.evaluations += 1
    terms = kernel.task_terms(q, v, w)
    try:
        sample = reference(0.0, q, v, None)
    except StopSimulation:
        record_final(
            0.0,
            q,
            w,
            v,
            TaskReference(terms.X.copy(), np.zeros(TASK_DIM), np.zeros(TASK_DIM)),
            terms,
        )
        raise
    t_sample = 0.0
    # A reference that can advance without the state (the planner between its updates,
    # wmm.task.ReferenceSource) is not handed the dense output at ticks nobody reads.
    advance = getattr(reference, "advance", None)
    free_until = reference.state_free_until() if advance is not None else -math.inf
    terms, out, k1 = control(0.0, y, sample, terms)
    check(0.0, y, out, sample, terms)
    record(0.0, q, w, v, out, sample, terms, n_ticks == 0 and not ends_off_grid)
    if n_ticks == 0 and not ends_off_grid:
        return
    j = 1  # the next sample
    h = min(h_max, period, t_end)
    K = np.empty((7, len(y)))
    # The sampled-data fallback (HOLD_AFTER): step attempts since t_count, hold until hold_to,
    # over hold_len recorded samples (doubled when the law collapses again right after).
    t_count, attempts, hold_to, hold_len = 0.0, 0, -math.inf, 1
    while True:
        # ---- one step from t
        if t >= t_count + period:
            t_count, attempts = t, 0
        attempts += 1
        if attempts > HOLD_AFTER and hold_to < t:
            hold_len = min(2 * hold_len, MAX_HOLD) if t < hold_to + 2 * period else 1
            r = min((int((t - tick_time(0)) / (every * period)) + hold_len) * every, n_ticks)
            hold_to = max(tick_time(r), t + period)
        tau_hold = out.tau if t < hold_to else None
        h = min(h, h_max, t_end - t, period if tau_hold is not None else math.inf)
        t_new = None
        # End the step on the last recorded sample within (t + h/2, t + h] (shortened, never
        # lengthened beyond rounding: a step lengthened by a quarter, as tried, has 1.25^5 =
        # 3 times the error and was rejected a third of the time in free motion): its terms
        # serve both; the samples before it come from the dense output.
        reach = t + min(h, h_max) * (1.0 + 1e-9)
        r = min(int((reach - tick_time(0)) / (every * period)) * every, n_ticks)
        while r >= j and tick_time(r) > reach:
            r -= every
        if r >= j and tick_time(r) > t + 0.5 * h:
            h, t_new = tick_time(r) - t, tick_time(r)
        if t_end - t <= h:
            h, t_new = t_end - t, t_end
        K[0] = k1
        for i in range(1, 7):
            y_i = y + h * (_A[i, :i] @ K[:i])
            if i == 6:
                y_new = y_i
                # The seventh stage is at y_new: its terms serve the step end's sample.
                q_n, w_n, v_n = y_new[:iw], y_new[iw:iv], y_new[iv:]
                K[6], terms_new, tau_new = last_stage(y_new, sample, t + h - t_sample, tau_hold)
            else:
                K[i] = evaluate(y_i, sample, t + dp.C[i] * h - t_sample, tau_hold)
        err = dp.error_norm(h * (dp.E @ K), y, y_new, tol)
        if not err <= 1.0:  # also a NaN: a step too long for a state that ran away
            stats.rejected += 1
            h *= (
                _MIN_FACTOR
                if not math.isfinite(err)
                else max(_MIN_FACTOR, _SAFETY * err**_EXPONENT)
            )
            if h < MIN_STEP:
                bad = np.flatnonzero(~np.isfinite(y_new)).tolist()
                raise Diverged(
                    f"the adaptive step fell below {MIN_STEP:g} s at t = {t:.4g} s "
                    + (
                        f"(non-finite entries {bad} of [q, wheel angles, v])"
                        if bad
                        else "(the rate is not smooth there)"
                    )
                )
            continue
        stats.accepted += 1
        if tau_hold is not None:
            stats.held_steps += 1
        if t_new is None:
            t_new = t + h
        # ---- the samples in (t, t_new]
        X_new = terms_new.X
        X_dot_new = terms_new.J @ v_n
        ref_end = _held(sample, t_new - t_sample)
        e_new, e_dot_new = ref_end.X_d - X_new, ref_end.Xd_dot - X_dot_new
        Q: np.ndarray | None = None
        end = None  # the controller's output and rate at t_new, if a recorded sample is there
        pending: list[float] = []  # ticks for the reference's filter alone (``advance``)
        while j <= n_ticks and tick_time(j) <= t_new:
            t_j = tick_time(j)
            if (
                advance is not None
                and j % every
                and j < n_ticks
                and t_j < free_until
                and tick_time(j + 1) <= t_new
            ):
                # Not recorded, not the step's last tick (the next step's sample), no update
                # due: nothing reads the state here, the reference's filter alone moves.
                pending.append(t_j)
                stats.t = t_j
                j += 1
                continue
            if pending and advance is not None:  # pending only fills where there is advance
                advance(pending)
                pending = []
            if t_j == t_new:
                y_j, terms_j = y_new, terms_new
            else:
                if Q is None:
                    Q = h * (K.T @ dp.P)
                th = (t_j - t) / h
                y_j, terms_j = y + Q @ np.array([th, th * th, th**3, th**4]), None
            q_j, w_j, v_j = y_j[:iw], y_j[iw:iv], y_j[iv:]
            stats.t = t_j
            last = _between(
                out, tau_new, X_new, X_dot_new, e_new, e_dot_new, max(0.0, t_j - period - t) / h
            )
            try:
                sample = reference(t_j, q_j, v_j, last)
            except StopSimulation:
                if terms_j is None:
                    stats.evaluations += 1
                    terms_j = kernel.task_terms(q_j, v_j, w_j)
                record_final(t_j, q_j, w_j, v_j, _held(sample, t_j - t_sample), terms_j)
                raise
            t_sample = t_j
            if advance is not None:
                free_until = reference.state_free_until()
            if j % every == 0 or j == n_ticks:
                terms_j, out_j, rate_j = control(t_j, y_j, sample, terms_j)
                check(t_j, y_j, out_j, sample, terms_j)
                record(
                    t_j, q_j, w_j, v_j, out_j, sample, terms_j, j == n_ticks and not ends_off_grid
                )
                if t_j == t_new:
                    end = out_j, rate_j
            j += 1
        if t_new >= t_end:
            if ends_off_grid:  # the run ends between samples: the last reference held
                record_final(t_end, q_n, w_n, v_n, _held(sample, t_end - t_sample), terms_new)
            return
        # ---- the step end: the controller with its logging, the next step's first rate
        t, y = t_new, y_new
        stats.t = t
        if end is not None:
            out, k1 = end
        else:
            ref_t = _held(sample, t - t_sample)
            _, out, k1 = control(t, y, ref_t, terms_new)
            check(t, y, out, ref_t, terms_new)
        h *= min(_MAX_FACTOR, _SAFETY * err**_EXPONENT) if err > 0.0 else _MAX_FACTOR
