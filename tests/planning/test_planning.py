"""The potential field (Eqs. 12-14) and the path generator (Eqs. 15-20)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import assert_close, fd_derivative

from wmm.collision import Box, Cylinder, RobotGeometry, Scene, Sphere
from wmm.errors import PlanningError
from wmm.params import PlannerParams, PotentialParams
from wmm.planning import (
    PathGenerator,
    PotentialField,
    attractive,
    attractive_eq13,
    repulsive,
)
from wmm.sim import run_kinematic

TABLE_III = [
    Cylinder(5.5, -1.0, 2.0),
    Cylinder(-3.0, 7.0, 3.0),
    Cylinder(5.5, 10.0, 2.0),
    Cylinder(16.0, 10.0, 3.0),
]


# ------------------------------------------------------------------ potentials
def test_vector_length_is_numpys_norm_to_the_last_bit(rng):
    from wmm.planning.potentials import vector_length

    for n in (2, 3, 5, 6):
        for scale in (1e-9, 1.0, 1e6):
            for _ in range(200):
                v = scale * rng.normal(size=8)
                for x in (v[:n], v[8 - n :], v[:n] - v[1 : n + 1]):
                    assert vector_length(x) == float(np.linalg.norm(x))
    assert vector_length(np.zeros(3)) == 0.0


def test_attractive_gradients_match_fd(rng):
    for m in (1.5, 2.0, 3.0):
        for _ in range(20):
            q, tar = rng.normal(size=3), rng.normal(size=3)
            g = attractive(q, tar, 0.7, m).grad
            fd = np.array(
                [
                    fd_derivative(
                        lambda e, i=i: attractive(q + e * np.eye(3)[i], tar, 0.7, m).value
                    )
                    for i in range(3)
                ]
            )
            assert_close(g, fd, atol=1e-8)


def test_eq13_temporary_term_only_within_D():
    q, tar, ga = np.zeros(2), np.array([10.0, 0.0]), np.array([0.0, 1.5])
    near = attractive_eq13(q, tar, 0.5, 2.0, ga, 10.0, 2.0, D=2.0)
    far = attractive_eq13(q, tar, 0.5, 2.0, ga, 10.0, 2.0, D=1.0)
    assert near.value == pytest.approx(0.25 * 100 + 5.0 * 1.5**2)
    assert far.value == pytest.approx(0.25 * 100)
    assert_close(near.grad, [-5.0, -15.0], atol=1e-12)


def test_repulsive_matches_fd_and_is_zero_beyond_rho0():
    eta, rho0 = 0.8, 1.0
    for n in (0.0, 2.0):
        for rho in (0.2, 0.5, 0.9):
            for rt in (0.5, 3.0):
                t = repulsive(rho, rt, eta, rho0, n)
                assert t.d_rho == pytest.approx(
                    fd_derivative(lambda e: repulsive(rho + e, rt, eta, rho0, n).value, h=1e-5),
                    rel=1e-7,
                )
                assert t.d_rho_rt == pytest.approx(
                    fd_derivative(lambda e: repulsive(rho, rt + e, eta, rho0, n).value, h=1e-5),
                    rel=1e-7,
                    abs=1e-12,
                )
    assert repulsive(1.0001, 2.0, eta, rho0, 2.0) == (0.0, 0.0, 0.0)
    # Eq. (14) corrected: the potential acts for 0 < rho <= rho_0 (ERRATA item 1).
    assert repulsive(0.99, 2.0, eta, rho0, 2.0).value > 0.0
    # Ge & Cui: the factor rho_RT^n vanishes at the target.
    assert repulsive(0.3, 0.0, eta, rho0, 2.0).value == 0.0
    assert repulsive(0.3, 0.0, eta, rho0, 0.0).value > 0.0


# ----------------------------------------------------------------------- field
@pytest.fixture(scope="module")
def near_obstacles(paper_robot):
    """The paper's robot next to a cylinder, a box and a column, all within rho_0."""
    obstacles = [
        Cylinder(0.9, 0.9, 0.3),
        Box((0.0, -0.85, 0.5), (2.0, 0.3, 1.0)),
        Cylinder(-1.0, 0.2, 0.3),
    ]
    return PotentialField(paper_robot, Scene(obstacles), RobotGeometry(paper_robot))


def _fd_gradient(field, q, goal, ga_offset, X_plan, h):
    return np.array(
        [
            fd_derivative(
                lambda e, i=i: field.potential(q, goal, ga_offset, X_plan + e * np.eye(5)[i]), h=h
            )
            for i in range(5)
        ]
    )


Q_NEAR = np.array([0.0, 0.0, 0.4, 0.1, 0.3, -1.2])
GOAL_NEAR = np.array([3.0, 2.0, 0.8, 2.5, 1.6])


@pytest.mark.parametrize("repulsion", ["ge_cui", "classic"])
def test_field_gradient_matches_fd_exact_distances(paper_robot, rng, repulsion):
    """With sphere obstacles every pair has FCL's closed-form distance (sphere-box,
    sphere-cylinder, sphere-sphere): the task gradient of Eq. (12) equals finite differences of
    the distances of the bodies translated with their points, to 1e-6 relative."""
    spheres = [
        Sphere((1.2, 0.8, 0.4), 0.25),
        Sphere((0.0, -1.0, 0.3), 0.25),
        Sphere((-1.0, 0.1, 0.6), 0.25),
    ]
    field = PotentialField(
        paper_robot,
        Scene(spheres),
        RobotGeometry(paper_robot),
        PotentialParams(repulsion=repulsion),
    )
    X0 = paper_robot.task_position(Q_NEAR)
    ga_offset = np.array([-0.5, -0.4])
    pairs = 0
    for _ in range(8):
        X_plan = X0 + 0.05 * rng.normal(size=5)
        ev = field.evaluate(Q_NEAR, GOAL_NEAR, ga_offset, X_plan)
        assert ev.ga_active
        pairs += len(ev.distances.pairs)
        fd = _fd_gradient(field, Q_NEAR, GOAL_NEAR, ga_offset, X_plan, h=1e-4)
        assert_close(ev.grad, fd, atol=1e-6 * np.abs(fd).max(), what=f"grad U ({repulsion})")
    assert pairs > 40


def test_field_gradient_with_gjk_pairs(paper_robot, near_obstacles, rng):
    """Cylinders and boxes go through GJK, whose nearest points between curved or flat faces
    (hence the normals) are accurate to ~1e-2 where the distance is accurate to 1e-6 m: the
    gradient then matches finite differences to 0.5 % of its largest component."""
    X0 = paper_robot.task_position(Q_NEAR)
    ga_offset = np.array([-0.5, -0.4])
    for _ in range(8):
        X_plan = X0 + 0.05 * rng.normal(size=5)
        ev = near_obstacles.evaluate(Q_NEAR, GOAL_NEAR, ga_offset, X_plan)
        assert ev.distances.pairs
        fd = _fd_gradient(near_obstacles, Q_NEAR, GOAL_NEAR, ga_offset, X_plan, h=1e-3)
        assert_close(ev.grad, fd, atol=5e-3 * np.abs(fd).max(), what="grad U (GJK pairs)")


def test_attachment_weights(paper_robot, near_obstacles):
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    w = dict(
        zip(near_obstacles.geometry.body_names, near_obstacles.attachment_weights(q), strict=True)
    )
    assert w["base_link"] == 0.0 and w["wheel_left_link"] == 0.0
    assert w["ee_link"] == pytest.approx(1.0)
    assert 0.2 < w["link_2"] < 0.8 and w["link_1"] < 0.05


def test_bad_goal(near_obstacles, paper_robot):
    with pytest.raises(PlanningError, match="goal must be 5 finite numbers"):
        near_obstacles.evaluate(paper_robot.neutral_configuration(), np.zeros(3))


# -------------------------------------------------------------------- planner
def _planner(robot, obstacles, goal, X_start, phi, ga_offset, potential=None, params=None):
    field = PotentialField(
        robot, Scene(obstacles), RobotGeometry(robot), potential or PotentialParams()
    )
    return PathGenerator(field, goal, X_start, phi, params or PlannerParams(), ga_offset=ga_offset)


Q_START = np.array([-2.2, -4.5, 0.0, 0.0, -np.arcsin(0.1), -np.pi + 2 * np.arcsin(0.1)])


@pytest.fixture(scope="module")
def paper_plan(paper_robot):
    """The paper's scenario, planned kinematically (an ideal tracker instead of the dynamics),
    with the GA at the start and during the motion, as in Section 3. The platform target is the
    GA's placement for the target (test_redundancy.py checks that placement)."""
    from wmm.redundancy import RedundancyResolver

    goal = np.array([6.5, 14.0, 0.7, 6.108, 13.949])
    scene, geometry = Scene(TABLE_III), RobotGeometry(paper_robot)
    ga = RedundancyResolver(
        paper_robot, clearance=lambda Q: scene.clearances(geometry, Q, max_distance=1.1)
    )
    field = PotentialField(paper_robot, scene, geometry)
    planner = PathGenerator(
        field,
        goal,
        np.array([-2.0, -4.0, 0.5, -2.0, -4.0]),
        np.pi / 2,
        solver=lambda q, x, travel=None: ga.solve(q, x, travel=travel),
    )
    return planner, run_kinematic(planner, Q_START, duration=100.0, dt=0.01)


def test_paper_scenario_is_planned_around_the_obstacles(paper_robot, paper_plan):
    planner, run = paper_plan
    assert run.goal_reached, run.reason
    assert np.linalg.norm(run.X[-1, :3] - [6.5, 14.0, 0.7]) < 0.02
    assert run.t[-1] < 100.0
    scene, geom = planner.field.scene, planner.field.geometry
    clearance = scene.clearances(geom, run.q[::10])
    assert clearance.min() > 0.5, clearance.min()
    # The path goes around obstacle 3, which the straight line from start to target crosses.
    d3 = np.linalg.norm(run.X[:, 3:] - [5.5, 10.0], axis=1)
    assert d3.min() > 2.0
    # The desired heading follows Eq. (5) along the planned platform path: on central
    # differences of (x_cd, y_cd, phi_d), d phi' = y' cos phi - x' sin phi up to the
    # discretisation (measured: at most 2.3e-5 m/s at a speed of 0.4 m/s, and the turn
    # rate within 0.05 % where it exceeds 0.2 rad/s; with 1.1 d it is 9 % off).
    rec = planner.record()
    phi = np.interp(run.t, rec.t, np.unwrap(rec.phi_d))
    dt = run.t[1] - run.t[0]
    dx, dy = (run.X_d[2:, 3:] - run.X_d[:-2, 3:]).T / (2 * dt)
    dphi = (phi[2:] - phi[:-2]) / (2 * dt)
    lateral = dy * np.cos(phi[1:-1]) - dx * np.sin(phi[1:-1])
    d = planner.robot.offset
    assert np.abs(lateral - d * dphi).max() < 1e-4, np.abs(lateral - d * dphi).max()
    turning = np.abs(dphi) > 0.2
    assert turning.sum() > 100  # the path turns: the check has something to check
    assert np.abs(lateral[turning] / (d * dphi[turning]) - 1.0).max() < 0.01


def test_planner_record_is_the_log_as_data(paper_plan):
    """record() copies the log into read-only arrays, one row per planning update, with the
    GA's runs and the outcome."""
    planner, run = paper_plan
    rec, lg = planner.record(), planner.log
    n = len(lg.t)
    assert n > 1000 and rec.t.shape == (n,) and np.all(np.diff(rec.t) > 0)
    for name in ("Z_p", "command", "grad_att", "grad_rep"):
        value = getattr(rec, name)
        assert value.shape == (n, 5) and not value.flags.writeable, name
        assert np.array_equal(value, np.array(getattr(lg, name))), name
    for name in ("alpha", "clearance", "phi_d"):
        assert np.array_equal(getattr(rec, name), np.array(getattr(lg, name))), name
    assert rec.ga_events == tuple(lg.ga_events) and rec.ga_events[0].trigger == "start"
    assert rec.goal_reached and run.goal_reached and rec.stall is None
    # The planner's point ends at the goal, moved with the speed-limited command.
    assert np.linalg.norm(rec.Z_p[-1, :3] - planner.goal[:3]) < 0.02
    assert np.linalg.norm(rec.command[:, :3], axis=1).max() <= planner.params.speed_ee + 1e-12


def test_an_empty_planner_record(paper_robot):
    field = PotentialField(paper_robot, Scene([]), RobotGeometry(paper_robot))
    X0 = paper_robot.task_position(Q_START)
    rec = PathGenerator(field, X0, X0, 0.0).record()
    assert rec.t.shape == (0,) and rec.Z_p.shape == (0, 5) and rec.ga_events == ()
    assert not rec.goal_reached and rec.stall is None


def test_gnron_ge_cui_reaches_classic_does_not(paper_robot):
    """A target 0.4 m from an obstacle: reachable with Eq. (14)'s rho_RT^n, not with n = 0."""
    obstacles = [Cylinder(4.0, 0.75, 0.3)]
    goal = np.array([4.0, 0.0, 0.6, 3.4, 0.0])
    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    X0 = paper_robot.task_position(q0)
    runs = {}
    for repulsion in ("ge_cui", "classic"):
        planner = _planner(
            paper_robot,
            obstacles,
            goal,
            X0,
            0.0,
            goal[3:] - goal[:2],
            PotentialParams(repulsion=repulsion),
        )
        runs[repulsion] = run_kinematic(planner, q0, duration=60.0, dt=0.01)
    assert runs["ge_cui"].goal_reached, runs["ge_cui"].reason
    classic = runs["classic"]
    assert not classic.goal_reached
    assert np.linalg.norm(classic.X[-1, :3] - goal[:3]) > 0.05
    assert "planner stalled" in classic.reason


def test_u_shaped_obstacle_ends_in_a_stall_report(paper_robot):
    """A U open towards the robot, the target behind its base: a local minimum, reported."""
    u_shape = [
        Box((3.0, 0.0, 1.0), (0.3, 4.0, 2.0)),  # base, between the robot and the target
        Box((1.5, 1.85, 1.0), (3.0, 0.3, 2.0)),  # arms, towards the robot
        Box((1.5, -1.85, 1.0), (3.0, 0.3, 2.0)),
    ]
    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    X0 = paper_robot.task_position(q0)
    goal = np.array([6.0, 0.0, 0.6, 5.4, 0.0])
    planner = _planner(paper_robot, u_shape, goal, X0, 0.0, goal[3:] - goal[:2])
    run = run_kinematic(planner, q0, duration=60.0, dt=0.01)
    assert run.status == "stopped" and not run.goal_reached
    assert (
        "planner stalled" in run.reason
        and "attractive force" in run.reason
        and "repulsive force" in run.reason
    )
    report = planner.stall
    assert report is not None and report.kind in ("local minimum", "no progress")
    assert planner.record().stall is report and not planner.record().goal_reached
    assert report.t < 60.0 and report.distance_to_goal > 2.0
    assert report.nearest_obstacle == 0  # the base of the U
    assert np.linalg.norm(report.attractive_force) > 0.1
    # Stopped short of the U's base, outside the obstacles.
    assert run.X[-1, 0] < 3.0 and run.clearance.min() > 0.0


def test_ground_repulsion_gradient_and_effect(paper_robot, rng):
    """The ground acts on the arm's bodies like an obstacle: its gradient (exact distances)
    matches finite differences and pushes z_e up; the platform is not repelled by it."""
    field = PotentialField(paper_robot, Scene([]), RobotGeometry(paper_robot))
    q = np.array([0.0, 0.0, 0.0, 0.0, -0.35, -0.2])  # the end-effector low, near the floor
    X = paper_robot.task_position(q)
    assert 0.0 < X[2] - 0.04 < field.params.ground_rho_0  # the ee sphere within rho_0 of the ground
    goal = X + np.array([2.0, 1.0, 0.3, 2.0, 1.0])
    for _ in range(5):
        X_plan = X + 0.01 * rng.normal(size=5)
        ev = field.evaluate(q, goal, None, X_plan)
        assert 0.0 < ev.ground_clearance < field.params.ground_rho_0
        fd = _fd_gradient(field, q, goal, None, X_plan, h=1e-5)
        assert_close(ev.grad, fd, atol=1e-6 * np.abs(fd).max(), what="grad U with the ground")
        assert ev.grad_rep[2] < 0.0  # -grad: a push upwards
    off = PotentialField(
        paper_robot, Scene([]), RobotGeometry(paper_robot), PotentialParams(ground_rho_0=0.0)
    )
    assert off.evaluate(q, goal).U_rep == 0.0


# ------------------------------------------------------------------ GA wiring
class _StubGA:
    """A solver that records its calls and returns a fixed answer."""

    def __init__(self, success, q):
        self.calls, self.success, self.q = [], success, np.array(q, dtype=float)

    def __call__(self, q, x, travel=None):
        from types import SimpleNamespace

        self.calls.append(np.array(x, dtype=float))
        return SimpleNamespace(
            success=self.success, q_ga=self.q[:2], q=self.q, reason="stub", wall_time=0.0
        )


def _free_planner(robot, solver, goal, X_start, phi_start=0.0, **params):
    geometry = RobotGeometry(robot)
    field = PotentialField(robot, Scene([]), geometry)
    return PathGenerator(field, goal, X_start, phi_start, PlannerParams(**params), solver=solver)


def test_ga_calls_back_off_while_the_trigger_persists(paper_robot):
    """Held at a nearly stretched posture (a singularity) that a failing GA cannot cure,
    the planner calls the GA at the start, then after 2, 4, 8 s (ga_cooldown doubling)."""
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.3, 1e-3])  # theta_3 ~ 0: stretched arm
    X0 = paper_robot.task_position(q)
    stub = _StubGA(False, q)
    planner = _free_planner(
        paper_robot, stub, X0 + np.array([8.0, 0.0, 0.0, 8.0, 0.0]), X0, stall_window=60.0
    )
    for k in range(1601):  # 16 s at 100 Hz, the robot held still
        planner(0.01 * k, q)
    times = [e.t for e in planner.log.ga_events]
    assert [e.trigger for e in planner.log.ga_events] == ["start"] + ["singularity"] * 3
    assert_close(np.array(times), np.array([0.0, 2.0, 6.0, 14.0]), atol=0.011, what="GA times")


def test_temporary_offset_is_the_ga_one_then_the_goal_one(paper_robot):
    """delta = q_GA - z_e,xy stays the GA's (world-fixed) while the planned heading turns,
    and becomes the goal's own offset within D of the end-effector target."""
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    X0 = paper_robot.task_position(q)
    q_ga = q.copy()
    q_ga[:2] = X0[:2] + np.array([-0.4, -0.2])
    goal = X0 + np.array([0.0, 6.0, 0.0, 0.3, 6.0])  # to the left: the heading turns
    planner = _free_planner(paper_robot, _StubGA(True, q_ga), goal, X0, phi_start=0.0)
    planner(0.0, q)
    for k in range(1, 301):  # 3 s
        planner(0.01 * k, q)
    assert abs(planner.heading) > 0.3, f"the planned heading did not turn ({planner.heading:.3f})"
    assert_close(planner.temporary_offset(X0), np.array([-0.4, -0.2]), atol=1e-12)
    near = goal.copy()
    near[:3] -= [0.0, 0.5 * planner.field.params.D, 0.0]
    assert_close(
        planner.temporary_offset(near), goal[3:] - goal[:2], atol=1e-12, what="goal offset"
    )


def test_advance_moves_the_filter_as_calls_at_those_times_do(paper_robot):
    """Driven at 1 kHz, a planner whose ticks between updates go through ``advance`` gives, at
    every tick it is called, the same reference to the last bit as one called at every tick;
    a tick with an update due is refused."""
    q = np.array([0.0, 0.0, 0.3, 0.0, 0.3, -1.2])
    X0 = paper_robot.task_position(q)
    goal = X0 + np.array([3.0, 1.0, 0.1, 3.0, 1.0])
    every, lazy = (_free_planner(paper_robot, None, goal, X0, 0.3) for _ in range(2))
    ticks = [k * 1e-3 for k in range(2001)]
    pending, checked = [], 0
    for t in ticks:
        ref = every(t, q)
        if t < lazy.state_free_until():
            pending.append(t)
            continue
        lazy.advance(pending)
        pending = []
        other = lazy(t, q)
        for a, b in zip(ref, other, strict=True):
            assert np.array_equal(a, b), t
        checked += 1
    assert checked == 201  # the updates at 100 Hz: 1,800 ticks went through advance
    assert every._state.phi_d == lazy._state.phi_d
    with pytest.raises(PlanningError, match="needs a planning update"):
        lazy.advance([ticks[-1] + 0.011])
    lazy.advance([])  # nothing to do
