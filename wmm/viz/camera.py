r"""Camera framing: a perspective camera that shows a whole box, and its projection.

meshcat's default camera sits 3 m from the origin: a 20 m scene (the paper's
Table III) would be seen from inside. :func:`frame_box` places the camera on a
given direction (azimuth and elevation, world z up) at the smallest distance
``D`` from the box centre ``c`` at which every corner ``p`` of the box is in
the view:

.. math::
    D = m \max_p \left[\max\left(\frac{|p \cdot r|}{\tan(\theta_h/2)},
        \frac{|p \cdot u|}{\tan(\theta_v/2)}\right) - p \cdot f\right]

with ``p`` relative to ``c``, ``r, u, f`` the camera's right, up and forward axes, ``theta_v`` the
vertical field of view, ``tan(theta_h/2) = aspect tan(theta_v/2)`` and ``m``
a margin (> 1). Perspective draws the near half of the box larger, so the
centre is then moved, in the view plane, to the middle of the corners' image,
and ``D`` found again (a few steps): the box fills the view on both sides.
:meth:`Camera.project` is three.js's perspective projection
(used by the browser test to find where things must appear on a screenshot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ViewerError

__all__ = [
    "DEFAULT_ASPECT",
    "DEFAULT_AZIMUTH",
    "DEFAULT_ELEVATION",
    "DEFAULT_FOV",
    "Camera",
    "box_corners",
    "frame_box",
]

#: Vertical field of view [deg] (three.js's default; meshcat's own is 75).
DEFAULT_FOV = 50.0
#: Width / height of the view the framing assumes [-] (a 1280 x 800 window).
DEFAULT_ASPECT = 1.6
#: Direction from the scene to the camera in the ground plane, from +x [deg]:
#: -90 puts the camera south of the scene, so +x runs left to right and +y
#: away from the viewer, as in the paper's plots.
DEFAULT_AZIMUTH = -90.0
#: Height of the camera direction above the ground plane [deg].
DEFAULT_ELEVATION = 55.0
#: Most re-centring steps of :func:`frame_box`.
_RECENTRE_STEPS = 8


@dataclass(frozen=True, eq=False)
class Camera:
    """A perspective camera looking from ``eye`` at ``target``, world z up.

    Attributes:
        target: (3,) point looked at, the orbit centre [m].
        eye: (3,) camera position [m].
        fov: vertical field of view [deg].
        near, far: clipping distances [m].
    """

    target: np.ndarray
    eye: np.ndarray
    fov: float = DEFAULT_FOV
    near: float = 0.01
    far: float = 100.0

    def __post_init__(self) -> None:
        for name in ("target", "eye"):
            a = np.array(getattr(self, name), dtype=float)
            if a.shape != (3,) or not np.all(np.isfinite(a)):
                raise ViewerError(f"Camera.{name} must be 3 finite numbers [m], got {a!r}")
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if not 0.0 < self.fov < 180.0:
            raise ViewerError(f"Camera.fov must be in (0, 180) deg, got {self.fov!r}")
        if not 0.0 < self.near < self.far:
            raise ViewerError(f"Camera needs 0 < near < far [m], got {self.near!r}, {self.far!r}")
        f = self.target - self.eye
        if np.linalg.norm(f) == 0.0 or np.linalg.norm(np.cross(f, [0.0, 0.0, 1.0])) < 1e-9 * (
            np.linalg.norm(f)
        ):
            raise ViewerError("Camera: the eye must not be at, or straight above, the target")

    @property
    def distance(self) -> float:
        """[m] from the eye to the target."""
        return float(np.linalg.norm(self.target - self.eye))

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(right, up, forward)`` unit vectors of the camera in the world (z up)."""
        f = self.target - self.eye
        f = f / np.linalg.norm(f)
        r = np.cross(f, [0.0, 0.0, 1.0])
        r = r / np.linalg.norm(r)
        return r, np.cross(r, f), f

    def project(self, points: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates of world points, as three.js draws them.

        Args:
            points: (n, 3) world points [m].
            width, height: viewport size [px]; the aspect ratio is ``width / height``.

        Returns:
            ``(uv, depth)``: (n, 2) pixel coordinates (u to the right, v down,
            origin at the top-left corner) and (n,) depths along the view axis [m].
        """
        p = np.atleast_2d(np.asarray(points, dtype=float)) - self.eye
        r, u, f = self.axes()
        depth = p @ f
        t = math.tan(math.radians(self.fov) / 2.0)
        x_ndc = (p @ r) / (depth * t * (width / height))
        y_ndc = (p @ u) / (depth * t)
        uv = np.column_stack([(x_ndc + 1.0) * 0.5 * width, (1.0 - y_ndc) * 0.5 * height])
        return uv, depth


def box_corners(bounds: np.ndarray) -> np.ndarray:
    """(8, 3) corners of the box ``bounds = [lower, upper]`` (2, 3)."""
    lo, hi = np.asarray(bounds, dtype=float)
    return np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )


def frame_box(
    bounds: np.ndarray,
    *,
    azimuth: float = DEFAULT_AZIMUTH,
    elevation: float = DEFAULT_ELEVATION,
    fov: float = DEFAULT_FOV,
    aspect: float = DEFAULT_ASPECT,
    margin: float = 1.08,
) -> Camera:
    """The camera on direction ``(azimuth, elevation)`` [deg] that just shows the box.

    Args:
        bounds: (2, 3) lower and upper corners of what must be seen [m].
        azimuth: direction from the box centre to the eye in the ground plane, from +x [deg].
        elevation: angle of that direction above the ground [deg], in (0, 90).
        fov: vertical field of view [deg].
        aspect: width / height of the view [-].
        margin: distance factor (> 1) leaving a border around the box.

    Raises:
        ViewerError: non-finite or inverted bounds, or arguments out of range.
    """
    b = np.asarray(bounds, dtype=float)
    if b.shape != (2, 3) or not np.all(np.isfinite(b)) or np.any(b[0] > b[1]):
        raise ViewerError(f"bounds must be (2, 3) finite [lower, upper] corners, got {bounds!r}")
    if not 0.0 < elevation < 90.0:
        raise ViewerError(f"elevation must be in (0, 90) deg, got {elevation!r}")
    if not (aspect > 0.0 and margin >= 1.0 and 0.0 < fov < 180.0):
        raise ViewerError(
            f"need aspect > 0, margin >= 1, 0 < fov < 180: {aspect!r}, {margin!r}, {fov!r}"
        )
    az, el = math.radians(azimuth), math.radians(elevation)
    back = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    f = -back
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    tv = math.tan(math.radians(fov) / 2.0)
    th = aspect * tv
    corners = box_corners(b)
    extent = float(np.linalg.norm(b[1] - b[0]))
    centre = b.mean(axis=0)
    for _ in range(_RECENTRE_STEPS):
        # Distance that shows every corner from this centre, then move the centre
        # (in the view plane) to the middle of the corners' image: perspective
        # draws the near half of the box larger, so the box centre is not the
        # image centre; a few steps make the framing tight on both sides.
        p = corners - centre
        need = np.maximum(np.abs(p @ r) / th, np.abs(p @ u) / tv) - p @ f
        distance = max(margin * float(need.max()), 0.5 * extent, 1.0)
        depth = distance + p @ f
        x, y = (p @ r) / (depth * th), (p @ u) / (depth * tv)  # NDC of the corners
        shift_x, shift_y = 0.5 * (x.max() + x.min()), 0.5 * (y.max() + y.min())
        if max(abs(shift_x), abs(shift_y)) < 1e-3:
            break
        centre = centre + distance * (shift_x * th * r + shift_y * tv * u)
    p = corners - centre
    need = np.maximum(np.abs(p @ r) / th, np.abs(p @ u) / tv) - p @ f
    distance = max(margin * float(need.max()), 0.5 * extent, 1.0)
    depths = distance + p @ f
    near = float(np.clip(0.2 * depths.min(), 0.01, 1.0))
    far = float(max(100.0, 2.0 * depths.max()))
    return Camera(centre, centre + distance * back, fov=fov, near=near, far=far)
