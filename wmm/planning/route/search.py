r"""The platform's route: a least-cost path on a clearance grid, checked with FCL.

**Grid.** The plane round the start, the goal and the obstacles is cut into
square cells of ``resolution``; at each cell centre :math:`c` the exact
distance :math:`\delta(c)` of P_c to the nearest obstacle cross-section
(:mod:`~wmm.planning.route.footprint`, closed forms; computed only within
``influence + radius`` of each obstacle, the map is capped there) and which
obstacle that is. The platform's clearance with P_c there is estimated by
:math:`\kappa(c) = \delta(c) - r(c)`, with :math:`r` the footprint's
half-width (driving straight) and, where the FCL check below asked for it,
its turning radius. A cell is free when :math:`\kappa \ge` ``clearance``.

**Cost.** The free cells, 8-connected, are the nodes of a graph
(``scipy.sparse.csgraph``); an edge of length :math:`\ell` costs

.. math:: \ell\,\tfrac12\,(f(c_i) + f(c_j)),\qquad
          f(c) = 1 + w \left(\frac{\max(0,\ \rho_p - \kappa(c))}{\rho_p}\right)^2

(``w`` = ``penalty``, :math:`\rho_p` = ``preferred``, the distance the
potential field likes, its influence distance rho_0). Where the clearance is
at least :math:`\rho_p` the cost is the length; closer to an obstacle every
metre costs up to ``1 + w`` metres, so the route keeps :math:`\rho_p` where
there is room, centres itself in a gap, and takes a narrow gap only when the
way round is more than about ``1 + w`` times as long. Dijkstra's algorithm
(``csgraph.dijkstra``) gives the least-cost path.

**Check.** The cell path is smoothed (a Gaussian filter of ``smoothing`` m
along the arc length, the ends kept) and checked with FCL: the platform's own
bodies (:func:`~wmm.collision.platform_bodies`) placed at every point with the
route's tangent as heading. Where the check fails (a turn sweeps the
platform's length, not its width), the cells near the failures are given the
turning radius and the search runs again (at most ``max_checks`` times); a
smoothing that fails is halved before that, down to the cell path itself.

**No route.** When the goal is not reachable, :class:`NoRouteError` says
which obstacles close the way (those whose cells border both the start's and
the goal's free regions) and the narrowest gap: the largest clearance
threshold at which start and goal are still connected (bisection on
``scipy.ndimage.label``), against the width the platform needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.ndimage import gaussian_filter1d
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ...collision import RobotGeometry, Scene
from ...errors import ConfigurationError, PlanningError
from ...model.robot import Robot
from .footprint import Footprint, cross_sections, platform_footprint, signed_distance
from .result import Route

__all__ = ["NoRouteError", "RouteParams", "RoutePlanner", "plan_route"]

_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class RouteParams:
    """The route's search (module docstring).

    Attributes:
        resolution: [m] cell size. 0.05: a gap 0.3 m wider than the platform
            leaves 0.15 m each side, three cells.
        clearance: [m] smallest clearance of the platform's bodies on the route:
            a gap of the platform's width plus twice this is passable. 0.05.
        preferred: [m] clearance the cost prefers (the potential field's
            influence distance rho_0; the runner passes it).
        penalty: [-] ``w``: a metre at contact costs ``1 + w`` metres. 8: a
            detour up to about 9 times the length of the tight stretch is
            preferred to it.
        smoothing: [m] standard deviation of the Gaussian smoothing along the
            route (the cell path turns in steps of 45 degrees). 0.3.
        margin: [m] the grid extends this far beyond the start, the goal and the
            obstacles, so that the route can go round the outermost obstacle.
        max_cells: [-] the resolution is coarsened so the grid has at most this
            many cells (memory and time: ~1 s per million cells).
        max_checks: [-] search, FCL check, widen where it failed: at most so many rounds.
    """

    resolution: float = 0.05
    clearance: float = 0.05
    preferred: float = 1.0
    penalty: float = 8.0
    smoothing: float = 0.3
    margin: float = 3.0
    max_cells: int = 2_000_000
    max_checks: int = 4

    def __post_init__(self) -> None:
        for name in ("resolution", "preferred", "margin"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigurationError(
                    f"RouteParams.{name} must be a finite number > 0, got {v!r}"
                )
        for name in ("clearance", "penalty", "smoothing"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigurationError(
                    f"RouteParams.{name} must be a finite number >= 0, got {v!r}"
                )
        for name in ("max_cells", "max_checks"):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                raise ConfigurationError(f"RouteParams.{name} must be an integer >= 1, got {v!r}")


class NoRouteError(PlanningError):
    """No collision-free way for the platform from ``start`` to ``goal``.

    Attributes:
        start, goal: (2,) [m].
        obstacles: indices of the obstacles that close the way.
        gap: [m] width of the narrowest gap on the best way there is (0 when the
            obstacles touch or overlap).
        needed: [m] the width the platform needs (its width plus twice the clearance).
        location: (2,) where that gap is [m], or None.
    """

    def __init__(self, start, goal, obstacles, gap, needed, location, detail: str = "") -> None:
        self.start = np.array(start, dtype=float)
        self.goal = np.array(goal, dtype=float)
        self.obstacles = tuple(int(k) for k in obstacles)
        self.gap = float(gap)
        self.needed = float(needed)
        self.location = None if location is None else np.array(location, dtype=float)

        def xy(p) -> str:
            return f"({p[0]:.2f}, {p[1]:.2f})"

        names = ", ".join(f"obstacles[{k}]" for k in self.obstacles) or "the obstacles"
        verb = "closes" if len(self.obstacles) == 1 else "close"
        where = "" if self.location is None else f" at {xy(self.location)}"
        gap_text = (
            f"the narrowest gap{where} is {self.gap:.2f} m"
            if self.gap > 0.0
            else f"{'it leaves' if len(self.obstacles) == 1 else 'they leave'} no gap at all{where}"
        )
        super().__init__(
            f"no collision-free way for the platform from {xy(self.start)} to {xy(self.goal)}: "
            f"{names} {verb} it; {gap_text}, the platform needs {self.needed:.2f} m"
            + (f" ({detail})" if detail else "")
        )


class _Grid:
    """Cell centres, the distance of P_c to the nearest section, and which obstacle it is."""

    def __init__(self, sections, lower, upper, h: float, cap: float) -> None:
        self.h = h
        self.lower = np.asarray(lower, dtype=float)
        self.shape = tuple(
            int(n) for n in np.ceil((np.asarray(upper) - self.lower) / h).astype(int)
        )
        nx, ny = self.shape
        self.xs = self.lower[0] + (np.arange(nx) + 0.5) * h
        self.ys = self.lower[1] + (np.arange(ny) + 0.5) * h
        self.delta = np.full(self.shape, cap)
        self.label = np.full(self.shape, -1, dtype=int)
        for sec in sections:
            i0, j0 = self.cell(sec.lower - cap)
            i1, j1 = self.cell(sec.upper + cap)
            i0, j0 = max(i0, 0), max(j0, 0)
            i1, j1 = min(i1 + 1, nx), min(j1 + 1, ny)
            if i0 >= i1 or j0 >= j1:
                continue
            X, Y = np.meshgrid(self.xs[i0:i1], self.ys[j0:j1], indexing="ij")
            d = signed_distance(sec, np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
            window = self.delta[i0:i1, j0:j1]
            closer = d < window
            window[closer] = d[closer]
            self.label[i0:i1, j0:j1][closer] = sec.index

    def cell(self, p) -> tuple[int, int]:
        i, j = np.floor((np.asarray(p, dtype=float)[:2] - self.lower) / self.h).astype(int)
        return int(i), int(j)

    def centre(self, i, j) -> np.ndarray:
        return np.array([self.xs[i], self.ys[j]])

    def contains(self, p) -> bool:
        i, j = self.cell(p)
        return 0 <= i < self.shape[0] and 0 <= j < self.shape[1]


class RoutePlanner:
    """Plans :class:`~wmm.planning.route.Route` s for a robot's platform among a scene's obstacles.

    Args:
        robot: the robot.
        scene: the obstacles (:class:`~wmm.collision.Scene`).
        params: the search's parameters.
        bodies: (n_bodies,) bool mask over ``RobotGeometry(robot).body_names``
            of the bodies that count as the platform (default:
            :func:`~wmm.collision.platform_bodies`).

    The clearance grid is kept between calls and reused while the new start
    and goal lie inside it (a re-plan during a run costs the search only).
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        params: RouteParams | None = None,
        bodies: np.ndarray | None = None,
    ) -> None:
        self.robot = robot
        self.scene = scene
        self.params = params or RouteParams()
        self.footprint: Footprint = platform_footprint(robot, bodies)
        fp = self.footprint
        self.sections = cross_sections(scene.obstacles, fp.z_low, fp.z_high)
        self.geometry = RobotGeometry(robot, bodies=fp.bodies)
        self._grid: _Grid | None = None

    # ---------------------------------------------------------------- grid
    @property
    def needed_width(self) -> float:
        """[m] the gap the platform needs to drive straight through."""
        return self.footprint.width + 2.0 * self.params.clearance

    def _cap(self) -> float:
        fp, p = self.footprint, self.params
        return max(p.preferred, fp.radius) + fp.radius + 1.0

    def grid(self, start, goal) -> _Grid:
        """The clearance grid covering ``start``, ``goal`` and the obstacles (cached)."""
        g = self._grid
        if g is not None and g.contains(start) and g.contains(goal):
            return g
        p = self.params
        corners = [np.asarray(start, float)[:2], np.asarray(goal, float)[:2]]
        for s in self.sections:
            corners += [s.lower, s.upper]
        pts = np.array(corners)
        margin = max(p.margin, 2.0 * self.footprint.radius + p.preferred)
        lower = pts.min(axis=0) - margin
        upper = pts.max(axis=0) + margin
        area = float(np.prod(upper - lower))
        h = max(p.resolution, math.sqrt(area / p.max_cells))
        self._grid = _Grid(self.sections, lower, upper, h, self._cap())
        return self._grid

    # -------------------------------------------------------------- search
    def plan(self, start, goal, avoid=()) -> Route:
        """The route for P_c from ``start`` (2,) to ``goal`` (2,) [m].

        ``avoid``: ``(point (2,), radius [m])`` pairs where the cost is raised by
        ``20 (1 + penalty)`` per metre (a re-plan after a stall there goes round if
        it can, and through the place if there is no other way).

        Raises:
            NoRouteError: there is no collision-free way (module docstring).
            PlanningError: ``start`` or ``goal`` is not 2 finite numbers.
        """
        start = _point(start, "start")
        goal = _point(goal, "goal")
        p, fp = self.params, self.footprint
        g = self.grid(start, goal)
        radius = np.full(g.shape, fp.half_width)
        for _ in range(p.max_checks):
            kappa = g.delta - radius
            free = self._free(g, kappa, start, goal)
            path, cost = self._search(g, kappa, free, start, goal, avoid)
            if path is None:
                raise self._diagnose(g, kappa, start, goal)
            route, failed = self._smooth_and_check(path, cost, start, goal, g.h)
            if failed is None:
                return route
            # Give the turning radius to the cells round the failures, then search again.
            for q in failed:
                i, j = g.cell(q)
                n = math.ceil((fp.radius + p.clearance) / g.h) + 1
                sl = (slice(max(i - n, 0), i + n + 1), slice(max(j - n, 0), j + n + 1))
                radius[sl] = fp.radius
        # Still short where FCL looked: no way that the platform's bodies confirm.
        raise self._diagnose(g, g.delta - radius, start, goal)

    def _free(self, g: _Grid, kappa, start, goal) -> np.ndarray:
        """Free cells. Round an endpoint whose own cell is short of the clearance (a robot
        parked near a wall), within the platform's radius, also the cells at least as clear
        as the endpoint's: the way out is never tighter than where the robot already is."""
        free = kappa >= self.params.clearance
        for e in (start, goal):
            i, j = g.cell(e)
            if not free[i, j]:
                n = math.ceil(self.footprint.radius / g.h)
                sl = (slice(max(i - n, 0), i + n + 1), slice(max(j - n, 0), j + n + 1))
                X, Y = np.meshgrid(g.xs[sl[0]], g.ys[sl[1]], indexing="ij")
                near = np.hypot(X - e[0], Y - e[1]) <= self.footprint.radius
                free[sl] |= near & (kappa[sl] >= kappa[i, j])
                free[i, j] = True
        return free

    def _search(self, g: _Grid, kappa, free, start, goal, avoid=()):
        p = self.params
        nx, ny = g.shape
        index = np.full(g.shape, -1, dtype=np.int64)
        n = int(free.sum())
        index[free] = np.arange(n)
        f = 1.0 + p.penalty * (np.maximum(0.0, p.preferred - kappa) / p.preferred) ** 2
        for centre, r in avoid:
            X, Y = np.meshgrid(g.xs, g.ys, indexing="ij")
            f = f + 20.0 * (1.0 + p.penalty) * (np.hypot(X - centre[0], Y - centre[1]) < r)
        rows, cols, weights = [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            a = (slice(0, nx - di), slice(max(0, -dj), ny - max(0, dj)))
            b = (slice(di, nx), slice(max(0, dj), ny - max(0, -dj)))
            both = free[a] & free[b]
            rows.append(index[a][both])
            cols.append(index[b][both])
            weights.append(g.h * math.hypot(di, dj) * 0.5 * (f[a][both] + f[b][both]))
        graph = coo_matrix(
            (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        ).tocsr()
        s = index[g.cell(start)]
        t = index[g.cell(goal)]
        dist, pred = dijkstra(graph, directed=False, indices=int(s), return_predecessors=True)
        if not np.isfinite(dist[t]):
            return None, math.inf
        cells = np.argwhere(free)  # row k is the cell of node k (index order = C order)
        chain = [int(t)]
        while chain[-1] != s:
            chain.append(int(pred[chain[-1]]))
        ij = cells[chain[::-1]]
        path = np.column_stack([g.xs[ij[:, 0]], g.ys[ij[:, 1]]])
        return path, float(dist[t])

    def _smooth_and_check(self, path, cost, start, goal, h):
        """The smoothed route and the points where FCL finds it short (None: it is clear)."""
        p = self.params
        pts = np.vstack([start, path[1:-1], goal]) if len(path) > 2 else np.vstack([start, goal])
        pts = _resample(pts, h)
        sigma = p.smoothing / h
        route = None
        radius = self.footprint.radius

        def end_clearance(r: Route) -> np.ndarray:
            # Within the platform's radius of an endpoint, the route may be as tight as the
            # endpoint is at its best heading (the caller placed the robot there).
            out = np.full(len(r), np.inf)
            for e, near in ((start, r.s < radius), (goal, r.s > r.length - radius)):
                out[near] = self._best_clearance(e)
            return out

        while True:
            smooth = pts.copy()
            if sigma > 0.0 and len(pts) > 3:
                smooth = np.column_stack(
                    [gaussian_filter1d(pts[:, k], sigma, mode="nearest") for k in (0, 1)]
                )
                smooth[0], smooth[-1] = start, goal
            route = self._route(smooth, cost, h)
            bad = route.clearance < np.minimum(p.clearance, end_clearance(route)) - 1e-9
            if not bad.any():
                return route, None
            if sigma < 0.5:
                return route, route.points[bad]
            sigma = 0.0 if sigma < 1.0 else sigma / 2.0

    def _best_clearance(self, p, headings: int = 16) -> float:
        """[m] the platform's FCL clearance at ``p`` at the best of ``headings`` headings."""
        if not len(self.scene):
            return math.inf
        q = np.tile(self.robot.neutral_configuration(), (headings, 1))
        q[:, :2] = p
        q[:, 2] = np.linspace(-math.pi, math.pi, headings, endpoint=False)
        return float(self.scene.clearances(self.geometry, q, max_distance=self._cap()).max())

    def _route(self, pts, cost, h) -> Route:
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        keep = np.concatenate([[True], seg > 1e-9])
        pts = pts[keep]
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        if len(pts) < 2:
            pts = np.vstack([pts, pts])
            s = np.array([0.0, 0.0])
        tangent = np.gradient(pts, axis=0) if len(pts) > 2 else np.diff(pts, axis=0).repeat(2, 0)
        heading = np.unwrap(np.arctan2(tangent[:, 1], tangent[:, 0]))
        cap = self._cap()
        q = np.tile(self.robot.neutral_configuration(), (len(pts), 1))
        q[:, :2] = pts
        q[:, 2] = heading
        clearance = (
            self.scene.clearances(self.geometry, q, max_distance=cap)
            if len(self.scene)
            else np.full(len(pts), cap)
        )
        return Route(
            pts, s, heading, clearance, cap, self.params.clearance, self.footprint.width, h, cost
        )

    # ----------------------------------------------------------- diagnosis
    def _diagnose(self, g: _Grid, kappa, start, goal) -> NoRouteError:
        p = self.params
        si, ti = g.cell(start), g.cell(goal)

        def regions(threshold):
            free = kappa >= threshold
            free[si] = free[ti] = True
            lab, _ = ndimage.label(free, structure=_EIGHT)
            return free, lab

        # The largest threshold at which start and goal are connected (bisection).
        lo, hi = float(kappa.min()) - 1.0, p.clearance
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            _, lab = regions(mid)
            if lab[si] == lab[ti]:
                lo = mid
            else:
                hi = mid
            if hi - lo < 0.25 * g.h:
                break
        # The pinch: cells of the band [lo, hi) (connected at `lo`, not yet at `hi`) next to
        # both the start's and the goal's regions at `hi` (the nearest such cells).
        _, lab_hi = regions(hi)
        band = (kappa >= lo) & (kappa < hi)
        a, b = lab_hi == lab_hi[si], lab_hi == lab_hi[ti]
        pinch = np.zeros_like(band)
        for _ in range(math.ceil(2.0 / g.h)):
            a = ndimage.binary_dilation(a, structure=_EIGHT) & (band | a)
            b = ndimage.binary_dilation(b, structure=_EIGHT) & (band | b)
            pinch = a & b & band
            if pinch.any():
                break
        location, gap, pinch_obstacles = None, 0.0, set()
        if pinch.any():
            cells = np.argwhere(pinch)
            k = int(np.argmax(kappa[pinch]))
            i, j = cells[k]
            location = g.centre(i, j)
            gap = max(0.0, 2.0 * float(g.delta[i, j]))
            d = np.array([signed_distance(s, location[None])[0] for s in self.sections])
            if len(d):
                pinch_obstacles = {
                    self.sections[m].index for m in np.flatnonzero(d <= d.min() + 2.0 * g.h)
                }
        # The obstacles that border both the start's and the goal's free regions.
        free, lab = regions(p.clearance)
        blocked = ~free
        touching = []
        for c in (si, ti):
            ring = ndimage.binary_dilation(lab == lab[c], structure=_EIGHT, iterations=2) & blocked
            touching.append(set(np.unique(g.label[ring]).tolist()) - {-1})
        closing = (touching[0] & touching[1]) | pinch_obstacles
        if not closing:
            closing = touching[0] if len(touching[0]) <= len(touching[1]) else touching[1]
        return NoRouteError(start, goal, sorted(closing), gap, self.needed_width, location)


def _point(p, name: str) -> np.ndarray:
    a = np.asarray(p, dtype=float).ravel()
    if a.shape[0] < 2 or not np.all(np.isfinite(a[:2])):
        raise PlanningError(f"the route's {name} must be 2 finite numbers [x, y] in m, got {p!r}")
    return a[:2].copy()


def _resample(pts: np.ndarray, step: float) -> np.ndarray:
    """Points every ``step`` [m] of arc length along the polyline (ends kept)."""
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0.0:
        return pts[:1].repeat(2, 0)
    n = max(2, math.ceil(s[-1] / step) + 1)
    u = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(u, s, pts[:, 0]), np.interp(u, s, pts[:, 1])])


def plan_route(robot: Robot, scene: Scene, start, goal, params: RouteParams | None = None) -> Route:
    """:meth:`RoutePlanner.plan` in one call (builds the grid each time)."""
    return RoutePlanner(robot, scene, params).plan(start, goal)
