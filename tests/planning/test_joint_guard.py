"""Joint limits on the planned motion of the paper's robot (wmm.planning.limits): the guard leaves a command alone away from the limits, bounds the rate towards a
limit as its damper says, and holds a joint that the planned motion would take past its
limit, where the unguarded planner takes it through."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm.collision import RobotGeometry, Scene
from wmm.params import PlannerParams, PotentialParams
from wmm.planning import PathGenerator, PotentialField
from wmm.planning.limits import LimitGuard
from wmm.sim import run_kinematic

ZONE, STOP, RATE = 0.05, 0.01, 0.5


def _guard(robot) -> LimitGuard:
    return LimitGuard(robot, ZONE, STOP, RATE, sigma_threshold=0.01)


def test_away_from_the_limits_the_command_is_the_same_object(paper_robot):
    q = np.array([0.0, 0.0, 0.3, 0.2, 0.6, -1.1])
    Z = paper_robot.task_position(q)
    u = np.array([0.3, -0.1, 0.05, 0.25, -0.12])
    res = _guard(paper_robot)(q, Z, u)
    assert res.command is u and not res.held and not res.near.any()
    np.testing.assert_allclose(res.predicted, q[3:], atol=1e-12)


def test_the_predicted_joints_are_those_at_the_planners_point(paper_robot):
    """theta(q) + [J^-1]_arm (Z_p - X(q)) against the joints of the configuration at Z_p: the
    error is second order in the move (a tenth of the move, a hundredth of the error)."""
    rng = np.random.default_rng(3)
    guard = _guard(paper_robot)
    for _ in range(5):
        q = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-3, 3), *rng.uniform(-1, 1, 3)])
        q[5] = -abs(q[5]) - 0.4  # away from the stretched arm
        v = rng.normal(size=5)
        errors = []
        for h in (1e-3, 1e-4):
            q2 = q + paper_robot.velocity_map(q) @ (h * v)
            pred = guard(q, paper_robot.task_position(q2), np.zeros(5)).predicted
            errors.append(float(np.abs(pred - q2[3:]).max()))
        assert errors[0] < 1e-3 * 0.2 and errors[1] < errors[0] / 30, errors


def test_the_rate_towards_a_limit_is_bounded_and_the_rest_kept(paper_robot):
    """joint_2 0.03 rad from its upper limit, a command that turns it up at 0.3 rad/s: the
    bounded command turns it no faster than the damper allows, and it is the nearest
    such command (what is taken away is along the bounded row only)."""
    robot = paper_robot
    q = np.array([0.0, 0.0, 0.0, 0.2, math.pi / 2 - 0.03, -1.4])
    Z = robot.task_position(q)
    guard = _guard(robot)
    A = np.linalg.inv(robot.task_jacobian(q))[2:]
    row = A[1]
    u = 0.3 * row / (row @ row) + np.array([0.05, 0.1, 0.0, 0.05, 0.1])
    res = guard(q, Z, u)
    bound = RATE * (0.03 - STOP) / (ZONE - STOP)
    assert res.held and res.near[1] and not res.near[[0, 2]].any()
    assert row @ res.command == pytest.approx(bound, abs=1e-9)
    removed = u - res.command
    cross = removed - (removed @ row) / (row @ row) * row
    assert np.linalg.norm(cross) < 1e-9 * np.linalg.norm(removed)
    # A command away from the limit is left alone.
    away = -u
    assert guard(q, Z, away).command is away


def _reach_too_close(robot, guard: bool):
    """The platform's target 0.2 m from the end-effector's, 1.2 m high: the arm would have to
    lean back past joint_2's limit (pi/2) to reach it. No GA, no obstacles."""
    goal = np.array([3.0, 0.0, 1.2, 2.8, 0.0])
    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    X0 = robot.task_position(q0)
    field = PotentialField(robot, Scene([]), RobotGeometry(robot), PotentialParams())
    planner = PathGenerator(
        field,
        goal,
        X0,
        0.0,
        PlannerParams(guide="none"),
        ga_offset=goal[3:] - goal[:2],
        guard=_guard(robot) if guard else None,
    )
    return run_kinematic(planner, q0, duration=30.0, dt=0.01)


def test_the_guard_holds_a_joint_the_plan_would_take_past_its_limit(paper_robot):
    free = _reach_too_close(paper_robot, guard=False)
    held = _reach_too_close(paper_robot, guard=True)
    hi = paper_robot.arm_upper[1]
    assert free.q[:, 4].max() > hi + 0.2  # measured: 0.47 rad past (the goal is reached)
    assert held.q[:, 4].max() <= hi - STOP + 5e-3  # held at the damper's stop
    assert not held.goal_reached  # the plan asks for what the limits forbid


# ---------------------------------------------------------------- the singularity damper
S_ZONE, S_STOP, S_RATE, PERIOD = 0.05, 0.03, 0.05, 0.01


def _singular_guard(robot) -> LimitGuard:
    return LimitGuard(robot, ZONE, STOP, RATE, 0.01, S_ZONE, S_STOP, S_RATE, PERIOD)


def _w(robot, q) -> float:
    from wmm.model.measures import manipulability

    return manipulability(robot.arm_position_jacobian(q))


def test_the_manipulability_gradient_is_its_derivative(paper_robot):
    """Taylor: w(q + eps d) - w(q) - eps g.d falls as eps^2 (a tenth of eps, a hundredth)."""
    guard = _singular_guard(paper_robot)
    rng = np.random.default_rng(5)
    for _ in range(4):
        q = np.array([*rng.uniform(-2, 2, 3), *rng.uniform(-1.2, 1.2, 2), -rng.uniform(0.2, 2.5)])
        w, g = guard.manipulability_gradient(q)
        assert w == pytest.approx(_w(paper_robot, q), abs=1e-15)
        d = np.zeros(6)
        d[3:] = rng.normal(size=3)
        rest = []
        for eps in (1e-2, 1e-3):
            rest.append(abs(_w(paper_robot, q + eps * d) - w - eps * (g @ d[3:])))
        assert rest[1] < rest[0] / 50, rest


def test_the_configuration_at_the_planners_point_reaches_it(paper_robot):
    """Newton's steps from the first-order joints: the task position of the predicted
    configuration is the planner's point to far better than the first-order step's."""
    robot, guard = paper_robot, _singular_guard(paper_robot)
    q = np.array([0.0, 0.0, 0.2, 0.1, 0.4, -0.5])
    X = robot.task_position(q)
    Z = X + np.array([0.018, -0.006, 0.015, -0.015, 0.009])  # a planner's lead
    A = np.linalg.inv(robot.task_jacobian(q))
    first = q + robot.velocity_map(q) @ (A @ (Z - X))
    q_hat = guard.configuration_at(q, Z, first[3:])
    newton = np.abs(robot.task_position(q_hat) - Z).max()
    assert newton < 0.05 * np.abs(robot.task_position(first) - Z).max()  # measured: 0.023
    # A step that would take the prediction away (here: none to take) is not taken.
    assert np.array_equal(guard.configuration_at(q, X, q[3:]), q)


def test_far_from_a_singularity_the_command_is_the_same_object(paper_robot):
    q = np.array([0.0, 0.0, 0.3, 0.2, 0.6, -1.1])
    u = np.array([0.3, -0.1, 0.05, 0.25, -0.12])
    res = _singular_guard(paper_robot)(q, paper_robot.task_position(q), u)
    assert res.command is u and not res.held
    assert res.manipulability == pytest.approx(_w(paper_robot, q), abs=1e-12)


def test_inside_the_zone_the_fall_is_bounded_and_the_rest_kept(paper_robot):
    """The arm nearly stretched (w between the stop and the zone's edge), a command that
    stretches it: the bounded command lowers w no faster than the damper allows, it is the
    nearest such command, and a command that bends the arm is left alone."""
    robot, guard = paper_robot, _singular_guard(paper_robot)
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.5, -0.17])
    w, g_theta = guard.manipulability_gradient(q)
    assert S_STOP < w < S_ZONE
    row = g_theta @ np.linalg.inv(robot.task_jacobian(q))[2:]  # dw/dX
    u = -0.2 * row / np.linalg.norm(row) + np.array([0.02, 0.0, 0.0, 0.03, 0.0])
    res = guard(q, robot.task_position(q), u)
    bound = S_RATE * (w - S_STOP) / (S_ZONE - S_STOP)
    assert res.held and -(row @ res.command) == pytest.approx(bound, rel=1e-6)
    removed = u - res.command
    cross = removed - (removed @ row) / (row @ row) * row
    assert np.linalg.norm(cross) < 1e-6 * np.linalg.norm(removed)
    away = -u
    assert guard(q, robot.task_position(q), away).command is away


def _reach_too_far(robot, singular: bool):
    """The platform's target 0.9 m behind the end-effector's, 1 m high: farther than the arm
    reaches, so the plan stretches the arm into its singularity (no GA, no obstacles)."""
    goal = np.array([3.0, 0.0, 1.0, 2.1, 0.0])
    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    field = PotentialField(robot, Scene([]), RobotGeometry(robot), PotentialParams())
    guard = _singular_guard(robot) if singular else _guard(robot)
    planner = PathGenerator(
        field,
        goal,
        robot.task_position(q0),
        0.0,
        PlannerParams(guide="none"),
        ga_offset=goal[3:] - goal[:2],
        guard=guard,
    )
    run = run_kinematic(planner, q0, duration=12.0, dt=0.01)
    return np.array([_w(robot, q) for q in run.q])


def test_the_singularity_damper_keeps_the_planned_motion_off_the_stretched_arm(paper_robot):
    free = _reach_too_far(paper_robot, singular=False)
    held = _reach_too_far(paper_robot, singular=True)
    assert free.min() < 1e-3  # measured: 2.9e-6 (the arm passes through its singularity)
    assert held.min() > S_STOP - 2e-3  # measured: 0.0300 (held at the damper's stop)


def test_the_singularity_dampers_stop_must_be_inside_its_zone():
    from wmm.errors import WmmError

    with pytest.raises(WmmError, match="singular_stop"):
        PlannerParams(singular_zone=0.05, singular_stop=0.05)


def test_the_guards_inverse_is_the_jacobians(paper_robot):
    """At random configurations (a third of them beside the stretched arm), the guard's
    J^-1: undamped, J^-1 J = I (the inverse of the Jacobian, not of another matrix); damped
    below the threshold, its largest singular value at most 1/sigma_threshold (the variable
    damping bounds the joint rates a task step asks for)."""
    robot = paper_robot
    rng = np.random.default_rng(11)
    thr = 0.03  # [m/rad]: below it at about a third of the 60 configurations (damped)
    guard = LimitGuard(robot, ZONE, STOP, RATE, thr, S_ZONE, S_STOP, S_RATE, PERIOD)
    damped = 0
    for i in range(60):
        arm = [rng.uniform(-2.5, 2.5), rng.uniform(-1.4, 1.4), -rng.uniform(0.3, 2.5)]
        if i % 3 == 0:
            arm[2] = -rng.uniform(0.0, 0.08)  # beside the stretched arm
        q = np.array([*rng.uniform(-3, 3, 2), rng.uniform(-3, 3), *arm])
        guard._known.clear()
        X, inverse = guard._terms(q)
        np.testing.assert_allclose(X, robot.task_position(q), rtol=0, atol=1e-14)
        J = robot.task_jacobian(q)
        s = np.linalg.svd(J, compute_uv=False)
        if s[-1] >= thr:
            np.testing.assert_allclose(inverse @ J, np.eye(5), atol=1e-9)
        else:
            damped += 1
            assert np.linalg.norm(inverse, 2) <= (1.0 + 1e-9) / thr
    assert 5 <= damped <= 55, damped


@pytest.mark.parametrize(
    "lead, taken",
    [
        ([0.015, 0.0, 0.0, -0.01, 0.0], 0),  # the first Newton step goes across: rejected
        ([0.02, 0.0, 0.0, 0.0, 0.0], 1),  # the first taken, the second rejected
    ],
)
def test_a_newton_step_that_overshoots_is_not_taken(paper_robot, lead, taken):
    """Beside the stretched arm (theta_3 = -0.01) a step of the configuration's Newton
    iteration can take X(q) farther from the planner's point: such a step is not taken, on
    both paths (found with the review's grid of leads; the two paths agree to 1e-15 there).
    The steps taken are counted by comparing the result with NEWTON_STEPS = 0, 1, 2."""
    robot = paper_robot
    guard = LimitGuard(robot, ZONE, STOP, RATE, 0.03, S_ZONE, S_STOP, S_RATE, PERIOD)
    q = np.array([0.0, 0.0, 0.0, 0.0, -0.6, -0.01])
    Z = robot.task_position(q) + np.array(lead)
    X, inverse = guard._terms(q)
    first = q[3:] + inverse[2:] @ (Z - X)
    results = []
    for steps in (0, 1, 2):
        guard.NEWTON_STEPS = steps
        guard._known.clear()
        results.append(guard.configuration_at(q, Z, first))
    assert np.array_equal(results[2], results[taken])  # no step after the rejected one
    if taken:
        assert not np.array_equal(results[1], results[0])
    from wmm.errors import ConfigurationError

    with pytest.raises(ConfigurationError, match="first"):
        guard.configuration_at(q, Z, first[:1])  # a wrong shape is named, on both paths
