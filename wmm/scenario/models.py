"""The scenario file's format: pydantic models, which are its schema (``wmm schema``).

:class:`ScenarioFile` is one YAML file: its sections are the frozen, validated
dataclasses below (``robot:`` is a :class:`RobotSpec`, ...) and those of
:mod:`wmm.params` (``potential:`` is a :class:`~wmm.params.PotentialParams`, ...);
each obstacle is validated by a model generated from its class in
:mod:`wmm.collision` (one declaration of its fields) with a ``type`` tag, and
becomes that :class:`~wmm.collision.Obstacle`. A value read from YAML is
validated with the context :func:`context` (relative files are taken from the
file's folder; ``1e-3`` is a number). :mod:`wmm.scenario.schema` turns the
result into a :class:`~wmm.scenario.schema.Scenario` and pydantic's errors into
``FILE:LINE: KEY: problem``.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union

import annotated_types as at
import pydantic
from pydantic import AfterValidator, BeforeValidator, ConfigDict, Field, ValidationInfo

from ..collision import Box, Cylinder, Mesh, Obstacle, Sphere
from ..errors import ConfigurationError, ModelError, ScenarioError, WmmError
from ..model.urdf_check import check_urdf_file
from ..params import (
    ControlParams,
    GAParams,
    MujocoParams,
    PlannerParams,
    PotentialParams,
    ReactiveQPParams,
    SimParams,
)
from ..resources import ERD_SCHEME, resolve_robot_path
from ..validation import (
    MAX_ANGLE,
    YAML,
    Angle,
    Coordinate,
    FieldError,
    Flag,
    choice,
    describe,
    describe_schema,
    file_path,
    integer,
    invalid,
    real,
    text,
    validated_dataclass,
    vector,
)

__all__ = [
    "DEFAULT_RECORD_PERIOD",
    "MAX_RECORD_PERIOD",
    "OBSTACLE_SPECS",
    "OBSTACLE_TYPES",
    "DesiredStartSpec",
    "GASection",
    "OutputSpec",
    "RobotSpec",
    "ScenarioFile",
    "SimSection",
    "StartSpec",
    "TargetSpec",
    "context",
    "obstacle_record",
]

BASE_DIR = "base_dir"


def context(base_dir: str | Path | None) -> dict:
    """The validation context of a scenario file in the folder ``base_dir`` (None: cwd)."""
    return {YAML: True, BASE_DIR: Path.cwd() if base_dir is None else Path(base_dir)}


def _base_dir(info: ValidationInfo) -> Path:
    ctx = info.context or {}
    return Path(ctx.get(BASE_DIR) or Path.cwd())


# ------------------------------------------------------------------ field types
#: Most arm joints a robot may have (TIAGo has 10 besides its wheels).
MAX_JOINTS = 64
#: Most obstacles of a scenario: their distances are taken at the planning rate, and
#: the plots draw each one (10,000 cylinders took 98 s to plot).
MAX_OBSTACLES = 1000
#: [characters] longest name: it names the results folder, and the writer's temporary
#: folders beside it add about 30 characters to the 255 a file name may have.
MAX_NAME = 100
#: [characters] longest description, and link or joint name.
MAX_DESCRIPTION, MAX_LINK_NAME = 10_000, 200

if TYPE_CHECKING:  # the values the validated types below give, for the type checker
    Point2 = tuple[float, float]
    Point3 = tuple[float, float, float]
    Joints = tuple[float, ...]
    LinkName = str
    Name = str
else:
    Point2 = vector(Coordinate, 2, what="numbers")
    Point3 = vector(Coordinate, 3, what="numbers")
    Joints = vector(
        real(ge=-MAX_ANGLE, le=MAX_ANGLE, unit="rad or m"), max_length=MAX_JOINTS, what="numbers"
    )
    LinkName = text(MAX_LINK_NAME)
    Name = text(
        MAX_NAME,
        r"[A-Za-z0-9._-]+",
        "must be a plain file name (letters, digits, '.', '_', '-'): it names the results folder",
        exclude=(".", ".."),
    )


def _description(value: Any) -> str:
    if not isinstance(value, str):
        raise invalid(f"must be a string, got {describe(value)}")
    if len(value) > MAX_DESCRIPTION:
        raise invalid(f"must be at most {MAX_DESCRIPTION} characters long, got {len(value)}")
    return value


Description = Annotated[str, pydantic.Strict(), BeforeValidator(_description)]


def _urdf(value: str, info: ValidationInfo) -> str:
    base = None if value.startswith(ERD_SCHEME) else _base_dir(info)
    try:
        path = resolve_robot_path(value, base_dir=base)
    except ModelError as exc:
        raise invalid(str(exc)) from None
    try:
        check_urdf_file(path)
    except ModelError as exc:
        raise invalid(str(exc)) from None
    return str(path)


def _empty_if_none(value: Any) -> Any:
    return () if value is None else value


# ------------------------------------------------------------------ sections
@validated_dataclass(ScenarioError)
class RobotSpec:
    """``robot:`` — which URDF, and how to read it.

    Attributes:
        urdf: the URDF file (relative to the scenario's folder, or
            ``example-robot-data:<path below robots/>``); resolved to an absolute path.
        wheels: ``(right, left)`` wheel joints, or None to find them.
        ee_frame: end-effector frame, or None for ``ee_link``/``ee``.
        lookahead: d [m] of P_c ahead of the axle, or None (see Robot.from_urdf).
        collision_exclude: links left out of the potential field and clearance.
    """

    urdf: Annotated[str, BeforeValidator(file_path), AfterValidator(_urdf)]
    wheels: vector(LinkName, 2, what="joint names [right, left]") | None = None
    ee_frame: LinkName | None = None
    lookahead: real(gt=0.0, le=10.0, unit="m") | None = None
    collision_exclude: Annotated[
        vector(LinkName, max_length=10_000, what="link names"),
        BeforeValidator(_empty_if_none, json_schema_input_type=list[str] | None),
    ] = ()


@validated_dataclass(ScenarioError)
class StartSpec:
    """``start:`` — the robot's initial state.

    Attributes:
        platform: (2,) P_c [m].
        heading: phi [rad].
        arm: (n_arm,) arm joints, or None to solve them from ``ee``.
        ee: (3,) end-effector position [m] the arm is posed to (inverse kinematics), or None.
        arm_seed: (n_arm,) where the inverse kinematics starts, or None (mid-range).
    """

    platform: Point2
    heading: Angle = 0.0
    arm: Joints | None = None
    ee: Point3 | None = None
    arm_seed: Joints | None = None

    def __post_init__(self) -> None:
        if (self.arm is None) == (self.ee is None):
            raise FieldError(
                "",
                "give exactly one of 'arm' (joint positions) or 'ee' (an end-effector "
                "position to solve for)",
            )


@validated_dataclass(ScenarioError)
class DesiredStartSpec:
    """``desired_start:`` — where the planned trajectory starts (default: the robot's start).

    Attributes:
        ee: (3,) end-effector position [m], or None: the robot's.
        platform: (2,) P_c [m], or None: the robot's.
        heading: phi [rad], or None: the robot's.
    """

    ee: Point3 | None = None
    platform: Point2 | None = None
    heading: Angle | None = None


@validated_dataclass(ScenarioError)
class TargetSpec:
    """``target:`` — the end-effector target and, optionally, the platform's.

    Attributes:
        ee: (3,) end-effector target [m], at or above the ground (z >= 0).
        platform: (2,) platform target [m], or None: the GA's placement for the target.
    """

    ee: Point3
    platform: Point2 | None = None

    def __post_init__(self) -> None:
        if self.ee[2] < 0.0:
            raise FieldError("ee", f"z = {self.ee[2]:g} m is below the ground (z = 0)")


@validated_dataclass(ScenarioError)
class OutputSpec:
    """``outputs:`` — what ``wmm run`` writes besides summary.json.

    Attributes:
        csv: write trajectory.csv.
        plots: write the PNG plots.
        html: write the self-contained meshcat animation view.html.
    """

    csv: Flag = True
    plots: Flag = True
    html: Flag = False


#: [s] longest time between two recorded samples of a scenario run: the run's checks
#: (clearance, ground, joint limits, start transient) are made on the samples.
MAX_RECORD_PERIOD = 0.1
#: [s] the scenario default of the time between two samples (SimParams records every
#: control update; a scenario that does not set ``record_every`` gets it from this and the
#: control rate: 10 at 1 kHz).
DEFAULT_RECORD_PERIOD = 0.01


@validated_dataclass(ConfigurationError)
class SimSection(SimParams):
    """``simulation:`` — :class:`~wmm.params.SimParams`, recorded at least every 0.1 s.

    Attributes:
        record_every: [control updates] record one sample every so many control
            updates; default: a sample every 10 ms (``round(0.01 control_rate)``, at least 1).
    """

    record_every: integer(ge=1, le=10**6) | None = None

    def __post_init__(self) -> None:
        rate = self.control_rate
        if rate * MAX_RECORD_PERIOD < 1.0:
            raise FieldError(
                "control_rate",
                f"{rate:g} Hz is below {1.0 / MAX_RECORD_PERIOD:g} Hz: a scenario run "
                f"records at control updates, at least one every {MAX_RECORD_PERIOD:g} s, because "
                "its checks (collisions, ground, joint limits, the start transient) look at the samples",
            )
        if self.record_every is None:  # the default keeps its period
            object.__setattr__(self, "record_every", max(1, round(DEFAULT_RECORD_PERIOD * rate)))
        super().__post_init__()
        period = self.record_every / rate
        if period > MAX_RECORD_PERIOD:
            best = math.floor(MAX_RECORD_PERIOD * rate + 1e-9)
            raise FieldError(
                "record_every",
                f"record_every = {self.record_every} at {rate:g} Hz is one sample every "
                f"{period:g} s; at most {MAX_RECORD_PERIOD:g} s, because the run's checks "
                "(collisions, ground, joint limits, the start transient) look at the samples: "
                f"set simulation.record_every <= {best}",
            )
        if self.duration < self.dt:
            raise FieldError(
                "duration",
                f"{self.duration:g} s is shorter than one step (simulation.dt = {self.dt:g} s)",
            )
        if self.plant == "mujoco":
            # A scenario's MuJoCo plant takes MujocoParams' defaults; the plant steps
            # dt / timestep times per simulator step (wmm.sim.mujoco_plant), so a dt that is
            # not a whole number of its steps would be refused only when the run starts.
            step = MujocoParams().timestep
            ratio = self.dt / step
            if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
                best = max(1, round(ratio)) * step
                raise FieldError(
                    "dt",
                    f"= {self.dt:g} s with plant: mujoco must be a whole multiple of MuJoCo's "
                    f"step ({step:g} s): MuJoCo takes dt / step steps per step of the "
                    f"simulator; e.g. dt = {best:g} s",
                )

    def params(self) -> SimParams:
        """The :class:`~wmm.params.SimParams` of this section."""
        return SimParams(**{f.name: getattr(self, f.name) for f in dataclasses.fields(SimParams)})


@validated_dataclass(ConfigurationError)
class GASection(GAParams):
    """``ga:`` — :class:`~wmm.params.GAParams`, and whether the GA runs.

    Attributes:
        enabled: false runs no GA; then ``target.platform`` is required, and the
            platform keeps the target's placement relative to the end-effector.
    """

    enabled: Flag = True

    def params(self) -> GAParams:
        """The :class:`~wmm.params.GAParams` of this section."""
        return GAParams(**{f.name: getattr(self, f.name) for f in dataclasses.fields(GAParams)})


# ------------------------------------------------------------------ obstacles
#: The obstacle classes by their ``type:`` in a scenario file.
OBSTACLE_CLASSES: dict[str, type[Obstacle]] = {
    "cylinder": Cylinder,
    "sphere": Sphere,
    "box": Box,
    "mesh": Mesh,
}
OBSTACLE_TYPES = tuple(OBSTACLE_CLASSES)
#: Field names that a scenario file spells differently: Mesh.path is ``file:``.
_RENAMED = {("mesh", "path"): "file"}


def _mesh_file(value: str, info: ValidationInfo) -> str:
    path = Path(value)
    if not path.is_absolute():
        path = (_base_dir(info) / path).resolve()
    if not path.is_file():
        raise invalid(f"mesh file not found: {path}")
    return str(path)


class _ObstacleSpec(pydantic.BaseModel):
    """The model of one obstacle type (:func:`_spec` makes one for each)."""

    def obstacle(self) -> Obstacle:
        """The obstacle the entry describes."""
        raise NotImplementedError  # each model of _spec overrides it


def _spec(tag: str, cls: type) -> type[_ObstacleSpec]:
    """The model of ``{type: tag, ...}``: the fields of ``cls``, and the obstacle it makes."""
    hints = typing.get_type_hints(cls, include_extras=True)
    fields: dict[str, Any] = {"type": (Literal[tag], ...)}
    names = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        key = _RENAMED.get((tag, f.name), f.name)
        names[key] = f.name
        annotation = hints[f.name]
        if key == "file":
            annotation = Annotated[str, BeforeValidator(file_path), AfterValidator(_mesh_file)]
        default = ... if f.default is dataclasses.MISSING else f.default
        fields[key] = (annotation, default)

    def schema_extra(schema: dict, _model: type) -> None:
        describe_schema(schema, cls, {v: k for (t, k), v in _RENAMED.items() if t == tag})
        schema["description"] = f"{tag}: {schema['description']}"

    class Base(_ObstacleSpec):  # create_model takes a base or a config, not both
        model_config = ConfigDict(
            extra="forbid", title=tag, frozen=True, json_schema_extra=schema_extra
        )

        def obstacle(self) -> Obstacle:
            return cls(**{names[k]: getattr(self, k) for k in names})

    return pydantic.create_model(
        f"{cls.__name__}Spec",
        __base__=Base,
        __doc__=f"``{{type: {tag}, ...}}``: a :class:`~wmm.collision.{cls.__name__}`.",
        **fields,
    )


OBSTACLE_SPECS = {tag: _spec(tag, cls) for tag, cls in OBSTACLE_CLASSES.items()}
_AnySpec = Annotated[Union[tuple(OBSTACLE_SPECS.values())], Field(discriminator="type")]  # noqa: UP007


def _build(spec: _ObstacleSpec) -> Obstacle:
    try:
        return spec.obstacle()
    except WmmError as exc:  # a mesh that loads but has no hull, ...
        raise invalid(str(exc)) from None


def _obstacle_list(value: Any) -> Any:
    if value is None:
        return []
    if not isinstance(value, list):
        raise invalid(f"must be a list of obstacles, got {describe(value)}")
    if len(value) > MAX_OBSTACLES:
        raise invalid(f"must have at most {MAX_OBSTACLES} obstacles, got {len(value)}")
    return value


Obstacles = Annotated[
    list[Annotated[_AnySpec, AfterValidator(_build)]],
    at.MaxLen(MAX_OBSTACLES),
    BeforeValidator(_obstacle_list, json_schema_input_type=list[_AnySpec] | None),
]


def obstacle_record(obstacle: Obstacle) -> dict:
    """An obstacle as a scenario file writes it: ``{"type": "box", "center": [...], ...}``."""
    tag = next(t for t, cls in OBSTACLE_CLASSES.items() if type(obstacle) is cls)
    out: dict[str, Any] = {"type": tag}
    if not dataclasses.is_dataclass(obstacle):  # every class of OBSTACLE_CLASSES is one
        raise TypeError(f"{type(obstacle).__name__} is not a dataclass")
    for f in dataclasses.fields(obstacle):
        if f.init:
            value = getattr(obstacle, f.name)
            out[_RENAMED.get((tag, f.name), f.name)] = (
                list(value) if isinstance(value, tuple) else value
            )
    return out


#: How a scenario is run: the paper's method, or the reactive-QP baseline.
METHODS = ("paper", "reactive_qp")


# ------------------------------------------------------------------ the file
def _section(cls: type) -> Any:
    """A section of the file: a mapping, or nothing (``potential:`` alone) for the defaults."""

    def none_is_empty(value: Any) -> Any:
        return {} if value is None else value

    return Annotated[cls, BeforeValidator(none_is_empty, json_schema_input_type=cls | None)]


class ScenarioFile(pydantic.BaseModel):
    """A wmm scenario file (docs/scenarios.md). Lengths in m, angles in rad, times in s.

    Attributes:
        name: names the results folder (default: the file name).
        description: free text.
        robot: which URDF, and how to read it.
        obstacles: cylinders, spheres, boxes and meshes (default: none).
        start: the robot's initial state.
        desired_start: where the planned trajectory starts (default: the robot's start).
        target: the end-effector target and, optionally, the platform's.
        potential: the potential field, Eqs. (12)-(14).
        planner: the path generator, Eqs. (15)-(20).
        ga: the genetic algorithm (Section 3), and whether it runs.
        control: task-space computed-torque control, Eqs. (21)-(24).
        simulation: the closed-loop simulation.
        outputs: what wmm run writes besides summary.json.
        method: ``paper`` (the GA, the potential field and computed-torque control of
            the paper) or ``reactive_qp`` (the reactive-QP baseline, docs/baselines.md).
        reactive_qp: the reactive-QP baseline's parameters (with ``method: reactive_qp``).
    """

    model_config = ConfigDict(
        extra="forbid", frozen=True, title="wmm scenario", json_schema_extra=describe_schema
    )

    name: Name | None = None
    description: Description = ""
    robot: RobotSpec
    obstacles: Obstacles = []
    start: StartSpec
    desired_start: _section(DesiredStartSpec) = DesiredStartSpec()
    target: TargetSpec
    potential: _section(PotentialParams) = PotentialParams()
    planner: _section(PlannerParams) = PlannerParams()
    ga: _section(GASection) = GASection()
    control: _section(ControlParams) = ControlParams()
    simulation: _section(SimSection) = SimSection()
    outputs: _section(OutputSpec) = OutputSpec()
    method: choice(*METHODS) = "paper"
    reactive_qp: _section(ReactiveQPParams) = ReactiveQPParams()


#: Section keys that must be given (a mapping, not nothing).
REQUIRED = tuple(k for k, f in ScenarioFile.model_fields.items() if f.is_required())
