"""The sweep file: scenarios x methods x seeds x a parameter grid, every combination one run.

.. code-block:: yaml

    name: methods                      # default: the file name
    scenarios:                         # files, globs (relative to the sweep file), generated scenes
      - ../scenarios/imece2014.yaml
      - scenes/*.yaml
      - generate: {count: 200, seed: 7, robot: paper}   # wmm.scenes.generate
    methods:                           # a name: overrides of scenario sections
      route+ga: {}
      paper: {planner: {guide: none}}
      no-ga: {ga: {enabled: false}}
      qp: {method: reactive_qp}
    seeds: [0, 1]                      # optional: ga.seed of each run (default: the scenario's)
    grid:                              # optional: dotted key -> values, every combination
      potential.rho_0: [0.6, 1.0]
    overrides: {simulation: {duration: 150}}   # optional: applied to every run first

Validation is as strict as a scenario file's: every message is ``FILE:LINE: KEY:
problem``. Every run's scenario is the scenario file's mapping with ``overrides``,
then the method's, then the grid point's and the seed merged in (mappings merge
key by key; anything else replaces), validated as a scenario file is; a method
whose overrides the scenario does not accept is named at its own line of the sweep
file. A run's key is a hash of its resolved scenario
(:meth:`~wmm.scenario.Scenario.to_record`, the file's location aside), its method
name and seed: an edited scenario, method or grid is a new run.
"""

from __future__ import annotations

import copy
import glob
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import pydantic
from pydantic import BeforeValidator, ConfigDict, Field

from ..errors import ScenarioError
from ..scenario import Scenario, load_yaml, parse_scenario
from ..scenario.models import Name
from ..scenario.schema import file_error, line_of
from ..validation import FieldError, describe, integer, invalid

__all__ = [
    "MAX_RUNS",
    "MAX_SCENES",
    "Run",
    "SweepFile",
    "SweepSpec",
    "load_sweep",
    "sweep_fingerprint",
]

#: Most runs a sweep file may make (a typing mistake in a grid multiplies fast). Counted
#: from the lengths (files, scene counts, methods, seeds, grid values) before anything is
#: loaded, generated or expanded.
MAX_RUNS = 100_000
#: Most scenes the ``generate`` blocks of one sweep file may make, all blocks together
#: (a scene takes about a second and a half to generate).
MAX_SCENES = 10_000

if TYPE_CHECKING:  # the values the validated types below give, for the type checker
    SceneCount = int
    GeneratorSeed = int
else:
    SceneCount = integer(ge=1, le=MAX_SCENES)
    GeneratorSeed = integer(ge=0, le=2**31 - 1)


class GenerateBlock(pydantic.BaseModel):
    """``{generate: {...}}``: scenes from :func:`wmm.scenes.generate`.

    Attributes:
        count: how many scenes; seed: the generator's seed; robot: ``paper`` or ``tiago``.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    count: SceneCount
    seed: GeneratorSeed
    robot: str = "paper"


class GenerateSource(pydantic.BaseModel):
    """A ``scenarios`` entry that generates its scenes."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    generate: GenerateBlock


def _scenario_entry(value: Any) -> Any:
    """A ``scenarios`` entry by its kind: a string is a file or a glob, a mapping a
    ``generate`` block, validated here so that its errors name the block's own keys
    (``scenarios[0].generate.count: must be ...``) rather than the union's branches
    (``scenarios[0].str: Input should be a valid string``)."""
    if isinstance(value, str):
        return value
    if isinstance(value, GenerateSource):
        return value
    if not isinstance(value, dict):
        raise invalid(
            "must be a scenario file or glob (a string) or {generate: {count, seed, robot}}, "
            f"got {describe(value)}"
        )
    try:
        return GenerateSource.model_validate(value)
    except pydantic.ValidationError as exc:
        # The entry's keys in their order, as lines: the first error in the entry is the
        # one reported (an unknown 'sed' before the 'seed' it leaves missing).
        order = {str(k): n for n, k in enumerate(value, start=1)}
        inner = value.get("generate")
        if isinstance(inner, dict):
            order |= {f"generate.{k}": n for n, k in enumerate(inner, start=len(order) + 1)}
        order.pop("generate", None)  # a missing key inside is not placed at its line
        err = file_error(exc, GenerateSource, None, order)
        raise FieldError(err.key or "", err.problem) from None


#: A ``scenarios`` entry (:func:`_scenario_entry`).
ScenarioEntry = Annotated[str | GenerateSource, BeforeValidator(_scenario_entry)]


class SweepFile(pydantic.BaseModel):
    """A wmm sweep file (module docstring).

    Attributes:
        name: names the sweep (default: the file name).
        description: free text.
        scenarios: scenario files, globs, or ``{generate: {count, seed, robot}}``.
        methods: method name -> overrides of scenario sections (``{}``: the file as it is).
        seeds: the GA's seeds (``ga.seed``) to run every combination with.
        grid: dotted scenario key -> the values to run every combination with.
        overrides: scenario sections applied to every run before the method's.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, title="wmm sweep")

    name: Name | None = None
    description: str = ""
    scenarios: Annotated[list[ScenarioEntry], Field(min_length=1, max_length=10_000)]
    methods: Annotated[dict[Name, dict[str, Any]], Field(min_length=1)] = {"paper": {}}
    seeds: (
        Annotated[list[Annotated[int, Field(ge=0, le=2**31 - 1)]], Field(min_length=1)] | None
    ) = None
    grid: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}
    overrides: dict[str, Any] = {}


@dataclass(frozen=True)
class Run:
    """One run of a sweep.

    Attributes:
        key: its key (module docstring), 16 hexadecimal digits.
        scenario: the resolved scenario; source: the file it came from (or the scene's name).
        method: the method's name; seed: ``ga.seed`` given by the sweep, or None.
        grid: the grid point ``{dotted key: value}``.
    """

    key: str
    scenario: Scenario
    source: str
    method: str
    seed: int | None
    grid: dict[str, Any]


@dataclass(frozen=True)
class SweepSpec:
    """A loaded sweep: its file, its name and every run, in a stable order."""

    path: str
    name: str
    runs: tuple[Run, ...]
    record: dict


def _merge(base: Any, over: Any) -> Any:
    if isinstance(base, dict) and isinstance(over, dict):
        out = dict(base)
        for k, v in over.items():
            out[k] = _merge(base.get(k), v)
        return out
    return copy.deepcopy(over)


def _dotted(key: str, value: Any) -> dict:
    out: Any = value
    for part in reversed(key.split(".")):
        out = {part: out}
    return out


def _leaves(mapping: dict, prefix: str = "") -> list[str]:
    out = []
    for k, v in mapping.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        out += _leaves(v, key) if isinstance(v, dict) and v else [key]
    return out


def run_key(sc: Scenario, method: str, seed: int | None) -> str:
    """The run's key: a hash of the resolved scenario (not where its file is), the method's
    name and the seed."""
    record = sc.to_record()
    record.pop("path", None)
    text = json.dumps({"scenario": record, "method": method, "seed": seed}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _files(entry: str, base: Path, path: Path, key: str, lines: dict[str, int]) -> list[str]:
    """The scenario files of a ``scenarios`` entry (a file, or a glob relative to the sweep
    file), sorted; none is read. A glob is listed up to one match past :data:`MAX_RUNS`."""
    line = line_of(lines, key)

    def error(message: str) -> ScenarioError:
        return ScenarioError(message, path=str(path), key=key, line=line)

    pattern = str(Path(entry) if Path(entry).is_absolute() else base / entry)
    if glob.has_magic(entry):
        files = sorted(itertools.islice(glob.iglob(pattern), MAX_RUNS + 1))
        if len(files) > MAX_RUNS:
            raise error(f"{entry!r} matches more than {MAX_RUNS} files")
    else:
        files = [pattern]
    if not files:
        raise error(f"{entry!r} matches no file")
    for f in files:
        if not Path(f).is_file():
            raise error(f"scenario file not found: {f}")
    return files


class _Sources:
    """The scenarios of a sweep, counted first (:meth:`count`: the files its entries name,
    the scenes its ``generate`` blocks would make), then loaded and generated
    (:meth:`load`: ``(data, path or None, lines, label)`` each)."""

    def __init__(self, spec: SweepFile, path: Path, lines: dict[str, int]) -> None:
        self.spec, self.path, self.lines = spec, path, lines
        #: ``(key, files or generate block)`` of each entry, in order.
        self.entries: list[tuple[str, list[str] | GenerateBlock]] = []
        scenes = 0
        for i, entry in enumerate(spec.scenarios):
            key = f"scenarios[{i}]"
            if isinstance(entry, str):
                self.entries.append((key, _files(entry, path.parent, path, key, lines)))
                continue
            scenes += entry.generate.count
            if scenes > MAX_SCENES:
                raise ScenarioError(
                    f"the generate blocks make {scenes} scenes up to this one; at most "
                    f"{MAX_SCENES} in a sweep file",
                    path=str(path),
                    key=f"{key}.generate.count",
                    line=line_of(lines, f"{key}.generate.count"),
                )
            self.entries.append((key, entry.generate))

    def count(self) -> int:
        """How many scenarios the entries make (before any is read)."""
        return sum(
            len(source) if isinstance(source, list) else source.count for _, source in self.entries
        )

    def load(self, workers: int = 1) -> list[tuple[dict, str | None, dict, str]]:
        """Read every file and generate every block's scenes (``workers`` processes)."""
        items: list[tuple[dict, str | None, dict, str]] = []
        path, lines = self.path, self.lines
        for key, source in self.entries:
            if isinstance(source, list):
                for f in source:
                    data, flines = load_yaml(f)
                    if not isinstance(data, dict):
                        parse_scenario(data, f, flines)  # raises, naming the file
                    items.append((data, f, flines, str(Path(f).resolve())))
                continue
            from ..scenes import generate

            g = source
            try:
                scenes = generate(g.count, g.seed, g.robot, workers=workers)
            except Exception as exc:  # a GeneratorError, an unknown robot
                raise ScenarioError(
                    str(exc), path=str(path), key=f"{key}.generate", line=line_of(lines, key)
                ) from None
            for scene in scenes:
                label = f"generate(seed={g.seed}, robot={g.robot}):{scene['name']}"
                items.append((scene, None, {}, label))
        return items


def _check_size(spec: SweepFile, sources: _Sources, seeds: list, path: Path, lines) -> None:
    """Refuse a sweep of more than :data:`MAX_RUNS` runs, multiplied out from the lengths
    (nothing is loaded, generated or expanded yet), at the line of its largest factor."""
    grid = [len(v) for v in spec.grid.values()]
    points = math.prod(grid)
    factors = {
        "scenarios": sources.count(),
        "methods": len(spec.methods),
        "seeds": len(seeds),
        "grid": points,
    }
    total = math.prod(factors.values())
    if total <= MAX_RUNS:
        return
    key = max(factors, key=lambda k: factors[k])
    if key != "scenarios" and key not in lines:
        key = "scenarios"
    shape = f" = {' x '.join(map(str, grid))}" if len(grid) > 1 else ""
    raise ScenarioError(
        f"makes {total} runs ({factors['scenarios']} scenarios x {factors['methods']} methods x "
        f"{factors['seeds']} seeds x {points} grid points{shape}); at most {MAX_RUNS}",
        path=str(path),
        key=key,
        line=line_of(lines, key),
    )


def sweep_fingerprint(path: str | Path, duration: float | None = None) -> str | None:
    """A hash of what decides a sweep's runs, read without generating or resolving them:
    the sweep file's bytes, the bytes of every scenario file its entries name (globs
    expanded), ``duration`` and wmm's version (a ``generate`` block's scenes are a
    function of its count, seed and robot under one version). None where the file cannot
    be read as a sweep file (:func:`load_sweep` then says why).

    The same fingerprint means the same runs, so a sweep folder whose ``sweep.json`` has
    it and a record for every key has nothing left to run."""
    from .. import __version__

    path = Path(path)
    try:
        raw = path.read_bytes()
        data, _ = load_yaml(path)
    except (OSError, ScenarioError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("scenarios"), list):
        return None
    h = hashlib.sha256()
    h.update(json.dumps({"wmm": __version__, "duration": duration}).encode())
    h.update(raw)
    for entry in data["scenarios"]:
        if not isinstance(entry, str):
            continue
        pattern = str(Path(entry) if Path(entry).is_absolute() else path.parent / entry)
        for f in sorted(glob.glob(pattern)) if glob.has_magic(entry) else [pattern]:
            try:
                h.update(f.encode() + b"\0" + Path(f).read_bytes())
            except OSError:
                return None  # load_sweep names the missing file
    return h.hexdigest()


def load_sweep(path: str | Path, duration: float | None = None, workers: int = 1) -> SweepSpec:
    """Load and validate a sweep file, and resolve every run (module docstring);
    ``duration`` [s] (``--duration``) sets every run's ``simulation.duration`` last;
    ``workers`` processes generate the scenes of a ``generate`` block (the same scenes
    for any count).

    The number of runs is multiplied out from the lengths and refused over
    :data:`MAX_RUNS` (the scenes of ``generate`` blocks over :data:`MAX_SCENES`) before
    any scenario file is read, any scene generated or the grid expanded; the grid's
    points are then taken one at a time.

    Raises:
        ScenarioError: the sweep file, or a scenario it names, is malformed; it makes too
            many runs or scenes; a method's, the grid's or the overrides' values do not
            fit a scenario (named at the sweep file's line).
    """
    path = Path(path)
    data, lines = load_yaml(path)
    if not isinstance(data, dict):
        raise ScenarioError(
            f"the file must hold a mapping (scenarios, methods, ...), got {type(data).__name__}",
            path=str(path),
        )
    try:
        spec = SweepFile.model_validate(data)
    except pydantic.ValidationError as exc:
        raise file_error(exc, SweepFile, str(path), lines) from None
    seeds: list[int | None] = list(spec.seeds) if spec.seeds else [None]
    sources = _Sources(spec, path, lines)
    _check_size(spec, sources, seeds, path, lines)
    items = sources.load(workers)
    grid_keys = list(spec.grid)
    runs: list[Run] = []
    keys: dict[str, Run] = {}
    for (data_s, file_s, lines_s, label), (method, over), seed, *values in itertools.product(
        items, spec.methods.items(), seeds, *spec.grid.values()
    ):
        point = dict(zip(grid_keys, values, strict=True))
        merged = _merge(data_s, spec.overrides)
        merged = _merge(merged, over)
        for k, v in point.items():
            merged = _merge(merged, _dotted(k, v))
        if seed is not None:
            merged = _merge(merged, {"ga": {"seed": seed}})
        if duration is not None:
            merged = _merge(merged, {"simulation": {"duration": float(duration)}})
        try:
            sc = parse_scenario(merged, file_s, lines_s)
        except ScenarioError as exc:
            raise _blame(exc, spec, path, lines, method, point, seed) from None
        key = run_key(sc, method, seed)
        run = Run(key, sc, label, method, seed, point)
        if key in keys:  # the same scenario twice (a glob and a file): one run
            continue
        keys[key] = run
        runs.append(run)
    name = spec.name or Path(path).stem
    record = {
        "name": name,
        "file": str(path.resolve()),
        "spec": spec.model_dump(mode="json"),
        "fingerprint": sweep_fingerprint(path, duration),
        "keys": [r.key for r in runs],
    }
    return SweepSpec(str(path), name, tuple(runs), record)


def _blame(exc: ScenarioError, spec: SweepFile, path: Path, lines, method, point, seed):
    """The error of a run's scenario, at the sweep file's line where the sweep set the key."""
    key = exc.key or ""
    where = None
    for prefix, mapping in (
        (f"methods.{method}", spec.methods[method]),
        ("overrides", spec.overrides),
    ):
        for leaf in _leaves(mapping):
            if (
                key == leaf
                or key.startswith(leaf + ".")
                or key.startswith(leaf + "[")
                or leaf.startswith(key + ".")
            ):
                where = f"{prefix}.{leaf}"
                break
        if where:
            break
    if where is None:
        for k in point:
            if key == k or key.startswith(k + ".") or k.startswith(key + "."):
                where = f"grid.{k}"
                break
    if where is None and seed is not None and key.startswith("ga.seed"):
        where = "seeds"
    if where is None:
        return exc  # the scenario's own fault: its file and line
    source = exc.path or "a generated scene"
    return ScenarioError(
        f"{exc.problem} (in the run of {Path(source).name} with method {method!r})",
        path=str(path),
        key=where,
        line=line_of(lines, where),
    )
