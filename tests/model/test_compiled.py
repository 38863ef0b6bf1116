"""The compiled stage evaluation (wmm-accel, wmm.model.compiled) computes what the Python
path computes, hands back the stages where the law takes another branch, and is used only
where it serves."""

from __future__ import annotations

import shutil
from importlib import metadata

import numpy as np
import pytest
from helpers import assert_close

from wmm.control import ComputedTorqueController, LinearReference
from wmm.model import compiled
from wmm.model.kernel import RobotKernel
from wmm.params import ControlParams, SimParams
from wmm.sim import Simulator
from wmm.sim.adaptive import _held
from wmm.task import TaskReference


def _installed() -> bool:
    try:
        metadata.version("wmm-accel")
    except metadata.PackageNotFoundError:
        return False
    return True


def test_an_installed_accel_serves_where_a_compiler_built_it():
    """``python3 -m pip install ./accel`` on a machine with a C++ compiler (as the README's
    commands do) gives a module this process can use; without one, wmm says why not."""
    ok, why = compiled.status()
    if _installed() and shutil.which("c++") is not None:
        assert ok, why
        assert compiled.field_kernel_class() is not None, (
            "wmm-accel before 0.2.0: reinstall ./accel"
        )
    if not ok:
        assert "accel" in why


needs_compiled = pytest.mark.skipif(
    compiled._module()[0] is None, reason=f"no compiled kernel: {compiled._module()[1]}"
)


def _python_stage(kernel, ctrl, y, ref, s, tau_hold=None):
    """The Python path of one stage (wmm.sim.adaptive's evaluate): rate and torque."""
    nq = kernel.nq
    q, w, v = y[:nq], y[nq : nq + 2], y[nq + 2 :]
    terms = kernel.task_terms(q, v, w, twist=False)
    tau = ctrl.torque(q, v, _held(ref, s), terms) if tau_hold is None else tau_hold
    v_dot = kernel.solve_reduced(terms.M, terms.h, kernel.input_torque(tau))
    d = kernel.robot.drive
    yd = np.concatenate([d.platform_rates(q[2], v[0], v[1]), v[2:], v[:2], v_dot])
    return yd, tau


def _states(robot, rng, n=20):
    for _ in range(n):
        q = robot.random_configuration(rng)
        q[3:] = np.clip(q[3:], robot.arm_lower, robot.arm_upper)
        yield np.concatenate([q, rng.uniform(-np.pi, np.pi, 2), rng.normal(size=robot.nv)])


@needs_compiled
def test_compiled_terms_are_the_python_kernels(any_robot, rng):
    robot = any_robot
    kernel, fast = RobotKernel(robot), compiled.build(robot)
    nq = robot.nq
    for y in _states(robot, rng):
        q, w, v = y[:nq], y[nq : nq + 2], y[nq + 2 :]
        got, want = fast.terms(q, v, w), kernel.task_terms(q, v, w)
        for name, a, b in zip(want._fields, got, want, strict=True):
            assert_close(a, b, atol=1e-12 * max(1.0, np.abs(b).max()), what=name)
        for a, b in zip(fast.last_terms(), got, strict=True):
            assert np.array_equal(a, b)


@needs_compiled
def test_compiled_stage_is_the_python_stage(any_robot, rng):
    """Rate and torque of a stage against the Python path's (the law, Eq. 11, Eq. 6), with
    the reference held 0 and 3 ms past its sample, and with a held torque. The state is
    near the one of the controller's last compute(), which decides the joints TIAGo's law
    holds at their limits (a third of the states start at an upper limit)."""
    robot = any_robot
    ctrl = ComputedTorqueController(robot)
    kernel, fast = RobotKernel(robot), ctrl.compiled_stage()
    nq = robot.nq
    n_fast = n_held = 0
    for k, y0 in enumerate(_states(robot, rng, 40)):
        if k % 3 == 2:
            y0[3:nq] = robot.arm_upper - 0.005
        q0, w, v0 = y0[:nq], y0[nq : nq + 2], y0[nq + 2 :]
        X = kernel.task_position(q0)
        ref = TaskReference(
            X + rng.normal(0, 0.02, 5), rng.normal(0, 0.1, 5), rng.normal(0, 0.3, 5)
        )
        ctrl.compute(q0, v0, ref, w)
        n_held += ctrl.redundant and bool(ctrl._held[0].any())
        y = y0 + 1e-3 * rng.normal(size=len(y0))
        for s in (0.0, 0.003):
            yd, tau = np.empty(len(y)), np.empty(robot.nv)
            if not fast.rate(y, ref.X_d, ref.Xd_dot, ref.Xd_ddot, s, yd, tau):
                continue  # another branch of the law: checked below
            n_fast += 1
            yd_p, tau_p = _python_stage(kernel, ctrl, y, ref, s)
            assert_close(tau, tau_p, atol=1e-9 * max(1.0, np.abs(tau_p).max()))
            # v_dot = M^-1 (B tau - h): TIAGo's M (light head and wrist links beside a
            # heavy base) turns the torque's 1e-9 into up to 2e-9 of the largest rate
            assert_close(yd, yd_p, atol=1e-8 * max(1.0, np.abs(yd_p).max()))
        held = rng.normal(0, 5, robot.nv)
        yd = np.empty(len(y))
        assert fast.rate_held(y, held, yd)
        yd_p = _python_stage(kernel, ctrl, y, ref, 0.0, held)[0]
        assert_close(yd, yd_p, atol=1e-8 * max(1.0, np.abs(yd_p).max()))
    assert n_fast > 40  # most random states are away from singularities
    if ctrl.redundant:
        assert n_held >= 5  # the held joints' branch was compared too


@needs_compiled
def test_a_redundant_law_without_its_rest_posture_is_left_to_python(tiago):
    """TIAGo's null-space term pulls to the posture of the first compute(): before one, the
    compiled stage hands back."""
    fast = ComputedTorqueController(tiago).compiled_stage()
    q = tiago.neutral_configuration()
    y = np.concatenate([q, np.zeros(2), np.zeros(tiago.nv)])
    X = tiago.task_position(q)
    yd, tau = np.empty(len(y)), np.empty(tiago.nv)
    assert not fast.rate(y, X, np.zeros(5), np.zeros(5), 0.0, yd, tau)


@needs_compiled
def test_compiled_stage_damps_and_clips_as_the_python_law(paper_robot, rng):
    """sigma_min below the threshold (the arm stretched: a singularity) is the damped
    inverse's branch (wmm-accel 0.3.0): the compiled stage and compute() give the Python
    law's torque and output to round-off there, lambda and the damped flag included; with
    the damped branch turned off (``set_damping(-1)``, as 0.2.0 had it) the stage is handed
    back. A torque past its limit is clipped as the Python law clips it."""
    ctrl, python = ComputedTorqueController(paper_robot), ComputedTorqueController(paper_robot)
    fast = ctrl.compiled_stage()
    kernel = RobotKernel(paper_robot)
    nq = paper_robot.nq
    damped = 0
    # the elbow from straight (singular) out to 0.3 rad, where sigma_min passes the threshold
    for elbow in (0.0, 1e-4, 0.01, 0.03, 0.06, 0.1, 0.2, 0.3):
        q = np.array([0.3, -0.2, 0.4, 0.5, 0.2, elbow])
        y = np.concatenate([q, rng.uniform(-np.pi, np.pi, 2), rng.normal(0, 0.2, paper_robot.nv)])
        X = paper_robot.task_position(q)
        ref = TaskReference(
            X + rng.normal(0, 0.02, 5), rng.normal(0, 0.1, 5), rng.normal(0, 0.3, 5)
        )
        want = python.compute(q, y[nq + 2 :], ref, y[nq : nq + 2])
        damped += want.damped
        for s in (0.0, 0.004):
            yd, tau = np.empty(len(y)), np.empty(paper_robot.nv)
            assert fast.rate(y, ref.X_d, ref.Xd_dot, ref.Xd_ddot, s, yd, tau), elbow
            yd_p, tau_p = _python_stage(kernel, python, y, ref, s)
            assert_close(tau, tau_p, atol=1e-9 * max(1.0, np.abs(tau_p).max()), what=f"tau {elbow}")
            assert_close(yd, yd_p, atol=1e-8 * max(1.0, np.abs(yd_p).max()), what=f"rate {elbow}")
        yd = np.empty(len(y))
        r = fast.control(y, ref.X_d, ref.Xd_dot, ref.Xd_ddot, yd)
        assert r is not None, elbow
        got = ctrl.output_from_compiled(X, r)
        assert got.damped == want.damped, elbow
        assert got.damping == pytest.approx(want.damping, rel=1e-8, abs=1e-12), elbow
        assert got.sigma_min == pytest.approx(want.sigma_min, rel=1e-8, abs=1e-12), elbow
        for name in ("tau", "v_dot"):
            a, b = getattr(got, name), getattr(want, name)
            assert_close(a, b, atol=1e-9 * max(1.0, np.abs(b).max()), what=f"{name} {elbow}")
    assert 4 <= damped < 8  # the damped states and an undamped one were compared
    fast.set_damping(-1.0)  # the damped branch handed back, as wmm-accel 0.2.0 did
    q = np.zeros(6)
    y = np.concatenate([q, np.zeros(2), np.zeros(paper_robot.nv)])
    X = paper_robot.task_position(q)
    yd, tau = np.empty(len(y)), np.empty(paper_robot.nv)
    assert not fast.rate(y, X + 0.01, np.zeros(5), np.zeros(5), 0.0, yd, tau)
    assert fast.control(y, X + 0.01, np.zeros(5), np.zeros(5), yd) is None

    limited = ComputedTorqueController(
        paper_robot, ControlParams(torque_limits=True), torque_limit=np.full(paper_robot.nv, 0.5)
    )
    fast = limited.compiled_stage()
    q = np.array([0.0, 0.0, 0.3, 0.1, 0.4, -1.0])
    y = np.concatenate([q, np.zeros(2), np.zeros(paper_robot.nv)])
    ref = TaskReference(paper_robot.task_position(q) + 0.05, np.zeros(5), np.zeros(5))
    assert fast.rate(y, ref.X_d, ref.Xd_dot, ref.Xd_ddot, 0.0, yd, tau)
    yd_p, tau_p = _python_stage(kernel, limited, y, ref, 0.0)
    assert np.abs(tau_p).max() == 0.5  # the case clips
    assert_close(tau, tau_p, atol=1e-12)
    assert_close(yd, yd_p, atol=1e-9 * np.abs(yd_p).max())


def test_the_compiled_kernel_is_used_only_where_it_serves(paper_robot, monkeypatch):
    """A subclass that changes the law has no compiled kernel; WMM_COMPILED=0 selects the
    Python path, and status() says so."""

    class _Other(ComputedTorqueController):
        def torque(self, q, v, ref, terms):
            return 0.5 * super().torque(q, v, ref, terms)

    assert _Other(paper_robot).compiled_stage() is None
    monkeypatch.setenv(compiled.ENV, "0")
    ok, why = compiled.status()
    assert not ok and compiled.ENV in why
    assert ComputedTorqueController(paper_robot).compiled_stage() is None


@needs_compiled
def test_a_run_with_the_compiled_stages_is_the_python_run_to_round_off(paper_robot, monkeypatch):
    """5 s of tracking with the adaptive integrator, compiled and Python: the same steps, the
    states within 1e-9 (round-off, not a different law), and each run says which ran."""
    q0 = np.array([0.0, 0.0, 0.2, 0.0, 0.3, -1.2])
    X0 = paper_robot.task_position(q0)
    ref = LinearReference(X0, X0 + np.array([0.3, 0.2, 0.05, 0.3, 0.2]), speed=0.1)
    params = SimParams(duration=5.0, integrator="adaptive", record_every=10)

    def run():
        return Simulator(paper_robot, params=params).run(ref, q0)

    a = run()
    monkeypatch.setenv(compiled.ENV, "off")
    b = run()
    assert a.extras["kernel"] == "compiled" and b.extras["kernel"] == "python"
    assert a.extras["python_stages"] == 0
    assert a.extras["accepted_steps"] == b.extras["accepted_steps"]
    assert np.array_equal(a.t, b.t)
    for name in ("q", "v", "X", "e"):
        assert_close(getattr(a, name), getattr(b, name), atol=1e-9, what=name)


@needs_compiled
@pytest.mark.parametrize("damped", [True, False], ids=["damped-compiled", "damped-handed-back"])
def test_a_step_in_one_call_is_the_step_a_stage_a_call(paper_robot, monkeypatch, damped):
    """StageKernel.dp_step (a whole step's stages in one call) against one call a stage, on a
    start at the singular set, where the damped law runs (compiled, or handed back to
    Python): the same steps and hand-backs, the states within 1e-7 (the stages'
    combination is summed in another order, and the damped law near the singular set
    amplifies that round-off)."""
    import wmm.sim.adaptive as adaptive

    # With the damped stages handed back, as before wmm-accel 0.3.0 served them, the
    # hand-backs in the middle of a step are compared; with them compiled, the damped
    # stages within one call.
    stage = ComputedTorqueController.compiled_stage

    def undamped_stage(self):
        k = stage(self)
        if k is not None:
            k.set_damping(-1.0)
        return k

    if not damped:
        monkeypatch.setattr(ComputedTorqueController, "compiled_stage", undamped_stage)
    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, -np.pi + 0.2])  # the arm folded: nearly singular
    X0 = paper_robot.task_position(q0)
    ref = LinearReference(X0, X0 + np.array([0.4, 0.3, 0.1, 0.3, 0.2]), speed=0.15)
    params = SimParams(duration=3.0, integrator="adaptive", record_every=10)
    runs = {}
    for one_call in (True, False):
        monkeypatch.setattr(adaptive, "COMPILED_STEP", one_call)
        runs[one_call] = Simulator(paper_robot, params=params).run(ref, q0)
    a, b = runs[True], runs[False]
    if damped:
        assert a.extras["python_stages"] == b.extras["python_stages"] == 0
        assert a.damped.any()  # the damped law ran, compiled
    else:
        assert a.extras["python_stages"] == b.extras["python_stages"] > 0
    for key in ("accepted_steps", "rejected_steps", "evaluations"):
        assert a.extras[key] == b.extras[key], key
    for name in ("q", "v", "X", "e"):
        assert_close(getattr(a, name), getattr(b, name), atol=1e-7, what=name)


@needs_compiled
def test_compiled_ga_evaluations_are_the_python_ones(any_robot, rng, monkeypatch):
    """The GA's per-candidate kinematics (end-effector error, arm manipulability) and its
    repair (damped Newton steps onto the target) compiled and in Python: the same numbers
    to round-off on 40 random candidates."""
    from wmm.params import GAParams
    from wmm.redundancy.problem import PlacementProblem, PlacementRepair

    robot = any_robot
    q = robot.neutral_configuration()
    q[3:] = 0.5 * (robot.arm_lower + robot.arm_upper)
    target = robot.ee_position(q) + np.array([0.3, 0.2, 0.1])
    problem = PlacementProblem(robot, q, target, GAParams())
    assert problem.compiled is not None
    X = problem.xl + (problem.xu - problem.xl) * rng.random((40, robot.nq))
    err_c, manip_c = problem.kinematics(X)
    repaired_c = PlacementRepair()._do(problem, X.copy())
    monkeypatch.setenv(compiled.ENV, "0")
    python = PlacementProblem(robot, q, target, GAParams())
    assert python.compiled is None
    err_p, manip_p = python.kinematics(X)
    repaired_p = PlacementRepair()._do(python, X.copy())
    assert_close(err_c, err_p, atol=1e-12)
    assert_close(manip_c, manip_p, atol=1e-12 * manip_p.max())
    assert np.abs(repaired_p - X).max() > 0.1  # the repair moved the candidates
    assert_close(repaired_c, repaired_p, atol=1e-10)


@needs_compiled
def test_the_compiled_reference_filter_is_the_python_one_to_the_last_bit(paper_robot, monkeypatch):
    """The planner's reference filter (PathGenerator._integrate) through periods of 0, 1 ms
    and 0.2 s (several sub-steps) under a random held command: compiled and in Python, the
    same bits."""
    from wmm.collision import Cylinder, RobotGeometry, Scene
    from wmm.planning import PathGenerator, PotentialField

    q0 = np.array([0.0, 0.0, 0.3, 0.0, 0.3, -1.2])
    X0 = paper_robot.task_position(q0)

    def planner():
        field = PotentialField(
            paper_robot, Scene([Cylinder(1.2, 0.9, 0.3)]), RobotGeometry(paper_robot)
        )
        return PathGenerator(field, X0 + np.array([2.0, 0.6, 0.1, 2.0, 0.6]), X0, q0[2])

    fast = planner()
    monkeypatch.setenv(compiled.ENV, "0")
    slow = planner()
    rng = np.random.default_rng(7)
    for k in range(200):
        u = rng.normal(0.0, 0.3, 5)
        fast._u, slow._u = u.copy(), u.copy()
        dts = [0.0, 0.001, 0.001] if k % 10 else [0.2, 0.0, 0.05]
        fast._integrate(dts)
        slow._integrate(dts)
    a, b = fast._state, slow._state
    for name in ("Z_p", "X_d", "Xd_dot", "Xd_ddot"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.phi_d == b.phi_d
    assert np.abs(a.X_d - X0).max() > 0.01  # the filter moved


@needs_compiled
def test_compiled_control_is_compute(any_robot, rng):
    """StageKernel.control against ComputedTorqueController.compute on random states: the
    same output to round-off where it serves (no joint to hold; for TIAGo's wide J also
    undamped), None where TIAGo's law damps or holds a joint (its states at an upper limit)."""
    robot = any_robot
    python, ctrl = ComputedTorqueController(robot), ComputedTorqueController(robot)
    kernel, fast = RobotKernel(robot), ctrl.compiled_stage()
    nq = robot.nq
    served = handed_back = 0
    for k, y in enumerate(_states(robot, rng, 40)):
        if k % 3 == 2:
            y[3:nq] = robot.arm_upper - 0.005
        q, w, v = y[:nq], y[nq : nq + 2], y[nq + 2 :]
        X = kernel.task_position(q)
        ref = TaskReference(
            X + rng.normal(0, 0.02, 5), rng.normal(0, 0.1, 5), rng.normal(0, 0.3, 5)
        )
        if k == 0:  # the redundant law's rest posture: the first compute()'s (Python) posture
            ctrl.compute(q, v, ref, w)
            python.compute(q, v, ref, w)
        want = python.compute(q, v, ref, w)
        held = robot.nv > 5 and bool(python._held[0].any())
        yd = np.empty(len(y))
        r = fast.control(y, ref.X_d, ref.Xd_dot, ref.Xd_ddot, yd)
        if r is None:  # a wide J's damped inverse, a joint to hold, no rest posture yet
            handed_back += 1
            assert (want.damped and robot.nv > 5) or held or k == 0
            continue
        served += 1
        assert not held and not (want.damped and robot.nv > 5)
        got = ctrl.output_from_compiled(X, r)
        assert got.damped == want.damped
        assert got.damping == pytest.approx(want.damping, rel=1e-8, abs=1e-12)
        for name in ("tau", "X_dot", "e", "e_dot", "v_dot"):
            a, b = getattr(got, name), getattr(want, name)
            assert_close(a, b, atol=1e-9 * max(1.0, np.abs(b).max()), what=name)
        assert got.sigma_min == pytest.approx(want.sigma_min, rel=1e-10)
        assert got.manipulability == pytest.approx(want.manipulability, rel=1e-10)
        assert got.saturated == want.saturated
        v_dot = kernel.solve_reduced(
            *kernel.reduced_dynamics(q, v, w), kernel.input_torque(want.tau)
        )
        assert_close(yd[nq + 2 :], v_dot, atol=1e-8 * max(1.0, np.abs(v_dot).max()))
    assert served >= 10  # TIAGo: 17 of 40 (the rest damped or holding a joint)
    if robot.nv > 5:
        assert handed_back >= 5  # the held joints' states went to Python


@needs_compiled
def test_compiled_element_poses_are_the_python_ones_to_the_last_bit(any_robot, rng, monkeypatch):
    """The collision elements' world poses and the task position (the field's and the
    clearances' forward kinematics): compiled and in Python, the same bits, and the same
    ConfigurationError for a bad q."""
    from wmm.collision import RobotGeometry
    from wmm.errors import ConfigurationError

    robot = any_robot
    fast = RobotGeometry(robot)
    monkeypatch.setenv(compiled.ENV, "0")
    slow = RobotGeometry(robot)
    for _ in range(50):
        q = robot.random_configuration(rng)
        monkeypatch.setenv(compiled.ENV, "1")
        a = fast.element_poses_and_task(q)
        monkeypatch.setenv(compiled.ENV, "0")
        b = slow.element_poses_and_task(q)
        for x, y in zip(a, b, strict=True):
            assert np.array_equal(x, y)
    monkeypatch.setenv(compiled.ENV, "1")
    with pytest.raises(ConfigurationError, match="non-finite"):
        fast.element_poses_and_task(np.full(robot.nq, np.nan))
    # All rows in one call (the GA's clearances): the same bits as row by row.
    Q = np.array([robot.random_configuration(rng) for _ in range(7)])
    R, p = fast.element_poses_rows(Q)
    for i, q in enumerate(Q):
        R_i, p_i, _ = fast.element_poses_and_task(q)
        assert np.array_equal(R[i], R_i) and np.array_equal(p[i], p_i)
    monkeypatch.setenv(compiled.ENV, "0")
    R_py, p_py = slow.element_poses_rows(Q)
    assert np.array_equal(R, R_py) and np.array_equal(p, p_py)
    monkeypatch.setenv(compiled.ENV, "1")
    Q[3, 1] = np.inf
    with pytest.raises(ConfigurationError, match="row 3 of Q"):
        fast.element_poses_rows(Q)


@needs_compiled
def test_compiled_field_is_the_python_field(any_robot, rng, monkeypatch, tmp_path):
    """PotentialField.evaluate with wmm-accel's FieldKernel and in Python: the same terms to
    round-off, the same pairs; where the screen answered, the bodies' FCL placement deferred
    and, once read, the Python path's."""
    import trimesh

    from wmm.collision import Box, Cylinder, Mesh, RobotGeometry, Scene, Sphere
    from wmm.params import PotentialParams
    from wmm.planning import PotentialField

    robot = any_robot
    mesh = tmp_path / "block.stl"
    trimesh.creation.box(extents=(0.5, 0.3, 0.6)).export(mesh)
    obstacles = [
        Cylinder(1.5, 0.5, 0.4),
        Cylinder(-1.8, -0.4, 0.3, height=0.8),
        Sphere((0.3, 2.0, 0.6), 0.3),
        Box((0.2, -1.9, 0.4), (0.6, 0.4, 0.8), yaw=0.7),
        Mesh(str(mesh), position=(-1.2, 1.6, 0.3), yaw=-0.4),
    ]
    scene = Scene(obstacles)
    geometry = RobotGeometry(robot)
    field = PotentialField(robot, scene, geometry, PotentialParams(rho_0=0.8))
    screened = with_pairs = 0
    for i in range(60):
        q = robot.random_configuration(rng, platform_box=3.0)
        q[3:] = np.clip(q[3:], robot.arm_lower, robot.arm_upper)
        goal = rng.uniform(-4.0, 4.0, 5)
        goal[2] = rng.uniform(0.2, 1.2)
        X_q = geometry.element_poses_and_task(q)[2]
        plan = None if i % 3 == 0 else X_q + rng.normal(scale=0.05, size=5)
        offset = None if i % 4 == 0 else rng.normal(scale=0.5, size=2)
        rho_0 = None if i % 2 else 0.5
        monkeypatch.setenv(compiled.ENV, "1")
        before = scene.screened
        a = field.evaluate(q, goal, offset, X_plan=plan, rho_0=rho_0)
        skipped = scene.screened > before
        fast_t = geometry.element_translations.copy()
        if skipped:
            screened += 1
            assert a.distances.pairs == () and geometry._pending is not None
            fast_placed = geometry.element_placements()  # placed where it is read
        monkeypatch.setenv(compiled.ENV, "0")
        b = field.evaluate(q, goal, offset, X_plan=plan, rho_0=rho_0)
        assert_close(a.X, b.X, atol=1e-12, what="X")
        assert_close(fast_t, geometry.element_translations, atol=1e-12, what="placement")
        if skipped:
            assert_close(fast_placed, geometry.element_placements(), atol=1e-12, what="FCL")
        for name in ("U_att", "U_rep", "rho_rt", "ground_clearance"):
            x, y = getattr(a, name), getattr(b, name)
            assert_close(x, y, atol=1e-10 * max(1.0, abs(y)), what=name)
        for name in ("grad_att", "grad_rep"):
            x, y = getattr(a, name), getattr(b, name)
            assert_close(x, y, atol=1e-10 * max(1.0, np.abs(y).max()), what=name)
        assert a.ga_active == b.ga_active
        assert [(p.body_index, p.obstacle_index) for p in a.distances.pairs] == [
            (p.body_index, p.obstacle_index) for p in b.distances.pairs
        ]
        with_pairs += bool(b.distances.pairs)
    assert screened >= 5 and with_pairs >= 5, (screened, with_pairs)


@needs_compiled
def test_the_kernels_kept_terms_are_those_of_its_last_state(paper_robot, rng):
    """The kernel keeps the terms of its last state (a step's last stage, then the step
    end's control at the same y): asked again at that state it gives the same terms, and
    after another state or another configuration's kinematics (the element poses) it
    computes them anew."""
    from wmm.collision import RobotGeometry

    robot = paper_robot
    geometry = RobotGeometry(robot)
    kernel = compiled.build(robot)
    origins = np.tile(np.eye(4).ravel(), (len(geometry.elements), 1))
    kernel.set_elements(
        [int(e.frame_id) for e in geometry.elements], origins, [True] * len(origins)
    )
    states = [next(_states(robot, rng, 1)) for _ in range(3)]
    nq = robot.nq

    def terms(y):
        return kernel.terms(y[:nq], y[nq + 2 :], y[nq : nq + 2])

    first = terms(states[0])
    for other in (lambda: terms(states[1]),
                  lambda: kernel.element_poses(states[2][:nq], np.empty((len(origins), 9)),
                                               np.empty((len(origins), 3)), np.empty(5))):  # fmt: skip
        other()
        again = terms(states[0])
        for a, b in zip(first, again, strict=True):
            assert np.array_equal(a, b)
    assert all(np.array_equal(a, b) for a, b in zip(first, terms(states[0]), strict=True))


@needs_compiled
def test_compiled_ground_clearances_are_the_python_ones(any_robot, rng, monkeypatch):
    """The clearances' ground model at every sample in one compiled call: the Python
    path's numbers (to round-off), for the default bodies and a chosen set; a bad row is
    named as the Python path names it."""
    from wmm.collision import RobotGeometry, ground_clearances
    from wmm.errors import ConfigurationError

    robot = any_robot
    geometry = RobotGeometry(robot)
    Q = np.array([robot.random_configuration(rng) for _ in range(40)])
    some = np.zeros(geometry.n_bodies, dtype=bool)
    some[-2:] = True
    for bodies in (None, some):
        monkeypatch.setenv(compiled.ENV, "1")
        fast = ground_clearances(geometry, Q, bodies)
        monkeypatch.setenv(compiled.ENV, "0")
        slow = ground_clearances(geometry, Q, bodies)
        assert_close(fast, slow, atol=1e-12, what="ground clearance")
    monkeypatch.setenv(compiled.ENV, "1")
    Q[5, 0] = np.nan
    with pytest.raises(ConfigurationError, match="non-finite"):
        ground_clearances(geometry, Q)


@needs_compiled
def test_compiled_arm_manipulability_is_the_python_one(any_robot, rng, monkeypatch):
    """The planner's singularity trigger reads the arm's manipulability from the kernel's
    kinematics: the same measure as manipulability(arm_position_jacobian) to round-off, also
    near the singular set."""
    from wmm.model.measures import manipulability

    robot = any_robot
    kernel = compiled.arm_kernel(robot)
    assert kernel is compiled.arm_kernel(robot)  # one per robot
    err, w = np.empty(1), np.empty(1)
    for i in range(60):
        q = robot.random_configuration(rng)
        if i % 3 == 0:  # the arm stretched out: the paper's singular set
            q[3:] = 0.0
        kernel.kinematics(q.reshape(1, -1), np.zeros(3), err, w)
        want = manipulability(robot.arm_position_jacobian(q))
        assert_close(w[0], want, atol=1e-12 + 1e-9 * want, what="manipulability")
    monkeypatch.setenv(compiled.ENV, "0")
    assert compiled.arm_kernel(robot) is None


def test_wmm_run_says_why_the_python_path_ran(tmp_path, monkeypatch, capsys):
    """Without a usable compiled kernel (here: status() says it is not installed), `wmm run`
    ends with one line on stderr that says so and why; with WMM_COMPILED=0 (the user's own
    choice) or --quiet it says nothing."""
    from conftest import REPO

    from wmm.cli import main

    scene = tmp_path / "free.yaml"
    scene.write_text(
        f"robot:\n  urdf: {REPO / 'urdf' / 'wmm.urdf'}\nstart:\n  platform: [0.0, 0.0]\n"
        "  arm: [0.0, 0.3, -1.2]\ntarget:\n  ee: [2.0, 0.5, 0.6]\n"
    )
    why = "wmm-accel is not installed (python3 -m pip install ./accel, ...)"
    monkeypatch.setattr(compiled, "status", lambda: (False, why))
    argv = ["run", str(scene), "--out", str(tmp_path / "r"), "--duration", "0.2"]
    main(argv)
    err = capsys.readouterr().err
    assert f"note: the Python path ran (the same results, slower): {why}" in err
    main([*argv, "--quiet"])
    assert "the Python path ran" not in capsys.readouterr().err
    monkeypatch.setattr(compiled, "status", lambda: (False, f"the Python path ({compiled.ENV}=0)"))
    main(argv)
    assert "the Python path ran" not in capsys.readouterr().err
