"""The genetic algorithm of Section 3 (items I-IV): reaches, avoids singularities, keeps a good
posture, is seeded, fails clearly."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import assert_close

from wmm.errors import RedundancyError
from wmm.params import GAParams
from wmm.redundancy import RedundancyResolver

#: The paper's start (ERRATA item 5): platform at (-2.2, -4.5), phi = 0, end-effector at
#: (-2.2, -4.5, 0.4), i.e. on the joint-1 axis: th2 = -asin 0.1, th3 = -pi + 2 asin 0.1.
Q_START = np.array([-2.2, -4.5, 0.0, 0.0, -np.arcsin(0.1), -np.pi + 2 * np.arcsin(0.1)])
DESIRED_START = np.array([-2.0, -4.0, 0.5])
TARGET = np.array([6.5, 14.0, 0.7])


@pytest.fixture(scope="module")
def resolver(paper_robot):
    return RedundancyResolver(paper_robot)


def _check_solution(robot, res, target, params):
    assert res.success, res.reason
    assert np.linalg.norm(robot.ee_position(res.q) - target) <= params.ee_tolerance
    w = np.prod(np.linalg.svd(robot.arm_position_jacobian(res.q), compute_uv=False))
    assert w >= params.manipulability_threshold
    assert res.manipulability == pytest.approx(w, rel=1e-9)
    assert np.all(res.q[3:] >= robot.arm_lower - 1e-12) and np.all(
        res.q[3:] <= robot.arm_upper + 1e-12
    )


def test_start_is_singular(paper_robot):
    assert_close(paper_robot.ee_position(Q_START), [-2.2, -4.5, 0.4], atol=1e-12)
    assert (
        np.prod(np.linalg.svd(paper_robot.arm_position_jacobian(Q_START), compute_uv=False)) < 1e-12
    )


@pytest.mark.parametrize("target", [DESIRED_START, TARGET], ids=["desired_start", "target"])
def test_reaches_target_away_from_singularity(paper_robot, resolver, target):
    res = resolver.solve(Q_START, target)
    _check_solution(paper_robot, res, target, resolver.params)
    # The platform left the end-effector's vertical (what makes the posture regular).
    assert np.linalg.norm(res.q_ga - target[:2]) > 0.2
    assert res.generations <= resolver.params.max_generations and res.evaluations > 0
    assert len(res.pareto_F) == len(res.pareto_G) == len(res.pareto_X) >= 1
    assert np.all(res.pareto_G <= 0.0)


def test_well_conditioned_posture_is_kept(paper_robot, resolver):
    """Item III: a posture that satisfies the constraints gives zero displacement."""
    q = np.array([1.0, 2.0, 0.3, 0.2, 0.3, -1.2])
    res = resolver.solve(q, paper_robot.ee_position(q))
    assert res.success
    assert_close(res.displacement, np.zeros(6), atol=1e-12, what="displacement")
    assert_close(res.q, q, atol=1e-12)
    assert "no displacement" in res.reason


def test_same_seed_same_result_other_seed_also_feasible(paper_robot, resolver):
    a = resolver.solve(Q_START, DESIRED_START, seed=3)
    b = resolver.solve(Q_START, DESIRED_START, seed=3)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.pareto_F, b.pareto_F)
    c = resolver.solve(Q_START, DESIRED_START, seed=4)
    _check_solution(paper_robot, c, DESIRED_START, resolver.params)


def test_warm_start_uses_previous_solution(paper_robot, resolver):
    cold = resolver.solve(Q_START, TARGET)
    warm = resolver.solve(Q_START, TARGET, previous=cold)
    _check_solution(paper_robot, warm, TARGET, resolver.params)
    # Seeded with the previous optimum, the warm run cannot end worse on both objectives.
    assert (
        warm.objectives[0] <= cold.objectives[0] + 1e-9
        or warm.objectives[1] <= cold.objectives[1] + 1e-9
    )


def test_unreachable_target_fails_within_budget(paper_robot):
    params = GAParams(max_generations=15)
    res = RedundancyResolver(paper_robot, params).solve(Q_START, np.array([0.0, 0.0, 3.0]))
    assert not res.success
    assert "end-effector error" in res.reason and "target out of reach" in res.reason
    assert res.generations <= 15


def test_tiago(tiago):
    q = tiago.neutral_configuration()
    q[3:] = 0.5 * (tiago.arm_lower + tiago.arm_upper)
    target = np.array([1.5, 0.5, 0.9])
    params = GAParams(manipulability_threshold=0.01)
    res = RedundancyResolver(tiago, params).solve(q, target)
    _check_solution(tiago, res, target, params)


def test_bad_target(paper_robot, resolver):
    with pytest.raises(RedundancyError, match="target must be 3 finite numbers"):
        resolver.solve(Q_START, np.array([1.0, np.nan, 0.0]))
