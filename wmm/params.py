"""Every tunable value the paper leaves open, in one place, with its unit and reason.

Each layer takes one of these frozen dataclasses; a scenario file overrides
fields by name (docs/scenarios.md). docs/parameters.md lists the same fields with
the reasons at more length; ``tests/test_parameters.py`` checks that every field
here is listed there. Construction validates and raises
:class:`~wmm.errors.ConfigurationError` naming the field, never ``assert``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .errors import ConfigurationError

__all__ = ["ControlParams", "SimParams", "check_fields"]


def _positive(obj, *names: str, allow_zero: bool = False) -> None:
    for name in names:
        value = getattr(obj, name)
        ok = (
            isinstance(value, (int, float))
            and math.isfinite(value)
            and (value >= 0 if allow_zero else value > 0)
        )
        if not ok:
            bound = ">= 0" if allow_zero else "> 0"
            raise ConfigurationError(
                f"{type(obj).__name__}.{name} must be a finite number {bound}, got {value!r}"
            )


def check_fields(cls, mapping: dict, where: str = "") -> None:
    """Raise if ``mapping`` has keys that are not fields of ``cls`` (lists the valid ones)."""
    valid = [f.name for f in fields(cls)]
    unknown = [k for k in mapping if k not in valid]
    if unknown:
        raise ConfigurationError(
            f"{where or cls.__name__}: unknown key(s) {', '.join(map(repr, unknown))}; valid keys: {', '.join(valid)}"
        )


@dataclass(frozen=True)
class ControlParams:
    """Task-space computed-torque control, Eqs. (21)-(24).

    Attributes:
        omega_n: [rad/s] natural frequency of the error dynamics of Eq. (23),
            ``e'' + k_v e' + k_p e = 0`` with ``k_p = omega_n^2`` and
            ``k_v = 2 zeta omega_n``. 4 rad/s settles a step in about 1.5 s, ten
            times faster than the planner's motion (20 m in 100 s), with wheel
            torques of a few N m for a 0.1 m error on the paper's robot.
        zeta: [-] damping ratio; 1 is the paper's "critical damping".
        sigma_threshold: [m/rad] smallest singular value of the task Jacobian
            below which the damped inverse engages. The paper's robot has
            sigma_min <= R/2 ~ 0.047 m/rad far from singularities (the platform
            rows); 0.01 is below the 5th percentile of random configurations.
        damping_max: [m/rad] largest damping lambda of the damped inverse,
            reached at sigma_min = 0 (variable damping,
            ``lambda^2 = lambda_max^2 (1 - (sigma/threshold)^2)``). It bounds
            ``|J^#| <= 1 / (2 lambda)``; 0.01 keeps the inverse continuous at the threshold.
        null_damping: [1/s] rate damping of the null-space motion of redundant
            robots (TIAGo): ``v_dot_0 = -null_damping v - null_stiffness (q - q_rest)``.
        null_stiffness: [1/s^2] stiffness of the null-space pull towards the rest posture.
        torque_limits: clip the torques to the URDF's effort limits (and flag it).
    """

    omega_n: float = 4.0
    zeta: float = 1.0
    sigma_threshold: float = 0.01
    damping_max: float = 0.01
    null_damping: float = 4.0
    null_stiffness: float = 4.0
    torque_limits: bool = False

    def __post_init__(self) -> None:
        _positive(self, "omega_n", "zeta", "sigma_threshold", "damping_max")
        _positive(self, "null_damping", "null_stiffness", allow_zero=True)
        if not isinstance(self.torque_limits, bool):
            raise ConfigurationError(
                f"ControlParams.torque_limits must be true or false, got {self.torque_limits!r}"
            )


@dataclass(frozen=True)
class SimParams:
    """Closed-loop simulation.

    Attributes:
        dt: [s] fixed RK4 step. 1 ms resolves the 4 rad/s control loop and the
            arm's fastest free modes with RK4 energy errors below 1e-8.
        control_rate: [Hz] rate of the controller (zero-order hold between
            updates); must divide 1/dt. 1 kHz, a usual rate for torque control.
        duration: [s] simulated time; 100 s is the paper's (Figs. 3-8).
        max_task_error: [m] stop when the task error |X_d - X| exceeds this
            (divergence); 2 m is well beyond any tracking transient.
        record_every: [steps] record one sample every so many control updates.
    """

    dt: float = 1e-3
    control_rate: float = 1000.0
    duration: float = 100.0
    max_task_error: float = 2.0
    record_every: int = 1

    def __post_init__(self) -> None:
        _positive(self, "dt", "control_rate", "duration", "max_task_error")
        if not (isinstance(self.record_every, int) and self.record_every >= 1):
            raise ConfigurationError(
                f"SimParams.record_every must be an integer >= 1, got {self.record_every!r}"
            )
        ratio = 1.0 / (self.dt * self.control_rate)
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ConfigurationError(
                f"SimParams.control_rate ({self.control_rate:g} Hz) must divide 1/dt ({1 / self.dt:g} Hz)"
            )

    @property
    def steps_per_control(self) -> int:
        """Integrator steps per control update."""
        return round(1.0 / (self.dt * self.control_rate))
