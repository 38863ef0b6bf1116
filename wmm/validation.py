"""The one way wmm validates a value: typed fields on pydantic v2.

Every checked value of wmm -- a parameter dataclass (:mod:`wmm.params`), an
obstacle (:mod:`wmm.collision.obstacles`), a recording of a run
(:mod:`wmm.viz.export`), a section of a scenario file (:mod:`wmm.scenario`) --
is a field whose type says what it accepts:

* :func:`real` (a finite float in a range), :func:`integer`, :data:`Flag`,
  :func:`text`, :func:`choice`, :func:`vector` (a fixed or bounded number of
  entries) and :func:`array` (a numpy array of a given shape);
* :func:`validated_dataclass`: a frozen dataclass whose construction validates
  those fields (pydantic's dataclasses) and raises the layer's
  :class:`~wmm.errors.WmmError` naming ``Class.field``;
* :class:`FieldError`: what a cross-field check (``__post_init__``) raises, with
  the field it is about, so that a message can name it without reading text.

The messages are written for a user (``must be a number, got a string
('two')``), never echo more than :data:`MAX_ECHO` characters of a bad value,
and the same types give the JSON Schema of the scenario file (``wmm schema``).
pydantic's own wording is kept only where nothing better is known.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import os
import re
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Annotated, Any, Literal, TypeVar

import annotated_types as at
import numpy as np
import pydantic
from pydantic import BeforeValidator, ConfigDict, PlainValidator, ValidationInfo
from pydantic_core import PydanticCustomError

from .errors import WmmError

if TYPE_CHECKING:
    # typing has it from Python 3.11; the checker reads typing_extensions' stub
    from typing_extensions import dataclass_transform
else:

    def dataclass_transform(**_: Any) -> Callable[[Any], Any]:
        """Nothing at run time: it only tells a type checker that the decorated factory
        makes dataclasses (PEP 681)."""
        return lambda f: f


__all__ = [
    "MAX_ANGLE",
    "MAX_COORDINATE",
    "MAX_ECHO",
    "MAX_PATH",
    "MAX_SIZE",
    "MIN_SIZE",
    "YAML",
    "Angle",
    "Coordinate",
    "FieldError",
    "Flag",
    "Size",
    "array",
    "choice",
    "clip",
    "describe",
    "describe_schema",
    "docstring_fields",
    "error_message",
    "file_path",
    "integer",
    "invalid",
    "key_of",
    "one_line",
    "range_text",
    "real",
    "text",
    "validated_dataclass",
    "vector",
]

#: [characters] longest part of a bad value that a message repeats (a 5 MB string
#: in a file must not give a 5 MB line).
MAX_ECHO = 80

#: Validation context key: the value comes from a YAML 1.1 file, where ``1e-3``
#: (an exponent without a dot) is read as a string; such strings are numbers there.
YAML = "yaml"

_EXPONENT_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")
_ERROR = "wmm"  # the type of every error raised by the validators below


class FieldError(ValueError):
    """A check across fields failed: ``field`` (dotted, relative to the object; ``""`` for
    the object itself) and the problem. Raised in ``__post_init__`` and in model validators."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field
        self.message = one_line(message)


def clip(text: str) -> str:
    """``text``, cut to :data:`MAX_ECHO` characters with a note of its length."""
    if len(text) <= MAX_ECHO:
        return text
    return f"{text[: MAX_ECHO - 20]}... ({len(text)} characters)"


def _number_text(value: numbers.Real | float) -> str:
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        value = int(value)
        if value.bit_length() > 64:  # str() of 10**5000 raises; nobody reads 400 digits
            sign = "-" if value < 0 else ""
            return f"{sign}an integer of about {math.floor(value.bit_length() * math.log10(2)) + 1} digits"
        return str(value)
    return repr(float(value))


def describe(value: Any) -> str:
    """What a value is, for a message: ``a string ('two')``, ``a list of 2``, ``nothing (null)``."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, (bool, np.bool_)):
        return f"a boolean ({bool(value)})"
    if isinstance(value, numbers.Real):
        return f"a number ({_number_text(value)})"
    if isinstance(value, str):
        return f"a string ({clip(repr(value))})"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping"
    return clip(type(value).__name__)


_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def one_line(text: str) -> str:
    """``text`` with its control characters escaped (``\\n``): a message is one line, even
    when it quotes a file name or a value that holds a newline."""
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], text)


def invalid(message: str) -> PydanticCustomError:
    """The error a validator raises: ``message`` (one line) is what the user reads."""
    return PydanticCustomError(_ERROR, one_line(message))  # no context: braces stay as written


def _g(x: float) -> str:
    """``1e+06`` -> ``1e6``, ``1e-05`` -> ``1e-5``, ``0.5`` -> ``0.5``."""
    return re.sub(r"e\+?(-?)0*(\d)", r"e\1\2", f"{x:g}")


def _bounds(gt=None, ge=None, lt=None, le=None) -> str:
    parts = []
    if gt is not None:
        parts.append(f"> {_g(gt)}")
    if ge is not None:
        parts.append(f">= {_g(ge)}")
    if lt is not None:
        parts.append(f"< {_g(lt)}")
    if le is not None:
        parts.append(f"<= {_g(le)}")
    return " and ".join(parts)


def _in(value: float, gt, ge, lt, le) -> bool:
    return (
        (gt is None or value > gt)
        and (ge is None or value >= ge)
        and (lt is None or value < lt)
        and (le is None or value <= le)
    )


def _yaml(info: ValidationInfo | None) -> bool:
    return bool(info is not None and info.context and info.context.get(YAML))


def real(
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    unit: str = "",
) -> Any:
    """A finite float in the given range (an int becomes the float it spells; not a bool);
    ``unit`` is said in the range's message (``must be a finite number > 0 [m]``).

    From a YAML file (validation context ``{"yaml": True}``), a string in exponent form
    without a dot (``1e-3``, which YAML 1.1 reads as a string) is the number it spells.
    """
    bounds = _bounds(gt, ge, lt, le)
    want = f"a finite number {bounds}".rstrip() + (f" [{unit}]" if unit else "")

    def check(value: Any, info: ValidationInfo) -> float:
        if isinstance(value, str) and _yaml(info) and _EXPONENT_NUMBER.fullmatch(value.strip()):
            value = float(value)
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise invalid(f"must be a number, got {describe(value)}")
        try:
            x = float(value)
        except OverflowError:  # an int beyond the float range (10**400)
            raise invalid(f"must be {want}, got {_number_text(value)}") from None
        if not (math.isfinite(x) and _in(x, gt, ge, lt, le)):
            raise invalid(f"must be {want}, got {_number_text(x)}")
        return x

    return Annotated[
        float, pydantic.Strict(), at.Interval(gt=gt, ge=ge, lt=lt, le=le), BeforeValidator(check)
    ]


def integer(ge: int | None = None, le: int | None = None) -> Any:
    """An integer in ``[ge, le]`` (not a bool, not a float such as 2.0)."""
    want = f"an integer {_bounds(ge=ge, le=le)}".rstrip()

    def check(value: Any) -> int:
        if isinstance(value, np.integer):
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise invalid(f"must be an integer, got {describe(value)}")
        if not _in(value, None, ge, None, le):
            raise invalid(f"must be {want}, got {_number_text(value)}")
        return value

    return Annotated[int, pydantic.Strict(), at.Interval(ge=ge, le=le), BeforeValidator(check)]


def _flag(value: Any) -> bool:
    if isinstance(value, np.bool_):
        value = bool(value)
    if not isinstance(value, bool):
        raise invalid(f"must be true or false, got {describe(value)}")
    return value


#: true or false (not 0/1, not "yes").
Flag = Annotated[bool, pydantic.Strict(), BeforeValidator(_flag)]


def text(
    max_length: int, pattern: str | None = None, rule: str = "", exclude: tuple[str, ...] = ()
) -> Any:
    """A non-empty string of at most ``max_length`` characters (matching ``pattern`` and
    none of ``exclude``, which ``rule`` says in words)."""
    compiled = None if pattern is None else re.compile(pattern)

    def check(value: Any) -> str:
        if not isinstance(value, str) or not value:
            raise invalid(f"must be a non-empty string, got {describe(value)}")
        if len(value) > max_length:
            raise invalid(f"must be at most {max_length} characters long, got {len(value)}")
        if (compiled is not None and not compiled.fullmatch(value)) or value in exclude:
            raise invalid(f"{clip(repr(value))} {rule}")
        return value

    constraints = pydantic.StringConstraints(
        min_length=1, max_length=max_length, pattern=None if pattern is None else f"^{pattern}$"
    )
    return Annotated[str, pydantic.Strict(), constraints, BeforeValidator(check)]


def choice(*values: str) -> Any:
    """One of the strings ``values``."""
    listed = ", ".join(repr(v) for v in values)

    def check(value: Any) -> str:
        if not (isinstance(value, str) and value in values):
            got = clip(repr(value)) if isinstance(value, str) else describe(value)
            raise invalid(f"must be one of {listed}, got {got}")
        return value

    return Annotated[Literal[values], BeforeValidator(check)]


def vector(
    item: Any, n: int | None = None, *, max_length: int | None = None, what: str = ""
) -> Any:
    """A tuple of ``n`` entries of type ``item`` (or of at most ``max_length``), from a list,
    a tuple or a 1-D numpy array; ``what`` names the entries in messages (``numbers``)."""
    noun = what or "entries"

    def check(value: Any) -> tuple:
        if isinstance(value, np.ndarray) and value.ndim == 1:
            value = tuple(value.tolist())
        if not isinstance(value, (list, tuple)):
            count = f"{n} " if n is not None else ""
            raise invalid(f"must be a list of {count}{noun}, got {describe(value)}")
        if n is not None and len(value) != n:
            raise invalid(f"must have {n} entries, got {len(value)}")
        if max_length is not None and len(value) > max_length:
            raise invalid(f"must have at most {max_length} entries, got {len(value)}")
        return tuple(value)

    length = at.Len(n, n) if n is not None else at.Len(0, max_length)
    return Annotated[tuple[item, ...], length, BeforeValidator(check)]


def array(ndim: int, columns: int | None = None) -> Any:
    """A float numpy array of ``ndim`` dimensions (and ``columns`` columns), or None."""
    want = "(N,)" if ndim == 1 else f"(N, {columns if columns is not None else 'nq'})"

    def check(value: Any) -> np.ndarray | None:
        if value is None:
            return None
        try:
            a = np.array(value, dtype=float)
        except (TypeError, ValueError, OverflowError) as exc:
            raise invalid(f"must be numbers: {clip(str(exc))}") from None
        if a.ndim != ndim or (columns is not None and a.shape[1] != columns):
            raise invalid(f"must have shape {want}, got {a.shape}")
        return a

    return Annotated[Any, PlainValidator(check)]


#: [characters] longest file path (Linux's PATH_MAX).
MAX_PATH = 4096


def file_path(value: Any) -> str:
    """A file path (str or os.PathLike) as a string."""
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str) or not value:
        raise invalid(f"must be a file path, got {describe(value)}")
    if len(value) > MAX_PATH or "\0" in value:
        raise invalid(f"is not a usable file path: {clip(repr(value))}")
    return value


# ------------------------------------------------------------------ the workspace
#: [m] largest |coordinate| of anything placed in the world (obstacles, start, targets):
#: FCL's broad phase crashed the interpreter (SIGSEGV) at 1e200 and the plots failed at
#: 1e308; 10 km is beyond any scene a mobile manipulator drives through.
MAX_COORDINATE = 1e4
#: [m] range of an obstacle's size (radius, height, edge): 1 mm is the smallest obstacle a
#: robot can meet; the largest fits the workspace.
MIN_SIZE, MAX_SIZE = 1e-3, 1e4
#: [rad] largest |angle| given (headings, yaws, joint positions): 16 turns.
MAX_ANGLE = 100.0

#: A coordinate in the world [m].
Coordinate = real(ge=-MAX_COORDINATE, le=MAX_COORDINATE, unit="m")
#: A size of an obstacle [m].
Size = real(ge=MIN_SIZE, le=MAX_SIZE, unit="m")
#: An angle [rad].
Angle = real(ge=-MAX_ANGLE, le=MAX_ANGLE, unit="rad")


# ------------------------------------------------------------------ messages
def error_message(error: Mapping[str, Any]) -> tuple[tuple, str]:
    """``(loc, message)`` of one of pydantic's error dicts, in wmm's words.

    ``loc`` is the error's location with the field of a :class:`FieldError` appended
    (split at dots). Unknown keys and missing keys are worded here without the list of
    valid keys (the scenario layer adds it, knowing the model).
    """
    kind, loc, value = error["type"], tuple(error["loc"]), error.get("input")
    ctx = error.get("ctx") or {}
    if kind == "value_error" and isinstance(ctx.get("error"), FieldError):
        exc = ctx["error"]
        extra = tuple(p for p in exc.field.split(".") if p) if exc.field else ()
        return loc + extra, exc.message
    if kind == _ERROR:
        return loc, error["msg"]
    if kind in ("missing", "missing_argument", "missing_keyword_only_argument"):
        return loc, f"missing required key {str(loc[-1])!r}" if loc else "missing"
    if kind in ("extra_forbidden", "unexpected_keyword_argument"):
        return loc, f"unknown key {clip(repr(loc[-1]))}"
    if kind in (
        "model_type",
        "model_attributes_type",
        "dataclass_type",
        "dataclass_exact_type",
        "dict_type",
    ):
        return loc, f"must be a mapping (key: value lines), got {describe(value)}"
    if kind in ("value_error", "assertion_error"):
        return loc, clip(str(ctx.get("error", error["msg"])))
    return loc, clip(error["msg"])  # pydantic's words, where wmm has none better


def key_of(loc: Sequence) -> str:
    """A location as a dotted key: ``('obstacles', 2, 'radius')`` -> ``obstacles[2].radius``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


# ------------------------------------------------------------------ docstrings
_ENTRY = re.compile(r"(\w+(?:, \w+)*): (.*)")


def docstring_fields(doc: str | None) -> tuple[str, dict[str, str]]:
    """``(summary, {field: description})`` of a Google-style docstring's ``Attributes:``."""
    lines = (doc or "").expandtabs().splitlines()
    first = []
    for ln in lines:
        if not ln.strip():
            break
        first.append(ln.strip())
    summary = " ".join(first)
    fields: dict[str, str] = {}
    try:
        start = next(i for i, ln in enumerate(lines) if ln.strip() == "Attributes:")
    except StopIteration:
        return summary, fields
    indent: int | None = None
    names: list[str] = []
    for ln in lines[start + 1 :]:
        if not ln.strip():
            if indent is not None:
                names = []
            continue
        depth = len(ln) - len(ln.lstrip())
        indent = depth if indent is None else indent
        m = _ENTRY.fullmatch(ln.strip())
        if depth == indent and m:
            names = m.group(1).split(", ")
            for n in names:
                fields[n] = m.group(2)
        elif depth > indent and names:
            for n in names:
                fields[n] += " " + ln.strip()
        elif depth < indent:
            break
    return summary, fields


def describe_schema(schema: dict, cls: type, renamed: dict[str, str] | None = None) -> None:
    """Put the summary of ``cls``'s docstring and its ``Attributes:`` entries into its JSON
    Schema (editors show them); ``renamed`` maps a key of the schema to the field it is."""
    summary, _ = docstring_fields(cls.__doc__)
    fields: dict[str, str] = {}
    for base in reversed(cls.__mro__):  # a subclass's section adds to its base's fields
        fields.update(docstring_fields(base.__doc__)[1])
    schema["description"] = summary
    for key, prop in schema.get("properties", {}).items():
        text_ = fields.get((renamed or {}).get(key, key))
        if text_:
            prop["description"] = text_
        prop.pop("title", None)


def range_text(schema: dict) -> str:
    """A field's range from its JSON Schema: ``[0.001, 1e3]``, ``(0, 10]``, ``>= 0``, ``-``."""
    lo = schema.get("minimum", schema.get("exclusiveMinimum"))
    hi = schema.get("maximum", schema.get("exclusiveMaximum"))
    if schema.get("type") == "boolean" or "enum" in schema or "const" in schema:
        return "-"
    left = "[" if "minimum" in schema else "("
    right = "]" if "maximum" in schema else ")"
    if lo is None:
        return "-" if hi is None else f"{'<=' if right == ']' else '<'} {_g(hi)}"
    if hi is None:
        return f"{'>=' if left == '[' else '>'} {_g(lo)}"
    return f"{left}{_g(lo)}, {_g(hi)}{right}"


# ------------------------------------------------------------------ dataclasses
_CONFIG = ConfigDict(
    extra="forbid", arbitrary_types_allowed=True, json_schema_extra=describe_schema
)


_Class = TypeVar("_Class", bound=type)


@dataclass_transform(frozen_default=True)
def validated_dataclass(error: type[WmmError], **options: Any) -> Callable[[_Class], _Class]:
    """Decorator: a frozen dataclass (pydantic's) whose construction validates its fields.

    Construction raises ``error("Class.field problem")`` for the first bad field (with
    the pydantic error chained), so Python callers get the layer's
    :class:`~wmm.errors.WmmError`; inside a scenario's validation the same fields give
    pydantic errors with their location instead.
    """

    def decorate(cls: _Class) -> _Class:
        cls = pydantic.dataclasses.dataclass(frozen=True, config=_CONFIG, **options)(cls)
        init = cls.__init__

        @functools.wraps(init)
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            try:
                init(self, *args, **kwargs)
            except pydantic.ValidationError as exc:
                raise error(_first(cls, exc)) from exc

        cls.__init__ = __init__
        return cls

    return decorate


def _first(cls: type, exc: pydantic.ValidationError) -> str:
    error = exc.errors(include_url=False)[0]
    name = cls.__name__
    fields = [f.name for f in dataclasses.fields(cls) if f.init]
    if error["type"] == "unexpected_positional_argument":
        return f"{name} takes {len(fields)} arguments ({', '.join(fields)})"
    if error["type"] == "unexpected_keyword_argument":
        return f"{name} has no field {clip(repr(error['loc'][-1]))}; fields: {', '.join(fields)}"
    loc, message = error_message(error)
    if loc and isinstance(loc[0], int):  # a positional argument: name it
        loc = (fields[loc[0]], *loc[1:])
    key = key_of(loc)
    return f"{name}.{key} {message}" if key else f"{name}: {message}"
