r"""pymoo's NSGA-II on arrays: the same generations as ``pymoo.algorithms.moo.nsga2.NSGA2``.

pymoo's NSGA-II keeps its population as :class:`pymoo.core.population.Population`,
a numpy array of :class:`~pymoo.core.individual.Individual` objects, and every
operator reads and writes the individuals' attributes one by one: under py-spy
about 60 % of a warm call of the GA (40 candidates, 5 to 17 generations, the
kinematics and the repair compiled) was that bookkeeping, ``Population.get``,
``split_by_feasibility`` and the duplicate elimination (issue 13,
docs/performance.md). :class:`ArrayNSGA2` keeps the population as arrays
``X (n, n_var)``, ``F (n, 2)``, ``G (n, n_constr)``, ``CV (n,)`` and calls pymoo's
own operators on them:

* mating: :func:`pymoo.util.misc.random_permutations` and the binary tournament of
  ``nsga2.binary_tournament`` (constraint violation first, then Pareto dominance,
  then the larger crowding distance, ties drawn with ``random_state.choice``);
  ``SBX(eta=15, prob=0.9)._do``; ``PM(eta=20)._do`` with the individual-level draw
  of :class:`pymoo.core.mutation.Mutation`; the problem's repair;
* the duplicate elimination of :class:`pymoo.core.duplicate.DefaultDuplicateElimination`
  (Euclidean distance <= 1e-16 against the batch itself, the population and the
  offspring so far; mating repeated until ``pop_size`` offspring, at most 100 times);
* the evaluation through ``problem.evaluate``, and pymoo's default constraint
  violation ``CV = sum_j max(0, g_j)`` (feasible: ``CV <= 0``);
* the survival of :class:`~pymoo.operators.survival.rank_and_crowding.RankAndCrowding`:
  the feasible candidates by :class:`~pymoo.util.nds.non_dominated_sorting.NonDominatedSorting`
  fronts, the last front cut by crowding distance with ``randomized_argsort``, the
  infeasible ones after them by increasing ``CV``.

Every random number is drawn by the same call, in the same order, from one
``numpy.random.default_rng(seed)``, as pymoo does (pymoo 0.6.2): the populations,
the Pareto sets and the generation counts are **the same to the last bit** as
``NSGA2(pop_size, sampling=X0, repair=..., eliminate_duplicates=True)`` stepped with
``setup(problem, termination=("n_gen", max_generations), seed=seed)`` / ``next()``.
``tests/redundancy/test_nsga2.py`` checks that generation by generation on random
problems with every constraint kind, infeasible starts and duplicate seeds;
:class:`~wmm.redundancy.solver.RedundancyResolver` runs either (``engine=``).
"""

from __future__ import annotations

import math

import numpy as np
from pymoo.util.misc import cdist, random_permutations
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
from pymoo.util.randomized_argsort import randomized_argsort

__all__ = ["ArrayNSGA2", "crowding_distances", "polynomial_mutation", "sbx_crossover"]

#: DefaultDuplicateElimination's distance below which two candidates are the same.
_DUPLICATE_EPS = 1e-16
#: InfillCriterion's cap on mating rounds per generation.
_MATING_ROUNDS = 100
#: Crossover's mating-level probability (NSGA2's ``SBX(eta=15, prob=0.9)``).
_CROSS_PROB = 0.9
#: PM's individual-level probability (``PolynomialMutation(prob=0.9)``).
_MUTATION_PROB = 0.9
#: SBX's distribution index and per-variable probability (``SBX(eta=15)``, prob_var 0.5).
_SBX_ETA, _SBX_PROB_VAR, _SBX_PROB_BIN, _SBX_EPS = 15.0, 0.5, 0.5, 1.0e-14
#: PM's distribution index (``PM(eta=20)``).
_PM_ETA = 20.0


def _clamped(X: np.ndarray, xl: np.ndarray, xu: np.ndarray) -> np.ndarray:
    """``repair_clamp`` / ``set_to_bounds_if_outside``: below ``xl`` to ``xl``, then above
    ``xu`` to ``xu`` (NaN left)."""
    X = np.where(X < xl, xl, X)
    return np.where(X > xu, xu, X)


def _sbx_betaq(beta: np.ndarray, rand: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """``cross_sbx``'s ``calc_betaq``, the same operations."""
    alpha = 2.0 - np.power(beta, -(eta + 1.0))
    mask, mask_not = (rand <= (1.0 / alpha)), (rand > (1.0 / alpha))
    betaq = np.zeros(mask.shape)
    betaq[mask] = np.power((rand * alpha), (1.0 / (eta + 1.0)))[mask]
    betaq[mask_not] = np.power((1.0 / (2.0 - rand * alpha)), (1.0 / (eta + 1.0)))[mask_not]
    return betaq


def sbx_crossover(X: np.ndarray, xl: np.ndarray, xu: np.ndarray, random_state) -> np.ndarray:
    """``SBX(eta=15)._do(problem, X)`` of pymoo 0.6.2 (simulated binary crossover, Deb and
    Agrawal 1995), the same draws and operations without its per-call set-up.

    Args:
        X: (2, n_matings, n_var) the parents.
        xl, xu: (n_var,) the bounds.
        random_state: the ``numpy.random.Generator`` (4 draws, as pymoo's).

    Returns:
        (2, n_matings, n_var) the children, clamped to the bounds.
    """
    _, n_matings, n_var = X.shape
    random_state.random((n_matings, 1))  # SBX._do's exchange draw: prob_exch = 1, never used
    cross = random_state.random((n_matings, n_var)) < np.full((n_matings, 1), _SBX_PROB_VAR)
    cross[np.abs(X[0] - X[1]) <= _SBX_EPS] = False
    cross[:, xl == xu] = False
    p1, p2 = X[0][cross], X[1][cross]
    sm = p1 < p2
    y1, y2 = np.where(sm, p1, p2), np.where(sm, p2, p1)
    cols = np.nonzero(cross)[1]
    _xl, _xu = xl[cols], xu[cols]
    eta = np.full(len(p1), _SBX_ETA)
    rand = random_state.random(len(eta))
    delta = y2 - y1
    beta = 1.0 + (2.0 * (y1 - _xl) / delta)
    c1 = 0.5 * ((y1 + y2) - _sbx_betaq(beta, rand, eta) * delta)
    beta = 1.0 + (2.0 * (_xu - y2) / delta)
    c2 = 0.5 * ((y1 + y2) + _sbx_betaq(beta, rand, eta) * delta)
    child1, child2 = np.where(sm, c1, c2), np.where(sm, c2, c1)
    b = np.bitwise_xor(random_state.random(len(eta)) < _SBX_PROB_BIN, p1 > p2)
    child1, child2 = np.where(b, (child2, child1), (child1, child2))
    Q = np.copy(X)
    Q[0, cross], Q[1, cross] = child1, child2
    return _clamped(Q, xl, xu)


def polynomial_mutation(X: np.ndarray, xl: np.ndarray, xu: np.ndarray, random_state) -> np.ndarray:
    """``PM(eta=20)._do(problem, X)`` of pymoo 0.6.2 (polynomial mutation, Deb and Goyal
    1996, each variable with probability ``min(0.5, 1 / n_var)``), the same draws and
    operations.

    Args:
        X: (n, n_var) the candidates.
        xl, xu: (n_var,) the bounds.
        random_state: the ``numpy.random.Generator`` (2 draws, as pymoo's).

    Returns:
        (n, n_var) the mutated candidates (the individual-level draw is the caller's).
    """
    n, n_var = X.shape
    prob = np.full(n, min(0.5, 1 / n_var))
    mut = random_state.random((n, n_var)) < prob[:, None]
    mut[:, xl == xu] = False
    Xp = np.array(X, dtype=float)
    cols = np.nonzero(mut)[1]
    _xl, _xu = xl[cols], xu[cols]
    x = X[mut]
    eta = np.full(len(x), _PM_ETA)
    delta1 = (x - _xl) / (_xu - _xl)
    delta2 = (_xu - x) / (_xu - _xl)
    mut_pow = 1.0 / (eta + 1.0)
    rand = random_state.random(x.shape)
    mask = rand <= 0.5
    mask_not = np.logical_not(mask)
    deltaq = np.zeros(x.shape)
    with np.errstate(invalid="ignore"):
        xy = 1.0 - delta1
        val = 2.0 * rand + (1.0 - 2.0 * rand) * (np.power(xy, (eta + 1.0)))
        d = np.power(val, mut_pow) - 1.0
        deltaq[mask] = d[mask]
        xy = 1.0 - delta2
        val = 2.0 * (1.0 - rand) + 2.0 * (rand - 0.5) * (np.power(xy, (eta + 1.0)))
        d = 1.0 - (np.power(val, mut_pow))
        deltaq[mask_not] = d[mask_not]
    Y = x + deltaq * (_xu - _xl)
    Y = np.where(Y < _xl, _xl, Y)
    Xp[mut] = np.where(Y > _xu, _xu, Y)
    return _clamped(Xp, xl, xu)


def crowding_distances(F: np.ndarray, fronts: list[np.ndarray]) -> np.ndarray:
    """NSGA-II's crowding distance of every row of ``F`` within its front, all fronts at once:
    pymoo's ``calc_crowding_distance`` of each front (``inf`` for a front of at most 2 and
    for each objective's extremes; an objective constant on the front counts 0), the same
    operations.

    Args:
        F: (n, n_obj) objectives.
        fronts: disjoint index arrays (ascending) of the rows to rank.

    Returns:
        (n,) the distances (NaN for rows in no front).
    """
    n, n_obj = F.shape
    out = np.full(n, np.nan)
    fronts = [f for f in fronts if len(f)]
    small = [f for f in fronts if len(f) <= 2]
    for f in small:
        out[f] = np.inf
    fronts = [f for f in fronts if len(f) > 2]
    if not fronts:
        return out
    rows = np.concatenate(fronts)
    m = len(rows)
    sizes = np.array([len(f) for f in fronts])
    fid = np.repeat(np.arange(len(fronts)), sizes)
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    last = first + sizes - 1
    Fr = F[rows]
    terms = np.empty((m, n_obj))
    for j in range(n_obj):
        order = np.lexsort((Fr[:, j], fid))  # stable: ties in the front's order (mergesort)
        s = Fr[order, j]
        prev = np.empty(m)
        nxt = np.empty(m)
        prev[1:] = s[1:] - s[:-1]
        nxt[:-1] = s[1:] - s[:-1]
        prev[first] = s[first] - (-np.inf)
        nxt[last] = np.inf - s[last]
        norm = s[last] - s[first]
        norm = np.where(norm == 0, np.nan, norm)[fid]
        to_last, to_next = prev / norm, nxt / norm
        to_last[np.isnan(to_last)] = 0.0
        to_next[np.isnan(to_next)] = 0.0
        terms[order, j] = to_last + to_next
    out[rows] = np.sum(terms, axis=1) / n_obj
    return out


def _constraint_violation(G: np.ndarray) -> np.ndarray:
    """(n,) pymoo's default ``CV``: ``sum_j max(0, g_j - 0)``, plus the empty equality term 0."""
    if G.shape[1] == 0:
        return np.zeros(len(G))
    return np.maximum(0.0, G - 0.0).sum(axis=1) + 0.0


def _near(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(n, m) ``cdist(A, B) <= 1e-16``, pymoo's duplicate test (a NaN distance: not near).

    The Euclidean distances in numpy (the same differences and squares as scipy's ``cdist``,
    summed in another order: within 1e-15 relative of its); where one lies within a factor 2
    of the threshold, scipy's own ``cdist`` decides (pymoo's ``cdist``, which imports
    scipy.spatial then: 0.1 s a process that the runs without such a pair do not pay).
    """
    d = A[:, None, :] - B[None, :, :]
    D = np.sqrt(np.einsum("ijk,ijk->ij", d, d))
    if np.any((D > 0.5 * _DUPLICATE_EPS) & (D < 2.0 * _DUPLICATE_EPS)):
        D = cdist(A, B)
    D[np.isnan(D)] = np.inf
    return D <= _DUPLICATE_EPS


def _duplicates_of_self(X: np.ndarray) -> np.ndarray:
    """Rows within the distance of an earlier row (``DefaultDuplicateElimination``, to itself)."""
    near = _near(X, X) & np.tri(len(X), k=-1, dtype=bool)  # j < i: pymoo's D[triu] = inf
    return np.any(near, axis=1)


def _duplicates_of(X: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Rows within the distance of a row of ``other``."""
    return np.any(_near(X, other), axis=1)


def _eliminate_duplicates(X: np.ndarray, *others: np.ndarray) -> np.ndarray:
    """Indices of the rows of ``X`` kept by ``DefaultDuplicateElimination.do(X, *others)``."""
    keep = np.arange(len(X))
    if len(X) == 0:
        return keep
    duplicate = _duplicates_of_self(X)
    others = [o for o in others if len(o) > 0]
    if others:  # the same distances as one cdist per population
        duplicate |= _duplicates_of(X, np.vstack(others))
    return keep[~duplicate]


class ArrayNSGA2:
    """NSGA-II on arrays, generation for generation pymoo's (module docstring).

    Args:
        problem: a pymoo :class:`~pymoo.core.problem.Problem` with ``xl``, ``xu``.
        X0: (n0, n_var) the initial population (repaired, then duplicates dropped).
        pop_size: the population size.
        repair: ``repair(problem, X) -> X`` (e.g. :meth:`PlacementRepair.apply
            <wmm.redundancy.problem.PlacementRepair.apply>`), or None.
        max_generations: pymoo's ``("n_gen", max_generations)`` termination.
        seed: the seed of the one random generator.

    Attributes after each :meth:`next`: ``X``, ``F``, ``G``, ``CV`` of the population,
    ``n_gen`` (pymoo's counter: 2 after the initial population), and :meth:`optimum`.
    """

    def __init__(
        self,
        problem,
        X0: np.ndarray,
        pop_size: int,
        repair=None,
        max_generations: int = 100,
        seed: int | None = None,
    ) -> None:
        self.problem = problem
        self.pop_size = int(pop_size)
        self.repair = repair
        self.max_generations = max_generations
        self.random_state = np.random.default_rng(seed)
        self._X0 = np.atleast_2d(np.asarray(X0, dtype=float))
        self._nds = NonDominatedSorting()
        self._perc = 0.0
        self._force_stop = False
        self.n_gen: int | None = None
        self.X = self.F = self.G = self.CV = None
        self.rank: np.ndarray | None = None
        self.crowding: np.ndarray | None = None

    # ---------------------------------------------------------------- the loop
    def has_next(self) -> bool:
        """pymoo's ``has_next``: the termination's progress below 1."""
        return self._perc < 1.0

    def next(self) -> None:
        """One generation (the first call: the initial population), as ``NSGA2.next``."""
        if self.n_gen is None:
            self.n_gen = 1
            X = self._repaired(self._X0)
            X = X[_eliminate_duplicates(X)]
            F, G, CV = self._evaluate(X)
            self._set_population(X, F, G, CV, len(X))
        else:
            off = self._mate()
            if off is None:
                self._force_stop = True
                self._set_population(self.X, self.F, self.G, self.CV, self.pop_size)
            else:
                F, G, CV = self._evaluate(off)
                self._set_population(
                    np.vstack([self.X, off]),
                    np.vstack([self.F, F]),
                    np.vstack([self.G, G]),
                    np.concatenate([self.CV, CV]),
                    self.pop_size,
                )
        # _post_advance: the optimum is read on demand; the termination; the counter
        self._perc = 1.0 if self._force_stop else self.n_gen / self.max_generations
        self.n_gen += 1

    def optimum(self) -> np.ndarray:
        """Indices into the population of NSGA2's ``opt``: the feasible rank-0 candidates in
        population order, or the least infeasible one (the first of the smallest ``CV``)."""
        feasible = self.CV <= 0.0
        if not feasible.any():
            return np.array([int(np.argmin(self.CV))])
        return np.flatnonzero(self.rank == 0)

    # ----------------------------------------------------------------- pieces
    def _repaired(self, X: np.ndarray) -> np.ndarray:
        if self.repair is None:
            return X
        return np.asarray(self.repair(self.problem, X), dtype=float)

    def _evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        out = self.problem.evaluate(X, return_values_of=["F", "G"], return_as_dictionary=True)
        F = np.asarray(out["F"], dtype=float)
        G = out.get("G")
        G = np.zeros((len(X), 0)) if G is None else np.asarray(G, dtype=float).reshape(len(X), -1)
        return F, G, _constraint_violation(G)

    def _set_population(self, X, F, G, CV, n_survive: int) -> None:
        """``RankAndCrowding.do`` (Survival with ``filter_infeasible``) on the merged arrays."""
        survivors, rank, crowding = self._survive(F, CV, n_survive)
        self.X, self.F, self.G, self.CV = X[survivors], F[survivors], G[survivors], CV[survivors]
        self.rank, self.crowding = rank[survivors], crowding[survivors]

    def _survive(self, F: np.ndarray, CV: np.ndarray, n_survive: int):
        n = len(F)
        rank = np.full(n, -1)
        crowding = np.full(n, np.nan)
        if n == 0:
            return np.arange(0), rank, crowding
        n_survive = min(n_survive, n)
        if self.problem.has_constraints():
            feasible = np.where(CV <= 0.0)[0]
            infeasible = np.where(~(CV <= 0.0))[0]
            infeasible = infeasible[np.argsort(CV[infeasible])]
        else:  # pragma: no cover - the placement problem always has constraints
            feasible, infeasible = np.arange(n), np.arange(0)
        survivors: list[int] = []
        if len(feasible):
            Ff = F[feasible].astype(float, copy=False)
            n_feasible = min(len(feasible), n_survive)
            fronts = self._nds.do(Ff, n_stop_if_ranked=n_feasible)
            cd = crowding_distances(Ff, fronts)
            kept: list[np.ndarray] = []
            n_kept = 0
            for k, front in enumerate(fronts):
                rank[feasible[front]] = k
                crowding[feasible[front]] = cd[front]
                if n_kept + len(front) > n_feasible:
                    n_remove = n_kept + len(front) - n_feasible
                    order = randomized_argsort(
                        cd[front],
                        order="descending",
                        method="numpy",
                        random_state=self.random_state,
                    )[:-n_remove]
                    front = front[order]
                kept.append(front)
                n_kept += len(front)
            survivors = list(feasible[np.concatenate(kept)])
        n_remaining = n_survive - len(survivors)
        if n_remaining > 0:
            survivors.extend(infeasible[:n_remaining])
        return np.asarray(survivors, dtype=int), rank, crowding

    def _tournament(self, P: np.ndarray) -> np.ndarray:
        """``nsga2.binary_tournament`` on index pairs ``P (n, 2)``: the winners (n,)."""
        a, b = P[:, 0], P[:, 1]
        cv_a, cv_b = self.CV[a], self.CV[b]
        Fa, Fb = self.F[a], self.F[b]
        cd_a, cd_b = self.crowding[a], self.crowding[b]
        S = np.full(len(P), -1)
        tie = np.zeros(len(P), dtype=bool)
        infeasible = (cv_a > 0.0) | (cv_b > 0.0)
        # at least one infeasible: the smaller violation, a tie drawn
        S[infeasible & (cv_a < cv_b)] = a[infeasible & (cv_a < cv_b)]
        S[infeasible & (cv_a > cv_b)] = b[infeasible & (cv_a > cv_b)]
        tie |= infeasible & ~(cv_a < cv_b) & ~(cv_a > cv_b)
        # both feasible: Pareto dominance, else the larger crowding distance, a tie drawn
        a_better = np.any(Fa < Fb, axis=1)
        b_better = np.any(Fb < Fa, axis=1)
        feasible = ~infeasible
        dom_a = feasible & a_better & ~b_better
        dom_b = feasible & b_better & ~a_better
        S[dom_a], S[dom_b] = a[dom_a], b[dom_b]
        rest = feasible & ~dom_a & ~dom_b
        S[rest & (cd_a > cd_b)] = a[rest & (cd_a > cd_b)]
        S[rest & (cd_a < cd_b)] = b[rest & (cd_a < cd_b)]
        tie |= rest & ~(cd_a > cd_b) & ~(cd_a < cd_b)
        for i in np.flatnonzero(tie):  # in tournament order: the draws in pymoo's order
            S[i] = self.random_state.choice([a[i], b[i]])
        return S

    def _offspring(self, n_remaining: int) -> np.ndarray:
        """``Mating._do``: selection, SBX and PM of ``ceil(n_remaining / 2)`` matings."""
        rs, problem = self.random_state, self.problem
        n_matings = math.ceil(n_remaining / 2)
        n_random = n_matings * 2 * 2
        n_perms = math.ceil(n_random / len(self.X))
        P = random_permutations(n_perms, len(self.X), random_state=rs)[:n_random]
        parents = self._tournament(np.reshape(P, (n_matings * 2, 2))).reshape(n_matings, 2)
        X = np.swapaxes(self.X[parents], 0, 1)  # (2, n_matings, n_var)
        Xp = np.empty_like(X)
        cross = rs.random(n_matings) < np.full(n_matings, _CROSS_PROB)
        if np.any(cross):
            Q = sbx_crossover(X, problem.xl, problem.xu, rs)
            Xp[:, cross] = Q[:, cross]
        Xp[:, ~cross] = X[:, ~cross]
        off = Xp.reshape(-1, X.shape[-1])
        mutated = polynomial_mutation(off, problem.xl, problem.xu, rs)
        mut = rs.random(size=len(off)) <= np.full(len(off), _MUTATION_PROB)
        off = off.copy()
        off[mut] = mutated[mut]
        return off

    def _mate(self) -> np.ndarray | None:
        """``InfillCriterion.do``: offspring until ``pop_size`` unique ones, or None (none)."""
        off = np.empty((0, self.X.shape[1]))
        for _ in range(_MATING_ROUNDS):
            if len(off) >= self.pop_size:
                break
            n_remaining = self.pop_size - len(off)
            batch = self._repaired(self._offspring(n_remaining))
            batch = batch[_eliminate_duplicates(batch, self.X, off)]
            if len(off) + len(batch) > self.pop_size:
                batch = batch[: self.pop_size - len(off)]
            off = np.vstack([off, batch])
        return off if len(off) else None
