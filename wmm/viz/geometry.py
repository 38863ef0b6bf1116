r"""meshcat geometry for URDF visual elements and obstacles, with their placements.

Every function returns a :class:`Drawable`: the meshcat geometry, its material
and the (4, 4) pose of the geometry in its parent frame (the link frame for a
URDF element, the world for an obstacle). Two conventions differ between the
sources and three.js, and are resolved here once:

* A URDF (and wmm's :class:`~wmm.collision.Cylinder`) cylinder has its axis
  along its own z; a three.js ``CylinderGeometry`` along its y. The pose gets
  a rotation :math:`R_x(+\pi/2)`, which maps y onto z.
* Meshes (STL, OBJ, Collada ``.dae``, anything trimesh reads) are loaded once
  per ``(file, scale)`` and handed to meshcat as triangles
  (``TriangularMeshGeometry``), split along sharp edges so that the browser's
  vertex normals shade flat faces flat. The colour is the URDF material's,
  else the mesh's own (Collada materials), else :data:`~wmm.viz.colors.DEFAULT_LINK`.

Obstacles are read by their fields (duck typing), so this module does not
depend on :mod:`wmm.collision`: ``x, y, radius, height, z_min`` is a vertical
cylinder, ``center, radius`` a sphere, ``center, size, yaw`` a box,
``path, position, yaw, scale`` a mesh. Lengths in metres, angles in radians.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import meshcat.geometry as mg
import numpy as np

from ..errors import ViewerError
from ..meshes import read_mesh
from . import colors

__all__ = [
    "CYLINDER_Y_TO_Z",
    "Drawable",
    "MeshData",
    "load_mesh",
    "obstacle_bounds",
    "obstacle_drawable",
    "obstacle_kind",
    "shape_drawable",
]

#: (4, 4) rotation R_x(+pi/2): three.js cylinder axis (y) onto the URDF's z.
CYLINDER_Y_TO_Z = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)
CYLINDER_Y_TO_Z.setflags(write=False)

#: Angle [rad] above which two faces of a mesh do not share vertex normals.
_SHARP_EDGE = math.radians(30.0)


@dataclass(frozen=True, eq=False)
class Drawable:
    """A meshcat geometry, its material and its pose.

    Attributes:
        geometry: meshcat geometry.
        material: meshcat material.
        pose: (4, 4) pose of the geometry in its parent frame [m].
    """

    geometry: mg.Geometry
    material: mg.Material
    pose: np.ndarray


@dataclass(frozen=True, eq=False)
class MeshData:
    """A mesh file as triangles, loaded once (see :func:`load_mesh`).

    Attributes:
        path: the file.
        vertices: (n, 3) float32 read-only vertices, scaled [m].
        faces: (m, 3) uint32 read-only triangles.
        rgba: the mesh's own main colour, or ``None``.
    """

    path: str
    vertices: np.ndarray
    faces: np.ndarray
    rgba: colors.RGBA | None

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) lower and upper corners of the vertices [m]."""
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)], dtype=float)


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = np.asarray(p, dtype=float)
    return T


def _yaw(yaw: float) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def _mesh_rgba(mesh) -> colors.RGBA | None:
    """The mesh's own colour: its material's (Collada, OBJ) or its face/vertex colours'."""
    visual: Any = getattr(mesh, "visual", None)  # trimesh's visuals: one class per format
    kind = getattr(visual, "kind", None)  # None: trimesh's default grey, no colour defined
    try:
        if kind == "texture":
            rgba = np.asarray(visual.material.main_color, dtype=float)
        elif kind in ("face", "vertex"):
            rgba = np.asarray(visual.main_color, dtype=float)
        else:
            return None
    except Exception:  # trimesh visuals vary by format; a colour is optional
        return None
    rgba = rgba.ravel()[:4] / 255.0
    if rgba.shape != (4,) or not np.all(np.isfinite(rgba)):
        return None
    return (float(rgba[0]), float(rgba[1]), float(rgba[2]), float(rgba[3]))


@functools.lru_cache(maxsize=128)
def load_mesh(path: str, scale: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> MeshData:
    """Load ``path`` with trimesh, once per ``(path, scale)`` (cached).

    Raises:
        ViewerError: the file is missing, unreadable, or has no triangles.
    """
    import trimesh

    try:
        mesh = read_mesh(path)
    except ValueError as exc:
        raise ViewerError(str(exc)) from exc
    faces = np.asarray(getattr(mesh, "faces", np.empty((0, 3))))
    if faces.ndim != 2 or len(faces) == 0:
        raise ViewerError(f"{path}: the mesh has no triangles to draw")
    rgba = _mesh_rgba(mesh)
    try:
        mesh = trimesh.graph.smooth_shade(mesh, angle=_SHARP_EDGE)
    except Exception:  # a degenerate mesh: draw it as loaded
        pass
    vertices = np.asarray(mesh.vertices, dtype=np.float64) * np.asarray(scale, dtype=float)
    vertices = np.ascontiguousarray(vertices, dtype=np.float32)
    faces = np.ascontiguousarray(mesh.faces, dtype=np.uint32)
    vertices.setflags(write=False)
    faces.setflags(write=False)
    return MeshData(str(path), vertices, faces, rgba)


def shape_drawable(shape) -> Drawable:
    """meshcat geometry of one URDF visual element (:class:`wmm.model.urdf_info.Shape`).

    The pose is in the link frame: the element's ``origin``, times
    :data:`CYLINDER_Y_TO_Z` for a cylinder.

    Raises:
        ViewerError: an unknown kind, or a mesh that cannot be loaded (naming the link).
    """
    origin = np.asarray(shape.origin, dtype=float)
    rgba = shape.rgba
    if shape.kind == "box":
        geometry, pose = mg.Box(list(shape.size)), origin
    elif shape.kind == "cylinder":
        radius, length = shape.size
        geometry, pose = mg.Cylinder(float(length), float(radius)), origin @ CYLINDER_Y_TO_Z
    elif shape.kind == "sphere":
        geometry, pose = mg.Sphere(float(shape.size[0])), origin
    elif shape.kind == "mesh":
        try:
            data = load_mesh(str(shape.mesh), tuple(float(s) for s in shape.size))
        except ViewerError as exc:
            raise ViewerError(f"link {shape.link!r}: {exc}") from exc
        geometry = mg.TriangularMeshGeometry(data.vertices, data.faces)
        pose = origin
        rgba = rgba or data.rgba
    else:
        raise ViewerError(
            f"link {shape.link!r}: cannot draw a visual element of kind {shape.kind!r}; "
            "kinds are 'box', 'cylinder', 'sphere', 'mesh'"
        )
    return Drawable(geometry, colors.surface_material(rgba or colors.DEFAULT_LINK), pose)


def obstacle_kind(obstacle) -> str:
    """``"cylinder"``, ``"sphere"``, ``"box"`` or ``"mesh"``, from the obstacle's fields.

    Raises:
        ViewerError: the fields match no kind (listing the kinds and their fields).
    """

    def has(*names: str) -> bool:
        return all(hasattr(obstacle, n) for n in names)

    if has("x", "y", "radius", "height"):
        return "cylinder"
    if has("center", "radius"):
        return "sphere"
    if has("center", "size"):
        return "box"
    if has("path"):
        return "mesh"
    raise ViewerError(
        f"cannot draw obstacle {obstacle!r}: the viewer knows a cylinder (x, y, radius, height, "
        "z_min), a sphere (center, radius), a box (center, size, yaw) and a mesh (path, position, "
        "yaw, scale)"
    )


def _mesh_pose(obstacle) -> np.ndarray:
    return _translation(getattr(obstacle, "position", (0.0, 0.0, 0.0))) @ _yaw(
        float(getattr(obstacle, "yaw", 0.0))
    )


def _mesh_scale(obstacle) -> tuple[float, float, float]:
    scale = getattr(obstacle, "scale", 1.0)
    s = np.broadcast_to(np.asarray(scale, dtype=float), (3,))
    return (float(s[0]), float(s[1]), float(s[2]))


def obstacle_drawable(obstacle, rgba: object = colors.OBSTACLE) -> Drawable:
    """meshcat geometry of an obstacle, posed in the world.

    Raises:
        ViewerError: an unknown kind, or a mesh that cannot be loaded.
    """
    kind = obstacle_kind(obstacle)
    if kind == "cylinder":
        h = float(obstacle.height)
        z0 = float(getattr(obstacle, "z_min", 0.0))
        geometry = mg.Cylinder(h, float(obstacle.radius))
        pose = _translation((obstacle.x, obstacle.y, z0 + 0.5 * h)) @ CYLINDER_Y_TO_Z
    elif kind == "sphere":
        geometry = mg.Sphere(float(obstacle.radius))
        pose = _translation(obstacle.center)
    elif kind == "box":
        geometry = mg.Box([float(s) for s in obstacle.size])
        pose = _translation(obstacle.center) @ _yaw(float(getattr(obstacle, "yaw", 0.0)))
    else:
        data = load_mesh(str(obstacle.path), _mesh_scale(obstacle))
        geometry = mg.TriangularMeshGeometry(data.vertices, data.faces)
        pose = _mesh_pose(obstacle)
    return Drawable(geometry, colors.surface_material(rgba), pose)


def obstacle_bounds(obstacle) -> np.ndarray:
    """(2, 3) world-aligned lower and upper corners enclosing the obstacle [m]."""
    kind = obstacle_kind(obstacle)
    if kind == "cylinder":
        r, z0 = float(obstacle.radius), float(getattr(obstacle, "z_min", 0.0))
        lo = [obstacle.x - r, obstacle.y - r, z0]
        hi = [obstacle.x + r, obstacle.y + r, z0 + float(obstacle.height)]
        return np.array([lo, hi], dtype=float)
    if kind == "sphere":
        c, r = np.asarray(obstacle.center, dtype=float), float(obstacle.radius)
        return np.array([c - r, c + r])
    if kind == "box":
        half = 0.5 * np.asarray(obstacle.size, dtype=float)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pose = _translation(obstacle.center) @ _yaw(float(getattr(obstacle, "yaw", 0.0)))
        pts = (corners * half) @ pose[:3, :3].T + pose[:3, 3]
        return np.array([pts.min(axis=0), pts.max(axis=0)])
    data = load_mesh(str(obstacle.path), _mesh_scale(obstacle))
    pose = _mesh_pose(obstacle)
    pts = data.vertices.astype(float) @ pose[:3, :3].T + pose[:3, 3]
    return np.array([pts.min(axis=0), pts.max(axis=0)])
