"""What wmm reads from a URDF with yourdfpy: joint types and link geometry.

Pinocchio gives the kinematic tree and the inertia; yourdfpy gives the parts of
the URDF Pinocchio does not keep in its model: joint types (``continuous`` vs
``revolute``), and each link's visual and collision geometry with its origin, so
that the collision layer (python-fcl) and the viewer (meshcat) read their shapes
from the same file the dynamics come from.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy

from ..errors import ModelError, format_choices

__all__ = ["Shape", "UrdfInfo"]


@dataclass(frozen=True)
class Shape:
    """One visual or collision element of a link.

    Attributes:
        link: URDF link name.
        kind: ``"box"``, ``"cylinder"``, ``"sphere"`` or ``"mesh"``.
        size: ``(x, y, z)`` [m] for a box, ``(radius, length)`` for a cylinder
            (axis along the element's z), ``(radius,)`` for a sphere, and the
            ``(sx, sy, sz)`` scale for a mesh.
        origin: (4, 4) pose of the element in the link frame.
        mesh: resolved mesh file path for a mesh, else ``None``.
        rgba: colour (0-1) from the URDF material, or ``None``.
    """

    link: str
    kind: str
    size: tuple[float, ...]
    origin: np.ndarray
    mesh: str | None = None
    rgba: tuple[float, float, float, float] | None = None


class UrdfInfo:
    """A parsed URDF (yourdfpy), with the lookups wmm needs."""

    def __init__(self, path: Path, urdf: yourdfpy.URDF, package_dirs: list[str]) -> None:
        self.path = path
        self._urdf = urdf
        self.package_dirs = package_dirs
        self.name = urdf.robot.name

    @classmethod
    def load(
        cls, path: str | Path, package_dirs: list[str] | tuple[str, ...] | None = None
    ) -> UrdfInfo:
        """Parse ``path`` without loading meshes.

        Raises:
            ModelError: the file is missing, not XML, or not a valid URDF.
        """
        from ..resources import package_dirs_for

        path = Path(path)
        if path.is_dir():
            raise ModelError(f"{path} is a folder, not a URDF file")
        if not path.is_file():
            raise ModelError(f"URDF file not found: {path}")
        dirs = [*(package_dirs or []), *package_dirs_for(path)]
        try:
            urdf = yourdfpy.URDF.load(
                str(path), build_scene_graph=False, load_meshes=False, load_collision_meshes=False
            )
        except Exception as exc:  # yourdfpy raises lxml, KeyError, ValueError, ...
            raise ModelError(f"{path}: not a valid URDF: {exc}") from exc
        if not urdf.robot.links:
            raise ModelError(f"{path}: the URDF has no links")
        return cls(path, urdf, dirs)

    @property
    def urdf(self) -> yourdfpy.URDF:
        """The underlying yourdfpy object."""
        return self._urdf

    def validate(self) -> bool:
        """yourdfpy's own validation of the URDF."""
        return bool(self._urdf.validate())

    def joint_type(self, name: str) -> str | None:
        """URDF type (``revolute``, ``continuous``, ...) of joint ``name``, or ``None``."""
        joint = self._urdf.joint_map.get(name)
        return None if joint is None else joint.type

    def child_link(self, joint: str) -> str:
        """Child link of ``joint``."""
        j = self._urdf.joint_map.get(joint)
        if j is None:
            raise ModelError(
                f"{self.path}: no joint {joint!r}; joints are {format_choices(self._urdf.joint_map)}"
            )
        return j.child

    def wheel_radius(self, joint: str) -> float:
        """Radius [m] of the wheel driven by ``joint``, from its collision cylinder or sphere."""
        link = self.child_link(joint)
        for shape in self.shapes(link, collision=True):
            if shape.kind in ("cylinder", "sphere"):
                return float(shape.size[0])
        raise ModelError(
            f"{self.path}: the wheel link {link!r} of joint {joint!r} has no collision cylinder or "
            "sphere to read the wheel radius from; pass wheel_radius="
        )

    @property
    def link_names(self) -> tuple[str, ...]:
        """Every link of the URDF."""
        return tuple(self._urdf.link_map)

    @functools.cache  # noqa: B019 - one UrdfInfo per robot, a handful of links
    def shapes(self, link: str, collision: bool = True) -> tuple[Shape, ...]:
        """Collision (or visual) elements of ``link``, in the link frame."""
        lk = self._urdf.link_map.get(link)
        if lk is None:
            raise ModelError(
                f"{self.path}: no link {link!r}; links are {format_choices(self.link_names)}"
            )
        elements = lk.collisions if collision else lk.visuals
        out = []
        for el in elements:
            origin = np.eye(4) if el.origin is None else np.array(el.origin, dtype=float)
            geom = el.geometry
            rgba = None
            if not collision and getattr(el, "material", None) is not None:
                rgba = self._material_rgba(el.material)
            if geom.box is not None:
                out.append(
                    Shape(link, "box", tuple(float(s) for s in geom.box.size), origin, rgba=rgba)
                )
            elif geom.cylinder is not None:
                c = geom.cylinder
                out.append(
                    Shape(link, "cylinder", (float(c.radius), float(c.length)), origin, rgba=rgba)
                )
            elif geom.sphere is not None:
                out.append(Shape(link, "sphere", (float(geom.sphere.radius),), origin, rgba=rgba))
            elif geom.mesh is not None:
                scale = geom.mesh.scale
                if scale is None:
                    scale3 = (1.0, 1.0, 1.0)
                elif np.ndim(scale) == 0:
                    scale3 = (float(scale),) * 3
                else:
                    scale3 = tuple(float(s) for s in scale)
                out.append(
                    Shape(
                        link,
                        "mesh",
                        scale3,
                        origin,
                        mesh=self.resolve_uri(geom.mesh.filename),
                        rgba=rgba,
                    )
                )
        return tuple(out)

    def _material_rgba(self, material) -> tuple[float, float, float, float] | None:
        color = getattr(material, "color", None)
        if color is None and material.name:
            named = {m.name: m for m in self._urdf.robot.materials}
            if material.name in named:
                color = named[material.name].color
        if color is None or color.rgba is None:
            return None
        r, g, b, a = (float(x) for x in color.rgba)
        return (r, g, b, a)

    def resolve_uri(self, uri: str) -> str:
        """File path for a mesh URI (``package://``, ``file://`` or relative)."""
        if uri.startswith("package://"):
            rel = uri[len("package://") :]
            for d in self.package_dirs:
                candidate = Path(d) / rel
                if candidate.is_file():
                    return str(candidate)
            return str(Path(self.package_dirs[0]) / rel) if self.package_dirs else rel
        if uri.startswith("file://"):
            return uri[len("file://") :]
        p = Path(uri)
        return str(p if p.is_absolute() else self.path.parent / p)
