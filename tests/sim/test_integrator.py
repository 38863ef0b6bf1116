"""The adaptive integrator (wmm.sim.adaptive): its Runge-Kutta pair, its energy error, its
agreement with the reference integrator, and when a run falls back to the reference one.

The paper's scenario run both ways (the accuracy guard of issue 13) is in tests/scenario/test_scenarios.py,
on the runs the shipped-scenario tests make anyway."""

from __future__ import annotations

import numpy as np
import pytest
from test_sim import OFFSET, Q_PAPER, Offset, _circle_line

from wmm.control import ComputedTorqueController, ConstantReference, ZeroTorqueController
from wmm.params import SimParams
from wmm.sim import Simulator
from wmm.sim import dormand_prince as dp

FREE_Q0 = np.array([0.5, -0.3, 0.4, 0.2, 0.3, -1.0])
FREE_V0 = np.array([3.0, -2.0, 1.5, -1.0, 2.0])


def _dp_step(f, y, h):
    """One Dormand-Prince step: (y_new, stages)."""
    K = np.empty((7, len(y)))
    K[0] = f(y)
    for i in range(1, 7):
        K[i] = f(y + h * sum(a * K[m] for m, a in enumerate(dp.A[i])))
    return y + h * (dp.B @ K), K


def test_dormand_prince_orders():
    """On y' = [y1, -y0] (exact: a rotation), the step's local error falls as h^6, the
    embedded estimate as h^5, the dense output at mid-step as h^5; the seventh stage is at
    the new state (first same as last)."""

    def f(y):
        return np.array([y[1], -y[0]])

    y0 = np.array([1.0, 0.0])

    def exact(t):
        return np.array([np.cos(t), -np.sin(t)])

    errs, ests, mids = [], [], []
    for h in (0.4, 0.2):
        y1, K = _dp_step(f, y0, h)
        assert np.allclose(K[6], f(y1), rtol=0, atol=1e-15)
        errs.append(np.linalg.norm(y1 - exact(h)))
        ests.append(np.linalg.norm(h * (dp.E @ K)))
        mid = y0 + h * (K.T @ dp.dense_weights(0.5))
        mids.append(np.linalg.norm(mid - exact(0.5 * h)))
    assert 50 < errs[0] / errs[1] < 80  # 2^6 = 64
    assert 25 < ests[0] / ests[1] < 40  # 2^5 = 32
    assert 25 < mids[0] / mids[1] < 40
    # the dense output ends on the step's own states
    y1, K = _dp_step(f, y0, 0.3)
    assert np.allclose(y0 + 0.3 * (K.T @ dp.dense_weights(1.0)), y1, rtol=0, atol=1e-15)


def _free_motion(robot, integrator, q0, v0, duration):
    params = SimParams(duration=duration, max_task_error=1e3, integrator=integrator)
    return Simulator(robot, ZeroTorqueController(robot), params).run(
        ConstantReference(robot.task_position(q0)), q0, v0
    )


def _energy_error(tr) -> float:
    return float(np.abs(tr.energy - tr.energy[0]).max() / abs(tr.energy[0]))


def test_adaptive_energy_error_is_as_small_as_the_reference_integrators(paper_robot):
    """Controller off, 5 s of fast free motion (wheels at 3 rad/s, the arm swinging): at the
    default tolerance the energy error is no larger than RK4's at 1 ms (3.3e-10), and
    Eq. (5) holds along the motion as tightly."""
    ref = _free_motion(paper_robot, "reference", FREE_Q0, FREE_V0, 5.0)
    fast = _free_motion(paper_robot, "adaptive", FREE_Q0, FREE_V0, 5.0)
    assert fast.extras["integrator"] == "adaptive" and ref.extras["integrator"] == "reference"
    assert fast.extras["held_steps"] == 0  # a smooth law is never held (HOLD_AFTER)
    assert fast.status == "completed" and len(fast.t) == len(ref.t)
    assert _energy_error(fast) <= _energy_error(ref), (_energy_error(fast), _energy_error(ref))
    assert np.abs(fast.constraint_residual).max() < 1e-9
    # a tighter tolerance shrinks the error: the steps are error-controlled
    tight = Simulator(
        paper_robot,
        ZeroTorqueController(paper_robot),
        SimParams(duration=5.0, max_task_error=1e3, tolerance=1e-12),
    ).run(ConstantReference(paper_robot.task_position(FREE_Q0)), FREE_Q0, FREE_V0)
    assert _energy_error(tight) < 0.5 * _energy_error(fast)
    assert tight.extras["accepted_steps"] > fast.extras["accepted_steps"]


def test_tiago_energy_conserved_adaptive(tiago):
    q0 = tiago.neutral_configuration()
    q0[3:] = 0.5 * (tiago.arm_lower + tiago.arm_upper)
    v0 = np.zeros(tiago.nv)
    v0[:2], v0[3:6] = [2.0, 1.0], [0.5, -0.4, 0.3]
    tr = _free_motion(tiago, "adaptive", q0, v0, 2.0)
    assert tr.extras["integrator"] == "adaptive"
    assert _energy_error(tr) < 1e-9
    assert np.abs(tr.constraint_residual).max() < 1e-9


def test_adaptive_tracks_as_the_reference_does(paper_robot):
    """The circle-and-line test with a 10 cm initial error, both ways: the task errors agree to
    0.2 mm through the transient (the zero-order hold's own effect) and both settle below
    0.1 mm; the adaptive run makes a fifth of the reference's model evaluations or fewer."""
    runs = {
        integ: Simulator(
            paper_robot, params=SimParams(duration=8.0, integrator=integ, record_every=10)
        ).run(Offset(_circle_line(paper_robot, Q_PAPER), OFFSET), Q_PAPER)
        for integ in ("reference", "adaptive")
    }
    ref, fast = runs["reference"], runs["adaptive"]
    assert np.array_equal(ref.t, fast.t)
    assert np.abs(ref.e - fast.e).max() < 2e-4
    for tr in (ref, fast):
        assert np.linalg.norm(tr.e, axis=1)[tr.t >= 5.0].max() < 1e-4
    # reference: 1 + 3 forward dynamics per 1 ms step
    assert fast.extras["evaluations"] < 0.2 * 4 * ref.steps


class _NoTorque:
    """A controller without torque(): the adaptive integrator cannot evaluate it at a stage."""

    def __init__(self, robot):
        self._inner = ComputedTorqueController(robot)
        self.robot, self.params = robot, self._inner.params

    def reset(self):
        self._inner.reset()

    def compute(self, *args, **kwargs):
        return self._inner.compute(*args, **kwargs)


def test_a_controller_without_torque_runs_the_reference_integrator(paper_robot, caplog):
    sim = Simulator(paper_robot, _NoTorque(paper_robot), SimParams(duration=0.05))
    assert sim.params.integrator == "adaptive" and sim.integrator == "reference"
    with caplog.at_level("INFO", logger="wmm.sim.simulator"):
        tr = sim.run(ConstantReference(paper_robot.task_position(Q_PAPER)), Q_PAPER)
    assert tr.extras == {"integrator": "reference"} and tr.steps == 50
    assert "this run uses 'reference'" in caplog.text


@pytest.mark.parametrize("duration", [0.0005, 0.0125, 0.05])
def test_adaptive_runs_end_where_the_reference_ones_do(paper_robot, duration):
    """The same samples, the same last sample time and step count, also for a duration that
    is not a whole number of control periods (control at 200 Hz)."""
    runs = [
        Simulator(
            paper_robot,
            params=SimParams(duration=duration, control_rate=200.0, integrator=integ),
        ).run(Offset(_circle_line(paper_robot, Q_PAPER), OFFSET), Q_PAPER)
        for integ in ("reference", "adaptive")
    ]
    assert np.array_equal(runs[0].t, runs[1].t)
    assert runs[0].steps == runs[1].steps and runs[0].status == runs[1].status == "completed"
    assert np.abs(runs[0].e - runs[1].e).max() < 1e-4


class _CallsOnly:
    """The planner behind ``__call__`` alone (no ``advance``): every tick gets the state."""

    def __init__(self, planner):
        self.planner, self.calls = planner, 0

    def __call__(self, t, q, v=None, last=None):
        self.calls += 1
        return self.planner(t, q, v, last)


def test_ticks_skipped_through_advance_change_nothing(paper_robot):
    """The adaptive integrator hands the planner the state only at the ticks it reads it
    (updates, recorded samples, a step's last tick): the same run to the last bit as with
    the state at every tick, in a quarter of the calls or fewer."""
    from wmm.collision import Cylinder, RobotGeometry, Scene
    from wmm.planning import PathGenerator, PotentialField

    X0 = paper_robot.task_position(Q_PAPER)
    goal = X0 + np.array([2.0, 0.6, 0.1, 2.0, 0.6])

    def planner():
        scene = Scene([Cylinder(1.2, 0.9, 0.3)])
        field = PotentialField(paper_robot, scene, RobotGeometry(paper_robot))
        return PathGenerator(field, goal, X0, Q_PAPER[2])

    params = SimParams(duration=1.5, integrator="adaptive", record_every=10)
    lazy, full = planner(), planner()
    counted = _CountingCalls(lazy)
    wrapped = _CallsOnly(full)
    a = Simulator(paper_robot, params=params).run(counted, Q_PAPER)
    b = Simulator(paper_robot, params=params).run(wrapped, Q_PAPER)
    for name in ("t", "q", "v", "tau", "X", "X_d", "Xd_dot", "e", "e_dot"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(np.array(lazy.log.Z_p), np.array(full.log.Z_p))
    assert wrapped.calls == 1501
    assert counted.calls < 0.25 * wrapped.calls and counted.advanced > 0


def test_a_reference_of_time_alone_is_called_only_where_it_is_read(paper_robot):
    """The analytic references are functions of ``t`` alone (``state_free_until`` infinite):
    the adaptive integrator calls them at the recorded samples and a step's last tick only,
    and the run is the same to the last bit as with a call at every 1 ms tick."""
    ref = _circle_line(paper_robot, Q_PAPER)
    assert ref.state_free_until() == np.inf

    class _EveryTick:  # the same reference without the two methods: called at every tick
        def __init__(self):
            self.calls = 0

        def __call__(self, t, q=None, v=None, last=None):
            self.calls += 1
            return ref(t)

    class _Counted(_EveryTick):
        state_free_until = staticmethod(ref.state_free_until)
        advance = staticmethod(ref.advance)

    params = SimParams(duration=2.0, integrator="adaptive", record_every=10)
    every, counted = _EveryTick(), _Counted()
    a = Simulator(paper_robot, params=params).run(counted, Q_PAPER)
    b = Simulator(paper_robot, params=params).run(every, Q_PAPER)
    for name in ("t", "q", "v", "tau", "X", "X_d", "Xd_dot", "e", "e_dot"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert every.calls == 2001
    # the 201 recorded samples, and a step's last tick where no sample is (steps of ~10 ms)
    assert 201 <= counted.calls < 0.25 * every.calls


class _CountingCalls:
    """The planner with its ``advance``, counting the calls of each kind."""

    def __init__(self, planner):
        self.planner, self.calls, self.advanced = planner, 0, 0

    def __call__(self, t, q, v=None, last=None):
        self.calls += 1
        return self.planner(t, q, v, last)

    def state_free_until(self):
        return self.planner.state_free_until()

    def advance(self, times):
        self.advanced += len(times)
        self.planner.advance(times)


class _Relay(ZeroTorqueController):
    """Coulomb friction of 2 N m on the arm's first joint, ``tau = -2 sign(w_1)``: a law
    that is not even continuous, so the joint sticks in a sliding mode."""

    def _tau(self, v):
        tau = np.zeros(self.robot.nv)
        tau[2] = -2.0 * np.sign(v[2])
        return tau

    def compute(self, q, v, ref, wheel_angles=None, t=None, terms=None):
        return super().compute(q, v, ref, wheel_angles, t, terms)._replace(tau=self._tau(v))

    def torque(self, q, v, ref, terms):
        return self._tau(v)


def _relay_run(robot, integrator):
    q0 = np.array([0.5, -0.3, 0.4, 0.2, 0.3, -1.0])
    v0 = np.array([0.0, 0.0, 1.5, 0.0, 0.0])
    params = SimParams(duration=0.5, max_task_error=1e3, integrator=integrator)
    return Simulator(robot, _Relay(robot), params).run(
        ConstantReference(robot.task_position(q0)), q0, v0
    )


def test_a_law_the_step_cannot_resolve_is_held_as_the_reference_integrator_holds_it(
    paper_robot, monkeypatch
):
    """A relay law (the step collapses at its switch): without the fallback the adaptive
    step falls below MIN_STEP and the run diverges; with it (HOLD_AFTER) the torque is held
    over steps of at most a sampling period, the run completes with at most 3 times the
    reference integrator's 4 evaluations a millisecond, and its samples agree with the
    reference integrator's (0.55 mrad on the sticking joint, 3.6 um elsewhere, 3,623
    evaluations, measured)."""
    import wmm.sim.adaptive as adaptive

    ref = _relay_run(paper_robot, "reference")
    held = _relay_run(paper_robot, "adaptive")
    assert ref.status == "completed" and held.status == "completed", held.reason
    assert held.extras["held_steps"] > 0
    assert held.extras["evaluations"] <= 3 * 4 * 500
    assert len(held.t) == len(ref.t)
    diff = np.abs(np.asarray(held.q) - np.asarray(ref.q)).max(axis=0)
    assert diff[3] < 5e-3, diff  # the sticking joint [rad]
    assert np.delete(diff, 3).max() < 1e-4, diff
    monkeypatch.setattr(adaptive, "HOLD_AFTER", 10**9)
    collapsed = _relay_run(paper_robot, "adaptive")
    assert collapsed.status == "diverged" and "fell below" in collapsed.reason, collapsed.reason
