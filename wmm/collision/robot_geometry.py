r"""The robot's collision geometry from its URDF, placed by Pinocchio's forward kinematics.

One ``fcl.CollisionObject`` per URDF ``<collision>`` element; elements are
grouped by **body** = URDF link (the paper's robot: ``base_link``,
``wheel_right_link``, ``wheel_left_link``, ``caster_link``, ``link_1``,
``link_2``, ``link_3``, ``ee_link``). Every URDF link is a Pinocchio BODY frame
of the same name, so an element's world placement is

.. math:: {}^oM_e(q) = {}^oM_f(q)\, {}^fM_e

with ``oMf`` the link frame from ``framesForwardKinematics`` at the reduced
configuration ``q`` (docs/model.md) and ``fMe`` the element's URDF origin.

Primitive elements map one to one (URDF cylinders, like FCL's, lie along the
element's z and are centred on its origin). Meshes become their convex hulls
(``fcl.Convex``; :mod:`wmm.collision.convex` says why), loaded once per file.

Wheel angles are not part of ``q``; they are held at 0, which changes nothing
for wheels whose collision geometry is a cylinder about the axle (both robots).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

import fcl
import numpy as np
import pinocchio as pin

from ..errors import ConfigurationError, ModelError, format_choices
from ..model.robot import Robot
from ..model.urdf_info import Shape
from .convex import ConvexHull, fcl_convex, load_convex_hull
from .screen import element_radii

__all__ = ["CollisionElement", "RobotGeometry"]


@dataclass(frozen=True, eq=False)
class CollisionElement:
    """One collision element of a body and its FCL object.

    Attributes:
        body: URDF link the element belongs to.
        body_index: index of ``body`` in :attr:`RobotGeometry.body_names`.
        kind: ``"box"``, ``"cylinder"``, ``"sphere"`` or ``"convex"`` (a mesh's hull).
        size: the URDF size (box edges, cylinder ``(radius, length)``, sphere
            ``(radius,)``) [m], or the mesh scale for ``"convex"``.
        frame_id: Pinocchio BODY frame of ``body``.
        origin: element pose in the link frame, ``fMe``.
        geometry: the FCL geometry (owned by this element alone).
        object: the FCL collision object; :meth:`RobotGeometry.update` places it.
        hull: the convex hull for ``"convex"``, else ``None``.
    """

    body: str
    body_index: int
    kind: str
    size: tuple[float, ...]
    frame_id: int
    origin: pin.SE3
    geometry: fcl.CollisionGeometry
    object: fcl.CollisionObject
    hull: ConvexHull | None = None


def _fcl_geometry(
    shape: Shape, robot: Robot
) -> tuple[str, fcl.CollisionGeometry, ConvexHull | None]:
    if shape.kind == "box":
        return "box", fcl.Box(*shape.size), None
    if shape.kind == "cylinder":
        radius, length = shape.size
        return "cylinder", fcl.Cylinder(radius, length), None
    if shape.kind == "sphere":
        return "sphere", fcl.Sphere(shape.size[0]), None
    if shape.kind == "mesh":
        try:
            hull = load_convex_hull(str(shape.mesh), tuple(float(s) for s in shape.size))
        except ValueError as exc:
            raise ModelError(
                f"{robot.urdf.path}: collision mesh of link {shape.link!r}: {exc}"
            ) from exc
        return "convex", fcl_convex(hull), hull
    raise ModelError(
        f"{robot.urdf.path}: link {shape.link!r} has a collision element of kind {shape.kind!r}; "
        "wmm supports 'box', 'cylinder', 'sphere' and 'mesh'"
    )


class RobotGeometry:
    """FCL collision objects of a robot's bodies, placed at a configuration ``q``.

    Args:
        robot: the robot; its URDF gives the collision elements.
        bodies: the URDF links to include, in any order; ``None`` takes every
            link with collision geometry.
        exclude: links to leave out (e.g. the wheels, which always touch the
            ground and which a planner may not want repelled).

    Raises:
        ModelError: a named body is not a link, has no collision geometry, or
            has no Pinocchio frame; a mesh cannot be loaded.

    Bodies keep the URDF's link order whatever the order of ``bodies``
    (:attr:`body_names`), so results index the same way from run to run.
    Each instance owns its Pinocchio ``Data``: updating it leaves
    ``robot.data`` alone.
    """

    def __init__(
        self,
        robot: Robot,
        bodies: Iterable[str] | None = None,
        exclude: Iterable[str] = (),
    ) -> None:
        self.robot = robot
        self._data = robot.model.createData()
        with_geometry = [
            lk for lk in robot.urdf.link_names if robot.urdf.shapes(lk, collision=True)
        ]
        exclude = list(exclude)
        wanted = with_geometry if bodies is None else list(bodies)
        for name in [*wanted, *exclude]:
            if name not in with_geometry:
                kind = (
                    "has no collision geometry"
                    if name in robot.urdf.link_names
                    else "is not a link"
                )
                raise ModelError(
                    f"{robot.urdf.path}: body {name!r} {kind}; bodies with collision geometry are: "
                    f"{format_choices(with_geometry)}"
                )
        chosen = set(wanted) - set(exclude)
        if not chosen:
            raise ModelError(
                f"{robot.urdf.path}: no collision bodies left after bodies={wanted} exclude={exclude}"
            )
        #: Bodies (URDF links) with collision geometry, in URDF order.
        self.body_names: tuple[str, ...] = tuple(lk for lk in with_geometry if lk in chosen)
        elements = []
        for index, body in enumerate(self.body_names):
            if not robot.model.existFrame(body, pin.BODY):
                raise ModelError(f"{robot.urdf.path}: link {body!r} has no Pinocchio BODY frame")
            frame_id = robot.model.getFrameId(body, pin.BODY)
            for shape in robot.urdf.shapes(body, collision=True):
                kind, geometry, hull = _fcl_geometry(shape, robot)
                origin = pin.SE3(np.asarray(shape.origin, dtype=float))
                obj = fcl.CollisionObject(geometry, fcl.Transform())
                elements.append(
                    CollisionElement(
                        body, index, kind, tuple(shape.size), frame_id, origin, geometry, obj, hull
                    )
                )
        #: Every collision element, grouped by body in :attr:`body_names` order.
        self.elements: tuple[CollisionElement, ...] = tuple(elements)
        # (frame, fMe or None for the identity, object): what update() walks.
        self._placements = tuple(
            (e.frame_id, None if e.origin.isIdentity() else e.origin, e.object) for e in elements
        )
        self._body_of_element = np.array([e.body_index for e in elements], dtype=int)
        self._body_of_element.setflags(write=False)
        #: (n_elements,) read-only radius [m] of the ball about each element's frame origin
        #: that holds it (:func:`~wmm.collision.screen.element_radii`).
        self.element_radii = element_radii(elements)
        self.element_radii.setflags(write=False)
        self._translations = np.zeros((len(elements), 3))
        #: ``id(fcl geometry) -> element index``: how a broad-phase callback,
        #: which sees only FCL objects, finds the element.
        self.element_of_geometry: Mapping[int, int] = MappingProxyType(
            {id(e.geometry): k for k, e in enumerate(elements)}
        )
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        self._manager.registerObjects([e.object for e in elements])
        self._manager.setup()
        #: Poses given to :meth:`defer_element_poses`, not yet in the FCL objects.
        self._pending: tuple[np.ndarray, np.ndarray] | None = None
        #: (nq,) read-only configuration of the current placement, or ``None``.
        self.q: np.ndarray | None = None
        self.update(robot.neutral_configuration())

    # ----------------------------------------------------------------- queries
    @property
    def n_bodies(self) -> int:
        """Number of bodies, ``len(body_names)``."""
        return len(self.body_names)

    @property
    def body_of_element(self) -> np.ndarray:
        """(n_elements,) read-only body index of each element."""
        return self._body_of_element

    def body_index(self, body: str) -> int:
        """Index of ``body`` in :attr:`body_names`."""
        try:
            return self.body_names.index(body)
        except ValueError:
            raise ModelError(
                f"body {body!r} is not in this geometry; bodies are: {format_choices(self.body_names)}"
            ) from None

    # --------------------------------------------------------------- placement
    def update(self, q: np.ndarray) -> None:
        """Place every element at the reduced configuration ``q`` (robot.nq,).

        Cost: 28 us for the paper's robot (8 elements), 66 us for TIAGo (26):
        6 us of ``Robot.full_configuration``, under 2 us of forward kinematics,
        and ~2 us per element for the SE3 product and python-fcl's two setters
        (each recomputes the object's AABB), which bound what a batch can save.

        Raises:
            ConfigurationError: ``q`` has the wrong shape or non-finite entries.
        """
        q_full = self.robot.full_configuration(q)  # checks q
        pin.framesForwardKinematics(self.robot.model, self._data, q_full)
        self._place()
        q = np.array(q, dtype=float)
        q.setflags(write=False)
        self.q = q

    def _place(self) -> None:
        oMf = self._data.oMf
        translations = np.empty((len(self._placements), 3))
        for k, (frame, origin, obj) in enumerate(self._placements):
            oMe = oMf[frame] if origin is None else oMf[frame] * origin
            obj.setRotation(oMe.rotation)
            obj.setTranslation(oMe.translation)
            translations[k] = oMe.translation
        self._manager.update()
        self._pending = None
        self._translations = translations

    def set_body_placement(self, body: str, transform_body_to_world: np.ndarray) -> None:
        """Place the link ``body`` at the (4, 4) world pose ``oMb`` (its elements follow).

        For tests and for callers that pose bodies themselves; :meth:`update`
        overwrites it. :attr:`q` becomes ``None`` (the placement is no longer a
        configuration).
        """
        index = self.body_index(body)
        pose = np.asarray(transform_body_to_world, dtype=float)
        if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
            raise ConfigurationError(
                f"transform_body_to_world must be a finite (4, 4) pose, got shape {pose.shape}"
            )
        oMb = pin.SE3(pose)
        self.sync()
        for e in self.elements:
            if e.body_index == index:
                oMe = oMb * e.origin
                e.object.setRotation(oMe.rotation)
                e.object.setTranslation(oMe.translation)
        self._manager.update()
        self._translations = np.array([e.object.getTranslation() for e in self.elements])
        self.q = None

    def element_poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, pin.Data]:
        """World poses the elements would have at ``q``, without placing them.

        Returns ``(rotations (n, 3, 3), translations (n, 3), data)``, ``data``
        the Pinocchio data of the forward-kinematics pass (its ``oMf`` holds
        every frame at ``q``); :meth:`set_element_poses` places them.
        """
        q_full = self.robot.full_configuration(q)
        pin.framesForwardKinematics(self.robot.model, self._data, q_full)
        oMf = self._data.oMf
        n = len(self._placements)
        rotations = np.empty((n, 3, 3))
        translations = np.empty((n, 3))
        for k, (frame, origin, _) in enumerate(self._placements):
            oMe = oMf[frame] if origin is None else oMf[frame] * origin
            rotations[k] = oMe.rotation
            translations[k] = oMe.translation
        return rotations, translations, self._data

    def element_poses_and_task(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`element_poses` without the Pinocchio data: ``(rotations (n, 3, 3),
        translations (n, 3), X (5,))``, ``X`` the task position ``[x_e, y_e, z_e, x_c,
        y_c]`` at ``q``.

        Raises:
            ConfigurationError: ``q`` has the wrong shape or non-finite entries.
        """
        R, p, data = self.element_poses(q)
        oMf = data.oMf
        X = np.concatenate(
            [
                oMf[self.robot.ee_frame_id].translation,
                oMf[self.robot.platform_frame_id].translation[:2],
            ]
        )
        return R, p, X

    def element_poses_rows(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`element_poses_and_task` at every row of ``Q`` (N, nq), without the task
        positions: ``(rotations (N, n, 3, 3), translations (N, n, 3))``.

        Raises:
            ConfigurationError: a row has the wrong length or non-finite entries.
        """
        Q = np.asarray(Q, dtype=float)
        n = len(self._placements)
        rows = [self.element_poses_and_task(q) for q in Q]  # checks each row
        R = np.array([r for r, _, _ in rows]).reshape(len(Q), n, 3, 3)
        return R, np.array([p for _, p, _ in rows]).reshape(len(Q), n, 3)

    def set_element_poses(self, rotations: np.ndarray, translations: np.ndarray) -> None:
        """Place every element at the given world poses (one refit of the broad-phase tree).

        :attr:`q` becomes ``None``: the placement need not be a configuration.
        """
        for (_, _, obj), R, p in zip(self._placements, rotations, translations, strict=True):
            obj.setRotation(R)
            obj.setTranslation(p)
        self._manager.update()
        self._pending = None
        self._translations = np.array(translations, dtype=float)
        self.q = None

    def defer_element_poses(self, rotations: np.ndarray, translations: np.ndarray) -> None:
        """:meth:`set_element_poses`, with the FCL objects placed only when something reads
        them: :attr:`manager`, :meth:`sync`, :meth:`element_placements` or a query of
        :class:`~wmm.collision.Scene`. :attr:`element_translations` is the new placement at
        once. For a caller that often needs no FCL query at all (the field where the
        collision screen answers, wmm.planning.field): python-fcl's two setters per element
        are most of a placement's cost. Code that reads an element's ``object`` directly
        calls :meth:`sync` first."""
        self._pending = (rotations, translations)
        self._translations = np.array(translations, dtype=float)
        self.q = None

    def place_elements(self, indices) -> None:
        """Place the FCL objects of the elements ``indices`` only, at the poses
        :meth:`defer_element_poses` was given (if any; the others stay pending, and the
        broad-phase tree is not refitted): for a caller that queries those objects directly
        (:meth:`Scene.distances` screening pair by pair)."""
        if self._pending is None:
            return
        rotations, translations = self._pending
        placements = self._placements
        for e in indices:
            obj = placements[e][2]
            obj.setRotation(rotations[e])
            obj.setTranslation(translations[e])

    def sync(self) -> None:
        """Place the FCL objects at the poses :meth:`defer_element_poses` was given, if any."""
        if self._pending is not None:
            self.set_element_poses(*self._pending)

    @property
    def manager(self) -> fcl.DynamicAABBTreeCollisionManager:
        """The elements' broad-phase tree, refitted by :meth:`update`;
        :class:`~wmm.collision.Scene` traverses it against the obstacles' tree (placed first
        where :meth:`defer_element_poses` left poses pending)."""
        self.sync()
        return self._manager

    def place(self, q: np.ndarray, rotations: np.ndarray, translations: np.ndarray) -> None:
        """:meth:`set_element_poses` with the poses :meth:`element_poses_and_task` gave at
        ``q`` (not checked): the placement :meth:`update` ``(q)`` makes, without computing the
        poses again."""
        self.set_element_poses(rotations, translations)
        q = np.array(q, dtype=float)
        q.setflags(write=False)
        self.q = q

    @property
    def element_translations(self) -> np.ndarray:
        """(n_elements, 3) read-only world position [m] of each element's frame origin, as
        placed."""
        view = self._translations.view()
        view.setflags(write=False)
        return view

    def element_placements(self) -> np.ndarray:
        """(n_elements, 4, 4) current world pose ``oMe`` of each element."""
        self.sync()
        out = np.tile(np.eye(4), (len(self.elements), 1, 1))
        for k, e in enumerate(self.elements):
            obj = e.object
            out[k, :3, :3] = obj.getRotation()
            out[k, :3, 3] = obj.getTranslation()
        return out

    def __repr__(self) -> str:
        return (
            f"RobotGeometry({self.robot.name!r}, {self.n_bodies} bodies, "
            f"{len(self.elements)} elements)"
        )
