"""A sweep folder's files read back as untrusted input: a run record (``runs/KEY.json``) and
``sweep.json``, validated by pydantic models (the library that validates scenario files)
before the resume or the report uses a field of them.

A sweep folder may come from someone else, or have been edited: a record without its
``method``, a ``success`` that is a string, a ``summary`` that is a list, a ``spec``
that is not a mapping. :func:`validate_record` and :func:`validate_sweep_json` give the
data back when it has every field the resume and the report use, with the type they use
it as, and otherwise either ``None`` (the caller treats the file as missing: the run is
run again, as a truncated record is; a warning names the file and the key at fault) or,
with ``strict=True``, a :class:`~wmm.errors.WmmError` naming them (exit 2).

Only what is used is constrained: a record may carry more keys (a later version's), and
a summary's other keys are any JSON.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path
from typing import Annotated, Any, Literal, overload

import pydantic
from pydantic import ConfigDict, Field, StrictBool, StrictFloat, StrictInt, StrictStr

from ..errors import WmmError
from ..validation import FieldError, error_message, key_of

__all__ = ["RunRecord", "SweepRecord", "validate_record", "validate_sweep_json"]

log = logging.getLogger(__name__)

#: A run's key: 16 hexadecimal digits (:func:`wmm.sweep.spec.run_key`).
KEY = re.compile(r"[0-9a-f]{16}")

Number = StrictInt | StrictFloat
#: A number, or null (a non-finite value is written as null).
MaybeNumber = Number | None


class _Open(pydantic.BaseModel):
    """A mapping whose other keys are kept as they are."""

    model_config = ConfigDict(extra="allow", frozen=True)


class JointExcess(_Open):
    """One entry of a summary's ``joint_limit_violations``."""

    max_excess_after_transient: MaybeNumber = None


class SummaryRecord(_Open):
    """The fields of a run's summary (summary.json's content) that the report computes
    with: ``collisions`` and ``sim_time_s`` are read by key, the others when present."""

    success: StrictBool | None = None
    status: StrictStr | None = None
    reason: StrictStr | None = None
    collisions: StrictInt
    sim_time_s: Number
    joint_limit_violations: dict[str, JointExcess] | None = None
    min_manipulability_after_transient: MaybeNumber = None


class AttemptRecord(_Open):
    """A failed attempt of a run (:class:`wmm.sweep.pool.Attempt`)."""

    reason: StrictStr | None = None
    worker: StrictStr | None = None
    wall_time: MaybeNumber = None


class RunRecord(_Open):
    """``runs/KEY.json``: one run of a sweep (docs/sweeps.md)."""

    key: Annotated[StrictStr, Field(pattern=KEY.pattern)]
    scenario: StrictStr
    source: StrictStr
    method: StrictStr
    seed: StrictInt | None
    grid: dict[str, Any]
    status: Literal["done", "refused", "error"]
    reason: StrictStr | None = None
    success: StrictBool
    failures: list[AttemptRecord] = []
    worker: StrictStr | None = None
    measures: dict[str, Number]
    summary: SummaryRecord | None

    @pydantic.model_validator(mode="after")
    def _summary_of_a_success(self) -> RunRecord:
        if self.success and self.summary is None:  # the report reads its time to goal
            raise FieldError("summary", "a run that succeeded must have its summary")
        return self


class SpecRecord(_Open):
    """``sweep.json``'s ``spec``: what the report reads of it (the methods, in order)."""

    methods: dict[str, Any] = {}


class SweepRecord(_Open):
    """``sweep.json``: the sweep file as resolved (:attr:`wmm.sweep.spec.SweepSpec.record`)."""

    name: StrictStr
    file: StrictStr | None = None
    spec: SpecRecord


def _problem(exc: pydantic.ValidationError) -> str:
    """The first error, as ``key: problem``."""
    loc, message = error_message(exc.errors(include_url=False)[0])
    key = key_of(loc)
    return f"{key}: {message}" if key else message


def _refuse(path: str | Path, problem: str, strict: bool, what: str) -> None:
    if strict:
        raise WmmError(f"{path}: not {what} ({problem}); remove it or run the sweep again")
    log.warning("%s: not %s (%s): taken as missing", path, what, problem)


def _valid(
    model: type[pydantic.BaseModel], data: Any, path: str | Path, strict: bool, what: str
) -> bool:
    """``data`` is a mapping that ``model`` accepts; else refused (:func:`_refuse`)."""
    if not isinstance(data, dict):
        _refuse(path, f"a {type(data).__name__}, not a mapping", strict, what)
        return False
    try:
        model.model_validate(data)
    except pydantic.ValidationError as exc:
        _refuse(path, _problem(exc), strict, what)
        return False
    return True


def validate_record(data: Any, path: str | Path, *, strict: bool = False) -> dict | None:
    """``data`` (a run record's parsed JSON) if it is a run record whose key is its file's
    name (``runs/KEY.json``), else None with a warning naming the file and the key at
    fault (the caller runs that run again).

    Raises:
        WmmError: with ``strict``, instead of returning None.
    """
    what = "a run record of a wmm sweep"
    if not _valid(RunRecord, data, path, strict, what):
        return None
    stem = Path(path).stem
    if data["key"] != stem:
        _refuse(path, f"key: {data['key']!r} is not the file's name {stem!r}", strict, what)
        return None
    return data


@overload
def validate_sweep_json(data: Any, path: str | Path, *, strict: Literal[True]) -> dict: ...
@overload
def validate_sweep_json(data: Any, path: str | Path, *, strict: bool = False) -> dict | None: ...
def validate_sweep_json(data: Any, path: str | Path, *, strict: bool = False) -> dict | None:
    """``data`` (``sweep.json``'s parsed JSON) if it has a ``name`` and a ``spec`` mapping
    whose ``methods`` is a mapping, else None with a warning naming the file (the caller
    takes the folder as holding no sweep file: the report names the sweep after its folder).

    Raises:
        WmmError: with ``strict``, instead of returning None.
    """
    return (
        data
        if _valid(SweepRecord, data, path, strict, what="the sweep.json of a wmm sweep")
        else None
    )
