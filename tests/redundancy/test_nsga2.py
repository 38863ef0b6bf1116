"""The GA is pymoo's NSGA-II: stepped through ask-and-tell it gives what pymoo's own
``minimize`` gives, the same seed gives the same result, and a search that can breed no
new candidate says so."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.optimize import minimize

from wmm.collision import Cylinder, RobotGeometry, Scene
from wmm.params import GAParams
from wmm.redundancy import RedundancyResolver, solver
from wmm.redundancy.problem import PlacementProblem, PlacementRepair

Q_START = np.array([-2.2, -4.5, 0.0, 0.0, -np.arcsin(0.1), -np.pi + 2 * np.arcsin(0.1)])
TARGET = np.array([-2.0, -4.0, 0.5])


def _clearance(robot):
    scene = Scene([Cylinder(-1.0, -3.2, 0.4)])
    geometry = RobotGeometry(robot)
    return lambda Q: scene.clearances(geometry, Q, max_distance=1.0)


def test_the_loop_is_pymoos_minimize(paper_robot):
    """With the stopping rule reduced to the generation budget, the resolver's front is the
    optimum of ``pymoo.optimize.minimize`` on the same problem, start and seed, to the bit."""
    params = GAParams(max_generations=6, min_generations=6, patience=1000, seed=2)
    resolver = RedundancyResolver(paper_robot, params)
    ours = resolver.solve(Q_START, TARGET)
    problem = PlacementProblem(paper_robot, Q_START, TARGET, params)
    X0 = resolver._initial_population(problem, Q_START, None, np.random.default_rng(2))
    algorithm = NSGA2(
        pop_size=params.pop_size, sampling=X0, repair=PlacementRepair(), eliminate_duplicates=True
    )
    theirs = minimize(problem, algorithm, ("n_gen", 6), seed=2, verbose=False)
    feasible = theirs.opt.get("CV")[:, 0] <= 0.0
    assert ours.success and feasible.any()
    assert ours.generations == 6 and "budget of 6 generations" in ours.reason
    assert np.array_equal(ours.pareto_X, theirs.opt.get("X")[feasible])
    assert np.array_equal(ours.pareto_F, theirs.opt.get("F")[feasible])
    assert ours.evaluations == problem.evaluations


@pytest.mark.parametrize("seed", [0, 3])
def test_the_same_seed_gives_the_same_cold_and_warm_results(paper_robot, seed):
    """Two resolvers, the same seed: the same placements, fronts, generations and
    evaluations, cold and warm-started (a clearance constraint active)."""
    runs = []
    for _ in range(2):
        resolver = RedundancyResolver(
            paper_robot, GAParams(seed=seed), clearance=_clearance(paper_robot)
        )
        cold = resolver.solve(Q_START, TARGET)
        warm = resolver.solve(Q_START, TARGET + np.array([0.05, 0.0, 0.0]), previous=cold)
        runs.append((cold, warm))
    for a, b in zip(*runs, strict=True):
        assert a.success and a.reason == b.reason
        assert a.generations == b.generations and a.evaluations == b.evaluations
        for field in ("q", "objectives", "pareto_X", "pareto_F", "pareto_G"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), field
    other = RedundancyResolver(
        paper_robot, GAParams(seed=seed + 1), clearance=_clearance(paper_robot)
    ).solve(Q_START, TARGET)
    assert not np.array_equal(other.pareto_X, runs[0][0].pareto_X)


def test_a_search_that_breeds_nothing_new_says_so(paper_robot, monkeypatch):
    """Every bound fixed: the start population is one candidate, every child is a
    duplicate, pymoo ends the search, and the reason says so (not the generation budget)."""

    class Pinned(PlacementProblem):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.xu = self.xl.copy()

    monkeypatch.setattr(solver, "PlacementProblem", Pinned)
    params = GAParams(max_generations=10, repair_iterations=0)
    res = RedundancyResolver(paper_robot, params).solve(Q_START, np.array([0.0, 0.0, 3.0]))
    assert not res.success
    assert "no new candidate could be bred" in res.reason
    assert res.generations == 2 and res.evaluations == 1 and len(res.pareto_X) == 1
