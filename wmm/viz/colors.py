"""The viewer's palette and meshcat materials.

Colours are ``(r, g, b, a)`` tuples in [0, 1]. The robot keeps its URDF
colours; everything wmm adds to the scene has a colour of its own, chosen so
that no two kinds of item share a hue with each other or with the paper's
robot (blue platform, orange links, red end-effector, black wheels), and so
that each reads on the light background.
"""

from __future__ import annotations

from typing import Any

import meshcat.geometry as mg

from ..errors import ViewerError

__all__ = [
    "BACKGROUND_BOTTOM",
    "BACKGROUND_TOP",
    "BEACON",
    "DEFAULT_LINK",
    "DESIRED_PATH",
    "EE_DESIRED",
    "EE_PATH",
    "EE_TARGET",
    "GRID",
    "OBSTACLE",
    "PLATFORM_PATH",
    "PLATFORM_TARGET",
    "RGBA",
    "line_material",
    "surface_material",
    "to_hex",
]

RGBA = tuple[float, float, float, float]

#: Obstacles: a saturated green, a hue no robot part uses.
OBSTACLE: RGBA = (0.18, 0.62, 0.26, 1.0)
#: The ring drawn on the ground around the platform (see docs/viewer.md):
#: magenta, half transparent, so that a 0.8 m robot is found at a glance in a
#: 20 m scene.
BEACON: RGBA = (0.85, 0.11, 0.55, 0.55)
#: The desired end-effector path: dark violet.
DESIRED_PATH: RGBA = (0.42, 0.16, 0.62, 1.0)
#: The travelled end-effector path: red-orange.
EE_PATH: RGBA = (0.90, 0.30, 0.10, 1.0)
#: The travelled platform-point path: dark cyan.
PLATFORM_PATH: RGBA = (0.0, 0.52, 0.58, 1.0)
#: The end-effector target point: crimson.
EE_TARGET: RGBA = (0.80, 0.05, 0.20, 1.0)
#: The moving desired end-effector point of a recorded run: violet, as its path.
EE_DESIRED: RGBA = (0.55, 0.30, 0.80, 1.0)
#: The genetic algorithm's temporary platform targets: amber.
PLATFORM_TARGET: RGBA = (1.0, 0.70, 0.0, 1.0)
#: Ground grid lines.
GRID: RGBA = (0.72, 0.74, 0.78, 1.0)
#: A robot link with no URDF colour and no mesh colour.
DEFAULT_LINK: RGBA = (0.75, 0.75, 0.75, 1.0)
#: Background gradient: near white at the top, light grey at the bottom.
BACKGROUND_TOP: tuple[float, float, float] = (1.0, 1.0, 1.0)
BACKGROUND_BOTTOM: tuple[float, float, float] = (0.86, 0.88, 0.90)


def _check(rgba: Any) -> RGBA:
    """``rgba`` (anything a caller passed: what is not a colour raises) as an RGBA tuple."""
    values: tuple[float, ...]
    try:
        values = tuple(float(c) for c in rgba)
    except (TypeError, ValueError):
        values = ()
    if len(values) == 3:
        values = (*values, 1.0)
    if len(values) != 4 or not all(0.0 <= c <= 1.0 for c in values):
        raise ViewerError(f"a colour must be (r, g, b) or (r, g, b, a) in [0, 1], got {rgba!r}")
    r, g, b, a = values
    return (r, g, b, a)


def to_hex(rgba: object) -> int:
    """``0xRRGGBB`` for a colour ``(r, g, b[, a])`` in [0, 1] (meshcat's colour format)."""
    r, g, b, _ = _check(rgba)
    return (round(r * 255) << 16) | (round(g * 255) << 8) | round(b * 255)


def surface_material(rgba: object, *, vertex_colors: bool = False) -> mg.MeshPhongMaterial:
    """A new lit (Phong) material of colour ``rgba``; transparent when alpha < 1."""
    c = _check(rgba)
    transparent = c[3] < 1.0
    return mg.MeshPhongMaterial(
        color=to_hex(c),
        opacity=c[3],
        transparent=transparent,
        vertexColors=vertex_colors,
    )


def line_material(rgba: object) -> mg.LineBasicMaterial:
    """A new unlit line material of colour ``rgba`` (WebGL draws lines 1 px wide)."""
    c = _check(rgba)
    return mg.LineBasicMaterial(color=to_hex(c), opacity=c[3], transparent=c[3] < 1.0)
