"""What the viewer draws besides the robot and the obstacles: targets and paths.

:class:`Markers` is a frozen, validated set of optional items, all in the world
frame [m]:

* ``ee_target``: the end-effector target point (3,), a sphere;
* ``platform_targets``: the genetic algorithm's temporary platform targets,
  ``(n, 2)`` points ``(x, y)`` or ``(n, 3)`` rows ``(t, x, y)`` with the time
  [s] at which each was set (a recorded view then shows each from its time on);
  drawn as discs on the ground;
* ``desired_path``: ``(N, 3)`` desired end-effector positions, a line;
* ``ee_path``: ``(N, 3)`` travelled end-effector positions, a line;
* ``platform_path``: ``(N, 2)`` or ``(N, 3)`` travelled platform-point
  positions, a line just above the ground.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import ViewerError

__all__ = ["Markers"]


def _finite(name: str, value) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ViewerError(f"Markers.{name} must be numbers, got {value!r}") from exc
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ViewerError(
            f"Markers.{name} has a non-finite entry at index {tuple(int(i) for i in bad)}"
        )
    a.setflags(write=False)
    return a


def _point(name: str, value) -> np.ndarray | None:
    if value is None:
        return None
    a = _finite(name, value)
    if a.shape != (3,):
        raise ViewerError(f"Markers.{name} must have shape (3,) [m], got {a.shape}")
    return a


def _rows(name: str, value, columns: tuple[int, ...], min_rows: int) -> np.ndarray | None:
    if value is None:
        return None
    a = _finite(name, value)
    if a.ndim != 2 or a.shape[1] not in columns or a.shape[0] < min_rows:
        cols = " or ".join(f"(n, {c})" for c in columns)
        raise ViewerError(
            f"Markers.{name} must have shape {cols} with n >= {min_rows}, got {a.shape}"
        )
    return a


@dataclass(frozen=True, eq=False)
class Markers:
    """Targets and paths to draw (module docstring); every field optional, read-only arrays.

    Attributes:
        ee_target: (3,) end-effector target [m], or ``None``.
        platform_targets: (n, 2) ``(x, y)`` or (n, 3) ``(t, x, y)`` [s, m], or ``None``.
        desired_path: (N, 3) desired end-effector path [m], or ``None``.
        ee_path: (N, 3) travelled end-effector path [m], or ``None``.
        platform_path: (N, 2) or (N, 3) travelled platform-point path [m], or ``None``.

    Raises:
        ViewerError: a field has the wrong shape or a non-finite entry.
    """

    ee_target: np.ndarray | None = None
    platform_targets: np.ndarray | None = None
    desired_path: np.ndarray | None = None
    ee_path: np.ndarray | None = None
    platform_path: np.ndarray | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "ee_target", _point("ee_target", self.ee_target))
        set_(self, "platform_targets", _rows("platform_targets", self.platform_targets, (2, 3), 1))
        set_(self, "desired_path", _rows("desired_path", self.desired_path, (3,), 2))
        set_(self, "ee_path", _rows("ee_path", self.ee_path, (3,), 2))
        set_(self, "platform_path", _rows("platform_path", self.platform_path, (2, 3), 2))

    @property
    def target_points(self) -> np.ndarray | None:
        """(n, 2) ``(x, y)`` of the platform targets [m], or ``None``."""
        p = self.platform_targets
        return None if p is None else p[:, -2:]

    @property
    def target_times(self) -> np.ndarray | None:
        """(n,) times [s] at which the platform targets were set, or ``None`` if not given."""
        p = self.platform_targets
        return None if p is None or p.shape[1] != 3 else p[:, 0]

    def points(self) -> np.ndarray:
        """(k, 3) every point of every item (platform items at z = 0), for camera framing [m]."""
        parts = [np.empty((0, 3))]
        if self.ee_target is not None:
            parts.append(self.ee_target.reshape(1, 3))
        for path in (self.desired_path, self.ee_path):
            if path is not None:
                parts.append(path)
        for xy in (self.target_points, self.platform_path):
            if xy is not None:
                parts.append(np.column_stack([xy[:, :2], np.zeros(len(xy))]))
        return np.concatenate(parts)

    def merged(self, other: Markers | None) -> Markers:
        """These markers with every item that ``other`` sets replacing ours."""
        if other is None:
            return self
        values = {
            f.name: getattr(other, f.name)
            if getattr(other, f.name) is not None
            else getattr(self, f.name)
            for f in dataclasses.fields(self)
        }
        return Markers(**values)
