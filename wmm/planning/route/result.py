"""The planned route: a polyline for P_c with its arc length, heading and clearance.

:class:`Route` is what :class:`~wmm.planning.route.RoutePlanner` returns. Its
:meth:`Route.project` finds the robot's place on it (the nearest point of the
polyline, optionally searched only in a window of arc length, so that a route
that comes back near itself is not short-cut), and :meth:`Route.lookahead` the
point a given arc length ahead of that place: the moving subgoal a
potential field can pull towards.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = ["Route", "RoutePoint"]


def _clip(x, lo, hi):
    """``np.clip`` of one number without numpy's call (a route's queries make several an
    update of the planner): ``min(max(x, lo), hi)``, the same result for numbers, infinities
    and ties (a review compared them; a NaN bound, which no caller passes, aside)."""
    return min(max(x, lo), hi)


class RoutePoint(NamedTuple):
    """A place on the route.

    Attributes:
        s: [m] arc length from the route's start.
        point: (2,) the point on the route [m].
        distance: [m] distance of the queried point from the route (0 for :meth:`Route.at`).
        heading: [rad] the route's tangent direction there.
    """

    s: float
    point: np.ndarray
    distance: float
    heading: float


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Route:
    """A collision-free route for the platform point P_c.

    Attributes:
        points: (N, 2) read-only polyline [m], from the start to the goal.
        s: (N,) read-only arc length at each point [m] (``s[0] = 0``).
        heading: (N,) read-only tangent direction [rad], unwrapped.
        clearance: (N,) read-only FCL distance [m] of the platform's bodies to the
            obstacles with P_c at the point and the heading of the route there,
            capped at ``clearance_cap``.
        clearance_cap: [m] the cap of ``clearance`` (the query stops looking farther).
        required: [m] the smallest clearance the planner asked for.
        width: [m] the platform's width (the footprint's, :class:`Footprint`).
        resolution: [m] the grid's cell size.
        cost: the search's cost of the route [m of clearance-weighted length].
    """

    points: np.ndarray
    s: np.ndarray
    heading: np.ndarray
    clearance: np.ndarray
    clearance_cap: float
    required: float
    width: float
    resolution: float
    cost: float

    def __post_init__(self) -> None:
        for name in ("points", "s", "heading", "clearance"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))

    # ------------------------------------------------------------ measures
    @property
    def length(self) -> float:
        """[m] arc length of the whole route."""
        return float(self.s[-1])

    @property
    def start(self) -> np.ndarray:
        """(2,) first point [m]."""
        return self.points[0]

    @property
    def goal(self) -> np.ndarray:
        """(2,) last point [m]."""
        return self.points[-1]

    @property
    def min_clearance(self) -> float:
        """[m] the smallest of :attr:`clearance`."""
        return float(self.clearance.min())

    def __len__(self) -> int:
        return len(self.points)

    # ------------------------------------------------------------- queries
    def at(self, s: float) -> RoutePoint:
        """The point at arc length ``s`` [m] (clamped to the route)."""
        s = _clip(float(s), 0.0, self.length)
        k = _clip(int(np.searchsorted(self.s, s, side="right")) - 1, 0, len(self.s) - 2)
        seg = self.s[k + 1] - self.s[k]
        t = 0.0 if seg <= 0.0 else (s - self.s[k]) / seg
        p = self.points[k] + t * (self.points[k + 1] - self.points[k])
        h = self.heading[k] + t * (self.heading[k + 1] - self.heading[k])
        return RoutePoint(s, p, 0.0, float(h))

    def project(self, p: np.ndarray, s_min: float = 0.0, s_max: float = np.inf) -> RoutePoint:
        """The nearest point of the route to ``p`` (2,), searched within ``[s_min, s_max]`` [m].

        The window keeps a projection from jumping to a later part of a route
        that passes near itself (a caller tracking the robot passes a window
        around its last projection).
        """
        p = np.asarray(p, dtype=float)[:2]
        s_min = _clip(float(s_min), 0.0, self.length)
        s_max = _clip(float(s_max), s_min, self.length)
        lo = _clip(int(np.searchsorted(self.s, s_min, side="right")) - 1, 0, len(self.s) - 2)
        hi = _clip(int(np.searchsorted(self.s, s_max, side="left")), lo + 1, len(self.s) - 1)
        a = self.points[lo:hi]
        b = self.points[lo + 1 : hi + 1]
        e = b - a
        ee = np.einsum("ij,ij->i", e, e)
        t = np.where(ee > 0.0, np.einsum("ij,ij->i", p - a, e) / np.where(ee > 0.0, ee, 1.0), 0.0)
        s_seg = self.s[lo:hi] + t.clip(0.0, 1.0) * (self.s[lo + 1 : hi + 1] - self.s[lo:hi])
        # Clamp to the window, then measure.
        s_seg = np.clip(s_seg, s_min, s_max)
        seg = self.s[lo + 1 : hi + 1] - self.s[lo:hi]
        t = np.where(seg > 0.0, (s_seg - self.s[lo:hi]) / np.where(seg > 0.0, seg, 1.0), 0.0)
        nearest = a + t[:, None] * e
        d = np.linalg.norm(nearest - p, axis=1)
        k = int(np.argmin(d))
        h = self.heading[lo + k] + t[k] * (self.heading[lo + k + 1] - self.heading[lo + k])
        return RoutePoint(float(s_seg[k]), nearest[k], float(d[k]), float(h))

    def lookahead(
        self, p: np.ndarray, distance: float, s_min: float = 0.0, s_max: float = np.inf
    ) -> tuple[RoutePoint, RoutePoint]:
        """``(projection of p, the point `distance` [m] of arc length ahead of it)``.

        The second is the route's goal once the projection is within ``distance`` of it.
        """
        here = self.project(p, s_min, s_max)
        return here, self.at(here.s + float(distance))
