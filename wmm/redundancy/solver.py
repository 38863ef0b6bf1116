"""NSGA-II (pymoo) on :class:`~wmm.redundancy.problem.PlacementProblem`: seeded, warm-started.

**The loop.** pymoo's ``NSGA2`` (SBX crossover, polynomial mutation, binary tournament,
rank-and-crowding survival, duplicate elimination; the Lamarckian
:class:`~wmm.redundancy.problem.PlacementRepair` on every candidate) is stepped generation
by generation through pymoo's ask-and-tell interface, so that the stopping rule is item I's: go on
until a candidate meets the end-effector tolerance (and the other constraints), then for at
least ``min_generations`` and until the chosen solution has not improved for ``patience``
generations; stop at ``max_generations`` or ``time_budget`` otherwise, and say which.

**Seeding and warm start.** The initial population holds the current
configuration, the previous solution (when given), Gaussian perturbations of
the current configuration and uniform samples of the bounds, all drawn from one
``numpy.random.Generator`` of ``params.seed``; pymoo's operators get the same
seed. The same inputs and seed give the same result.

**Choosing one solution from the Pareto front.** Among the feasible
non-dominated candidates, each objective is scaled by its range on the front
and the candidate with the smallest sum (the point nearest the ideal point
in the L1 sense) is chosen; ties go to the smaller energy. When the current
configuration is feasible its objectives are ``(0, 0)``, it dominates every
other candidate, and the displacement returned is exactly zero (item III).
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.termination import get_termination

from ..errors import RedundancyError
from ..model.robot import Robot
from ..params import GAParams
from .problem import ClearanceFn, PlacementProblem, PlacementRepair

__all__ = ["RedundancyResolver", "RedundancyResult"]


class RedundancyResult(NamedTuple):
    """What one call of the genetic algorithm found.

    Attributes:
        success: a candidate satisfies every constraint.
        reason: why the search stopped, in words (constraint values if it failed).
        q: (nq,) chosen configuration ``[x_c, y_c, phi, arm...]``.
        q_ga: (2,) its platform position, the temporary target of Eq. (13) [m].
        heading: its heading [rad].
        posture: (n_arm,) its arm joints.
        displacement: (nq,) ``q - q_now`` (heading wrapped).
        objectives: (2,) ``[energy J s^2, joint travel rad]`` of the chosen one.
        ee_error: [m] its end-effector error.
        manipulability: its arm manipulability.
        clearance: [m] its clearance (``inf`` without a scene).
        ground_clearance: [m] its arm's lowest point above the ground (``inf``
            without a ground function).
        pareto_X: (k, nq) the final non-dominated candidates.
        pareto_F: (k, 2) their objectives.
        pareto_G: (k, n_constr) their constraint values (``<= 0`` satisfied).
        generations: generations run.
        evaluations: candidate evaluations.
        wall_time: [s].
    """

    success: bool
    reason: str
    q: np.ndarray
    q_ga: np.ndarray
    heading: float
    posture: np.ndarray
    displacement: np.ndarray
    objectives: np.ndarray
    ee_error: float
    manipulability: float
    clearance: float
    ground_clearance: float
    pareto_X: np.ndarray
    pareto_F: np.ndarray
    pareto_G: np.ndarray
    generations: int
    evaluations: int
    wall_time: float


def _optimum(algorithm: NSGA2) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(X, F, G, CV)`` of NSGA2's current optimum ``opt``: its feasible non-dominated
    candidates, or the least infeasible one (new arrays: ``Population.get`` copies)."""
    opt = algorithm.opt
    if opt is None or len(opt) == 0:  # pragma: no cover - pymoo always keeps one
        opt = algorithm.pop
    X, F, G, CV = opt.get("X", "F", "G", "CV")
    return X, F, G, CV[:, 0]


def _choose(F: np.ndarray) -> int:
    """Index of the compromise solution of the module docstring."""
    if len(F) == 1:
        return 0
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = np.where(hi - lo > 0, hi - lo, 1.0)
    score = ((F - lo) / span).sum(axis=1)
    order = np.lexsort((F[:, 0], score))
    return int(order[0])


class RedundancyResolver:
    """Finds a platform placement and arm posture that reach a target away from singularities.

    Args:
        robot: the robot.
        params: GA parameters (:class:`~wmm.params.GAParams`).
        clearance: batched clearance ``(N, nq) -> (N,)`` from the FCL scene,
            or ``None`` when there are no obstacles.
        ground: batched height ``(N, nq) -> (N,)`` [m] of the arm's lowest point
            above the ground (kept above ``params.ground_margin``), or ``None``.
    """

    def __init__(
        self,
        robot: Robot,
        params: GAParams | None = None,
        clearance: ClearanceFn | None = None,
        ground: ClearanceFn | None = None,
    ) -> None:
        self.robot = robot
        self.params = params or GAParams()
        self.clearance = clearance
        self.ground = ground
        self.calls = 0

    def solve(
        self,
        q_now: np.ndarray,
        target: np.ndarray,
        previous: RedundancyResult | np.ndarray | None = None,
        seed: int | None = None,
        travel: np.ndarray | None = None,
        heading: float | None = None,
    ) -> RedundancyResult:
        """Run the GA from the configuration ``q_now`` for the end-effector ``target`` (3,) [m].

        Args:
            q_now: (nq,) current configuration.
            target: (3,) end-effector position to reach.
            previous: the last result (or a configuration) to warm-start from.
            seed: overrides ``params.seed`` for this call.
            travel: (2,) direction the end-effector is travelling in: the
                platform must stay ``params.trail`` behind it (None: no such constraint).
            heading: [rad] the heading the robot will have at the placement (fixed in
                the search, :class:`~wmm.redundancy.problem.PlacementProblem`), or None.
        """
        robot, p = self.robot, self.params
        q_now = robot.check_q(q_now, "q_now")
        target = np.asarray(target, dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise RedundancyError(f"target must be 3 finite numbers [m], got {target!r}")
        seed = p.seed if seed is None else int(seed)
        t0 = time.perf_counter()
        self.calls += 1
        problem = PlacementProblem(
            robot, q_now, target, p, self.clearance, travel, self.ground, heading
        )
        rng = np.random.default_rng(seed)
        X0 = self._initial_population(problem, q_now, previous, rng)
        algorithm = self._algorithm(problem, X0, seed)
        best_key: tuple[float, ...] | None = None
        stale = 0
        generations = 0
        reason = ""
        while algorithm.has_next():
            infills = algorithm.ask()  # None when mating found no new candidate: pymoo stops
            if infills is not None:
                algorithm.evaluator.eval(problem, infills, algorithm=algorithm)
            algorithm.tell(infills=infills)
            generations = algorithm.n_gen - 1  # pymoo counts the initial population as 1
            _, F, _, CV = _optimum(algorithm)
            F = F[CV <= 0.0]
            if len(F):
                k = _choose(F)
                key = tuple(np.round(F[k], 12))
                if best_key is not None and key >= best_key:
                    stale += 1
                else:
                    stale = 0
                    best_key = key
                if generations >= p.min_generations and stale >= p.patience:
                    reason = f"feasible; no improvement for {p.patience} generations"
                    break
                if np.all(F[k] == 0.0) and generations >= 1:
                    reason = "the current configuration satisfies every constraint: no displacement"
                    break
            if time.perf_counter() - t0 > p.time_budget:
                reason = f"time budget of {p.time_budget:g} s used up"
                break
        else:
            if algorithm.termination.force_termination:  # pymoo: mating found nothing new
                reason = "no new candidate could be bred (every child a duplicate)"
            else:
                reason = f"budget of {p.max_generations} generations used up"
        return self._result(
            problem, algorithm, q_now, generations, reason, time.perf_counter() - t0
        )

    def _algorithm(self, problem: PlacementProblem, X0: np.ndarray, seed: int) -> NSGA2:
        """pymoo's NSGA2 set up for ``problem`` from the initial population ``X0`` (repaired,
        duplicates dropped by pymoo), its random numbers all drawn from ``seed``."""
        p = self.params
        algorithm = NSGA2(
            pop_size=p.pop_size, sampling=X0, repair=PlacementRepair(), eliminate_duplicates=True
        )
        algorithm.setup(
            problem,
            termination=get_termination("n_gen", p.max_generations),
            seed=seed,
            verbose=False,
        )
        return algorithm

    def _initial_population(self, problem, q_now, previous, rng) -> np.ndarray:
        p = self.params
        lo, hi = problem.xl, problem.xu
        seeds = [np.clip(q_now, lo, hi)]
        if previous is not None:
            prev = (
                previous.q
                if isinstance(previous, RedundancyResult)
                else np.asarray(previous, dtype=float)
            )
            prev = prev.copy()
            prev[2] = q_now[2] + ((prev[2] - q_now[2] + np.pi) % (2 * np.pi) - np.pi)
            seeds.append(np.clip(prev, lo, hi))
        n_rest = p.pop_size - len(seeds)
        n_gauss = n_rest // 2
        span = hi - lo
        centre = seeds[-1]
        gauss = np.clip(centre + 0.15 * span * rng.standard_normal((n_gauss, len(lo))), lo, hi)
        uniform = lo + span * rng.random((n_rest - n_gauss, len(lo)))
        return np.vstack([np.array(seeds), gauss, uniform])

    def _result(
        self, problem: PlacementProblem, algorithm, q_now, generations, reason, wall
    ) -> RedundancyResult:
        p = self.params
        X, F, G, CV = _optimum(algorithm)
        feasible_mask = CV <= 0.0
        if feasible_mask.any():  # X, F, G are copies (Population.get): ours to freeze
            X, F, G = X[feasible_mask], F[feasible_mask], G[feasible_mask]
        success = bool(feasible_mask.any())
        if success:
            k = _choose(F)
        else:
            k = int(np.argmin(np.maximum(G, 0.0).sum(axis=1)))
        x = X[k].copy()
        _, measures = problem.constraints(x[None, :])
        err = float(measures["ee_error"][0])
        manip = float(measures["manipulability"][0])
        clear = float(measures["clearance"][0]) if "clearance" in measures else math.inf
        height = (
            float(measures["ground_clearance"][0]) if "ground_clearance" in measures else math.inf
        )
        if not success:
            problems = []
            if err > p.ee_tolerance:
                problems.append(
                    f"end-effector error {err:.4g} m > tolerance {p.ee_tolerance:g} m (target out of reach?)"
                )
            if manip < p.manipulability_threshold:
                problems.append(
                    f"arm manipulability {manip:.4g} < threshold {p.manipulability_threshold:g}"
                )
            if clear < p.clearance_margin:
                problems.append(
                    f"clearance {clear:.4g} m < margin {p.clearance_margin:g} m (target inside or next to an obstacle?)"
                )
            if height < p.ground_margin:
                problems.append(
                    f"the arm's lowest point {height:.4g} m above the ground < margin {p.ground_margin:g} m "
                    "(target too close to the floor?)"
                )
            if "platform_ahead" in measures and measures["platform_ahead"][0] > -p.trail:
                problems.append(
                    f"the platform is {measures['platform_ahead'][0] + p.trail:.3g} m short of trailing the end-effector"
                )
            reason = (
                f"no candidate satisfies every constraint ({reason}); the best has "
                + "; ".join(problems)
            )
        disp = problem.displacement(x[None, :])[0]
        if success and np.all(np.abs(disp) < 1e-12):
            x, disp = q_now.copy(), np.zeros_like(disp)
        for a in (x, disp, F, G, X):
            a.setflags(write=False)
        return RedundancyResult(
            success=success,
            reason=reason,
            q=x,
            q_ga=x[:2].copy(),
            heading=float(x[2]),
            posture=x[3:].copy(),
            displacement=disp,
            objectives=problem.objectives(x[None, :])[0],
            ee_error=err,
            manipulability=manip,
            clearance=clear,
            ground_clearance=height,
            pareto_X=X,
            pareto_F=F,
            pareto_G=G,
            generations=generations,
            evaluations=problem.evaluations,
            wall_time=wall,
        )
