r"""A batched lower bound of the robot-obstacle distances, to skip FCL where it cannot matter.

A query with a bound ``b`` (the influence distance rho_0 of Eq. (14) for the field, the
GA's capped clearance) only needs FCL where some element may be nearer than ``b`` to
some obstacle. Each element lies in the ball of radius ``r_e`` about its frame's
origin ``p_e`` (:func:`element_radii`), and the signed distance to an obstacle is
1-Lipschitz, so

.. math:: d(e, k) \ge d_k(p_e) - r_e ,

with ``d_k`` the obstacle's exact point distance (:meth:`Obstacle.distance_to_point`: a
vertical cylinder, a box turned about z, a sphere) or, for a mesh, the distance to a
ball around its hull. When the least of these bounds is at least
``b + SCREEN_MARGIN``, FCL would find no pair below ``b``: its GJK distances err by at
most 2e-4 m (docs/collision.md), far below the margin, so the query's answer (no pair
for :meth:`Scene.distances`, ``b`` itself for a capped :meth:`Scene.clearance`) is the
one FCL gives, without its traversal and, for a batch, without placing the elements.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .obstacles import Box, Cylinder, Mesh, Obstacle, Sphere

__all__ = ["SCREEN_MARGIN", "ObstacleBounds", "element_radii"]

#: [m] how far beyond a query's bound the screen's lower bound must be for the query to
#: skip FCL: 50 times the largest GJK error seen (2e-4 m, docs/collision.md).
SCREEN_MARGIN = 0.01


def element_radii(elements: Sequence) -> np.ndarray:
    """(n,) radius [m] of the ball about each element's frame origin that holds the element.

    Boxes: half the diagonal; cylinders (along z, centred): ``sqrt(r^2 + (l/2)^2)``;
    spheres: ``r``; convex hulls: the farthest vertex.
    """
    out = np.empty(len(elements))
    for i, e in enumerate(elements):
        if e.kind == "box":
            out[i] = 0.5 * math.sqrt(sum(s * s for s in e.size))
        elif e.kind == "cylinder":
            out[i] = math.hypot(e.size[0], 0.5 * e.size[1])
        elif e.kind == "sphere":
            out[i] = e.size[0]
        else:
            out[i] = float(np.linalg.norm(e.hull.vertices, axis=1).max())
    return out


class ObstacleBounds:
    """``lower_bound(P)``: the least signed distance [m] from points to the obstacles.

    Exact for cylinders, boxes and spheres (the formulas of :mod:`wmm.collision.obstacles`,
    vectorised); for a mesh, the distance to the ball about its hull's vertices (a lower
    bound, since the hull lies in it).
    """

    def __init__(self, obstacles: Sequence[Obstacle]) -> None:
        cyl = [o for o in obstacles if isinstance(o, Cylinder)]
        boxes = [o for o in obstacles if isinstance(o, Box)]
        balls = [
            (np.asarray(o.center, dtype=float), o.radius)
            for o in obstacles
            if isinstance(o, Sphere)
        ]
        #: The obstacles' indices of the cylinders, boxes and balls (spheres, then meshes),
        #: in the order of the bounds' arrays (:meth:`pair_bounds`).
        self._order = (
            [i for i, o in enumerate(obstacles) if isinstance(o, Cylinder)],
            [i for i, o in enumerate(obstacles) if isinstance(o, Box)],
            [i for i, o in enumerate(obstacles) if isinstance(o, Sphere)]
            + [i for i, o in enumerate(obstacles) if isinstance(o, Mesh)],
        )
        self.n_obstacles = len(obstacles)
        for o in obstacles:
            if isinstance(o, Mesh):
                v = o.hull.vertices
                centre_local = 0.5 * (v.min(axis=0) + v.max(axis=0))
                radius = float(np.linalg.norm(v - centre_local, axis=1).max())
                balls.append((o.rotation @ centre_local + o.translation, radius))
        known = len(cyl) + len(boxes) + len(balls)
        #: False when an obstacle of a kind the screen does not know is present (it then
        #: never skips).
        self.complete = known == len(obstacles)
        self._cyl = None
        if cyl:
            self._cyl = (
                np.array([[o.x, o.y, o.z_min + 0.5 * o.height] for o in cyl]),
                np.array([o.radius for o in cyl]),
                np.array([0.5 * o.height for o in cyl]),
            )
        self._box = None
        if boxes:
            self._box = (
                np.array([o.center for o in boxes], dtype=float),
                np.array([o.rotation for o in boxes]),  # (k, 3, 3)
                0.5 * np.array([o.size for o in boxes], dtype=float),
            )
        self._ball = None
        if balls:
            self._ball = (
                np.array([c for c, _ in balls]),
                np.array([r for _, r in balls], dtype=float),
            )

    def pair_bounds(self, points: np.ndarray) -> np.ndarray:
        """(n, k): the signed distance [m] from each point ``points`` (n, 3) to each obstacle,
        in the obstacles' order (exact for cylinders, boxes and spheres, a lower bound for
        meshes, as :meth:`lower_bound`, which is its least over the obstacles). Only where
        :attr:`complete`."""
        P = np.asarray(points, dtype=float)
        out = np.empty((len(P), self.n_obstacles))
        cyl, box, ball = self._order
        if self._cyl is not None:
            c, radius, half = self._cyl
            d = P[:, None, :] - c
            radial = np.hypot(d[..., 0], d[..., 1]) - radius
            axial = np.abs(d[..., 2]) - half
            outside = np.hypot(np.maximum(radial, 0.0), np.maximum(axial, 0.0))
            out[:, cyl] = outside + np.minimum(np.maximum(radial, axial), 0.0)
        if self._box is not None:
            c, R, half = self._box
            local = np.einsum("kji,nkj->nki", R, P[:, None, :] - c)
            u = np.abs(local) - half
            out[:, box] = np.linalg.norm(np.maximum(u, 0.0), axis=-1) + np.minimum(
                u.max(axis=-1), 0.0
            )
        if self._ball is not None:
            c, radius = self._ball
            out[:, ball] = np.linalg.norm(P[:, None, :] - c, axis=-1) - radius
        return out

    def lower_bound(self, points: np.ndarray) -> np.ndarray:
        """(...,) the least over the obstacles of the signed distance from each point
        ``points`` (..., 3) [m] (``inf`` without obstacles)."""
        P = np.asarray(points, dtype=float)
        best = np.full(P.shape[:-1], math.inf)
        if self._cyl is not None:
            c, radius, half = self._cyl
            d = P[..., None, :] - c  # (..., k, 3)
            radial = np.hypot(d[..., 0], d[..., 1]) - radius
            axial = np.abs(d[..., 2]) - half
            outside = np.hypot(np.maximum(radial, 0.0), np.maximum(axial, 0.0))
            inside = np.minimum(np.maximum(radial, axial), 0.0)
            best = np.minimum(best, (outside + inside).min(axis=-1))
        if self._box is not None:
            c, R, half = self._box
            local = np.einsum("kji,...kj->...ki", R, P[..., None, :] - c)  # R^T (p - c)
            u = np.abs(local) - half
            d = np.linalg.norm(np.maximum(u, 0.0), axis=-1) + np.minimum(u.max(axis=-1), 0.0)
            best = np.minimum(best, d.min(axis=-1))
        if self._ball is not None:
            c, radius = self._ball
            d = np.linalg.norm(P[..., None, :] - c, axis=-1) - radius
            best = np.minimum(best, d.min(axis=-1))
        return best
