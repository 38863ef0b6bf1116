"""Self-collision: the robot's own collision bodies against each other, with Pinocchio and coal.

The pairs are every two collision bodies of the URDF (``pin.buildGeomFromUrdf`` with
``COLLISION``) less those that cannot or need not be checked:

* bodies moved by the same joint (a link and the links fixed to it: they touch by design);
* bodies of adjacent links (a joint's parent and child: the URDF's shapes overlap at the
  joint on nearly every robot, the paper's and example-robot-data's included);
* the pairs an SRDF's ``<disable_collisions>`` names (``pin.removeCollisionPairs``): what
  a robot's maker says never collides, or always touches.

:meth:`SelfCollision.check` returns the pairs in contact at a configuration with their
link names; :meth:`SelfCollision.min_distance` the smallest distance over the pairs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelError
from ..resources import package_dirs_for

__all__ = ["SelfCollision", "SelfContact"]


@dataclass(frozen=True)
class SelfContact:
    """Two links of the robot in contact (or the closest two, with ``distance`` > 0).

    Attributes:
        link_a, link_b: the links' names; distance: [m] their bodies' distance
            (negative: penetration depth, as coal reports it).
    """

    link_a: str
    link_b: str
    distance: float


class SelfCollision:
    """The self-collision pairs of a robot (module docstring).

    Args:
        robot: a :class:`~wmm.model.Robot`.
        srdf: an SRDF file whose ``<disable_collisions>`` pairs are left out, or None.

    Raises:
        ModelError: the URDF's collision geometry cannot be loaded, or the SRDF cannot be read.
    """

    def __init__(self, robot, srdf: str | Path | None = None) -> None:
        self.robot = robot
        model = robot.model
        path = str(robot.urdf.path)
        try:
            geom = pin.buildGeomFromUrdf(
                model, path, pin.GeometryType.COLLISION, package_dirs=package_dirs_for(path)
            )
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"{path}: its collision geometry cannot be loaded: {exc}") from None
        geom.addAllCollisionPairs()
        keep = []
        for k, pair in enumerate(geom.collisionPairs):
            ja = geom.geometryObjects[pair.first].parentJoint
            jb = geom.geometryObjects[pair.second].parentJoint
            if ja == jb or model.parents[ja] == jb or model.parents[jb] == ja:
                continue
            keep.append(k)
        pairs = [geom.collisionPairs[k] for k in keep]
        geom.removeAllCollisionPairs()
        for pair in pairs:
            geom.addCollisionPair(pair)
        if srdf is not None:
            srdf = Path(srdf)
            if not srdf.is_file():
                raise ModelError(f"SRDF file not found: {srdf}")
            try:
                pin.removeCollisionPairs(model, geom, str(srdf))
            except (RuntimeError, ValueError) as exc:
                raise ModelError(f"{srdf}: cannot be read as an SRDF: {exc}") from None
        self.geometry = geom
        self.data = pin.GeometryData(geom)
        self._model_data = model.createData()
        self._links = [self._link_of(o) for o in geom.geometryObjects]

    def _link_of(self, obj) -> str:
        return str(self.robot.model.frames[obj.parentFrame].name)

    @property
    def pairs(self) -> list[tuple[str, str]]:
        """The checked pairs as link names (a link with several bodies appears once a pair)."""
        out = []
        for pair in self.geometry.collisionPairs:
            names = (self._links[pair.first], self._links[pair.second])
            if names not in out:
                out.append(names)
        return out

    def _place(self, q: np.ndarray) -> np.ndarray:
        qf = self.robot.full_configuration(q)
        pin.updateGeometryPlacements(
            self.robot.model, self._model_data, self.geometry, self.data, qf
        )
        return qf

    def contacts(self, q: np.ndarray) -> list[SelfContact]:
        """The pairs of links in contact at the reduced configuration ``q`` (nq,)."""
        qf = self._place(q)
        pin.computeCollisions(
            self.robot.model, self._model_data, self.geometry, self.data, qf, False
        )
        out: dict[tuple[str, str], float] = {}
        for k, pair in enumerate(self.geometry.collisionPairs):
            if self.data.collisionResults[k].isCollision():
                names = (self._links[pair.first], self._links[pair.second])
                depth = -float(self.data.collisionResults[k].getContact(0).penetration_depth)
                out[names] = min(out.get(names, 0.0), -abs(depth))
        return [SelfContact(a, b, d) for (a, b), d in out.items()]

    def closest(self, q: np.ndarray) -> SelfContact | None:
        """The closest pair of links at ``q`` and their distance [m] (None: no pairs)."""
        if not len(self.geometry.collisionPairs):
            return None
        self._place(q)
        pin.computeDistances(self.geometry, self.data)
        d = np.array([r.min_distance for r in self.data.distanceResults], dtype=float)
        k = int(np.argmin(d))
        pair = self.geometry.collisionPairs[k]
        return SelfContact(self._links[pair.first], self._links[pair.second], float(d[k]))
