"""The scenario file: a frozen, validated :class:`Scenario` from a YAML mapping.

docs/scenarios.md documents every key and default. Validation here is about the
file alone (keys, types, ranges, files); what needs the robot (the start inside
an obstacle, a target out of reach) is checked by :mod:`wmm.scenario.build`.
Every error is a :class:`~wmm.errors.ScenarioError` naming the file, the
dotted key, the line where the YAML parser knows it, and the problem.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from ..collision import Box, Cylinder, Mesh, Obstacle, Sphere
from ..errors import ConfigurationError, ModelError, PlanningError, ScenarioError
from ..params import ControlParams, GAParams, PlannerParams, PotentialParams, SimParams
from ..resources import ERD_SCHEME, resolve_robot_path
from .loader import load_yaml

__all__ = [
    "OBSTACLE_TYPES",
    "DesiredStartSpec",
    "OutputSpec",
    "RobotSpec",
    "Scenario",
    "StartSpec",
    "TargetSpec",
    "load_scenario",
    "parse_scenario",
]

#: [s] longest time between two recorded samples of a scenario run: the run's checks
#: (clearance, ground, joint limits, start transient) are made on the samples.
MAX_RECORD_PERIOD = 0.1
#: [s] the scenario default of the time between two samples (SimParams records every
#: control update; a scenario that does not set ``record_every`` gets it from this and the
#: control rate: 10 at 1 kHz).
DEFAULT_RECORD_PERIOD = 0.01
OBSTACLE_TYPES = ("cylinder", "sphere", "box", "mesh")
TOP_KEYS = (
    "name",
    "description",
    "robot",
    "obstacles",
    "start",
    "desired_start",
    "target",
    "potential",
    "planner",
    "ga",
    "control",
    "simulation",
    "outputs",
)


@dataclass(frozen=True)
class RobotSpec:
    """``robot:`` — which URDF, and how to read it.

    Attributes:
        urdf: resolved path of the URDF file.
        wheels: ``(right, left)`` wheel joints, or None to find them.
        ee_frame: end-effector frame, or None for ``ee_link``/``ee``.
        lookahead: d [m] of P_c ahead of the axle, or None (see Robot.from_urdf).
        collision_exclude: links left out of the potential field and clearance.
    """

    urdf: str
    wheels: tuple[str, str] | None = None
    ee_frame: str | None = None
    lookahead: float | None = None
    collision_exclude: tuple[str, ...] = ()


@dataclass(frozen=True)
class StartSpec:
    """``start:`` — the robot's initial state.

    Attributes:
        platform: (2,) P_c [m].
        heading: phi [rad].
        arm: (n_arm,) arm joints, or None to solve them from ``ee``.
        ee: (3,) end-effector position [m] the arm is posed to (inverse kinematics), or None.
        arm_seed: (n_arm,) where the inverse kinematics starts, or None (mid-range).
    """

    platform: tuple[float, float]
    heading: float = 0.0
    arm: tuple[float, ...] | None = None
    ee: tuple[float, float, float] | None = None
    arm_seed: tuple[float, ...] | None = None


@dataclass(frozen=True)
class DesiredStartSpec:
    """``desired_start:`` — where the planned trajectory starts (default: the robot's start).

    Attributes:
        ee: (3,) [m] or None; platform: (2,) [m] or None; heading: [rad] or None.
    """

    ee: tuple[float, float, float] | None = None
    platform: tuple[float, float] | None = None
    heading: float | None = None


@dataclass(frozen=True)
class TargetSpec:
    """``target:`` — the end-effector target and, optionally, the platform's.

    Attributes:
        ee: (3,) end-effector target [m].
        platform: (2,) platform target [m], or None: the GA's placement for the target.
    """

    ee: tuple[float, float, float]
    platform: tuple[float, float] | None = None


@dataclass(frozen=True)
class OutputSpec:
    """``outputs:`` — what ``wmm run`` writes besides summary.json.

    Attributes:
        csv: write trajectory.csv.
        plots: write the PNG plots.
        html: write the self-contained meshcat animation view.html.
    """

    csv: bool = True
    plots: bool = True
    html: bool = False


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (every field has its default filled in)."""

    path: str | None
    name: str
    description: str
    robot: RobotSpec
    obstacles: tuple[Obstacle, ...]
    start: StartSpec
    desired_start: DesiredStartSpec
    target: TargetSpec
    potential: PotentialParams
    planner: PlannerParams
    ga_enabled: bool
    ga: GAParams
    control: ControlParams
    simulation: SimParams
    outputs: OutputSpec
    lines: dict = field(default_factory=dict, compare=False, repr=False)

    def error(self, key: str, message: str) -> ScenarioError:
        """A :class:`ScenarioError` at ``key`` of this scenario's file."""
        return ScenarioError(message, path=self.path, key=key, line=self.lines.get(key))


# ------------------------------------------------------------------ parsing
class _Ctx:
    def __init__(self, path: str | None, lines: dict[str, int], base_dir: Path) -> None:
        self.path, self.lines, self.base_dir = path, lines, base_dir

    def error(self, key: str, message: str) -> ScenarioError:
        line = self.lines.get(key)
        if line is None and "." in key:  # fall back to the enclosing key's line
            parent = key.rsplit(".", 1)[0]
            line = self.lines.get(parent)
        return ScenarioError(message, path=self.path, key=key, line=line)

    def mapping(
        self, value: Any, key: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()
    ) -> dict:
        if value is None:
            value = {}
        if not isinstance(value, dict):
            raise self.error(key, f"must be a mapping (key: value lines), got {_kind(value)}")
        for k in value:
            if not isinstance(k, str):
                raise self.error(key, f"keys must be strings, got {k!r}")
            if k not in allowed:
                hint = _closest(k, allowed)
                raise self.error(
                    _join(key, k),
                    f"unknown key {k!r}"
                    + (f" (did you mean {hint!r}?)" if hint else "")
                    + f"; valid keys: {', '.join(allowed)}",
                )
        for k in required:
            if k not in value or value[k] is None:
                raise self.error(_join(key, k), f"missing required key {k!r}")
        return value

    def number(
        self, value: Any, key: str, *, positive: bool = False, nonneg: bool = False
    ) -> float:
        if isinstance(value, str) and _EXPONENT_NUMBER.fullmatch(value.strip()):
            value = float(value)  # YAML 1.1 reads 1e-3 (no dot) as a string; users mean a number
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"must be a number, got {_kind(value)}")
        value = float(value)
        if not math.isfinite(value):
            raise self.error(key, f"must be finite, got {value}")
        if positive and value <= 0:
            raise self.error(key, f"must be > 0, got {value:g}")
        if nonneg and value < 0:
            raise self.error(key, f"must be >= 0, got {value:g}")
        return value

    def vector(self, value: Any, key: str, n: int | None) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)):
            raise self.error(
                key,
                f"must be a list of {n if n else ''} numbers, got {_kind(value)}".replace(
                    "of  ", "of "
                ),
            )
        if n is not None and len(value) != n:
            raise self.error(key, f"must have {n} entries, got {len(value)}")
        return tuple(self.number(x, f"{key}[{i}]") for i, x in enumerate(value))

    def string(self, value: Any, key: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.error(key, f"must be a non-empty string, got {_kind(value)}")
        return value

    def boolean(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {_kind(value)}")
        return value


def _kind(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({value})"
    if isinstance(value, (int, float)):
        return f"a number ({value})"
    if isinstance(value, str):
        return f"a string ({value!r})"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def _join(key: str, sub: str) -> str:
    return f"{key}.{sub}" if key else sub


def _closest(word: str, choices: tuple[str, ...]) -> str | None:
    import difflib

    match = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return match[0] if match else None


_FIELD_IN_MESSAGE = re.compile(r"\b\w+Params\.(\w+)\b")
_SAFE_NAME = re.compile(r"[A-Za-z0-9._-]+")
_EXPONENT_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def _params(ctx: _Ctx, value: Any, key: str, cls, extra: tuple[str, ...] = ()):
    """A parameter dataclass from a mapping, type-checked field by field."""
    names = tuple(f.name for f in fields(cls))
    data = ctx.mapping(value, key, names + extra)
    kwargs = {}
    for f in fields(cls):
        if f.name not in data:
            continue
        v = data[f.name]
        k = _join(key, f.name)
        default = f.default
        if isinstance(default, bool):
            kwargs[f.name] = ctx.boolean(v, k)
        elif isinstance(default, int):
            if isinstance(v, bool) or not isinstance(v, int):
                raise ctx.error(k, f"must be an integer, got {_kind(v)}")
            kwargs[f.name] = v
        elif isinstance(default, float):
            kwargs[f.name] = ctx.number(v, k)
        elif isinstance(default, str):
            kwargs[f.name] = ctx.string(v, k)
        else:  # pragma: no cover - every parameter is a bool, int, float or str
            kwargs[f.name] = v
    try:
        return cls(**kwargs), data
    except ConfigurationError as exc:
        m = _FIELD_IN_MESSAGE.search(str(exc))
        raise ctx.error(_join(key, m.group(1)) if m else key, str(exc)) from exc


def _obstacle(ctx: _Ctx, value: Any, key: str) -> Obstacle:
    if not isinstance(value, dict):
        raise ctx.error(
            key,
            f"must be a mapping with a 'type' ({', '.join(OBSTACLE_TYPES)}), got {_kind(value)}",
        )
    kind = value.get("type")
    if kind not in OBSTACLE_TYPES:
        raise ctx.error(
            _join(key, "type"), f"must be one of {', '.join(OBSTACLE_TYPES)}, got {kind!r}"
        )
    try:
        if kind == "cylinder":
            d = ctx.mapping(
                value, key, ("type", "x", "y", "radius", "height", "z_min"), ("x", "y", "radius")
            )
            return Cylinder(
                ctx.number(d["x"], _join(key, "x")),
                ctx.number(d["y"], _join(key, "y")),
                ctx.number(d["radius"], _join(key, "radius"), positive=True),
                ctx.number(d.get("height", 2.0), _join(key, "height"), positive=True),
                ctx.number(d.get("z_min", 0.0), _join(key, "z_min")),
            )
        if kind == "sphere":
            d = ctx.mapping(value, key, ("type", "center", "radius"), ("center", "radius"))
            return Sphere(
                ctx.vector(d["center"], _join(key, "center"), 3),
                ctx.number(d["radius"], _join(key, "radius"), positive=True),
            )
        if kind == "box":
            d = ctx.mapping(value, key, ("type", "center", "size", "yaw"), ("center", "size"))
            size = ctx.vector(d["size"], _join(key, "size"), 3)
            for i, s in enumerate(size):
                if s <= 0:
                    raise ctx.error(f"{key}.size[{i}]", f"must be > 0, got {s:g}")
            return Box(
                ctx.vector(d["center"], _join(key, "center"), 3),
                size,
                ctx.number(d.get("yaw", 0.0), _join(key, "yaw")),
            )
        d = ctx.mapping(value, key, ("type", "file", "position", "yaw", "scale"), ("file",))
        file = Path(ctx.string(d["file"], _join(key, "file")))
        if not file.is_absolute():
            file = (ctx.base_dir / file).resolve()
        if not file.is_file():
            raise ctx.error(_join(key, "file"), f"mesh file not found: {file}")
        return Mesh(
            str(file),
            ctx.vector(d.get("position", [0.0, 0.0, 0.0]), _join(key, "position"), 3),
            ctx.number(d.get("yaw", 0.0), _join(key, "yaw")),
            ctx.number(d.get("scale", 1.0), _join(key, "scale"), positive=True),
        )
    except PlanningError as exc:
        raise ctx.error(key, str(exc)) from exc


def _robot(ctx: _Ctx, value: Any) -> RobotSpec:
    d = ctx.mapping(
        value, "robot", ("urdf", "wheels", "ee_frame", "lookahead", "collision_exclude"), ("urdf",)
    )
    text = ctx.string(d["urdf"], "robot.urdf")
    try:
        urdf = resolve_robot_path(
            text, base_dir=None if text.startswith(ERD_SCHEME) else ctx.base_dir
        )
    except ModelError as exc:
        raise ctx.error("robot.urdf", str(exc)) from exc
    wheels = None
    if d.get("wheels") is not None:
        w = d["wheels"]
        if not (isinstance(w, list) and len(w) == 2 and all(isinstance(x, str) for x in w)):
            raise ctx.error("robot.wheels", f"must be [right, left] joint names, got {_kind(w)}")
        wheels = (w[0], w[1])
    ee = None if d.get("ee_frame") is None else ctx.string(d["ee_frame"], "robot.ee_frame")
    lookahead = (
        None
        if d.get("lookahead") is None
        else ctx.number(d["lookahead"], "robot.lookahead", positive=True)
    )
    exclude = d.get("collision_exclude") or []
    if not (isinstance(exclude, list) and all(isinstance(x, str) for x in exclude)):
        raise ctx.error(
            "robot.collision_exclude", f"must be a list of link names, got {_kind(exclude)}"
        )
    return RobotSpec(str(urdf), wheels, ee, lookahead, tuple(exclude))


def parse_scenario(
    data: Any, path: str | Path | None = None, lines: dict[str, int] | None = None
) -> Scenario:
    """A :class:`Scenario` from a YAML-like mapping (``path`` for messages and relative files)."""
    path_s = None if path is None else str(path)
    base_dir = Path(path).resolve().parent if path is not None else Path.cwd()
    ctx = _Ctx(path_s, lines or {}, base_dir)
    if not isinstance(data, dict):
        raise ScenarioError(
            f"the file must hold a mapping of sections ({', '.join(TOP_KEYS)}), got {_kind(data)}",
            path=path_s,
        )
    top = ctx.mapping(data, "", TOP_KEYS, ("robot", "start", "target"))
    if "name" in top:
        name = ctx.string(top["name"], "name")
    else:  # from the file name, made safe for a folder name ("my scenario" -> "my_scenario")
        stem = Path(path_s).stem if path_s else "scenario"
        name = re.sub(r"[^A-Za-z0-9._-]+", "_", stem).strip("._") or "scenario"
    if not _SAFE_NAME.fullmatch(name) or name in (".", ".."):
        raise ctx.error(
            "name",
            f"{name!r} must be a plain file name (letters, digits, '.', '_', '-'): it names the results folder",
        )
    description = top.get("description", "")
    if not isinstance(description, str):
        raise ctx.error("description", f"must be a string, got {_kind(description)}")
    robot = _robot(ctx, top["robot"])

    obstacles_raw = top.get("obstacles") or []
    if not isinstance(obstacles_raw, list):
        raise ctx.error("obstacles", f"must be a list of obstacles, got {_kind(obstacles_raw)}")
    obstacles = tuple(_obstacle(ctx, o, f"obstacles[{i}]") for i, o in enumerate(obstacles_raw))

    s = ctx.mapping(
        top["start"], "start", ("platform", "heading", "arm", "ee", "arm_seed"), ("platform",)
    )
    if (s.get("arm") is None) == (s.get("ee") is None):
        raise ctx.error(
            "start",
            "give exactly one of 'arm' (joint positions) or 'ee' (an end-effector position to solve for)",
        )
    start = StartSpec(
        ctx.vector(s["platform"], "start.platform", 2),
        ctx.number(s.get("heading", 0.0), "start.heading"),
        None if s.get("arm") is None else ctx.vector(s["arm"], "start.arm", None),
        None if s.get("ee") is None else ctx.vector(s["ee"], "start.ee", 3),
        None if s.get("arm_seed") is None else ctx.vector(s["arm_seed"], "start.arm_seed", None),
    )
    ds = ctx.mapping(top.get("desired_start"), "desired_start", ("ee", "platform", "heading"))
    desired = DesiredStartSpec(
        None if ds.get("ee") is None else ctx.vector(ds["ee"], "desired_start.ee", 3),
        None
        if ds.get("platform") is None
        else ctx.vector(ds["platform"], "desired_start.platform", 2),
        None if ds.get("heading") is None else ctx.number(ds["heading"], "desired_start.heading"),
    )
    t = ctx.mapping(top["target"], "target", ("ee", "platform"), ("ee",))
    target_ee = ctx.vector(t["ee"], "target.ee", 3)
    if target_ee[2] < 0.0:
        raise ctx.error("target.ee", f"z = {target_ee[2]:g} m is below the ground (z = 0)")
    target = TargetSpec(
        target_ee,
        None if t.get("platform") is None else ctx.vector(t["platform"], "target.platform", 2),
    )
    potential, _ = _params(ctx, top.get("potential"), "potential", PotentialParams)
    planner, _ = _params(ctx, top.get("planner"), "planner", PlannerParams)
    ga, ga_raw = _params(ctx, top.get("ga"), "ga", GAParams, extra=("enabled",))
    ga_enabled = ctx.boolean(ga_raw.get("enabled", True), "ga.enabled")
    if not ga_enabled and target.platform is None:
        raise ctx.error(
            "target.platform", "is required when the GA is disabled (ga.enabled: false)"
        )
    control, _ = _params(ctx, top.get("control"), "control", ControlParams)
    simulation, raw = _params(ctx, top.get("simulation"), "simulation", SimParams)
    if simulation.duration < simulation.dt:
        raise ctx.error(
            "simulation.duration",
            f"{simulation.duration:g} s is shorter than one step (simulation.dt = {simulation.dt:g} s)",
        )
    if simulation.control_rate * MAX_RECORD_PERIOD < 1.0:
        raise ctx.error(
            "simulation.control_rate",
            f"{simulation.control_rate:g} Hz is below {1.0 / MAX_RECORD_PERIOD:g} Hz: a scenario run "
            f"records at control updates, at least one every {MAX_RECORD_PERIOD:g} s, because its "
            "checks (collisions, ground, joint limits, the start transient) look at the samples",
        )
    if "record_every" not in raw:  # the default keeps its period; within the bound below
        simulation = dataclasses.replace(
            simulation, record_every=max(1, round(DEFAULT_RECORD_PERIOD * simulation.control_rate))
        )
    period = simulation.record_every / simulation.control_rate
    if period > MAX_RECORD_PERIOD:
        best = math.floor(MAX_RECORD_PERIOD * simulation.control_rate + 1e-9)
        raise ctx.error(
            "simulation.record_every",
            f"record_every = {simulation.record_every} at {simulation.control_rate:g} Hz is one "
            f"sample every {period:g} s; at most "
            f"{MAX_RECORD_PERIOD:g} s, because the run's checks (collisions, ground, joint limits, "
            f"the start transient) look at the samples: set simulation.record_every <= {best}",
        )
    o = ctx.mapping(top.get("outputs"), "outputs", ("csv", "plots", "html"))
    outputs = OutputSpec(
        ctx.boolean(o.get("csv", True), "outputs.csv"),
        ctx.boolean(o.get("plots", True), "outputs.plots"),
        ctx.boolean(o.get("html", False), "outputs.html"),
    )
    return Scenario(
        path_s,
        name,
        description,
        robot,
        obstacles,
        start,
        desired,
        target,
        potential,
        planner,
        ga_enabled,
        ga,
        control,
        simulation,
        outputs,
        dict(lines or {}),
    )


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate the scenario file ``path`` (safe YAML only)."""
    data, lines = load_yaml(path)
    return parse_scenario(data, path, lines)
