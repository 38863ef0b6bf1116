r"""Meshes as convex hulls: loaded once, handed to FCL as ``fcl.Convex``.

Every mesh wmm collides (a robot's collision mesh, a :class:`~wmm.collision.Mesh`
obstacle) is replaced by the convex hull of its vertices. Reasons, measured on
TIAGo's collision meshes (docs/collision.md):

* **speed**: GJK on the hull costs 2-5 us per pair against 25-900 us for the
  triangle soup as an ``fcl.BVHModel`` (OBBRSS tree);
* **nearest points and signed distance**: FCL's shape-shape path (GJK, then EPA
  in penetration) gives both for a ``Convex``; for a ``BVHModel`` it gives
  neither a penetration depth nor, in python-fcl 0.7, a reliable result (a
  BVH-cylinder distance at contact crashed the interpreter);
* **conservative**: the hull contains the mesh, so a hull distance is never
  larger than the mesh distance. TIAGo's collision meshes are already coarse,
  near-convex parts (the arm links lose nothing; the base's is a cylinder).

The hull is a closed convex polytope ``{x : A x <= b}`` (``equations`` holds the
outward unit normals and offsets), which is also what
:func:`point_distance` measures exactly.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import fcl
import numpy as np

from ..meshes import read_mesh

__all__ = ["ConvexHull", "fcl_convex", "load_convex_hull", "point_distance"]


@dataclass(frozen=True, eq=False)
class ConvexHull:
    """Convex hull of a mesh, in the mesh's own frame, after scaling.

    Attributes:
        path: the mesh file.
        scale: (3,) scale applied to the vertices before taking the hull [-].
        vertices: (n, 3) read-only hull vertices [m].
        faces: (m, 3) read-only triangles (indices into ``vertices``), outward.
        equations: (m, 4) read-only ``[n_x, n_y, n_z, -b]`` per face with
            ``|n| = 1``; a point x is inside when ``n . x - b <= 0`` for all faces.
        mesh_vertex_count: vertices of the original mesh.
    """

    path: str
    scale: tuple[float, float, float]
    vertices: np.ndarray
    faces: np.ndarray
    equations: np.ndarray
    mesh_vertex_count: int

    @property
    def volume(self) -> float:
        """Hull volume [m^3] (divergence theorem on the outward triangles)."""
        v = self.vertices[self.faces]
        return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@functools.lru_cache(maxsize=256)
def load_convex_hull(path: str, scale: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> ConvexHull:
    """Load ``path`` (STL, OBJ, PLY, Collada ``.dae``, ...) with trimesh and take its hull.

    Cached on ``(path, scale)``: each file is read once per process.

    Raises:
        ValueError: the file is missing, unreadable or has fewer than 4
            non-coplanar vertices. Callers re-raise it as their layer's error
            with the link or obstacle at fault.
    """
    import trimesh

    mesh = read_mesh(path)
    vertices = np.asarray(getattr(mesh, "vertices", np.empty((0, 3))), dtype=float)
    if len(vertices) < 4:
        raise ValueError(f"{path}: the mesh has {len(vertices)} vertices; a hull needs 4")
    scaled = trimesh.Trimesh(vertices * np.asarray(scale, dtype=float), process=False)
    try:
        with np.errstate(invalid="ignore", divide="ignore"):  # trimesh on flat hulls
            hull = scaled.convex_hull
    except Exception as exc:  # qhull: flat or degenerate point sets
        raise ValueError(f"{path}: no 3-D convex hull (flat or degenerate mesh): {exc}") from exc
    hv = np.asarray(hull.vertices, dtype=float)
    hf = np.asarray(hull.faces, dtype=np.int64)
    normals = np.asarray(hull.face_normals, dtype=float)
    offsets = np.einsum("ij,ij->i", normals, hv[hf[:, 0]])
    extent = float(np.ptp(hv, axis=0).max()) if len(hv) else 0.0
    corners = hv[hf]
    volume = np.einsum("ij,ij->i", corners[:, 0], np.cross(corners[:, 1], corners[:, 2])).sum() / 6
    if len(hf) < 4 or not np.all(np.isfinite(normals)) or not volume > 1e-9 * extent**3:
        raise ValueError(
            f"{path}: the convex hull is degenerate ({len(hf)} faces, volume {volume:.3g} m^3): "
            "a flat or empty mesh"
        )
    return ConvexHull(
        path=str(path),
        scale=(float(scale[0]), float(scale[1]), float(scale[2])),
        vertices=_readonly(hv),
        faces=_readonly(hf),
        equations=_readonly(np.column_stack([normals, -offsets])),
        mesh_vertex_count=len(vertices),
    )


def fcl_convex(hull: ConvexHull) -> fcl.Convex:
    """A new ``fcl.Convex`` of ``hull`` (FCL's face list: ``[3, i, j, k, 3, ...]``)."""
    faces = np.column_stack([np.full(len(hull.faces), 3), hull.faces]).ravel()
    return fcl.Convex(hull.vertices, len(hull.faces), faces)


def point_distance(hull: ConvexHull, points: np.ndarray) -> np.ndarray:
    r"""Signed distance [m] from points (n, 3), in the hull frame, to the hull; < 0 inside.

    Inside a convex polytope the distance to the boundary is the distance to
    the nearest face plane, :math:`-\min_i (b_i - n_i \cdot x)`; outside it is
    the distance to the nearest point of the surface (trimesh's exact
    point-triangle projection).
    """
    import trimesh

    points = np.atleast_2d(np.asarray(points, dtype=float))
    plane = points @ hull.equations[:, :3].T + hull.equations[:, 3]  # (n, m): n.x - b
    worst = plane.max(axis=1)
    out = worst.copy()
    outside = worst > 0.0
    if outside.any():
        tm = trimesh.Trimesh(hull.vertices, hull.faces, process=False)
        _, dist, _ = trimesh.proximity.closest_point(tm, points[outside])
        out[outside] = dist
    return out
