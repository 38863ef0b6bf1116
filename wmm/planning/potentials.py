r"""The artificial potentials of Section 3: attractive (Eq. 13) and repulsive (Eq. 14).

Attractive potential, Eq. (13), for a point ``q_rob`` with global target
``q_tar`` and the genetic algorithm's temporary target ``q_GA``:

.. math::

    U_{att} = \tfrac12 \xi_1 \|q_{tar} - q_{rob}\|^{m_1}
              + \begin{cases} \tfrac12 \xi_2 \|q_{GA} - q_{rob}\|^{m_2}
                  & \|q_{GA} - q_{rob}\| < D \\ 0 & \text{otherwise.}\end{cases}

Repulsive potential, Eq. (14) with the misprint corrected (ERRATA item 1: the
cases compare with the influence distance :math:`\rho_0`, not with 0), after
Ge & Cui (2000):

.. math::

    U_{rep} = \begin{cases}
        \tfrac12 \eta \left(\frac{1}{\rho_{Ro}} - \frac{1}{\rho_0}\right)^2 \rho_{RT}^{\,n}
            & \rho_{Ro} \le \rho_0 \\
        0 & \rho_{Ro} > \rho_0, \end{cases}

with :math:`\rho_{Ro}` the robot-obstacle distance and :math:`\rho_{RT}` the
robot-target distance. The factor :math:`\rho_{RT}^n` makes the target the
global minimum even when it lies within :math:`\rho_0` of an obstacle (the
GNRON problem); ``n = 0`` is the classic potential of Khatib.

Units: distances in m; :math:`\xi` in J/m^m, :math:`\eta` in J m^(2-n), so
that the potentials are in J (the planner only uses their gradients).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["AttractiveTerm", "RepulsiveTerm", "attractive", "attractive_eq13", "repulsive"]


class AttractiveTerm(NamedTuple):
    """Value and gradient (w.r.t. ``q_rob``) of an attractive potential."""

    value: float
    grad: np.ndarray


class RepulsiveTerm(NamedTuple):
    """Value of Eq. (14) and its partial derivatives w.r.t. the two distances.

    Attributes:
        value: U_rep [J].
        d_rho: dU/d rho_Ro [J/m] (<= 0: the potential falls with the clearance).
        d_rho_rt: dU/d rho_RT [J/m] (>= 0).
    """

    value: float
    d_rho: float
    d_rho_rt: float


def vector_length(v: np.ndarray) -> float:
    """``|v|`` [units of v] of a contiguous 1-D float array: ``np.linalg.norm``'s own
    ``sqrt(v . v)``, bit for bit, without its dispatch (about 4 us of a planner update's
    dozen norms; tests/planning/test_potentials.py compares the two)."""
    return math.sqrt(v.dot(v))


def attractive(q_rob: np.ndarray, q_tar: np.ndarray, xi: float, m: float) -> AttractiveTerm:
    r"""``1/2 xi |q_tar - q_rob|^m`` and its gradient ``-m/2 xi |d|^(m-2) d`` (``d = q_tar - q_rob``)."""
    d = np.asarray(q_tar, dtype=float) - np.asarray(q_rob, dtype=float)
    r = vector_length(d)
    if r == 0.0:
        return AttractiveTerm(0.0, np.zeros_like(d))
    value = 0.5 * xi * r**m
    grad = -0.5 * m * xi * r ** (m - 2.0) * d
    return AttractiveTerm(value, grad)


def attractive_eq13(
    q_rob: np.ndarray,
    q_tar: np.ndarray,
    xi1: float,
    m1: float,
    q_ga: np.ndarray | None = None,
    xi2: float = 0.0,
    m2: float = 2.0,
    D: float = 0.0,
) -> AttractiveTerm:
    """Eq. (13): the global term, plus the temporary target's term within ``D`` [m] of it."""
    total = attractive(q_rob, q_tar, xi1, m1)
    if q_ga is None:
        return total
    if float(np.linalg.norm(np.asarray(q_ga) - np.asarray(q_rob))) < D:
        ga = attractive(q_rob, q_ga, xi2, m2)
        return AttractiveTerm(total.value + ga.value, total.grad + ga.grad)
    return total


def repulsive(rho: float, rho_rt: float, eta: float, rho_0: float, n: float) -> RepulsiveTerm:
    r"""Eq. (14) (corrected) at clearance ``rho`` [m] and target distance ``rho_rt`` [m].

    ``rho <= 0`` (contact or penetration) has no finite potential; it returns
    the value and slope at a floor of 1 mm so that the planner pushes out
    with a large, finite force (the collision is reported by the scene).
    """
    if rho > rho_0:
        return RepulsiveTerm(0.0, 0.0, 0.0)
    rho = max(rho, 1e-3)
    g = 1.0 / rho - 1.0 / rho_0
    rt_n = rho_rt**n if n != 0.0 else 1.0
    value = 0.5 * eta * g * g * rt_n
    d_rho = -eta * g * rt_n / (rho * rho)
    d_rho_rt = 0.5 * eta * g * g * n * rho_rt ** (n - 1.0) if (n != 0.0 and rho_rt > 0.0) else 0.0
    return RepulsiveTerm(value, d_rho, d_rho_rt)
