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

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..errors import ConfigurationError

if TYPE_CHECKING:
    from .robot import Robot

__all__ = [
    "MEASURES",
    "RobotMeasures",
    "SingularityMeasures",
    "condition_number",
    "determinant",
    "is_near_singular",
    "manipulability",
    "robot_measures",
    "singularity_measures",
    "smallest_singular_value",
]

#: Names accepted by :func:`is_near_singular`.
MEASURES = ("sigma_min", "manipulability", "inverse_condition")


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
    return J


def _sigmas(J: np.ndarray) -> np.ndarray:
    """Singular values padded with zeros to ``m`` (rows) entries."""
    m, n = J.shape
    s = np.linalg.svd(J, compute_uv=False)
    if m > n:
        s = np.concatenate([s, np.zeros(m - n)])
    return s


def singularity_measures(J: np.ndarray) -> SingularityMeasures:
    """Every measure of ``J`` (m, n) from one singular value decomposition."""
    J = _as_matrix(J)
    s = _sigmas(J)
    s_min, s_max = float(s[-1]), float(s[0])
    det = float(np.linalg.det(J)) if J.shape[0] == J.shape[1] else float("nan")
    cond = s_max / s_min if s_min > 0.0 else float("inf")
    return SingularityMeasures(float(np.prod(s)), s_min, s_max, cond, det)


def manipulability(J: np.ndarray) -> float:
    r"""Yoshikawa's manipulability :math:`\sqrt{\det(J J^T)}` of ``J`` (m, n)."""
    return float(np.prod(_sigmas(_as_matrix(J))))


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
    return float(_sigmas(_as_matrix(J))[-1])


def condition_number(J: np.ndarray) -> float:
    """``sigma_max / sigma_min`` of ``J``; ``inf`` when J is singular."""
    s = _sigmas(_as_matrix(J))
    return float(s[0] / s[-1]) if s[-1] > 0.0 else float("inf")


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
