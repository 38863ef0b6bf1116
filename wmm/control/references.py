r"""Analytic task references ``X_d(t)`` with exact rates and accelerations.

They are what the controller tracks in its tests and examples (the planner of
:mod:`wmm.planning` is the other reference source). Each is a callable
``ref(t, q, v, last) -> TaskReference`` (the state arguments are ignored), and a
function of ``t`` alone: each tells the integrator so (``state_free_until`` is
infinite, ``advance`` does nothing; :class:`~wmm.task.ReferenceSource`), and the
adaptive integrator evaluates it only where a step or a recorded sample reads it.

Motions start from rest through the time warp

.. math:: \tau(t) = \tfrac{t}{2} - \tfrac{T}{2\pi}\sin\tfrac{\pi t}{T}\ (t < T),
          \qquad \tau(t) = t - \tfrac{T}{2}\ (t \ge T),

whose rate :math:`\dot\tau = \sin^2(\pi t / 2T)` rises smoothly from 0 to 1
over the ramp time T (with zero acceleration at both ends).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ControlError
from ..task import TASK_DIM, TaskReference

__all__ = [
    "CircleLineReference",
    "ConstantReference",
    "FunctionReference",
    "LinearReference",
    "time_warp",
]


def time_warp(t: float, ramp: float) -> tuple[float, float, float]:
    """``(tau, tau', tau'')`` of the module's smooth start over ``ramp`` [s] (zero for t < 0)."""
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if ramp <= 0.0:
        return t, 1.0, 0.0
    if t < ramp:
        a = math.pi / ramp
        return (
            t / 2.0 - math.sin(a * t) / (2.0 * a),
            math.sin(a * t / 2.0) ** 2,
            0.5 * a * math.sin(a * t),
        )
    return t - ramp / 2.0, 1.0, 0.0


class _OfTimeAlone:
    """A reference that reads neither the state nor the last output, and keeps no state: it
    needs no call at the ticks nobody reads (:class:`~wmm.task.ReferenceSource`)."""

    def state_free_until(self) -> float:
        """[s] Never reads the state: infinite."""
        return math.inf

    def advance(self, times) -> None:
        """Nothing to move: the reference is a function of ``t`` alone."""


def _vec(x, n: int, name: str) -> np.ndarray:
    a = np.array(x, dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ControlError(f"{name} must be {n} finite numbers, got {x!r}")
    return a


@dataclass(frozen=True)
class ConstantReference(_OfTimeAlone):
    """Hold ``X_d`` (5,) [m] still."""

    X_d: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "X_d", _vec(self.X_d, TASK_DIM, "X_d"))

    def __call__(self, t, q=None, v=None, last=None) -> TaskReference:
        z = np.zeros(TASK_DIM)
        return TaskReference(self.X_d.copy(), z, z.copy())


@dataclass(frozen=True)
class LinearReference(_OfTimeAlone):
    """Move from ``start`` to ``end`` (5,) [m] along a straight line at ``speed`` [m/s]
    (the norm of the 5-vector's rate), starting and stopping smoothly over ``ramp`` [s]."""

    start: np.ndarray
    end: np.ndarray
    speed: float
    ramp: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _vec(self.start, TASK_DIM, "start"))
        object.__setattr__(self, "end", _vec(self.end, TASK_DIM, "end"))
        if not (self.speed > 0 and self.ramp >= 0):
            raise ControlError(f"speed must be > 0 and ramp >= 0, got {self.speed}, {self.ramp}")

    @property
    def duration(self) -> float:
        """[s] time to arrive: ``L / speed + ramp``."""
        return float(np.linalg.norm(self.end - self.start)) / self.speed + self.ramp

    def __call__(self, t, q=None, v=None, last=None) -> TaskReference:
        # sigma(t) = speed (tau(t) - tau(t - L / speed)): ramp in, cruise, ramp out.
        delta = self.end - self.start
        length = float(np.linalg.norm(delta))
        if length == 0.0:
            return ConstantReference(self.start)(t)
        u = delta / length
        t_cruise = length / self.speed
        a, ad, add = time_warp(t, self.ramp)
        b, bd, bdd = time_warp(t - t_cruise, self.ramp)
        sp = self.speed
        return TaskReference(
            self.start + u * sp * (a - b), u * sp * (ad - bd), u * sp * (add - bdd)
        )


@dataclass(frozen=True)
class CircleLineReference(_OfTimeAlone):
    r"""Platform point on a line, end-effector on a circle carried along with it.

    .. math::
        p_c(t) = p_0 + u\,s\,\tau(t),\qquad
        p_e(t) = [p_c(t), 0] + c + r\,[\cos\beta, \sin\beta, 0],\quad
        \beta = \beta_0 + \Omega\,\tau(t)

    Attributes:
        platform_start: (2,) p_0 [m].
        heading: [rad] direction of the line.
        speed: s [m/s] along the line.
        center: (3,) c, centre of the circle relative to the platform point [m].
        radius: r [m].
        rate: Omega [rad/s] along the circle.
        phase: beta_0 [rad].
        ramp: T [s] of the smooth start.
    """

    platform_start: np.ndarray
    heading: float = 0.0
    speed: float = 0.05
    center: np.ndarray = field(default_factory=lambda: np.array([0.6, 0.0, 0.6]))
    radius: float = 0.15
    rate: float = 1.0
    phase: float = 0.0
    ramp: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "platform_start", _vec(self.platform_start, 2, "platform_start"))
        object.__setattr__(self, "center", _vec(self.center, 3, "center"))
        if not (self.radius >= 0 and self.ramp >= 0):
            raise ControlError(f"radius and ramp must be >= 0, got {self.radius}, {self.ramp}")

    @classmethod
    def through(
        cls,
        X0: np.ndarray,
        heading: float,
        speed: float = 0.05,
        radius: float = 0.15,
        rate: float = 1.0,
        ramp: float = 1.0,
    ) -> CircleLineReference:
        """The reference whose start is the task position ``X0`` (5,): the circle
        (horizontal, radius ``radius`` [m]) passes through the end-effector, the
        line starts at the platform point and runs along ``heading`` [rad]."""
        X0 = _vec(X0, TASK_DIM, "X0")
        center = X0[:3] - np.array([X0[3], X0[4], 0.0]) - np.array([radius, 0.0, 0.0])
        return cls(X0[3:], heading, speed, center, radius, rate, 0.0, ramp)

    def __call__(self, t, q=None, v=None, last=None) -> TaskReference:
        tau, td, tdd = time_warp(t, self.ramp)
        u = np.array([math.cos(self.heading), math.sin(self.heading)])
        pc = self.platform_start + u * self.speed * tau
        pc_d = u * self.speed * td
        pc_dd = u * self.speed * tdd
        b = self.phase + self.rate * tau
        bd = self.rate * td
        bdd = self.rate * tdd
        cb, sb = math.cos(b), math.sin(b)
        r = self.radius
        cx, cy, cz = self.center
        X = np.array([pc[0] + cx + r * cb, pc[1] + cy + r * sb, cz, pc[0], pc[1]])
        Xd = np.array([pc_d[0] - r * bd * sb, pc_d[1] + r * bd * cb, 0.0, pc_d[0], pc_d[1]])
        Xdd = np.array(
            [
                pc_dd[0] - r * bdd * sb - r * bd**2 * cb,
                pc_dd[1] + r * bdd * cb - r * bd**2 * sb,
                0.0,
                pc_dd[0],
                pc_dd[1],
            ]
        )
        return TaskReference(X, Xd, Xdd)


@dataclass(frozen=True)
class FunctionReference(_OfTimeAlone):
    """Wrap ``f(t) -> (X_d, Xd_dot, Xd_ddot)``: a function of ``t`` alone (it is not called at
    the control ticks that nobody reads)."""

    f: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]

    def __call__(self, t, q=None, v=None, last=None) -> TaskReference:
        X, Xd, Xdd = self.f(t)
        return TaskReference(np.asarray(X, float), np.asarray(Xd, float), np.asarray(Xdd, float))
