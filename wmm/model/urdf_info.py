r"""What wmm reads from a URDF besides Pinocchio's model: joint types and link geometry.

Pinocchio gives the kinematic tree and the inertia; this module gives the parts of
the URDF Pinocchio does not keep in its model: joint types (``continuous`` vs
``revolute``), each link's own inertia (Pinocchio merges the links of fixed joints into
their parent body), and each link's visual and collision geometry with its origin and
material, so that the collision layer (python-fcl) and the viewer (meshcat) read their
shapes from the same file the dynamics come from. yourdfpy reads the file (meshes are
not loaded here: :mod:`wmm.meshes` reads them when a layer needs them), after
:func:`~wmm.model.urdf_check.check_urdf_file` has refused what is not strict XML (yourdfpy
recovers from broken XML and reads what it can).

It also checks what every physics engine needs of a link's inertia
(:func:`inertia_problem`): a rigid body's principal moments of inertia about its
centre of mass are :math:`I_1 = \int (y^2 + z^2)\,dm` and its cyclic versions, so
they are non-negative and satisfy the triangle inequality
:math:`I_i + I_j \ge I_k` (:math:`I_i + I_j - I_k = 2 \int x_k^2\,dm`). Pinocchio
loads any symmetric matrix; MuJoCo refuses the model ("inertia must satisfy
A + B >= C"), and other engines misbehave. :meth:`UrdfInfo.load` logs a warning
naming each link that fails.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ModelError, format_choices
from ..interrupt import latch

# yourdfpy's import loads trimesh's compiled helpers (manifold3d, a nanobind module): a
# Ctrl-C inside their initialisation aborts the process (SIGABRT), so it waits until the
# import is over (wmm.interrupt.Latch.deferred).
with latch.deferred():
    import yourdfpy
from .urdf_check import check_urdf_file

__all__ = ["InertiaProblem", "Shape", "UrdfInfo", "inertia_problem"]

log = logging.getLogger(__name__)

#: Relative tolerance of the inertia check (of the largest principal moment): URDF
#: values written to 9 digits pass when they are exact to their last digit.
INERTIA_RTOL = 1e-9


def inertia_problem(mass: float, inertia: np.ndarray) -> str | None:
    r"""What makes ``(mass, inertia)`` impossible for a rigid body, or ``None`` if it is valid.

    Args:
        mass: [kg] the link's mass.
        inertia: (3, 3) inertia about the centre of mass [kg m^2], in any axes.

    A valid inertia is symmetric, its principal moments (eigenvalues)
    :math:`I_1 \le I_2 \le I_3` are :math:`\ge 0` and :math:`I_1 + I_2 \ge I_3`
    (the triangle inequality; the other two permutations follow), to
    :data:`INERTIA_RTOL` of :math:`I_3`. A massless link must have no inertia.
    """
    inertia = np.asarray(inertia, dtype=float)
    if not (np.isfinite(mass) and mass >= 0.0):
        return f"mass {mass!r} kg is not a finite number >= 0"
    if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
        return "the inertia is not a finite 3 x 3 matrix"
    if np.abs(inertia - inertia.T).max() > INERTIA_RTOL * max(np.abs(inertia).max(), 1e-300):
        return "the inertia matrix is not symmetric"
    moments = np.linalg.eigvalsh(inertia)
    tol = INERTIA_RTOL * max(abs(moments[2]), 1e-300)
    shown = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] < -tol:
        return f"principal moments ({shown}) kg m^2: one is negative"
    if moments[0] + moments[1] < moments[2] - tol:
        return (
            f"principal moments ({shown}) kg m^2 break the triangle inequality: "
            f"{moments[0]:.6g} + {moments[1]:.6g} < {moments[2]:.6g}"
        )
    if mass == 0.0 and moments[2] > tol:
        return "a massless link has a non-zero inertia"
    return None


@dataclass(frozen=True)
class InertiaProblem:
    """A link whose ``<inertial>`` no rigid body can have.

    Attributes:
        link: URDF link name.
        reason: what is wrong, with the principal moments [kg m^2].
    """

    link: str
    reason: str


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


#: (URDF path, link) pairs whose inertia warning was logged in this process.
_WARNED: set[tuple[str, str]] = set()


class UrdfInfo:
    """A parsed URDF, with the lookups wmm needs."""

    def __init__(self, path: Path, urdf: yourdfpy.URDF, package_dirs: list[str]) -> None:
        self.path = path
        #: The file as read by yourdfpy (no meshes loaded).
        self.urdf = urdf
        self.package_dirs = package_dirs
        self.name = urdf.robot.name
        self._materials = {m.name: m for m in urdf.robot.materials}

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
        check_urdf_file(path)
        dirs = [*(package_dirs or []), *package_dirs_for(path)]
        try:
            urdf = yourdfpy.URDF.load(
                str(path), build_scene_graph=False, load_meshes=False, load_collision_meshes=False
            )
        except Exception as exc:  # KeyError (a missing attribute), ValueError, AttributeError
            raise ModelError(f"{path}: not a valid URDF: {exc}") from exc
        if not urdf.robot.links:
            raise ModelError(f"{path}: the URDF has no links")
        info = cls(path, urdf, dirs)
        for problem in info.inertia_problems():
            if (str(path), problem.link) in _WARNED:  # once per process: a sweep loads it often
                continue
            _WARNED.add((str(path), problem.link))
            log.warning(
                "%s: link %r has an inertia no rigid body can have (%s); Pinocchio loads it, "
                "MuJoCo and other engines refuse or misbehave",
                path,
                problem.link,
                problem.reason,
            )
        return info

    def validate(self) -> bool:
        """yourdfpy's own validation of the URDF."""
        return bool(self.urdf.validate())

    def inertia_problems(self) -> tuple[InertiaProblem, ...]:
        """Every link whose ``<inertial>`` fails :func:`inertia_problem`, in URDF order
        (links without ``<inertial>`` are massless and pass)."""
        out = []
        for link in self.urdf.robot.links:
            if link.inertial is None:
                continue
            mass = 0.0 if link.inertial.mass is None else float(link.inertial.mass)
            inertia = np.zeros((3, 3)) if link.inertial.inertia is None else link.inertial.inertia
            reason = inertia_problem(mass, inertia)
            if reason is not None:
                out.append(InertiaProblem(link.name, reason))
        return tuple(out)

    def joint_type(self, name: str) -> str | None:
        """URDF type (``revolute``, ``continuous``, ...) of joint ``name``, or ``None``."""
        joint = self.urdf.joint_map.get(name)
        return None if joint is None else joint.type

    def child_link(self, joint: str) -> str:
        """Child link of ``joint``."""
        j = self.urdf.joint_map.get(joint)
        if j is None:
            raise ModelError(
                f"{self.path}: no joint {joint!r}; joints are {format_choices(self.urdf.joint_map)}"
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
        return tuple(self.urdf.link_map)

    @functools.cache  # noqa: B019 - one UrdfInfo per robot, a handful of links
    def shapes(self, link: str, collision: bool = True) -> tuple[Shape, ...]:
        """Collision (or visual) elements of ``link``, in the link frame."""
        lk = self.urdf.link_map.get(link)
        if lk is None:
            raise ModelError(
                f"{self.path}: no link {link!r}; links are {format_choices(self.link_names)}"
            )
        return tuple(self._shape(link, el) for el in (lk.collisions if collision else lk.visuals))

    def _shape(self, link: str, el: yourdfpy.Collision | yourdfpy.Visual) -> Shape:
        origin = np.eye(4) if el.origin is None else np.array(el.origin, dtype=float)
        material = getattr(el, "material", None)  # a <collision> has none
        rgba = None if material is None else self._material_rgba(material)
        g = el.geometry
        if g.box is not None:
            return Shape(link, "box", tuple(float(x) for x in g.box.size), origin, rgba=rgba)
        if g.cylinder is not None:
            size = (float(g.cylinder.radius), float(g.cylinder.length))
            return Shape(link, "cylinder", size, origin, rgba=rgba)
        if g.sphere is not None:
            return Shape(link, "sphere", (float(g.sphere.radius),), origin, rgba=rgba)
        if g.mesh is None:
            raise ModelError(f"{self.path}: link {link!r} has an element without geometry")
        scale = g.mesh.scale
        scale3: tuple[float, ...]  # three factors; a URDF's own <mesh scale> is not checked
        if scale is None:
            scale3 = (1.0, 1.0, 1.0)
        elif np.ndim(scale) == 0:
            scale3 = (float(scale),) * 3
        else:
            scale3 = tuple(float(s) for s in scale)
        mesh = self.resolve_uri(g.mesh.filename)
        return Shape(link, "mesh", scale3, origin, mesh=mesh, rgba=rgba)

    def _material_rgba(
        self, material: yourdfpy.Material
    ) -> tuple[float, float, float, float] | None:
        """A visual's colour: its own ``<color>``, else the robot-level material of its name."""
        color = material.color
        if color is None and material.name in self._materials:
            color = self._materials[material.name].color
        if color is None:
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
