r"""Static obstacles: frozen, validated shapes with their FCL geometry and a closed-form distance.

The paper's obstacles (Table III) are circles ``(x, y, R)`` in the plane; here
they are vertical :class:`Cylinder` s standing on the ground. The paper gives no
heights; the default 2.0 m (:data:`DEFAULT_CYLINDER_HEIGHT`) is the extent of its
3-D figure (z in [0, 2] m), and is taller than either robot, so the arm cannot
reach over an obstacle.

Every obstacle

* validates in construction and raises :class:`~wmm.errors.PlanningError`
  naming the field (``Cylinder.radius must be ...``);
* builds a new FCL geometry in its own frame (:meth:`Obstacle.fcl_geometry`) and
  the frame's placement in the world (:meth:`Obstacle.fcl_transform`);
* has an exact signed distance to a point, :meth:`Obstacle.distance_to_point`
  (negative inside), written out in closed form, against which the tests
  check FCL.

All lengths are in metres, angles in radians, in the world frame (z up).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import field
from typing import TYPE_CHECKING, Annotated

import fcl
import numpy as np
from pydantic import BeforeValidator

from ..errors import PlanningError
from ..validation import (
    MAX_COORDINATE,
    Angle,
    Coordinate,
    FieldError,
    Size,
    file_path,
    real,
    validated_dataclass,
    vector,
)
from .convex import ConvexHull, fcl_convex, load_convex_hull, point_distance

__all__ = ["DEFAULT_CYLINDER_HEIGHT", "Box", "Cylinder", "Mesh", "Obstacle", "Sphere"]

#: Height [m] of a :class:`Cylinder` when none is given: the paper's 3-D figure
#: spans z in [0, 2] m (Table III gives only the circles).
DEFAULT_CYLINDER_HEIGHT = 2.0


#: Field types (wmm.validation): coordinates within MAX_COORDINATE, sizes within
#: [MIN_SIZE, MAX_SIZE], angles within MAX_ANGLE.
if TYPE_CHECKING:  # what the validator makes of the field, for the checker
    _Point = tuple[float, float, float]
else:
    _Point = vector(Coordinate, 3, what="numbers")


def _rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class Obstacle(ABC):
    """A static obstacle: FCL geometry, its world placement and an exact point distance."""

    @abstractmethod
    def fcl_geometry(self) -> fcl.CollisionGeometry:
        """A new FCL geometry in the obstacle's own frame (one per collision object)."""

    @property
    @abstractmethod
    def rotation(self) -> np.ndarray:
        """(3, 3) orientation of the obstacle frame in the world."""

    @property
    @abstractmethod
    def translation(self) -> np.ndarray:
        """(3,) origin of the obstacle frame in the world [m]."""

    @abstractmethod
    def distance_to_point(self, p: np.ndarray) -> float:
        """Signed distance [m] from the world point ``p`` (3,) to the surface; < 0 inside."""

    def fcl_transform(self) -> fcl.Transform:
        """World placement of the obstacle frame."""
        return fcl.Transform(self.rotation, self.translation)

    def collision_object(self) -> fcl.CollisionObject:
        """A new, placed ``fcl.CollisionObject`` (its own geometry)."""
        return fcl.CollisionObject(self.fcl_geometry(), self.fcl_transform())

    def _local(self, p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        if p.shape != (3,):
            raise PlanningError(f"point must have shape (3,) [m], got shape {p.shape}")
        return self.rotation.T @ (p - self.translation)


@validated_dataclass(PlanningError)
class Cylinder(Obstacle):
    r"""Vertical cylinder of radius ``radius`` on the circle ``(x, y)``, from ``z_min`` up.

    Attributes:
        x, y: centre of the circle [m] (Table III).
        radius: R [m], > 0.
        height: [m], > 0; default :data:`DEFAULT_CYLINDER_HEIGHT`.
        z_min: height of the bottom face [m]; 0 stands it on the ground.

    .. math::
        d(p) = \begin{cases}
            \max(r - R, |z - z_c| - h/2) & \text{inside} \\
            \lVert (\max(r - R, 0), \max(|z - z_c| - h/2, 0)) \rVert & \text{outside}
        \end{cases}

    with ``r`` the horizontal distance of p to the axis and ``z_c`` the mid-height.
    """

    x: Coordinate
    y: Coordinate
    radius: Size
    height: Size = DEFAULT_CYLINDER_HEIGHT
    z_min: Coordinate = 0.0

    @property
    def rotation(self) -> np.ndarray:
        return np.eye(3)

    @property
    def translation(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z_min + 0.5 * self.height])

    def fcl_geometry(self) -> fcl.Cylinder:
        return fcl.Cylinder(self.radius, self.height)  # FCL's axis is z, centred

    def distance_to_point(self, p: np.ndarray) -> float:
        local = self._local(p)
        d_radial = math.hypot(local[0], local[1]) - self.radius
        d_axial = abs(local[2]) - 0.5 * self.height
        if d_radial <= 0.0 and d_axial <= 0.0:
            return max(d_radial, d_axial)
        return math.hypot(max(d_radial, 0.0), max(d_axial, 0.0))


@validated_dataclass(PlanningError)
class Sphere(Obstacle):
    r"""Sphere: ``d(p) = |p - c| - r``.

    Attributes:
        center: (3,) centre [m].
        radius: r [m], > 0.
    """

    center: _Point
    radius: Size

    @property
    def rotation(self) -> np.ndarray:
        return np.eye(3)

    @property
    def translation(self) -> np.ndarray:
        return np.array(self.center)

    def fcl_geometry(self) -> fcl.Sphere:
        return fcl.Sphere(self.radius)

    def distance_to_point(self, p: np.ndarray) -> float:
        return float(np.linalg.norm(self._local(p))) - self.radius


@validated_dataclass(PlanningError)
class Box(Obstacle):
    r"""Box of edge lengths ``size`` centred at ``center``, turned by ``yaw`` about the vertical.

    Attributes:
        center: (3,) centre [m].
        size: (3,) edge lengths along the box's own x, y, z [m], each > 0.
        yaw: rotation about the world z axis [rad].

    With ``u = |R^T (p - c)| - size / 2`` (elementwise):
    ``d(p) = |max(u, 0)| + min(max_i u_i, 0)``.
    """

    center: _Point
    size: vector(Size, 3, what="numbers")
    yaw: Angle = 0.0

    @property
    def rotation(self) -> np.ndarray:
        return _rot_z(self.yaw)

    @property
    def translation(self) -> np.ndarray:
        return np.array(self.center)

    def fcl_geometry(self) -> fcl.Box:
        return fcl.Box(*self.size)

    def distance_to_point(self, p: np.ndarray) -> float:
        u = np.abs(self._local(p)) - 0.5 * np.asarray(self.size)
        return float(np.linalg.norm(np.maximum(u, 0.0)) + min(u.max(), 0.0))


@validated_dataclass(PlanningError)
class Mesh(Obstacle):
    """A mesh file (any format trimesh reads), collided as its convex hull.

    Attributes:
        path: mesh file; loaded (and checked) in construction.
        position: (3,) world position of the mesh origin [m].
        yaw: rotation about the world z axis [rad].
        scale: uniform scale of the mesh's vertices [-], > 0.

    The FCL geometry is the hull (``fcl.Convex``, :mod:`wmm.collision.convex`
    says why), so :meth:`distance_to_point` is the exact distance to the hull.
    """

    path: Annotated[str, BeforeValidator(file_path)]
    position: _Point = (0.0, 0.0, 0.0)
    yaw: Angle = 0.0
    scale: real(gt=0.0, le=1e4, unit="-") = 1.0
    hull: ConvexHull = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        try:
            hull = load_convex_hull(self.path, (self.scale,) * 3)
        except ValueError as exc:
            raise FieldError("path", f"is not a usable mesh: {exc}") from exc
        extent = (
            float(np.max(np.abs(hull.vertices))) if np.all(np.isfinite(hull.vertices)) else math.inf
        )
        if not extent + float(np.max(np.abs(self.position))) <= MAX_COORDINATE:
            raise FieldError(
                "path",
                f"reaches {extent:.3g} m from its origin (scaled by {self.scale:g}): the mesh "
                f"must stay within {MAX_COORDINATE:g} m of the world's origin",
            )
        object.__setattr__(self, "hull", hull)

    @property
    def rotation(self) -> np.ndarray:
        return _rot_z(self.yaw)

    @property
    def translation(self) -> np.ndarray:
        return np.array(self.position)

    def fcl_geometry(self) -> fcl.Convex:
        return fcl_convex(self.hull)

    def distance_to_point(self, p: np.ndarray) -> float:
        return float(point_distance(self.hull, self._local(p))[0])
