r"""What the platform sees: its footprint, and the obstacles cut at its height.

The route (:mod:`wmm.planning.route.search`) is planned in the plane for the
platform point P_c. What can block the platform are the obstacles that meet
the vertical band :math:`[z_{lo}, z_{hi}]` occupied by the bodies the
platform carries alone (:func:`~wmm.collision.platform_bodies`: the base, its
wheels and casters, and whatever is fixed on the base) and by the bodies the
arm's joints turn in place (:func:`column_bodies`: the paper's link 1, a
vertical column on the axis of joint 1, stands where it stands whatever the
arm does). An obstacle entirely above that band (the platform passes under
it), or one only the arm's moving links reach, is no wall for the platform:
the potential field keeps the arm away from it.

**The footprint** is measured on the URDF's collision elements of those bodies,
in the platform frame (P_c at the origin, heading along +x):

* ``half_width``: the largest :math:`|y|` of any element, the half of the
  width the platform sweeps when it drives straight (paper's robot: the
  wheels' outer faces, 0.325 m);
* ``radius``: the largest horizontal distance of any element from P_c, the
  radius of the disc the platform sweeps when it turns on P_c (0.47 m).

**Cross-sections.** Each obstacle becomes a 2-D shape, the horizontal
projection of its part inside the band: a vertical cylinder its circle, a
sphere the circle of its widest section in the band
(:math:`r' = \sqrt{r^2 - \delta z^2}`, :math:`\delta z` the distance of its
centre from the band), a box (turned about z only) its rectangle, a mesh the
convex hull of its hull clipped to the band. :func:`signed_distance` gives the
exact signed distance of points to each shape in closed form (negative inside).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull as _QHull

from ...collision import Box, Cylinder, Mesh, Obstacle, RobotGeometry, Sphere, platform_bodies
from ...errors import PlanningError
from ...model.robot import Robot

__all__ = [
    "Footprint",
    "Section",
    "column_bodies",
    "cross_sections",
    "platform_footprint",
    "signed_distance",
]

#: Points sampled on each curved edge of an element (cylinder rims) for the footprint.
_RIM_SAMPLES = 32


@dataclass(frozen=True)
class Footprint:
    """The platform's bodies as the route sees them.

    Attributes:
        bodies: the URDF links (the platform's own bodies).
        half_width: [m] largest lateral distance of the bodies from P_c.
        radius: [m] largest horizontal distance of the bodies from P_c.
        z_low, z_high: [m] the vertical band the bodies occupy.
        outline: (n, 2) read-only points of the bodies' outline in the platform frame [m].
    """

    bodies: tuple[str, ...]
    half_width: float
    radius: float
    z_low: float
    z_high: float
    outline: np.ndarray

    @property
    def width(self) -> float:
        """[m] the width the platform needs to drive straight through a gap."""
        return 2.0 * self.half_width


def _element_points(kind: str, size: tuple, R: np.ndarray, p: np.ndarray, hull) -> np.ndarray:
    """(n, 3) points whose convex hull bounds the element (exact for boxes and hulls)."""
    if kind == "box":
        s = 0.5 * np.asarray(size)
        corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)]) * s
        return corners @ R.T + p
    if kind == "cylinder":
        r, length = size
        t = np.linspace(0.0, 2.0 * np.pi, _RIM_SAMPLES, endpoint=False)
        rim = np.column_stack([r * np.cos(t), r * np.sin(t), np.zeros_like(t)])
        pts = np.vstack(
            [rim - np.array([0.0, 0.0, 0.5 * length]), rim + np.array([0.0, 0.0, 0.5 * length])]
        )
        return pts @ R.T + p
    if kind == "sphere":
        r = size[0]
        return p + r * np.vstack([np.eye(3), -np.eye(3)])
    return np.asarray(hull.vertices) @ R.T + p


def column_bodies(geometry: RobotGeometry, samples: int = 16, seed: int = 0) -> np.ndarray:
    """(n_bodies,) True for the bodies that an arm joint carries but only turns in place.

    A body qualifies when each of its elements is a sphere, or a cylinder or capsule
    with a vertical axis, whose centre stays put at ``samples`` random arm postures
    (seeded): it turns about its own vertical axis and occupies the same space
    whatever the arm does (the paper's link 1, the column from the platform's top to
    the shoulder on the axis of joint 1). The platform's own bodies are not counted.
    Seen from the route, such a body is part of the platform: an obstacle it meets
    (a ball whose underside is lower than the shoulder) is a wall.
    """
    robot = geometry.robot
    rng = np.random.default_rng(seed)
    q = robot.neutral_configuration()
    R0, p0, _ = geometry.element_poses_and_task(q)
    lo = np.where(np.isfinite(robot.arm_lower), robot.arm_lower, -np.pi)
    hi = np.where(np.isfinite(robot.arm_upper), robot.arm_upper, np.pi)
    still = np.ones(len(geometry.elements), dtype=bool)
    for _ in range(samples):
        q[3:] = rng.uniform(lo, hi)
        _, p, _ = geometry.element_poses_and_task(q)
        still &= np.linalg.norm(p - p0, axis=1) < 1e-9
    turning = np.array(
        [
            e.kind == "sphere"
            or (e.kind in ("cylinder", "capsule") and abs(float(R0[k][2, 2])) > 1.0 - 1e-9)
            for k, e in enumerate(geometry.elements)
        ]
    )
    ok = np.ones(geometry.n_bodies, dtype=bool)
    np.logical_and.at(ok, geometry.body_of_element, still & turning)
    return ok & ~platform_bodies(geometry)


def platform_footprint(robot: Robot, bodies: np.ndarray | None = None) -> Footprint:
    """The :class:`Footprint` of ``robot``'s platform bodies.

    Args:
        robot: the robot.
        bodies: (n_bodies,) bool mask over ``RobotGeometry(robot).body_names``,
            or None for :func:`~wmm.collision.platform_bodies` and
            :func:`column_bodies`.

    Cylinder rims are sampled at 32 points (the half-width of a wheel seen
    edge-on is exact; a rim at an angle is under-estimated by at most
    ``r (1 - cos(pi/32)) = 0.5 %`` of its radius).
    """
    geometry = RobotGeometry(robot)
    mask = (
        platform_bodies(geometry) | column_bodies(geometry)
        if bodies is None
        else np.asarray(bodies, dtype=bool)
    )
    if mask.shape != (geometry.n_bodies,) or not mask.any():
        raise PlanningError(
            f"the route needs at least one platform body; got the mask {mask.tolist()} over "
            f"{list(geometry.body_names)}"
        )
    q = robot.neutral_configuration()  # P_c at the origin, heading 0
    R, p, _ = geometry.element_poses_and_task(q)
    pts = np.vstack(
        [
            _element_points(e.kind, e.size, Ri, pi, e.hull)
            for e, Ri, pi in zip(geometry.elements, R, p, strict=True)
            if mask[e.body_index]
        ]
    )
    xy = pts[:, :2].copy()
    xy.setflags(write=False)
    return Footprint(
        bodies=tuple(n for n, m in zip(geometry.body_names, mask, strict=True) if m),
        half_width=float(np.abs(xy[:, 1]).max()),
        radius=float(np.linalg.norm(xy, axis=1).max()),
        z_low=float(pts[:, 2].min()),
        z_high=float(pts[:, 2].max()),
        outline=xy,
    )


# A dataclass, not a NamedTuple: the field ``index`` would shadow ``tuple.index``.
@dataclass(frozen=True)
class Section:
    """An obstacle's cross-section in the platform's band.

    Attributes:
        index: the obstacle's index in the scene.
        kind: ``"disc"``, ``"rect"`` or ``"polygon"``.
        center: (2,) centre [m] (disc, rect) or the polygon's centroid.
        size: disc ``(radius,)``; rect ``(half length, half width, yaw)``; polygon ``()``.
        vertices: (k, 2) polygon vertices counter-clockwise (empty otherwise) [m].
        lower, upper: (2,) bounding box of the shape [m].
    """

    index: int
    kind: str
    center: np.ndarray
    size: tuple
    vertices: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


def _band_gap(z0: float, z1: float, lo: float, hi: float) -> bool:
    """The interval [z0, z1] meets [lo, hi]."""
    return z1 >= lo and z0 <= hi


def _polygon_section(index: int, points: np.ndarray) -> Section | None:
    if len(points) < 3:
        return None
    try:
        hull = _QHull(points)
    except Exception:  # qhull: collinear points, a shape of no area in the band
        return None
    v = points[hull.vertices]  # counter-clockwise for 2-D input
    return Section(index, "polygon", v.mean(axis=0), (), v, v.min(axis=0), v.max(axis=0))


def _mesh_points_in_band(obstacle: Mesh, lo: float, hi: float) -> np.ndarray:
    """The hull's vertices inside the band and its edges' crossings of the band's planes."""
    hull = obstacle.hull
    world = np.asarray(hull.vertices) @ obstacle.rotation.T + obstacle.translation
    faces = np.asarray(hull.faces)
    edges = np.unique(
        np.sort(np.vstack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1), axis=0
    )
    out = [world[(world[:, 2] >= lo) & (world[:, 2] <= hi), :2]]
    a, b = world[edges[:, 0]], world[edges[:, 1]]
    for z in (lo, hi):
        dz = b[:, 2] - a[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (z - a[:, 2]) / dz
        cross = (dz != 0.0) & (t >= 0.0) & (t <= 1.0)
        out.append((a[cross] + t[cross, None] * (b[cross] - a[cross]))[:, :2])
    return np.vstack(out)


def cross_sections(obstacles, z_low: float, z_high: float) -> list[Section]:
    """The :class:`Section` of every obstacle that meets the band ``[z_low, z_high]`` [m]."""
    out: list[Section] = []
    for k, o in enumerate(obstacles):
        if isinstance(o, Cylinder):
            if _band_gap(o.z_min, o.z_min + o.height, z_low, z_high):
                c = np.array([o.x, o.y])
                out.append(
                    Section(k, "disc", c, (o.radius,), np.empty((0, 2)), c - o.radius, c + o.radius)
                )
        elif isinstance(o, Sphere):
            cz = o.center[2]
            dz = max(0.0, z_low - cz, cz - z_high)
            if dz < o.radius:
                r = math.sqrt(o.radius**2 - dz**2)
                c = np.array(o.center[:2])
                out.append(Section(k, "disc", c, (r,), np.empty((0, 2)), c - r, c + r))
        elif isinstance(o, Box):
            cz, sz = o.center[2], o.size[2]
            if _band_gap(cz - 0.5 * sz, cz + 0.5 * sz, z_low, z_high):
                c = np.array(o.center[:2])
                hx, hy = 0.5 * o.size[0], 0.5 * o.size[1]
                cy, sy = math.cos(o.yaw), math.sin(o.yaw)
                ex = abs(cy) * hx + abs(sy) * hy
                ey = abs(sy) * hx + abs(cy) * hy
                out.append(
                    Section(
                        k,
                        "rect",
                        c,
                        (hx, hy, o.yaw),
                        np.empty((0, 2)),
                        c - np.array([ex, ey]),
                        c + np.array([ex, ey]),
                    )
                )
        elif isinstance(o, Mesh):
            s = _polygon_section(k, _mesh_points_in_band(o, z_low, z_high))
            if s is not None:
                out.append(s)
        elif isinstance(o, Obstacle):  # pragma: no cover - every shipped obstacle is handled
            raise PlanningError(
                f"obstacles[{k}]: the route has no cross-section for {type(o).__name__}"
            )
    return out


def signed_distance(section: Section, points: np.ndarray) -> np.ndarray:
    r"""(n,) exact signed distance [m] of the points (n, 2) to the section (< 0 inside).

    Disc: :math:`|p - c| - r`. Rectangle (local coordinates u, half sizes s):
    :math:`|\max(|u| - s, 0)| + \min(\max_i(|u_i| - s_i), 0)`. Convex polygon:
    inside, the largest (negative) distance to an edge's line; outside, the
    distance to the nearest edge segment.
    """
    p = np.asarray(points, dtype=float)
    if section.kind == "disc":
        return np.linalg.norm(p - section.center, axis=1) - section.size[0]
    if section.kind == "rect":
        hx, hy, yaw = section.size
        c, s = math.cos(yaw), math.sin(yaw)
        d = p - section.center
        u = np.abs(np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]]))
        u -= (hx, hy)
        return np.linalg.norm(np.maximum(u, 0.0), axis=1) + np.minimum(u.max(axis=1), 0.0)
    v = section.vertices
    a, b = v, np.roll(v, -1, axis=0)
    e = b - a
    length = np.linalg.norm(e, axis=1)
    normal = np.column_stack([e[:, 1], -e[:, 0]]) / length[:, None]  # outward for CCW
    side = np.einsum("nkj,kj->nk", p[:, None, :] - a[None], normal)  # (n, k)
    worst = side.max(axis=1)
    t = np.clip(np.einsum("nkj,kj->nk", p[:, None, :] - a[None], e) / length**2, 0.0, 1.0)
    nearest = a[None] + t[..., None] * e[None]
    seg = np.linalg.norm(p[:, None, :] - nearest, axis=2).min(axis=1)
    return np.where(worst > 0.0, seg, worst)
