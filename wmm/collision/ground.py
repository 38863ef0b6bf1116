r"""The ground plane z = 0 as an obstacle for the arm.

The platform and its wheels stand on the ground; the arm must not go through
it. For each collision element the lowest point in world z is exact for the
primitives and the hulls:

* sphere of radius r at c: :math:`c_z - r`;
* cylinder of radius r and half-length h along the unit axis a:
  :math:`c_z - h |a_z| - r \sqrt{1 - a_z^2}`;
* box of half-sizes s with rotation R: :math:`c_z - \sum_i |R_{zi}| s_i`;
* convex hull: the lowest of its vertices.

The element's ground distance is that height (negative: below the ground), its
nearest point the lowest point, the normal ``(0, 0, 1)``.
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numpy as np

from .robot_geometry import RobotGeometry

__all__ = [
    "GroundDistances",
    "ground_bodies",
    "ground_clearances",
    "ground_distances",
    "ground_heights",
    "platform_bodies",
]


class GroundDistances(NamedTuple):
    """Each body's distance to the ground plane.

    Attributes:
        distance: (n_bodies,) height of the body's lowest point [m] (< 0 below the ground).
        point: (n_bodies, 3) that lowest point [m].
    """

    distance: np.ndarray
    point: np.ndarray


def _element_lowest(element, R: np.ndarray, p: np.ndarray) -> tuple[float, np.ndarray]:
    kind = element.kind
    if kind == "sphere":
        r = element.size[0]
        return p[2] - r, p - np.array([0.0, 0.0, r])
    if kind == "cylinder":
        r, length = element.size
        a = R[:, 2]
        h = 0.5 * length
        end = p - np.sign(a[2]) * h * a if a[2] != 0.0 else p.copy()
        radial = np.array([-a[0] * a[2], -a[1] * a[2], 1.0 - a[2] ** 2])  # z minus its axial part
        norm = float(np.linalg.norm(radial))
        low = end - r * radial / norm if norm > 1e-12 else end
        return float(p[2] - h * abs(a[2]) - r * np.sqrt(max(0.0, 1.0 - a[2] ** 2))), low
    if kind == "box":
        s = 0.5 * np.asarray(element.size)
        signs = -np.sign(R[2, :])
        low = p + R @ (signs * s)
        return float(p[2] - np.abs(R[2, :]) @ s), low
    verts = np.asarray(element.hull.vertices) @ R.T + p  # convex hull
    k = int(np.argmin(verts[:, 2]))
    return float(verts[k, 2]), verts[k]


def ground_distances(
    geometry: RobotGeometry, rotations: np.ndarray, translations: np.ndarray
) -> GroundDistances:
    """Ground distance of every body for the element poses ``rotations`` (n, 3, 3) and
    ``translations`` (n, 3) (as :meth:`RobotGeometry.element_poses` gives them)."""
    n = geometry.n_bodies
    distance = np.full(n, np.inf)
    point = np.zeros((n, 3))
    for element, R, p in zip(geometry.elements, rotations, translations, strict=True):
        d, low = _element_lowest(element, R, p)
        b = element.body_index
        if d < distance[b]:
            distance[b] = d
            point[b] = low
    return GroundDistances(distance, point)


class _Kinds:
    """The elements of one geometry grouped by kind, for :func:`ground_heights`."""

    def __init__(self, geometry: RobotGeometry) -> None:
        elements = geometry.elements
        kinds = np.array([e.kind for e in elements])
        self.body = np.array([e.body_index for e in elements], dtype=np.intp)
        self.n_bodies = geometry.n_bodies
        #: One element per body: the least per body is the element's own (a copy, not
        #: ``np.minimum.at``: the same numbers).
        self.one_each = len(set(self.body.tolist())) == len(self.body) == self.n_bodies
        self.sphere = np.flatnonzero(kinds == "sphere")
        self.sphere_r = np.array([elements[k].size[0] for k in self.sphere])
        self.cylinder = np.flatnonzero(kinds == "cylinder")
        self.cylinder_r = np.array([elements[k].size[0] for k in self.cylinder])
        self.cylinder_h = np.array([0.5 * elements[k].size[1] for k in self.cylinder])
        self.box = np.flatnonzero(kinds == "box")
        self.box_s = np.array([0.5 * np.asarray(elements[k].size) for k in self.box]).reshape(
            -1, 3, 1
        )
        self.hulls: list[tuple[int, np.ndarray]] = []
        for k in np.flatnonzero(~np.isin(kinds, ("sphere", "cylinder", "box"))).tolist():
            hull = elements[k].hull
            if hull is None:  # the other kind, "convex", always has its hull
                raise RuntimeError(f"element {k} ({kinds[k]}) has no convex hull")
            self.hulls.append((k, np.asarray(hull.vertices)))


_KINDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def ground_heights(
    geometry: RobotGeometry, rotations: np.ndarray, translations: np.ndarray
) -> np.ndarray:
    """(n_bodies,) the ``distance`` of :func:`ground_distances` [m], without the points.

    The same numbers to the last bit (the same operations, per kind of element at once
    instead of per element): what the field's ground repulsion and the clearance checks
    need at every sample.
    """
    kinds = _KINDS.get(geometry)
    if kinds is None:
        kinds = _KINDS[geometry] = _Kinds(geometry)
    d = np.empty(len(translations))
    k = kinds.sphere
    d[k] = translations[k, 2] - kinds.sphere_r
    k = kinds.cylinder
    if len(k):
        az = rotations[k, 2, 2]
        d[k] = (
            translations[k, 2]
            - kinds.cylinder_h * np.abs(az)
            - kinds.cylinder_r * np.sqrt(np.maximum(0.0, 1.0 - az**2))
        )
    k = kinds.box
    if len(k):
        # One (1 x 3) @ (3 x 1) product per box: the dot product of _element_lowest.
        d[k] = translations[k, 2] - (np.abs(rotations[k, 2:3, :]) @ kinds.box_s)[:, 0, 0]
    for k, vertices in kinds.hulls:
        d[k] = (vertices @ rotations[k].T + translations[k])[:, 2].min()
    out = np.full(kinds.n_bodies, np.inf)
    if kinds.one_each:
        out[kinds.body] = d
    else:
        np.minimum.at(out, kinds.body, d)
    return out


def platform_bodies(geometry: RobotGeometry) -> np.ndarray:
    """(n_bodies,) True for the bodies the platform carries alone (their Pinocchio parent
    is the planar root joint or a wheel joint): they stand on the ground."""
    import pinocchio as pin

    robot = geometry.robot
    model = robot.model
    carried = {robot.indices.root_joint, *robot.indices.wheel_joints}
    return np.array(
        [
            model.frames[model.getFrameId(b, pin.BODY)].parentJoint in carried
            for b in geometry.body_names
        ]
    )


def ground_bodies(geometry: RobotGeometry, samples: int = 16, seed: int = 0) -> np.ndarray:
    """(n_bodies,) True for the bodies whose height above the ground the arm's joints change.

    The others stand where they stand whatever the arm does: the platform, its wheels and
    casters, and a column like the paper's link 1, which turns about the vertical on the
    floor. Only the former can be driven into the ground, so only they are repelled by it
    and counted in its clearance. Found by sampling ``samples`` random arm postures.
    """
    robot = geometry.robot
    rng = np.random.default_rng(seed)
    q = robot.neutral_configuration()
    lows = []
    for _ in range(samples):
        q[3:] = rng.uniform(robot.arm_lower, robot.arm_upper)
        R, p, _ = geometry.element_poses_and_task(q)
        lows.append(ground_heights(geometry, R, p))
    spread = np.array(lows)
    return (spread.max(axis=0) - spread.min(axis=0)) > 1e-6


def ground_clearances(
    geometry: RobotGeometry, Q: np.ndarray, bodies: np.ndarray | None = None
) -> np.ndarray:
    """(N,) smallest ground distance [m] of ``bodies`` (n_bodies,) bool (default
    :func:`ground_bodies`, the bodies the arm moves up and down) at each row of
    ``Q`` (N, nq) or for one ``q`` (nq,); ``inf`` for a robot without such bodies."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    arm = ground_bodies(geometry) if bodies is None else np.asarray(bodies, dtype=bool)
    out = np.full(len(Q), np.inf)
    if not arm.any():
        return out
    for i, q in enumerate(Q):
        R, p, _ = geometry.element_poses_and_task(q)
        out[i] = float(ground_heights(geometry, R, p)[arm].min())
    return out
