r"""Damped least squares: the one solve of ``J x = b`` for a wide or square Jacobian.

.. math:: x = W J^T (J W J^T + \lambda^2 I)^{-1} b \;+\; (I - W J^T (J W J^T + \lambda^2 I)^{-1} J)\, x_0

with ``J`` (m, n), ``m <= n``, ``W`` an optional positive diagonal weight on the
columns (a smaller weight makes a coordinate stiffer) and ``x_0`` an optional
vector projected onto the null space. With :math:`\lambda = 0` and a full-rank J it
is the minimum-(weighted-)norm solution (the exact :math:`J^{-1} b` for a square J);
with :math:`\lambda > 0` it is the Levenberg-Marquardt step, bounded where J loses
rank (Nakamura & Hanafusa, Wampler). Its callers: the task-space controller
(Eq. 21, :mod:`wmm.control.computed_torque`), the kinematic simulator
(:mod:`wmm.sim.kinematic`), the arm's inverse kinematics (:mod:`wmm.model.ik`) and
the genetic algorithm's repair (:mod:`wmm.redundancy.problem`).

The damping the controller and the kinematic simulator use grows as the smallest
singular value falls below a threshold, :func:`variable_damping` (Maciejewski &
Klein):

.. math:: \lambda^2 = \lambda_{max}^2 \big(1 - (\sigma_{min}/\sigma_{thr})^2\big)
          \quad (\sigma_{min} < \sigma_{thr}),\qquad 0 \text{ otherwise}.

**Factorisation.** ``J W J^T + lambda^2 I`` is symmetric and, with lambda > 0 or a
full-rank J, positive definite. ``method="cholesky"`` (LAPACK ``dpotrf``/``dpotrs``,
which also proves positive definiteness) is the controller's; ``method="lu"``
(``dgesv``, partial pivoting) the other callers'. Both solve the same system and
differ only in round-off; each caller keeps the one it has had, because the shipped
scenarios' stored results (tests/data/scenario_digests.json) pin the last bits.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from ..errors import ConfigurationError, format_choices

__all__ = ["DLS_METHODS", "damped_least_squares", "variable_damping"]

#: Factorisations accepted by :func:`damped_least_squares`.
DLS_METHODS = ("lu", "cholesky")


def variable_damping(sigma_min: float, threshold: float, damping_max2: float) -> float:
    r"""``lambda^2`` [J's units squared] of the module docstring: 0 for
    ``sigma_min >= threshold``, rising continuously to ``damping_max2`` at ``sigma_min = 0``.

    The damped inverse then has :math:`\|J^\#\| \le \max(1/\sigma_{thr}, 1/(2\lambda_{max}))`.
    """
    if sigma_min < threshold:
        return damping_max2 * (1.0 - (sigma_min / threshold) ** 2)
    return 0.0


def damped_least_squares(
    J: np.ndarray,
    b: np.ndarray,
    lam2: float = 0.0,
    *,
    weights: np.ndarray | None = None,
    null: np.ndarray | None = None,
    method: str = "lu",
) -> np.ndarray:
    r"""(n,) ``x`` of the module docstring (unchecked: the control loop's fast path).

    Args:
        J: (m, n) float array, ``m <= n``.
        b: (m,) right-hand side.
        lam2: :math:`\lambda^2 \ge 0` [J's units squared].
        weights: (n,) the diagonal of ``W`` (> 0), or None for ``W = I``.
        null: (n,) ``x_0`` to project onto the null space of J, or None.
        method: ``"lu"`` or ``"cholesky"`` (module docstring).

    Raises:
        ConfigurationError: ``J W J^T + lambda^2 I`` is singular (``"lu"``) or not
            positive definite (``"cholesky"``), or ``method`` is unknown.
    """
    JW = J if weights is None else J * weights
    G = JW @ J.T
    if lam2 > 0.0:
        G.flat[:: G.shape[0] + 1] += lam2
    if method == "cholesky":
        c, info = lapack.dpotrf(G, lower=0)
        if info != 0:
            raise ConfigurationError(
                f"J W J^T + lambda^2 I is not positive definite (LAPACK dpotrf info = {info})"
            )
        y, _ = lapack.dpotrs(c, b)
        x = JW.T @ y
        if null is not None:
            y0, _ = lapack.dpotrs(c, J @ null)
            x = x + null - JW.T @ y0
        return x
    if method != "lu":
        raise ConfigurationError(
            f"unknown method {method!r} for damped_least_squares; choose one of {format_choices(DLS_METHODS)}"
        )
    lu, piv, y, info = lapack.dgesv(G, b)
    if info != 0:
        raise ConfigurationError(
            f"J W J^T + lambda^2 I is singular (LAPACK dgesv info = {info}); use lam2 > 0"
        )
    x = JW.T @ y
    if null is not None:
        y0, _ = lapack.dgetrs(lu, piv, J @ null)
        x = x + null - JW.T @ y0
    return x
