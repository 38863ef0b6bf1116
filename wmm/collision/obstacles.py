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
from dataclasses import dataclass, field
from pathlib import Path

import fcl
import numpy as np

from ..errors import PlanningError
from .convex import ConvexHull, fcl_convex, load_convex_hull, point_distance

__all__ = ["DEFAULT_CYLINDER_HEIGHT", "Box", "Cylinder", "Mesh", "Obstacle", "Sphere"]

#: Height [m] of a :class:`Cylinder` when none is given: the paper's 3-D figure
#: spans z in [0, 2] m (Table III gives only the circles).
DEFAULT_CYLINDER_HEIGHT = 2.0


def _number(
    obj: object, name: str, value: object, *, positive: bool = False, unit: str = "m"
) -> float:
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if ok:
        value = float(value)
        ok = math.isfinite(value) and (value > 0.0 or not positive)
    if not ok:
        bound = "a finite number > 0" if positive else "a finite number"
        raise PlanningError(f"{type(obj).__name__}.{name} must be {bound} [{unit}], got {value!r}")
    return value


def _vector3(obj: object, name: str, value: object, *, positive: bool = False) -> tuple:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        a = None
    ok = a is not None and a.shape == (3,) and bool(np.all(np.isfinite(a)))
    if ok and positive:
        ok = bool(np.all(a > 0.0))
    if not ok:
        what = "3 finite numbers > 0" if positive else "3 finite numbers"
        raise PlanningError(f"{type(obj).__name__}.{name} must be {what} [m], got {value!r}")
    return (float(a[0]), float(a[1]), float(a[2]))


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


@dataclass(frozen=True)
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

    x: float
    y: float
    radius: float
    height: float = DEFAULT_CYLINDER_HEIGHT
    z_min: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "z_min"):
            object.__setattr__(self, name, _number(self, name, getattr(self, name)))
        for name in ("radius", "height"):
            object.__setattr__(self, name, _number(self, name, getattr(self, name), positive=True))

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


@dataclass(frozen=True)
class Sphere(Obstacle):
    r"""Sphere: ``d(p) = |p - c| - r``.

    Attributes:
        center: (3,) centre [m].
        radius: r [m], > 0.
    """

    center: tuple[float, float, float]
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector3(self, "center", self.center))
        object.__setattr__(self, "radius", _number(self, "radius", self.radius, positive=True))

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


@dataclass(frozen=True)
class Box(Obstacle):
    r"""Box of edge lengths ``size`` centred at ``center``, turned by ``yaw`` about the vertical.

    Attributes:
        center: (3,) centre [m].
        size: (3,) edge lengths along the box's own x, y, z [m], each > 0.
        yaw: rotation about the world z axis [rad].

    With ``u = |R^T (p - c)| - size / 2`` (elementwise):
    ``d(p) = |max(u, 0)| + min(max_i u_i, 0)``.
    """

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector3(self, "center", self.center))
        object.__setattr__(self, "size", _vector3(self, "size", self.size, positive=True))
        object.__setattr__(self, "yaw", _number(self, "yaw", self.yaw, unit="rad"))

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


@dataclass(frozen=True)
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

    path: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw: float = 0.0
    scale: float = 1.0
    hull: ConvexHull = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.path, (str, Path)):
            raise PlanningError(f"Mesh.path must be a file path, got {self.path!r}")
        object.__setattr__(self, "path", str(self.path))
        object.__setattr__(self, "position", _vector3(self, "position", self.position))
        object.__setattr__(self, "yaw", _number(self, "yaw", self.yaw, unit="rad"))
        object.__setattr__(
            self, "scale", _number(self, "scale", self.scale, positive=True, unit="-")
        )
        try:
            hull = load_convex_hull(self.path, (self.scale,) * 3)
        except ValueError as exc:
            raise PlanningError(f"Mesh.path: {exc}") from exc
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
