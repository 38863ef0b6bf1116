r"""Distance queries between a robot and static obstacles, pruned by FCL's broad phase.

:class:`Scene` holds the obstacles in one ``fcl.DynamicAABBTreeCollisionManager``
built once; :class:`~wmm.collision.RobotGeometry` keeps the robot's elements
in a second one, refitted at each ``update(q)``. A query walks the two trees
against each other with python-fcl's *distance* traversal (one call into FCL
per query): the callback computes the narrow-phase distance of each leaf pair
FCL reaches, records it when it is below ``max_distance`` (the influence
distance rho_0 of the repulsive potential, Eq. (14)) and hands
``max_distance`` back as the traversal's current bound, so FCL skips every
pair of subtrees whose AABBs are farther apart than rho_0. The narrow phase
runs only on obstacles near the robot, and the cost grows like the tree depth,
``O(log N)``, not like the number of obstacles N (docs/collision.md has the
measured numbers). :meth:`Scene.clearance` does the same with the running
minimum as the bound (a nearest-neighbour search) and FCL's compiled default
callback.

**The screen.** Before any of this, a query with a finite bound asks
:mod:`wmm.collision.screen` for a lower bound of every element-obstacle distance
(each element's bounding ball against the obstacles' exact point distances, one
vectorised pass). Where it is beyond the bound by :data:`~wmm.collision.screen.SCREEN_MARGIN`,
FCL would find nothing below the bound, and the query answers without it: the same
answer, without the traversal's Python callbacks and, in a batch
(:meth:`Scene.clearances`), without placing the elements.

Narrow phase, per pair (what python-fcl 0.7 does is checked in
``tests/collision/test_collision_fcl.py``; docs/collision.md has the measurements):

1. ``fcl.distance`` **without** signed distance. For sphere-sphere,
   sphere-box and sphere-cylinder FCL then uses its closed forms (exact to
   round-off); other pairs use libccd's GJK (tolerance 1e-6; errors median
   3e-7 m, worst seen 2e-4 m). For overlapping shapes this returns ``-1``
   (not a depth) and zero nearest points. (Asking for signed distance here
   would route the sphere pairs through GJK too, flexible-collision-library/fcl#294, and cost
   them their exactness.)
2. Only for overlaps: ``fcl.collide`` for the contact depth (MPR, bounded
   cost) and, when that is at most ``exact_depth_limit``, ``fcl.distance``
   **with** signed distance (EPA: the minimum depth to ~1e-6 m and the two
   deepest points). See :meth:`Scene._penetration`.

A penetrating pair is reported with ``distance = -depth <= 0`` and
``in_collision``; see :mod:`wmm.collision.results` for the fields.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import fcl
import numpy as np

from ..errors import ConfigurationError, PlanningError
from ..interrupt import latch
from .obstacles import Obstacle
from .results import DistanceReport, PairDistance
from .robot_geometry import RobotGeometry
from .screen import SCREEN_MARGIN, ObstacleBounds

__all__ = ["DEFAULT_EXACT_DEPTH_LIMIT", "DEGENERATE_SEPARATION", "Scene"]

#: Separation [m] of the two nearest points below which their difference gives
#: no direction; the normal then comes from FCL's contact normal (or the
#: centres) instead.
DEGENERATE_SEPARATION = 1e-9
#: Default :attr:`Scene.exact_depth_limit` [m]: deeper than the largest
#: penetration a grazing contact produces (a few cm), shallower than the
#: configurations where EPA's cost explodes (a body deep inside an obstacle).
DEFAULT_EXACT_DEPTH_LIMIT = 0.05
#: Rows of :meth:`Scene.clearances` whose element poses are computed at once (TIAGo: 2.5 kB
#: a row).
_BLOCK_ROWS = 4096
#: Bound [m] of the second, collision-only pass of :meth:`Scene.clearance`.
_CONTACT_BOUND = 1e-9
#: Element-obstacle pairs up to which :meth:`Scene.distances` screens pair by pair instead
#: of FCL's traversal (above it, the bounds' arrays cost more than the traversal saves).
PAIR_SCREEN_MAX = 4096
#: [m] how far beyond the least distance computed at a row a pair's lower bound must be
#: for :meth:`Scene._swept_clearances` to leave it: five times GJK's worst error seen
#: (module docstring), so that no pair GJK would put nearer is left.
_SWEPT_MARGIN = 1e-3


def _check_max_distance(max_distance: float) -> float:
    value = float(max_distance)
    if not value > 0.0:  # also rejects NaN; inf is allowed (no pruning)
        raise PlanningError(
            f"max_distance must be > 0 [m] (inf for no bound), got {max_distance!r}"
        )
    return value


class _Collector:
    """Traversal callback: narrow phase on each leaf pair FCL reaches, record pairs below the bound."""

    def __init__(self, request: fcl.DistanceRequest, bound: float) -> None:
        self.request = request
        self.bound = bound
        #: ``(id(geometry 1), id(geometry 2), distance, result)`` below the bound.
        self.hits: list[tuple[int, int, float, fcl.DistanceResult]] = []
        self.calls = 0

    def callback(self, o1: fcl.CollisionObject, o2: fcl.CollisionObject, _data) -> tuple:
        # FCL passes (leaf of the scene's tree, leaf of the robot's tree), as
        # its default callback (used by Scene.clearance) does; keeping that
        # order everywhere makes GJK, which is not symmetric to ~1e-6, give
        # the same numbers in every query. The callback gets fresh wrappers:
        # the geometries in the result say who is who.
        self.calls += 1
        result = fcl.DistanceResult()
        d = fcl.distance(o1, o2, self.request, result)
        if d < self.bound:
            self.hits.append((id(result.o1), id(result.o2), d, result))
        return False, self.bound


def _contact_normal(
    robot_object: fcl.CollisionObject, obstacle_object: fcl.CollisionObject
) -> np.ndarray:
    """Normal from the obstacle to the robot where the nearest points coincide (touching).

    FCL's contact normal (which points from o1, the robot, to o2); failing
    that, the direction between the two objects' origins; failing that, +z.
    """
    request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
    result = fcl.CollisionResult()
    if fcl.collide(robot_object, obstacle_object, request, result) and result.contacts:
        n = -np.asarray(result.contacts[0].normal, dtype=float)
        if np.linalg.norm(n) > 0.5:
            return n / np.linalg.norm(n)
    centres = robot_object.getTranslation() - obstacle_object.getTranslation()
    length = float(np.linalg.norm(centres))
    return centres / length if length > DEGENERATE_SEPARATION else np.array([0.0, 0.0, 1.0])


class Scene:
    """Static obstacles in an FCL broad-phase tree, and the distance queries against them.

    Args:
        obstacles: :class:`~wmm.collision.Obstacle` s (``Cylinder``, ``Sphere``,
            ``Box``, ``Mesh``); their order gives ``obstacle_index``.
        exact_depth_limit: [m] penetrations up to this depth are measured
            exactly (EPA, the minimum translation depth); deeper ones get FCL's
            contact depth (MPR), which is bounded in cost but may overestimate.
            ``inf`` always uses EPA, 0 never.
        screen: answer the queries the screen settles without FCL (module docstring); the
            answers are the same either way (``False``: for comparisons and benchmarks).

    Raises:
        PlanningError: an entry is not an obstacle, or the limit is negative.
    """

    def __init__(
        self,
        obstacles: Iterable[Obstacle],
        *,
        exact_depth_limit: float = DEFAULT_EXACT_DEPTH_LIMIT,
        screen: bool = True,
    ) -> None:
        limit = float(exact_depth_limit)
        if not limit >= 0.0:
            raise PlanningError(
                f"exact_depth_limit must be >= 0 [m] (inf: always EPA), got {exact_depth_limit!r}"
            )
        #: Penetration depth [m] up to which the exact (EPA) depth is computed.
        self.exact_depth_limit = limit
        obstacles = tuple(obstacles)
        for i, obstacle in enumerate(obstacles):
            if not isinstance(obstacle, Obstacle):
                raise PlanningError(
                    f"obstacles[{i}] must be a Cylinder, Sphere, Box or Mesh, got "
                    f"{type(obstacle).__name__}"
                )
        self.obstacles: tuple[Obstacle, ...] = obstacles
        self._geometries = tuple(o.fcl_geometry() for o in obstacles)
        self._objects = tuple(
            fcl.CollisionObject(g, o.fcl_transform())
            for g, o in zip(self._geometries, obstacles, strict=True)
        )
        self._index_of = {id(g): k for k, g in enumerate(self._geometries)}
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        self._manager.registerObjects(list(self._objects))
        self._manager.setup()
        self._request_unsigned = fcl.DistanceRequest(enable_nearest_points=True)
        self._request_contact = fcl.CollisionRequest(num_max_contacts=4, enable_contact=True)
        self._request_signed = fcl.DistanceRequest(
            enable_nearest_points=True, enable_signed_distance=True
        )
        self._bounds = ObstacleBounds(obstacles)
        #: Whether queries consult the screen (module docstring); settable, for comparisons.
        self.screen = bool(screen)
        #: Queries (or rows of a batch) the screen answered without FCL (module docstring).
        self.screened = 0

    def _clear_of(self, translations: np.ndarray, radii: np.ndarray, bound: float) -> np.ndarray:
        """Whether the screen shows every element farther than ``bound`` [m] from every
        obstacle, for element positions ``translations`` (..., n, 3): (...,) bools."""
        if not (self.screen and self._bounds.complete):
            return np.zeros(np.shape(translations)[:-2], dtype=bool)
        lower = (self._bounds.lower_bound(translations) - radii).min(axis=-1)
        return lower >= bound + SCREEN_MARGIN

    def __len__(self) -> int:
        return len(self.obstacles)

    def __repr__(self) -> str:
        return f"Scene({len(self.obstacles)} obstacles)"

    @property
    def bounds(self) -> ObstacleBounds:
        """The screen's view of the obstacles (:class:`~wmm.collision.screen.ObstacleBounds`)."""
        return self._bounds

    @property
    def collision_objects(self) -> tuple[fcl.CollisionObject, ...]:
        """The obstacles' FCL objects, in :attr:`obstacles` order."""
        return self._objects

    # ------------------------------------------------------------- full query
    def distances(
        self,
        geometry: RobotGeometry,
        q: np.ndarray | None,
        max_distance: float,
        *,
        broad_phase: bool = True,
        screen: bool = True,
    ) -> DistanceReport:
        """Every body-obstacle pair closer than ``max_distance`` at ``q``.

        Args:
            geometry: the robot's collision bodies.
            q: (nq,) reduced configuration; ``None`` keeps the current
                placement (after ``geometry.update`` or ``set_body_placement``).
            max_distance: rho_0 [m], > 0 (``inf``: every pair). Pairs at or
                beyond it are not reported, and the broad phase skips the
                obstacles whose bounding boxes are farther away.
            broad_phase: ``False`` computes every element-obstacle pair (the
                brute-force reference the tests compare against).
            screen: ``False`` skips the screen (module docstring) for a caller that has
                just screened this placement itself.

        Returns:
            The :class:`DistanceReport`; pairs in collision have
            ``distance <= 0`` and ``in_collision``.
        """
        max_distance = _check_max_distance(max_distance)
        if q is not None:
            geometry.update(q)
        if (
            broad_phase
            and screen
            and self._clear_of(geometry.element_translations, geometry.element_radii, max_distance)
        ):
            self.screened += 1
            return self.empty_report(geometry, max_distance, 0)
        hits, calls = self._collect(geometry, max_distance, broad_phase)
        return self._report(geometry, hits, max_distance, calls)

    @staticmethod
    def empty_report(
        geometry: RobotGeometry, max_distance: float, calls: int = 0
    ) -> DistanceReport:
        """The report of a query of ``geometry`` that found no pair below ``max_distance``
        [m] after ``calls`` narrow-phase calls (what :meth:`distances` returns where the
        screen answers)."""
        return DistanceReport(
            pairs=(),
            body_names=geometry.body_names,
            body_nearest=(None,) * geometry.n_bodies,
            max_distance=max_distance,
            min_distance=math.inf,
            nearest_body=None,
            nearest_obstacle=None,
            collision=False,
            narrow_phase_calls=calls,
            q=geometry.q,
        )

    def _collect(
        self, geometry: RobotGeometry, max_distance: float, broad_phase: bool
    ) -> tuple[list[tuple[int, int, float, np.ndarray, np.ndarray]], int]:
        """``(element, obstacle, unsigned distance, point on robot, point on obstacle)`` per
        pair below ``max_distance``, and the number of narrow-phase calls made."""
        collector = _Collector(self._request_unsigned, max_distance)
        n_pairs = len(geometry.elements) * len(self._objects)
        if broad_phase and self.screen and self._bounds.complete and n_pairs <= PAIR_SCREEN_MAX:
            # The screen pair by pair: FCL's distance only where the pair's lower bound
            # (module docstring of wmm.collision.screen) is within the bound. The same
            # calls, on the same objects in the same order of arguments, as the traversal
            # makes for those pairs, so the same numbers; no pair below the bound is left.
            lower = self._bounds.pair_bounds(geometry.element_translations)
            lower -= geometry.element_radii[:, None]
            near = np.argwhere(lower < max_distance + SCREEN_MARGIN).tolist()
            geometry.place_elements(sorted({e for e, _ in near}))
            elements, objects = geometry.elements, self._objects
            for e, k in near:
                collector.callback(objects[k], elements[e].object, None)
        elif broad_phase:
            # FCL calls the callback from Cython, which swallows an exception raised in
            # it (Ctrl-C): the signal waits until the traversal returns.
            with latch.deferred():
                self._manager.distance(geometry.manager, None, collector.callback)
        else:
            geometry.sync()
            for element in geometry.elements:
                for obj in self._objects:
                    collector.callback(obj, element.object, None)
        element_of = geometry.element_of_geometry
        out = []
        for id1, id2, d, result in collector.hits:
            found = self._index_of.get(id1)
            if found is not None:  # as expected: o1 the obstacle
                e, k = element_of[id2], found
                p_obstacle, p_robot = result.nearest_points
            else:
                e, k = element_of[id1], self._index_of[id2]
                p_robot, p_obstacle = result.nearest_points
            out.append((e, k, d, p_robot, p_obstacle))
        # By element, then obstacle, whichever way they were found: a body's nearest element
        # to an obstacle (_resolve) is then the same on a tie too.
        out.sort(key=lambda hit: (hit[0], hit[1]))
        return out, collector.calls

    def _resolve(
        self, geometry: RobotGeometry, hits: list[tuple[int, int, float, np.ndarray, np.ndarray]]
    ) -> dict[tuple[int, int], tuple[int, float, np.ndarray, np.ndarray]]:
        """``(body, obstacle) -> (element, signed distance, p_robot, p_obstacle)``, nearest element."""
        best: dict[tuple[int, int], tuple[int, float, np.ndarray, np.ndarray]] = {}
        body_of = geometry.body_of_element
        for e, k, d, p_robot, p_obstacle in hits:
            if d < 0.0:  # FCL's -1 for an overlap, without points
                d, p_robot, p_obstacle = self._penetration(
                    geometry.elements[e].object, self._objects[k]
                )
            key = (int(body_of[e]), k)
            if key not in best or d < best[key][1]:
                best[key] = (e, float(d), p_robot, p_obstacle)
        return best

    def _penetration(
        self, robot_object: fcl.CollisionObject, obstacle_object: fcl.CollisionObject
    ) -> tuple[float, np.ndarray, np.ndarray]:
        """``(-depth, p_robot, p_obstacle)`` of an overlapping pair; ``-depth <= 0`` always.

        FCL's collision query first (MPR, or FCL's closed forms where one
        shape is a sphere): bounded cost, and its depth is exact for spheres and
        flat faces along the contact normal. When that depth is at most
        :attr:`Scene.exact_depth_limit`, the signed-distance query (EPA) replaces it
        with the minimum translation depth and its witness points. EPA is not
        used deeper in, where a curved body near an obstacle's axis costs it
        up to 0.5 s per pair (docs/collision.md); there the result is MPR's
        depth along its contact normal, with the two points at the contact
        position -+ depth/2 along that normal.
        """
        result = fcl.CollisionResult()
        fcl.collide(robot_object, obstacle_object, self._request_contact, result)
        contact = max(result.contacts, key=lambda c: c.penetration_depth, default=None)
        if contact is None or contact.penetration_depth <= self.exact_depth_limit:
            signed = fcl.DistanceResult()
            d = fcl.distance(robot_object, obstacle_object, self._request_signed, signed)
            p_robot, p_obstacle = signed.nearest_points
            if d > 0.0:
                # EPA disagrees with GJK's overlap by a hair: a pair GJK found
                # overlapping is never reported with d > 0; call it touching
                # (coinciding points: the normal comes from FCL's contact).
                middle = 0.5 * (np.asarray(p_robot) + np.asarray(p_obstacle))
                return 0.0, middle, middle
            return d, p_robot, p_obstacle
        depth = float(contact.penetration_depth)
        toward_obstacle = np.asarray(contact.normal, dtype=float)  # from o1 (robot) to o2
        half = 0.5 * depth * toward_obstacle
        return -depth, contact.pos + half, contact.pos - half

    def _report(
        self,
        geometry: RobotGeometry,
        hits: list[tuple[int, int, float, np.ndarray, np.ndarray]],
        max_distance: float,
        calls: int,
    ) -> DistanceReport:
        if not hits:
            return self.empty_report(geometry, max_distance, calls)
        best = self._resolve(geometry, hits)
        keys = sorted(best)
        n = len(keys)
        distance = np.array([best[key][1] for key in keys], dtype=float)
        p_robot = np.array([best[key][2] for key in keys], dtype=float).reshape(n, 3)
        p_obstacle = np.array([best[key][3] for key in keys], dtype=float).reshape(n, 3)
        normal = self._normals(geometry, keys, best, distance, p_robot, p_obstacle)
        for a in (p_robot, p_obstacle, normal):
            a.setflags(write=False)
        names = geometry.body_names
        pairs = tuple(
            PairDistance(
                body=names[b],
                body_index=b,
                obstacle_index=k,
                distance=float(distance[i]),
                point_robot=p_robot[i],
                point_obstacle=p_obstacle[i],
                normal=normal[i],
                in_collision=bool(distance[i] <= 0.0),
                element_index=best[b, k][0],
            )
            for i, (b, k) in enumerate(keys)
        )
        body_nearest: list[PairDistance | None] = [None] * geometry.n_bodies
        for p in pairs:
            current = body_nearest[p.body_index]
            if current is None or p.distance < current.distance:
                body_nearest[p.body_index] = p
        nearest = pairs[int(np.argmin(distance))] if pairs else None
        return DistanceReport(
            pairs=pairs,
            body_names=names,
            body_nearest=tuple(body_nearest),
            max_distance=max_distance,
            min_distance=nearest.distance if nearest else math.inf,
            nearest_body=nearest.body if nearest else None,
            nearest_obstacle=nearest.obstacle_index if nearest else None,
            collision=bool((distance <= 0.0).any()),
            narrow_phase_calls=calls,
            q=geometry.q,
        )

    def _normals(
        self,
        geometry: RobotGeometry,
        keys: list[tuple[int, int]],
        best: dict[tuple[int, int], tuple[int, float, np.ndarray, np.ndarray]],
        distance: np.ndarray,
        p_robot: np.ndarray,
        p_obstacle: np.ndarray,
    ) -> np.ndarray:
        """(n, 3) unit normals from the obstacle to the robot: the gradient of d in the robot's translation."""
        diff = p_robot - p_obstacle
        length = np.linalg.norm(diff, axis=1)
        ok = length > DEGENERATE_SEPARATION
        sign = np.where(distance > 0.0, 1.0, -1.0)
        normal = np.zeros_like(diff)
        normal[ok] = diff[ok] * (sign[ok] / length[ok])[:, None]
        for i in np.flatnonzero(~ok):
            element = geometry.elements[best[keys[i]][0]]
            normal[i] = _contact_normal(element.object, self._objects[keys[i][1]])
        return normal

    # -------------------------------------------------------------- clearance
    def clearance(
        self, geometry: RobotGeometry, q: np.ndarray | None, max_distance: float = math.inf
    ) -> float:
        """Smallest signed distance [m] between the robot and any obstacle at ``q``.

        ``min(clearance, max_distance)``: a finite ``max_distance`` lets the
        broad phase stop looking past it. In collision the result is ``<= 0``,
        minus the deepest penetration, equal to ``distances(...).min_distance``.
        Cheaper than :meth:`distances` when clear of obstacles: FCL's compiled
        callback, no report, and the traversal's bound is the running minimum
        (a nearest-neighbour search); in collision it takes the penetration
        pass of :meth:`distances` on the overlapping pairs.
        """
        max_distance = _check_max_distance(max_distance)
        if q is not None:
            geometry.update(q)
        if self._clear_of(geometry.element_translations, geometry.element_radii, max_distance):
            self.screened += 1
            return max_distance
        return self._clearance(geometry, max_distance)

    def _clearance(self, geometry: RobotGeometry, max_distance: float) -> float:
        # The same request as distances() (nearest points cost nothing extra):
        # GJK's result depends on it by ~1e-6, and the two queries must agree.
        data = fcl.DistanceData(self._request_unsigned, fcl.DistanceResult(max_distance))
        with latch.deferred():  # see _collect
            self._manager.distance(geometry.manager, data, fcl.defaultDistanceCallback)
        d = data.result.min_distance
        if d > 0.0:
            return min(d, max_distance)
        # In contact or overlapping (FCL's -1): the depth needs the signed pass.
        hits, _ = self._collect(geometry, _CONTACT_BOUND, broad_phase=True)
        best = self._resolve(geometry, hits)
        return min((v[1] for v in best.values()), default=0.0)

    def clearances(
        self,
        geometry: RobotGeometry,
        Q: np.ndarray,
        max_distance: float = math.inf,
        *,
        path: bool = False,
    ) -> np.ndarray:
        """(N,) :meth:`clearance` [m] at each row of ``Q`` (N, nq), e.g. a GA population.

        ``path=True``: the rows are the consecutive samples of a motion (a run's), and
        without a bound the pairs their motion keeps far are not computed again
        (:meth:`_swept_clearances`): the same numbers, a third of the cost of a run's. Rows
        far apart (a population) are left to the traversal: there, each would compute
        nearly every pair.

        Raises:
            ConfigurationError: ``Q`` is not (N, nq) or has non-finite entries.
        """
        max_distance = _check_max_distance(max_distance)
        Q = np.asarray(Q, dtype=float)
        nq = geometry.robot.nq
        if Q.ndim != 2 or Q.shape[1] != nq:
            raise ConfigurationError(f"Q must have shape (N, {nq}), got shape {Q.shape}")
        if not np.isfinite(Q).all():
            bad = int(np.flatnonzero(~np.isfinite(Q).all(axis=1))[0])
            raise ConfigurationError(f"row {bad} of Q has non-finite entries: {Q[bad]}")
        out = np.empty(len(Q))
        if len(Q) == 0:
            return out
        if path and not math.isfinite(max_distance) and self.obstacles:
            return self._swept_clearances(geometry, Q, out)
        # The poses of a block of rows, one screen over all of them, FCL for the rows it
        # leaves; in blocks, so that a long run's samples need no more than a few MB.
        for start in range(0, len(Q), _BLOCK_ROWS):
            block = Q[start : start + _BLOCK_ROWS]
            R, t = geometry.element_poses_rows(block)  # checks each row
            if math.isfinite(max_distance) or not self.obstacles:
                clear = self._clear_of(t, geometry.element_radii, max_distance)
            else:  # the screen cannot answer an unbounded query among obstacles
                clear = np.zeros(len(block), dtype=bool)
            self.screened += int(clear.sum())
            out[start : start + len(block)][clear] = max_distance
            for i in np.flatnonzero(~clear):
                geometry.place(block[i], R[i], t[i])
                out[start + i] = self._clearance(geometry, max_distance)
        if clear[-1]:  # leave the geometry placed at the last row, as a query at it does
            geometry.place(block[-1], R[-1], t[-1])
        return out

    def _swept_clearances(
        self, geometry: RobotGeometry, Q: np.ndarray, out: np.ndarray
    ) -> np.ndarray:
        r"""The unbounded :meth:`clearances` of the consecutive rows of a path ``Q``, the
        narrow phase per pair where the motion leaves a pair in doubt (a run's samples move
        little from one to the next: 37 -> 13 us a row).

        An element moved from pose :math:`(R, t)` to :math:`(R', t')` has moved each of its
        points by at most :math:`\delta = |t' - t| + \lVert R' - R \rVert_F\, r`, ``r`` its
        :attr:`~RobotGeometry.element_radii` ball about its frame's origin, so a pair's
        (signed) distance, ``d`` at the row where it was last computed, is at least
        ``d - sum(delta)`` now (the obstacles are static). The first row computes every pair;
        each later row computes the pair of least bound, then the others whose bound is
        within :data:`_SWEPT_MARGIN` of the least distance computed, in the bounds' order,
        until the next bound is beyond it: none of the pairs left can be nearer, also with
        GJK's errors (module docstring). The pairs, the order (obstacle, element) and the
        request are those of FCL's traversal in :meth:`clearance`: the same numbers
        (tests/collision/test_collision.py). A row with a pair in contact (FCL's ``-1``), or
        one that would compute more pairs than there are elements (a jump), takes
        :meth:`clearance`'s own path; the bounds stay valid through it."""
        elements = [e.object for e in geometry.elements]
        obstacles, request = self._objects, self._request_unsigned
        m = len(obstacles)
        limit = len(elements)
        radii = np.asarray(geometry.element_radii, dtype=float)
        # at[e, o] - cumulative[e] at a row: the lower bound of pair (e, o)'s distance there
        # (-inf: not computed)
        at = np.full((len(elements), m), -math.inf)
        swept = np.zeros(len(elements))
        previous = None
        row = None  # (q, R, t) of the row at hand
        try:
            for start in range(0, len(Q), _BLOCK_ROWS):
                block = Q[start : start + _BLOCK_ROWS]
                R, t = geometry.element_poses_rows(block)  # checks each row
                if previous is not None:  # the motion from the last block's last row
                    R = np.concatenate([previous[0][None], R])
                    t = np.concatenate([previous[1][None], t])
                moved = np.linalg.norm(t[1:] - t[:-1], axis=2) + radii * np.linalg.norm(
                    (R[1:] - R[:-1]).reshape(len(t) - 1, len(elements), 9), axis=2
                )
                cumulative = np.empty((len(t), len(elements)))
                cumulative[0] = swept
                np.cumsum(moved, axis=0, out=cumulative[1:])
                cumulative[1:] += swept
                if previous is not None:
                    R, t, cumulative = R[1:], t[1:], cumulative[1:]
                for i in range(len(block)):
                    now = cumulative[i]
                    Ri, ti = R[i], t[i]
                    row = (block[i], Ri, ti)
                    bound = (at - now[:, None]).ravel()
                    first = int(bound.argmin())
                    cap = math.inf if bound[first] == -math.inf else limit  # the first row
                    fresh: set[int] = set()
                    best = math.inf
                    done = 0
                    pairs = [first]
                    traverse = False
                    while pairs:
                        pair = pairs.pop()
                        if bound[pair] - _SWEPT_MARGIN >= best:
                            break
                        if done >= cap:  # a jump: the traversal is cheaper
                            traverse = True
                            break
                        e, o = divmod(pair, m)
                        obj = elements[e]
                        if e not in fresh:
                            obj.setRotation(Ri[e])
                            obj.setTranslation(ti[e])
                            fresh.add(e)
                        d = fcl.distance(obstacles[o], obj, request, fcl.DistanceResult())
                        done += 1
                        if d <= 0.0:  # in contact: the depth needs the signed pass
                            traverse = True
                            break
                        at[e, o] = d + now[e]
                        if d < best:
                            best = d
                        if done == 1:  # the rest in doubt, nearest bound last (popped first)
                            doubt = bound - _SWEPT_MARGIN < best
                            doubt[first] = False
                            if doubt.any():
                                rest = np.flatnonzero(doubt)
                                pairs = rest[np.argsort(-bound[rest], kind="stable")].tolist()
                    if traverse:
                        geometry.place(*row)
                        best = self._clearance(geometry, math.inf)
                    out[start + i] = best
                swept = cumulative[-1]
                previous = (R[-1], t[-1])
        finally:  # every element placed at the last row reached, as a query at it leaves them
            if row is not None:
                geometry.place(*row)
        return out
