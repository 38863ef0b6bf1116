"""The summary of a scenario run: one frozen, typed record, written as summary.json.

:class:`RunSummary` is the one definition of the summary's keys: ``summary.json``
is :meth:`RunSummary.to_json`, docs/cli.md lists :meth:`RunSummary.keys` (a test
checks it), ``wmm run`` prints :meth:`RunSummary.verdict`, and
:meth:`RunSummary.from_json` reads a summary back (``wmm view``, sweeps). Units
are in the names (``_m`` metres, ``_s`` seconds); the joint-limit excess is in
the joint's own unit (rad or m, named in ``unit``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from .joint_use import JointUse

__all__ = ["GAEventSummary", "JointLimitExcess", "RunSummary", "TargetPlacement"]


@dataclass(frozen=True)
class JointLimitExcess:
    """An arm joint outside its URDF limits during a run.

    Attributes:
        unit: ``"rad"`` or ``"m"``.
        max_excess: largest excess beyond the nearer limit [unit].
        time_outside_s: [s] time outside the limits.
        max_excess_after_transient: largest excess after the start transient
            [unit]; ``None`` if the transient never ended.
    """

    unit: str
    max_excess: float
    time_outside_s: float
    max_excess_after_transient: float | None


@dataclass(frozen=True)
class GAEventSummary:
    """One run of the genetic algorithm during planning.

    Attributes:
        t_s: [s] when it ran; trigger: ``"start"``, ``"singularity"``, ``"joint limit"``;
        success: it found a feasible placement; q_ga_m: (x, y) the platform placement [m];
        wall_time_s: [s] its wall-clock time.
    """

    t_s: float
    trigger: str
    success: bool
    q_ga_m: tuple[float, ...]
    wall_time_s: float


@dataclass(frozen=True)
class TargetPlacement:
    """The GA's placement at the end-effector target (the platform target).

    Attributes:
        q: the configuration ``[x_c, y_c, phi, arm...]`` [m, rad]; manipulability: of the arm;
        clearance_m, ground_clearance_m: [m]; generations: run; wall_time_s: [s].
    """

    q: tuple[float, ...]
    manipulability: float
    clearance_m: float
    ground_clearance_m: float
    generations: int
    wall_time_s: float


def _floats(values) -> tuple[float, ...]:
    """Numbers back from JSON (null, the file's spelling of a missing or NaN value, is NaN)."""
    return tuple(math.nan if x is None else float(x) for x in values)


@dataclass(frozen=True)
class RunSummary:
    """What a run did, measured (summary.json; docs/cli.md says what each key means).

    Attributes are the keys of summary.json, in its order; ``success`` is the
    verdict of every check (docs/cli.md), ``reason`` why the run ended, then every
    failed check.
    """

    scenario: str
    wmm_version: str
    robot: str
    success: bool
    reason: str
    status: str
    goal_reached: bool
    final_ee_error_m: float
    final_ee_position_m: tuple[float, ...]
    final_platform_position_m: tuple[float, ...]
    target_ee_m: tuple[float, ...]
    target_platform_m: tuple[float, ...]
    min_clearance_m: float
    collisions: int
    min_ground_clearance_m: float
    ground_contacts: int
    joint_limit_violations: dict[str, JointLimitExcess]
    min_manipulability: float
    manipulability_floor: float
    start_transient_s: float
    min_manipulability_after_transient: float | None
    max_tracking_error_after_transient_m: float | None
    max_abs_torque: tuple[float, ...]
    damped_fraction: float
    ga_calls: int
    ga_events: tuple[GAEventSummary, ...]
    target_ga: TargetPlacement | None
    stall: str | None
    sim_time_s: float
    wall_time_s: float
    real_time_factor: float
    steps: int
    samples: int
    #: The plant's own measures (slip, odometry, tilt: :meth:`wmm.sim.Plant.summary`) when
    #: it is not the reduced model; absent from summary.json otherwise.
    plant: dict[str, Any] | None = None
    #: The global route the field followed (``planner.guide: route``): ``length_m``,
    #: ``min_clearance_m`` (the platform's, along it), ``events`` (its re-plans: ``t_s``,
    #: ``why``, ``length_m``); absent from summary.json for ``guide: none``.
    route: dict[str, Any] | None = None
    #: Per actuated joint (the two wheels, then the arm's), how hard the run drove it: its
    #: peak recorded rate and commanded effort against the URDF's limits
    #: (:class:`~wmm.scenario.joint_use.JointUse`). Reported; the verdict does not yet
    #: require them within their limits. Summaries of older versions read as ``{}``.
    joint_use: dict[str, JointUse] = dataclasses.field(default_factory=dict)

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        """The keys of summary.json, in order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @property
    def diverged(self) -> bool:
        """The simulation could not go on (exit code 3 of ``wmm run``)."""
        return self.status == "diverged"

    def to_json(self) -> dict[str, Any]:
        """summary.json's content: plain dicts, lists and numbers (non-finite floats stay
        floats here; the JSON writer turns them into null). ``plant`` is left out when
        there is none, so that runs on the reduced model write what they always wrote."""
        data = _plain(dataclasses.asdict(self))
        for optional in ("plant", "route"):
            if data[optional] is None:
                del data[optional]
        return data

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> RunSummary:
        """The summary back from summary.json's content (null floats become ``inf``
        where the field is a distance that was infinite: no obstacles, no arm bodies).
        Keys this version does not write (an older summary's ``kernel``) are ignored.

        Raises:
            KeyError, TypeError, ValueError: ``data`` is not a summary of this version.
        """
        d = dict(data)
        d.setdefault("plant", None)
        d.setdefault("route", None)
        d["joint_use"] = {name: JointUse(**v) for name, v in d.get("joint_use", {}).items()}
        missing = [k for k in cls.keys() if k not in d]
        if missing:
            raise KeyError(f"summary.json lacks {', '.join(missing)}")
        inf_if_null = ("min_clearance_m", "min_ground_clearance_m", "start_transient_s")
        for k in inf_if_null:
            if d[k] is None:
                d[k] = math.inf
        d["joint_limit_violations"] = {
            name: JointLimitExcess(**v) for name, v in d["joint_limit_violations"].items()
        }
        d["ga_events"] = tuple(
            GAEventSummary(**{**e, "q_ga_m": _floats(e["q_ga_m"])}) for e in d["ga_events"]
        )
        if d["target_ga"] is not None:
            tg = dict(d["target_ga"])
            tg["q"] = _floats(tg["q"])
            for k in ("clearance_m", "ground_clearance_m"):
                if tg[k] is None:
                    tg[k] = math.inf
            d["target_ga"] = TargetPlacement(**tg)
        for k in (
            "final_ee_position_m",
            "final_platform_position_m",
            "target_ee_m",
            "target_platform_m",
            "max_abs_torque",
        ):
            d[k] = _floats(d[k])
        return cls(**{k: d[k] for k in cls.keys()})

    def verdict(self, out_dir: str | None = None) -> str:
        """The lines ``wmm run`` prints: the verdict and reason, the end state, the cost."""
        where = f"; results in {out_dir}" if out_dir is not None else ""
        after = self.min_manipulability_after_transient
        lines = [
            f"{'success' if self.success else 'FAILED'}: {self.reason}",
            f"  at the end: end-effector {_length(self.final_ee_error_m)} from the target; "
            f"{self._clearance_text()}; min manipulability after the start transient "
            f"{'n/a' if after is None else format(after, '.4f')}",
        ]
        if self.route is not None:
            r = self.route
            lines.append(
                f"  route {r['length_m']:.2f} m, narrowest clearance {r['min_clearance_m']:.3f} m, "
                f"{len(r['events'])} re-plans"
            )
        if self.plant is not None and "max_lateral_slip_m_s" in self.plant:
            p = self.plant
            late = p.get("max_lateral_slip_after_transient_m_s")
            lines.append(
                f"  plant {p.get('name', '?')}: lateral slip up to {1e3 * p['max_lateral_slip_m_s']:.1f} mm/s"
                + ("" if late is None else f" ({1e3 * late:.1f} mm/s after the start transient)")
            )
        lines.append(
            f"  {self.ga_calls} GA calls, {self.sim_time_s:.2f} s simulated in "
            f"{self.wall_time_s:.1f} s ({self.samples} samples){where}"
        )
        return "\n".join(lines)

    def _clearance_text(self) -> str:
        c = self.min_clearance_m
        text = (
            "no obstacles"
            if c is None or c == math.inf
            else f"min clearance {c:.3f} m, collisions {self.collisions}"
        )
        if self.ground_contacts:
            text += f", {self.ground_contacts} samples with the arm in the ground"
        for name, v in self.joint_limit_violations.items():
            late = v.max_excess_after_transient
            when = (
                "the start transient never ended"
                if late is None
                else "during the start transient only"
                if late == 0.0
                else f"{late:.3g} {v.unit} after it"
            )
            text += f", {name} beyond its limit by up to {v.max_excess:.3g} {v.unit} ({when})"
        return text


def _length(x: float) -> str:
    """A distance as a user reads it: mm below 10 cm, m above."""
    return f"{x * 1000:.1f} mm" if x < 0.1 else f"{x:.3f} m"


def _plain(value):
    """Tuples to lists, recursively (``dataclasses.asdict`` keeps tuples)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value
