r"""The arm's manipulability and its gradient with respect to the arm joints (the QP's cost, Eq. B4).

The measure is Yoshikawa's manipulability of the arm's position Jacobian
:math:`J_a` (3 x n_arm, world-aligned axes, the platform held still), the
quantity the paper's genetic algorithm keeps above
``GAParams.manipulability_threshold``:

.. math:: w(q) = \sqrt{\det(J_a J_a^T)} = \sigma_1 \sigma_2 \sigma_3 .

**Its gradient** (RTB's ``jacobm``, Haviland & Corke, "Manipulator Differential
Kinematics", Part I, arXiv:2207.01796, 2022) needs the derivative of the Jacobian,
the kinematic Hessian. For a serial chain whose columns are ordered from the root
(Pinocchio's joint order along a support), with :math:`J_{\omega,k}` the
angular and :math:`J_{v,k}` the linear column of joint k,

.. math:: \frac{\partial J_{v,k}}{\partial q_i} = J_{\omega,\min(i,k)} \times J_{v,\max(i,k)}

(revolute and prismatic joints alike: a prismatic joint has
:math:`J_\omega = 0`). The gradient is then taken through the singular values,
:math:`\partial\sigma_j/\partial q_i = u_j^T (\partial J_a/\partial q_i) v_j`,

.. math:: \frac{\partial w}{\partial q_i} = \sum_j \Big(\prod_{l \ne j}\sigma_l\Big)\,
          u_j^T \frac{\partial J_a}{\partial q_i} v_j ,

which equals RTB's :math:`w\,\mathrm{vec}(J_a H_i^T)^T \mathrm{vec}((J_a J_a^T)^{-1})`
where :math:`J_a` has full rank, and stays finite on the singular set (the
paper's start and target are on it, ERRATA item 5), where that formula is 0/0:
there it gives the one-sided derivative of the zero singular value's direction.

The platform does not change :math:`w` (a turn rotates :math:`J_a`, which keeps
its singular values), so the gradient has no platform entries.
``tests/baselines/test_reactive_qp.py`` checks the Hessian against Pinocchio's
``getFrameJacobianTimeVariation`` and the gradient against finite differences
and against the closed form of the paper's arm,
:math:`w = l_2 l_3 |\sin\theta_3|\,|l_2\cos\theta_2 + l_3\cos(\theta_2+\theta_3)|`.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from scipy.linalg import lapack

from ..errors import ConfigurationError

__all__ = ["ManipulabilityGradient", "arm_position_hessian", "manipulability_gradient"]


class ManipulabilityGradient(NamedTuple):
    """The arm's manipulability at one configuration.

    Attributes:
        w: Yoshikawa's manipulability of the arm's position Jacobian
            [m^3/rad^3 for a 3-revolute arm].
        gradient: (n_arm,) ``dw/dq_arm``.
        sigma: (min(3, n_arm),) singular values of ``J_a``, largest first.
    """

    w: float
    gradient: np.ndarray
    sigma: np.ndarray


@lru_cache(maxsize=8)
def _chain_indices(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(min(i, k), max(i, k))`` for every ``(i, k)`` in ``range(n)^2``."""
    idx = np.arange(n)
    return np.minimum.outer(idx, idx), np.maximum.outer(idx, idx)


def arm_position_hessian(J_lin: np.ndarray, J_ang: np.ndarray) -> np.ndarray:
    r"""(n, 3, n) ``H[i] = dJ_lin/dq_i``, the kinematic Hessian of a point on a serial chain.

    Args:
        J_lin: (3, n) linear (point velocity) columns, world-aligned axes.
        J_ang: (3, n) angular columns, world-aligned axes. Columns are ordered
            from the root; joints not on the point's chain have zero columns.
    """
    n = J_lin.shape[1]
    first, second = _chain_indices(n)
    # cross(J_ang[:, min(i,k)], J_lin[:, max(i,k)]) for every (i, k), component by component.
    a = J_ang[:, first]  # (3, n, n)
    b = J_lin[:, second]
    H = np.empty((n, 3, n))
    H[:, 0, :] = a[1] * b[2] - a[2] * b[1]
    H[:, 1, :] = a[2] * b[0] - a[0] * b[2]
    H[:, 2, :] = a[0] * b[1] - a[1] * b[0]
    return H  # [i, :, k] = dJ_lin[:, k] / dq_i


def manipulability_gradient(J_lin: np.ndarray, J_ang: np.ndarray) -> ManipulabilityGradient:
    r"""Manipulability :math:`w` of ``J_lin`` (3, n) and :math:`\partial w/\partial q` (n,).

    ``J_lin``, ``J_ang``: the arm joints' columns of the end-effector frame's
    world-aligned Jacobian (Pinocchio's ``LOCAL_WORLD_ALIGNED``), root first.
    An arm with fewer than 3 joints has :math:`w = 0` and a zero gradient.
    """
    J_lin = np.asarray(J_lin, dtype=float)
    J_ang = np.asarray(J_ang, dtype=float)
    n = J_lin.shape[1]
    if not math.isfinite(float(J_lin.sum() + J_ang.sum())):
        raise ConfigurationError("the arm's Jacobian has non-finite entries")
    if n < 3:
        return ManipulabilityGradient(0.0, np.zeros(n), np.linalg.svd(J_lin, compute_uv=False))
    U, s, Vt, info = lapack.dgesdd(J_lin, compute_uv=1, full_matrices=0)  # (3, 3), (3,), (3, n)
    if info != 0:
        raise ConfigurationError(
            f"the SVD of the arm's Jacobian failed (LAPACK dgesdd info={info})"
        )
    H = arm_position_hessian(J_lin, J_ang)  # (n, 3, n)
    # d sigma_j / d q_i = u_j^T H_i v_j.
    dsigma = ((U.T @ H) * Vt).sum(axis=2)  # (n, 3)
    others = np.array([s[1] * s[2], s[0] * s[2], s[0] * s[1]])
    return ManipulabilityGradient(float(s[0] * s[1] * s[2]), dsigma @ others, s)
