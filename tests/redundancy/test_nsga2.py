"""wmm.redundancy.nsga2: pymoo's NSGA-II on arrays gives pymoo's generations to the last bit.

Each operator is compared with pymoo's own on the same draws (two generators of one
seed, compared after the call too: the same numbers drawn), then the whole loop with
pymoo's ``NSGA2`` generation by generation, on the placement problem with every
constraint kind and on the corner cases (duplicate seeds, no feasible candidate, no
offspring at all).
"""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.survival.rank_and_crowding.metrics import get_crowding_function
from pymoo.termination import get_termination

from wmm.collision import Cylinder, RobotGeometry, Scene
from wmm.errors import RedundancyError
from wmm.params import GAParams
from wmm.redundancy import RedundancyResolver
from wmm.redundancy.nsga2 import (
    ArrayNSGA2,
    crowding_distances,
    polynomial_mutation,
    sbx_crossover,
)
from wmm.redundancy.problem import PlacementProblem, PlacementRepair

Q_START = np.array([-2.2, -4.5, 0.0, 0.0, -np.arcsin(0.1), -np.pi + 2 * np.arcsin(0.1)])


class _Bounds(Problem):
    def __init__(self, xl, xu):
        super().__init__(n_var=len(xl), n_obj=2, xl=np.asarray(xl), xu=np.asarray(xu))


def _same_draws(a: np.random.Generator, b: np.random.Generator) -> bool:
    return np.array_equal(a.random(4), b.random(4))


def _bounds(rng, n_var):
    xl = rng.uniform(-3, 0, n_var)
    xu = xl + rng.uniform(0.5, 4, n_var)
    xu[1] = xl[1]  # a fixed variable: neither crossed nor mutated
    xu[2] = xl[2] + 2e-6  # the GA's fixed heading
    return xl, xu


@pytest.mark.parametrize("seed", range(6))
def test_sbx_is_pymoos(seed):
    rng = np.random.default_rng(seed)
    n_var, n_matings = 6, int(rng.integers(1, 25))
    xl, xu = _bounds(rng, n_var)
    X = xl + (xu - xl) * rng.random((2, n_matings, n_var))
    X[1, 0] = X[0, 0]  # identical parents: not crossed
    X[1, 1, 3] = X[0, 1, 3] + 1e-15  # too close in one variable
    ours, theirs = np.random.default_rng(seed + 100), np.random.default_rng(seed + 100)
    got = sbx_crossover(X, xl, xu, ours)
    want = SBX(eta=15, prob=0.9)._do(_Bounds(xl, xu), X, random_state=theirs)
    assert np.array_equal(got, want)
    assert _same_draws(ours, theirs)
    assert not np.array_equal(got, X)  # something was crossed


@pytest.mark.parametrize("seed", range(6))
def test_polynomial_mutation_is_pymoos(seed):
    rng = np.random.default_rng(seed)
    n_var, n = 6, int(rng.integers(1, 50))
    xl, xu = _bounds(rng, n_var)
    X = xl + (xu - xl) * rng.random((n, n_var))
    X[0] = xl  # on the bounds
    X[-1] = xu
    ours, theirs = np.random.default_rng(seed + 7), np.random.default_rng(seed + 7)
    got = polynomial_mutation(X, xl, xu, ours)
    want = PM(eta=20)._do(_Bounds(xl, xu), X, random_state=theirs)
    assert np.array_equal(got, want)
    assert _same_draws(ours, theirs)
    assert np.all((got >= xl) & (got <= xu))


def test_crowding_distances_are_pymoos_front_by_front():
    rng = np.random.default_rng(3)
    F = rng.random((60, 2))
    F[5] = F[4]  # a duplicate
    F[10:14, 1] = 0.25  # ties in one objective
    F[20:24] = [0.5, 0.5]  # a front constant in both objectives
    fronts = [
        np.arange(0, 9),
        np.arange(9, 15),
        np.array([15, 17]),  # at most two: inf
        np.array([16]),
        np.arange(20, 24),
        np.arange(30, 60, 3),
    ]
    got = crowding_distances(F, fronts)
    crowding = get_crowding_function("cd")
    for front in fronts:
        want = crowding.do(F[front], n_remove=0)
        assert np.array_equal(got[front], want), front
    unranked = np.setdiff1d(np.arange(60), np.concatenate(fronts))
    assert np.all(np.isnan(got[unranked]))


def _pymoo(problem, X0, pop_size, max_generations, seed):
    algorithm = NSGA2(
        pop_size=pop_size, sampling=X0, repair=PlacementRepair(), eliminate_duplicates=True
    )
    algorithm.setup(
        problem, termination=get_termination("n_gen", max_generations), seed=seed, verbose=False
    )
    return algorithm


def _assert_same_generations(make_problem, X0, pop_size=40, max_generations=8, seed=0):
    """Steps both engines on twin problems, comparing every generation's population and
    optimum; returns the number of generations run."""
    theirs = _pymoo(make_problem(), X0, pop_size, max_generations, seed)
    ours = ArrayNSGA2(make_problem(), X0, pop_size, PlacementRepair().apply, max_generations, seed)
    steps = 0
    while theirs.has_next():
        assert ours.has_next()
        theirs.next()
        ours.next()
        steps += 1
        assert ours.n_gen == theirs.n_gen
        X, F, G, CV = theirs.pop.get("X", "F", "G", "CV")
        assert np.array_equal(ours.X, X), steps
        assert np.array_equal(ours.F, F) and np.array_equal(ours.G, G)
        assert np.array_equal(ours.CV, CV[:, 0])
        opt = theirs.opt
        k = ours.optimum()
        assert np.array_equal(ours.X[k], opt.get("X")), steps
        assert np.array_equal(ours.CV[k], opt.get("CV")[:, 0])
    assert not ours.has_next()
    assert ours.problem.evaluations == theirs.problem.evaluations
    return steps


def _start_population(problem, q, n, seed):
    rng = np.random.default_rng(seed)
    span = problem.xu - problem.xl
    X = problem.xl + span * rng.random((n, len(q)))
    X[0] = np.clip(q, problem.xl, problem.xu)
    return X


@pytest.mark.parametrize(
    "case",
    ["free", "obstacles, trail and ground", "fixed heading", "out of reach", "equally infeasible"],
)
def test_array_engine_is_pymoos_generation_by_generation(paper_robot, case):
    params = GAParams()
    target = np.array([-2.0, -4.0, 0.5])
    kwargs = {}
    if case == "obstacles, trail and ground":
        scene = Scene([Cylinder(-1.2, -3.4, 0.5), Cylinder(-2.9, -4.6, 0.4)])
        geometry = RobotGeometry(paper_robot)
        kwargs = dict(
            clearance=lambda Q: scene.clearances(geometry, Q, max_distance=1.0),
            travel=np.array([1.0, 0.3]),
            ground=lambda Q: 0.1 + 0.0 * Q[:, 0],
        )
    elif case == "fixed heading":
        kwargs = dict(heading=0.4)
    elif case == "equally infeasible":  # the ground 1 m too high everywhere: ties in CV
        kwargs = dict(ground=lambda Q: np.full(len(Q), -1.0))
    elif case == "out of reach":
        target = np.array([-2.0, -4.0, 3.5])  # 3 m up: no candidate is feasible

    def make():
        return PlacementProblem(paper_robot, Q_START, target, params, **kwargs)

    X0 = _start_population(make(), Q_START, params.pop_size, seed=4)
    assert _assert_same_generations(make, X0, seed=11) == 8


def test_duplicate_seeds_and_a_smaller_start(paper_robot):
    params = GAParams()
    target = np.array([-1.5, -4.2, 0.6])

    def make():
        return PlacementProblem(paper_robot, Q_START, target, params)

    X0 = _start_population(make(), Q_START, 12, seed=2)
    X0[3] = X0[0]  # the current configuration twice, as when previous == q_now
    X0[7] = X0[5]
    assert _assert_same_generations(make, X0, pop_size=16, seed=5) == 8


def test_no_offspring_ends_the_search_as_pymoo_does(paper_robot):
    """With every bound fixed, every child is its parent: mating gives up after 100
    rounds, pymoo forces the termination, and so does the array engine."""
    params = GAParams()

    def make():
        problem = PlacementProblem(paper_robot, Q_START, np.array([-2.0, -4.0, 0.5]), params)
        problem.xu = problem.xl.copy()
        return problem

    X0 = np.repeat(make().xl[None, :], 5, axis=0)
    theirs = NSGA2(pop_size=5, sampling=X0, eliminate_duplicates=True)
    theirs.setup(make(), termination=get_termination("n_gen", 10), seed=1, verbose=False)
    ours = ArrayNSGA2(make(), X0, 5, None, 10, 1)
    while theirs.has_next():
        theirs.next()
        ours.next()
        assert np.array_equal(ours.X, theirs.pop.get("X"))
    assert theirs.n_gen == ours.n_gen == 3 and not ours.has_next()
    assert len(ours.X) == 1  # the five seeds were one candidate


@pytest.mark.parametrize("seed", [0, 3])
def test_the_resolver_gives_the_same_result_with_either_engine(paper_robot, seed):
    scene = Scene([Cylinder(-1.0, -3.2, 0.4)])
    geometry = RobotGeometry(paper_robot)
    params = GAParams(seed=seed)

    def clearance(Q):
        return scene.clearances(geometry, Q, max_distance=1.0)

    results = {}
    for engine in ("pymoo", "arrays"):
        resolver = RedundancyResolver(paper_robot, params, clearance=clearance, engine=engine)
        cold = resolver.solve(Q_START, np.array([-2.0, -4.0, 0.5]))
        warm = resolver.solve(Q_START, np.array([-1.95, -4.0, 0.5]), previous=cold)
        results[engine] = (cold, warm)
    for a, b in zip(results["pymoo"], results["arrays"], strict=True):
        assert a.success and a.reason == b.reason
        assert a.generations == b.generations and a.evaluations == b.evaluations
        for field in ("q", "objectives", "pareto_X", "pareto_F", "pareto_G"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), field


def test_an_unknown_engine_is_named(paper_robot):
    with pytest.raises(RedundancyError, match="engine must be one of"):
        RedundancyResolver(paper_robot, engine="numba")


def test_the_duplicate_test_is_pymoos_at_its_threshold():
    """Pairs at 0, 5e-17, 1e-16 and 3e-16 apart (scipy's cdist decides the unsure ones), a
    NaN row, and an ordinary population: the same rows dropped as pymoo's."""
    from pymoo.core.duplicate import DefaultDuplicateElimination
    from pymoo.core.population import Population

    from wmm.redundancy.nsga2 import _eliminate_duplicates

    rng = np.random.default_rng(8)
    X = rng.random((30, 6))
    X[4] = X[1]
    X[7] = X[2]
    X[7, 0] = X[2, 0] + 5e-17 if X[2, 0] < 0.5 else X[2, 0]
    X[9, :] = 0.0
    X[10, :] = 0.0
    X[10, 3] = 1e-16
    X[11, :] = 0.0
    X[11, 5] = 3e-16
    X[12, 2] = np.nan
    pop, other = X[:20], X[20:]
    other[0] = pop[15]
    want = DefaultDuplicateElimination().do(Population.new(X=pop), Population.new(X=other))
    kept = _eliminate_duplicates(pop, other)
    assert np.array_equal(pop[kept], want.get("X"), equal_nan=True)
    assert 15 not in kept and 4 not in kept and 10 not in kept and 11 in kept
