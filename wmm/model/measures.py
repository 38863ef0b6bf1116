r"""Singularity measures of a Jacobian.

For an ``m x n`` Jacobian with singular values :math:`\sigma_1 \ge \dots \ge \sigma_m`:

* Yoshikawa's manipulability :math:`w = \sqrt{\det(J J^T)} = \prod_i \sigma_i`
  (zero when ``m > n`` or when J loses rank);
* :math:`\det J` where J is square (signed; :math:`|\det J| = w`);
* the smallest singular value :math:`\sigma_m`, the distance (in the spectral
  norm) from J to the nearest rank-deficient matrix;
* the condition number :math:`\sigma_1 / \sigma_m` (``inf`` when singular).

The paper calls a configuration singular when ``rank J(q) < s`` (Section 2);
:func:`is_near_singular` says whether a measure is within a margin of that.
Units follow J: for the task Jacobian of :class:`wmm.Robot` the entries are
m/rad (or dimensionless for prismatic joints), so :math:`\sigma` is in m/rad.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from scipy.linalg import lapack

from ..errors import ConfigurationError

if TYPE_CHECKING:
    from .robot import Robot

__all__ = [
    "MEASURES",
    "RobotMeasures",
    "SingularityMeasures",
    "SvdMeasures",
    "condition_number",
    "determinant",
    "is_near_singular",
    "manipulability",
    "robot_measures",
    "singular_values",
    "singularity_measures",
    "smallest_singular_value",
    "svd_measures",
]

#: Names accepted by :func:`is_near_singular`.
MEASURES = ("sigma_min", "manipulability", "inverse_condition")


class SvdMeasures(NamedTuple):
    """The measures that need only the singular values (:func:`svd_measures`).

    Attributes:
        manipulability: Yoshikawa's ``sqrt(det(J J^T))`` (0 if ``m > n``).
        sigma_min: smallest singular value (0 if ``m > n``).
        sigma_max: largest singular value.
    """

    manipulability: float
    sigma_min: float
    sigma_max: float


class SingularityMeasures(NamedTuple):
    """All measures of one Jacobian, from one SVD.

    Attributes:
        manipulability: Yoshikawa's ``sqrt(det(J J^T))``.
        sigma_min: smallest singular value (0 if ``m > n``).
        sigma_max: largest singular value.
        condition: ``sigma_max / sigma_min`` (``inf`` if singular).
        det: ``det J`` for square J, else ``nan``.
    """

    manipulability: float
    sigma_min: float
    sigma_max: float
    condition: float
    det: float


def _as_matrix(J: np.ndarray) -> np.ndarray:
    J = np.asarray(J, dtype=float)
    if J.ndim != 2 or J.size == 0:
        raise ConfigurationError(f"a Jacobian must be a non-empty 2-D array, got shape {J.shape}")
    if not np.all(np.isfinite(J)):
        raise ConfigurationError(f"the {J.shape[0]} x {J.shape[1]} Jacobian has non-finite entries")
    return J


def singular_values(J: np.ndarray) -> np.ndarray:
    """(m,) singular values of ``J`` (m, n), descending, padded with zeros to ``m`` when
    ``m > n`` (a tall J has rank at most n).

    The one SVD of the package (LAPACK ``dgesdd``, values only). Unchecked: ``J`` must
    be a 2-D float array (the control loop calls this 1000 times per simulated second);
    the checked entry points are :func:`singularity_measures` and the functions below it.

    Raises:
        ConfigurationError: LAPACK reports a failure (a non-finite J).
    """
    _, s, _, info = lapack.dgesdd(J, compute_uv=0)
    if info != 0:
        raise ConfigurationError(
            f"the SVD of a {J.shape[0]} x {J.shape[1]} Jacobian failed (LAPACK dgesdd info = {info})"
        )
    m = J.shape[0]
    return s if len(s) == m else np.concatenate([s, np.zeros(m - len(s))])


def svd_measures(J: np.ndarray) -> SvdMeasures:
    r"""Yoshikawa's :math:`w = \prod_i \sigma_i` and the extreme singular values of ``J``
    (m, n), from :func:`singular_values` (unchecked, the loops' fast path).

    Raises:
        ConfigurationError: the SVD failed or ``w`` is not finite (a non-finite J).
    """
    s = singular_values(J).tolist()
    w = math.prod(s)
    if not math.isfinite(w):
        raise ConfigurationError(
            f"the singular values of a {J.shape[0]} x {J.shape[1]} Jacobian are not finite"
        )
    return SvdMeasures(w, s[-1], s[0])


def singularity_measures(J: np.ndarray) -> SingularityMeasures:
    """Every measure of ``J`` (m, n) from one singular value decomposition."""
    J = _as_matrix(J)
    w, s_min, s_max = svd_measures(J)
    det = float(np.linalg.det(J)) if J.shape[0] == J.shape[1] else float("nan")
    cond = s_max / s_min if s_min > 0.0 else float("inf")
    return SingularityMeasures(w, s_min, s_max, cond, det)


def manipulability(J: np.ndarray) -> float:
    r"""Yoshikawa's manipulability :math:`\sqrt{\det(J J^T)}` of ``J`` (m, n); 0 when ``m > n``."""
    return svd_measures(_as_matrix(J)).manipulability


def determinant(J: np.ndarray) -> float:
    """``det J`` of a square ``J``.

    Raises:
        ConfigurationError: J is not square (use :func:`manipulability`).
    """
    J = _as_matrix(J)
    if J.shape[0] != J.shape[1]:
        raise ConfigurationError(
            f"det J needs a square Jacobian, got shape {J.shape}; use manipulability() instead"
        )
    return float(np.linalg.det(J))


def smallest_singular_value(J: np.ndarray) -> float:
    """Smallest singular value of ``J`` (m, n); 0 when ``m > n``."""
    return svd_measures(_as_matrix(J)).sigma_min


def condition_number(J: np.ndarray) -> float:
    """``sigma_max / sigma_min`` of ``J``; ``inf`` when J is singular."""
    return singularity_measures(J).condition


def is_near_singular(J: np.ndarray, margin: float, measure: str = "sigma_min") -> bool:
    """True when ``J`` is within ``margin`` of singular.

    Args:
        J: (m, n) Jacobian.
        margin: threshold (> 0) in the units of the measure.
        measure: ``"sigma_min"`` (smallest singular value < margin),
            ``"manipulability"`` (Yoshikawa's w < margin) or
            ``"inverse_condition"`` (sigma_min / sigma_max < margin).
    """
    if not (np.isfinite(margin) and margin > 0.0):
        raise ConfigurationError(f"margin must be finite and > 0, got {margin}")
    m = singularity_measures(J)
    if measure == "sigma_min":
        value = m.sigma_min
    elif measure == "manipulability":
        value = m.manipulability
    elif measure == "inverse_condition":
        value = 0.0 if not np.isfinite(m.condition) else 1.0 / m.condition
    else:
        raise ConfigurationError(
            f"unknown measure {measure!r}; choose one of {', '.join(MEASURES)}"
        )
    return value < margin


class RobotMeasures(NamedTuple):
    """Measures of the task Jacobian and of the arm's position Jacobian at one ``q``."""

    task: SingularityMeasures
    arm: SingularityMeasures


def robot_measures(robot: Robot, q: np.ndarray) -> RobotMeasures:
    """:class:`SingularityMeasures` of ``robot.task_jacobian(q)`` and of the arm alone."""
    return RobotMeasures(
        singularity_measures(robot.task_jacobian(q)),
        singularity_measures(robot.arm_position_jacobian(q)),
    )
