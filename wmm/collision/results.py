r"""Results of the distance queries: one body-obstacle pair, and the report of a whole query.

Sign convention (every field, every query): ``distance > 0`` is a clearance;
``distance <= 0`` is a **collision**, with ``-distance`` the penetration depth
(FCL's signed distance) and ``in_collision`` set. A penetrating pair is never
reported with a positive distance.

The ``normal`` is the unit vector from the obstacle to the robot body, along
``point_robot - point_obstacle`` when the pair is apart and against it when
they overlap. It is the gradient of the pair's distance with respect to a
translation ``t`` of the robot body (tested against finite differences):

.. math:: \frac{\partial d}{\partial t} = n^T, \qquad
          \frac{\partial d}{\partial q} = n^T J_{p}(q)

with ``J_p`` the Jacobian of the robot-side nearest point, the chain rule a
potential-field planner needs for the repulsive force of the potential of Eq. (14).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = ["DistanceReport", "PairDistance"]


class PairDistance(NamedTuple):
    """Distance between one robot body and one obstacle (world frame).

    Attributes:
        body: URDF link of the robot body.
        body_index: its index in ``RobotGeometry.body_names``.
        obstacle_index: index of the obstacle in ``Scene.obstacles``.
        distance: signed distance [m]; ``<= 0`` in collision (minus the depth).
        point_robot: (3,) read-only nearest point on the body [m] (in
            collision: the body's point deepest inside the obstacle).
        point_obstacle: (3,) read-only nearest point on the obstacle [m].
        normal: (3,) read-only unit normal from the obstacle to the body.
        in_collision: ``distance <= 0``.
        element_index: which of the body's collision elements is nearest.
    """

    body: str
    body_index: int
    obstacle_index: int
    distance: float
    point_robot: np.ndarray
    point_obstacle: np.ndarray
    normal: np.ndarray
    in_collision: bool
    element_index: int


@dataclass(frozen=True)
class DistanceReport:
    """Every body-obstacle pair closer than ``max_distance`` at one configuration.

    Attributes:
        pairs: one :class:`PairDistance` per (body, obstacle) closer than
            ``max_distance``, sorted by ``(body_index, obstacle_index)``; a body
            with several collision elements counts its nearest element.
        body_names: the bodies queried, in ``RobotGeometry`` order.
        body_nearest: for each of ``body_names``, its nearest pair, or ``None``
            when no obstacle is within ``max_distance``.
        max_distance: the influence distance rho_0 of the query [m].
        min_distance: the smallest pair distance [m]; ``inf`` when no pair is
            within ``max_distance``.
        nearest_body: body of the smallest pair, or ``None``.
        nearest_obstacle: obstacle index of the smallest pair, or ``None``.
        collision: whether any pair is in collision.
        narrow_phase_calls: element-obstacle distances FCL's traversal asked
            for (the broad phase's work; the brute force makes
            ``n_elements * n_obstacles``).
        q: (nq,) read-only configuration of the query, or ``None`` when the
            bodies were placed by hand.
    """

    pairs: tuple[PairDistance, ...]
    body_names: tuple[str, ...]
    body_nearest: tuple[PairDistance | None, ...]
    max_distance: float
    min_distance: float
    nearest_body: str | None
    nearest_obstacle: int | None
    collision: bool
    narrow_phase_calls: int
    q: np.ndarray | None = None

    @property
    def nearest(self) -> PairDistance | None:
        """The smallest pair, or ``None``."""
        best = [p for p in self.body_nearest if p is not None]
        return min(best, key=lambda p: p.distance) if best else None

    def for_body(self, body: str) -> tuple[PairDistance, ...]:
        """The pairs of ``body`` (empty when none is within ``max_distance``)."""
        return tuple(p for p in self.pairs if p.body == body)

    def distance_matrix(self, n_obstacles: int) -> np.ndarray:
        """(n_bodies, n_obstacles) pair distances [m], ``inf`` where beyond ``max_distance``."""
        out = np.full((len(self.body_names), n_obstacles), np.inf)
        for p in self.pairs:
            out[p.body_index, p.obstacle_index] = p.distance
        return out
