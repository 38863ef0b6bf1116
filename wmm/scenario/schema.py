"""The scenario file: a frozen, validated :class:`Scenario` from a YAML mapping.

docs/scenarios.md documents every key and default; the format itself is the
pydantic models of :mod:`wmm.scenario.models` (``wmm schema`` prints them as a
JSON Schema). Validation here is about the file alone (keys, types, ranges,
files); what needs the robot (the start inside an obstacle, a target out of
reach) is checked by :mod:`wmm.scenario.build`. Every error is a
:class:`~wmm.errors.ScenarioError` naming the file, the dotted key, the line
where the YAML parser knows it (else the enclosing key's), and the problem.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import re
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Union

import pydantic
from pydantic_core import ErrorDetails

from ..collision import Obstacle
from ..errors import ConfigurationError, ScenarioError
from ..params import (
    ControlParams,
    GAParams,
    PlannerParams,
    PotentialParams,
    ReactiveQPParams,
    SimParams,
)
from ..validation import MAX_ECHO, describe, error_message, one_line
from .loader import load_yaml
from .models import (
    DEFAULT_RECORD_PERIOD,
    MAX_RECORD_PERIOD,
    OBSTACLE_TYPES,
    DesiredStartSpec,
    Obstacles,
    OutputSpec,
    RobotSpec,
    ScenarioFile,
    StartSpec,
    TargetSpec,
    context,
    obstacle_record,
)

__all__ = [
    "DEFAULT_RECORD_PERIOD",
    "MAX_RECORD_PERIOD",
    "OBSTACLE_TYPES",
    "DesiredStartSpec",
    "OutputSpec",
    "RobotSpec",
    "Scenario",
    "StartSpec",
    "TargetSpec",
    "check_duration",
    "file_error",
    "json_schema",
    "load_scenario",
    "obstacle_record",
    "obstacles_from_records",
    "parse_scenario",
]

TOP_KEYS = tuple(ScenarioFile.model_fields)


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
    method: str = "paper"
    reactive_qp: ReactiveQPParams = field(default_factory=ReactiveQPParams)
    lines: dict = field(default_factory=dict, compare=False, repr=False)

    def error(self, key: str, message: str) -> ScenarioError:
        """A :class:`ScenarioError` at ``key`` of this scenario's file."""
        return ScenarioError(message, path=self.path, key=key, line=line_of(self.lines, key))

    def to_record(self) -> dict:
        """The scenario as JSON-able data: a complete scenario file (every default written
        out, every path resolved) and its ``path``. :meth:`from_record` reads it back."""
        sections = {
            name: _plain(getattr(self, name))
            for name in ("robot", "start", "desired_start", "target")
        }
        params = {
            name: _plain(getattr(self, name))
            for name in ("potential", "planner", "control", "simulation", "outputs", "reactive_qp")
        }
        return {
            "path": self.path,
            "name": self.name,
            "description": self.description,
            **sections,
            "obstacles": [obstacle_record(o) for o in self.obstacles],
            **params,
            "ga": {"enabled": self.ga_enabled, **_plain(self.ga)},
            "method": self.method,
        }

    @classmethod
    def from_record(cls, record: object, source: str | None = None) -> Scenario:
        """The scenario of :meth:`to_record`'s data, validated as a file is
        (``source`` names it in messages, e.g. a results folder's scenario.json).

        Raises:
            ScenarioError: the record is not a valid scenario.
        """
        if not isinstance(record, dict):
            raise ScenarioError(f"a scenario record must be a mapping, got {describe(record)}")
        data = dict(record)
        path = data.pop("path", None)
        if path is not None and not isinstance(path, str):
            raise ScenarioError(f"must be a string, got {describe(path)}", path=source, key="path")
        sc = parse_scenario(
            data, source or path, base_dir=None if path is None else Path(path).parent
        )
        return dataclasses.replace(sc, path=path)


def _plain(obj: Any) -> Any:
    """Dataclass -> dict of its init fields, tuples -> lists (JSON's types)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.init}
    if isinstance(obj, (tuple, list)):
        return [_plain(x) for x in obj]
    return obj


def json_schema() -> dict:
    """The JSON Schema (draft 2020-12) of a scenario file, from :class:`ScenarioFile`."""
    schema = ScenarioFile.model_json_schema()
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **schema}


# ------------------------------------------------------------------ errors
_STEP = re.compile(r"(\.[^.\[]+|\[\d+\])$")


def line_of(lines: dict[str, int], key: str) -> int | None:
    """The line of ``key``, else of the nearest enclosing key that has one."""
    while key:
        if key in lines:
            return lines[key]
        m = _STEP.search(key)
        key = key[: m.start()] if m else ""
    return None


def _fields(tp: Any) -> dict[str, Any] | None:
    """name -> annotation of a model's or a dataclass's fields (None: not one)."""
    if isinstance(tp, type) and issubclass(tp, pydantic.BaseModel):
        return {k: f.annotation for k, f in tp.model_fields.items()}
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        hints = typing.get_type_hints(tp, include_extras=True)
        return {f.name: hints[f.name] for f in dataclasses.fields(tp) if f.init}
    return None


def _strip(tp: Any) -> Any:
    """The type under Annotated and Optional."""
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(args) != 1:
                return tp
            tp = args[0]
        else:
            return tp


def _tagged(tp: Any, tag: str) -> Any | None:
    """The member of a tagged union whose ``type`` is ``tag``, or None."""
    if typing.get_origin(tp) not in (Union, types.UnionType):
        return None
    for member in typing.get_args(tp):
        fields = _fields(member) or {}
        if tag in typing.get_args(fields.get("type")):
            return member
    return None


def _resolve(loc: tuple, root: Any = None) -> tuple[str, Any]:
    """``(dotted key, type of the mapping that holds it)`` of a location in a ``root`` model
    (default :class:`ScenarioFile`): list indices become ``[i]``, a tagged union's tag is
    dropped."""
    key, tp, parent = "", ScenarioFile if root is None else root, None
    for part in loc:
        tp = _strip(tp)
        if isinstance(part, int):
            key += f"[{part}]"
            args = typing.get_args(tp)
            parent, tp = None, args[0] if args else None
            continue
        member = _tagged(tp, part)
        if member is not None:  # pydantic's location names the tag: not a key of the file
            tp = member
            continue
        fields = _fields(tp)
        parent, tp = tp, None if fields is None else fields.get(part)
        key = f"{key}.{part}" if key else str(part)
    return key, parent


def _scenario_error(
    error: Mapping[str, Any], path: str | None, lines: dict[str, int], root: Any = None
) -> ScenarioError:
    loc, message = error_message(error)
    kind = error["type"]
    value = error.get("input")
    if kind == "union_tag_invalid" or kind == "union_tag_not_found":
        key, _ = _resolve(loc, root)
        got = value.get("type") if isinstance(value, dict) else None
        message = f"must be one of {', '.join(OBSTACLE_TYPES)}, got {_got(got)}"
        key += ".type"
    else:
        key, parent = _resolve(loc, root)
        if kind in ("extra_forbidden", "unexpected_keyword_argument"):
            allowed = tuple(_fields(parent) or ())
            word = str(loc[-1])
            hint = difflib.get_close_matches(word, allowed, n=1, cutoff=0.6)
            message += (f" (did you mean {hint[0]!r}?)" if hint else "") + (
                f"; valid keys: {', '.join(allowed)}"
            )
        elif kind == "model_attributes_type" and re.fullmatch(r"obstacles\[\d+\]", key):
            message = (
                f"must be a mapping with a 'type' ({', '.join(OBSTACLE_TYPES)}), "
                f"got {describe(value)}"
            )
    line = line_of(lines, key)
    message, key = one_line(message), one_line(key)
    if len(key) > MAX_ECHO:  # a key of 100,000 characters is not repeated whole
        key = f"{key[: MAX_ECHO - 20]}... ({len(key)} characters)"
    return ScenarioError(message, path=path, key=key or None, line=line)


def _got(value: Any) -> str:
    return repr(value) if isinstance(value, str) and len(value) < 80 else describe(value)


def _first_error(
    exc: pydantic.ValidationError, lines: dict[str, int], root: Any = None
) -> ErrorDetails:
    """The error the user reads first: the one earliest in the file (pydantic's order
    follows the model's fields)."""
    errors = exc.errors(include_url=False)

    def where(item):
        i, err = item
        loc, _ = error_message(err)
        key, _ = _resolve(loc, root)
        line = line_of(lines, key)
        return (math.inf if line is None else line, i)

    return min(enumerate(errors), key=where)[1]


def file_error(
    exc: pydantic.ValidationError, root: Any, path: str | None, lines: dict[str, int]
) -> ScenarioError:
    """The :class:`ScenarioError` (``FILE:LINE: KEY: problem``) of a pydantic validation of
    a YAML file against the model ``root``: the earliest error in the file, its dotted key,
    the suggestion for an unknown key. For files other than scenarios (a sweep file)."""
    return _scenario_error(_first_error(exc, lines, root), path, lines, root)


# ------------------------------------------------------------------ parsing
def _check_keys(data: dict, path: str | None, lines: dict[str, int]) -> None:
    """Every mapping's keys are strings (YAML also allows ``1:`` and ``? [a, b]``)."""
    stack: list[tuple[str, Any]] = [("", data)]
    while stack:
        key, value = stack.pop()
        if isinstance(value, dict):
            for k, v in value.items():
                if not isinstance(k, str):
                    raise ScenarioError(
                        f"keys must be strings, got {describe(k)}",
                        path=path,
                        key=key or None,
                        line=line_of(lines, key),
                    )
                stack.append((f"{key}.{k}" if key else k, v))
        elif isinstance(value, list):
            stack.extend((f"{key}[{i}]", v) for i, v in enumerate(value))


def _default_name(path: str | None) -> str:
    """From the file name, made safe for a folder name ("my scenario" -> "my_scenario")."""
    stem = Path(path).stem if path else "scenario"
    return re.sub(r"[^A-Za-z0-9._-]+", "_", stem).strip("._") or "scenario"


def parse_scenario(
    data: Any,
    path: str | Path | None = None,
    lines: dict[str, int] | None = None,
    *,
    base_dir: str | Path | None = None,
) -> Scenario:
    """A :class:`Scenario` from a YAML-like mapping (``path`` for messages and relative
    files; ``base_dir`` overrides the folder relative files are taken from)."""
    path_s = None if path is None else str(path)
    lines = dict(lines or {})
    if base_dir is None:
        base_dir = Path(path).resolve().parent if path is not None else Path.cwd()
    if not isinstance(data, dict):
        raise ScenarioError(
            f"the file must hold a mapping of sections ({', '.join(TOP_KEYS)}), got {describe(data)}",
            path=path_s,
        )
    _check_keys(data, path_s, lines)
    try:
        f = ScenarioFile.model_validate(data, context=context(base_dir))
    except pydantic.ValidationError as exc:
        raise _scenario_error(_first_error(exc, lines), path_s, lines) from None

    return Scenario(
        path_s,
        f.name if f.name is not None else _default_name(path_s),
        f.description,
        f.robot,
        tuple(f.obstacles),
        f.start,
        f.desired_start,
        f.target,
        f.potential,
        f.planner,
        f.ga.enabled,
        f.ga.params(),
        f.control,
        f.simulation.params(),
        f.outputs,
        f.method,
        f.reactive_qp,
        lines,
    )


def check_duration(sc: Scenario, duration: float, flag: str = "--duration") -> None:
    """Raise a :class:`ScenarioError` naming ``flag`` unless ``sc`` can run for ``duration``
    [s] instead of its own: at least one step, at most MAX_DURATION, MAX_SAMPLES samples."""
    where = f"simulation.dt = {sc.simulation.dt:g} s of {sc.path or sc.name}"
    if not duration >= sc.simulation.dt:
        raise ScenarioError(f"{flag} {duration:g} s is shorter than one step ({where})")
    try:
        dataclasses.replace(sc.simulation, duration=duration)
    except ConfigurationError as exc:
        raise ScenarioError(f"{flag} {duration:g} s: {exc}") from None


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate the scenario file ``path`` (safe YAML only)."""
    data, lines = load_yaml(path)
    return parse_scenario(data, path, lines)


def obstacles_from_records(
    records: Any, source: str | None = None, base_dir: str | Path | None = None
) -> tuple[Obstacle, ...]:
    """Obstacles from their records (:func:`obstacle_record`, a scenario file's
    ``obstacles:`` list), validated as in a file; ``source`` names the file in messages,
    relative mesh files are taken from ``base_dir`` (default: the working directory).

    Raises:
        ScenarioError: at ``obstacles[i]...``, what is wrong.
    """
    adapter = _obstacles_adapter()
    try:
        return tuple(adapter.validate_python(records, context=context(base_dir)))
    except pydantic.ValidationError as exc:
        first = exc.errors(include_url=False)[0]
        error = dict(first)
        error["loc"] = ("obstacles", *first["loc"])
        raise _scenario_error(error, source, {}) from None


@functools.cache
def _obstacles_adapter() -> pydantic.TypeAdapter:
    return pydantic.TypeAdapter(Obstacles)
