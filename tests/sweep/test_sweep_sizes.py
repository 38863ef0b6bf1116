"""A sweep file's size is multiplied out from its lengths (files, scene counts, methods,
seeds, grid values) and refused over the limits before anything is read, generated or
expanded; a ``generate`` block's errors name its own keys."""

from __future__ import annotations

import math
import tracemalloc

import pytest
from helpers import free_scenario_text
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import wmm.scenes
import wmm.sweep.spec as spec_module
from wmm.cli import EXIT_BAD_INPUT, main
from wmm.errors import ScenarioError
from wmm.sweep import MAX_RUNS, load_sweep
from wmm.sweep.spec import MAX_SCENES

GRID_KEYS = [
    "potential.rho_0",
    "potential.xi",
    "potential.eta",
    "potential.m1",
    "potential.m2",
    "potential.n",
    "planner.rate",
    "control.omega_n",
]


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "free.yaml").write_text(free_scenario_text())
    return tmp_path


@pytest.fixture
def no_generation(monkeypatch):
    """Every call of the scene generator, recorded (and refused: a test that reaches it
    with a block of thousands of scenes must not wait hours)."""
    calls = []

    def generate(count, seed, robot="paper", workers=1):
        calls.append(count)
        raise RuntimeError("the scene generator was called")

    monkeypatch.setattr(wmm.scenes, "generate", generate)
    return calls


def test_a_grid_is_counted_not_expanded(folder):
    """8 keys x 20 values in a 10-line file: 2.56e10 points, refused at the grid's line
    with a few MB of memory (it once ran out of memory expanding them)."""
    values = "[" + ", ".join(f"{0.5 + 0.01 * i:.2f}" for i in range(20)) + "]"
    path = folder / "grid.yaml"
    path.write_text(
        "scenarios: [free.yaml]\ngrid:\n" + "".join(f"  {k}: {values}\n" for k in GRID_KEYS)
    )
    tracemalloc.start()
    try:
        with pytest.raises(ScenarioError) as info:
            load_sweep(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    err = info.value
    assert (err.path, err.key, err.line) == (str(path), "grid", 2)
    assert f"makes {20**8} runs" in str(err) and f"at most {MAX_RUNS}" in str(err)
    assert peak < 20e6, peak


def test_a_generate_block_is_counted_not_generated(folder, no_generation):
    path = folder / "gen.yaml"
    methods = ", ".join(f"m{i}: {{}}" for i in range(11))
    path.write_text(
        f"scenarios:\n  - generate: {{count: 10000, seed: 1}}\nmethods: {{{methods}}}\n"
    )
    with pytest.raises(ScenarioError, match="makes 110000 runs \\(10000 scenarios x 11 methods"):
        load_sweep(path)
    assert no_generation == []


def test_the_scenes_of_all_blocks_are_counted_together(folder, no_generation):
    path = folder / "gen.yaml"
    path.write_text(
        "scenarios:\n"
        f"  - generate: {{count: {MAX_SCENES - 1}, seed: 1}}\n"
        "  - free.yaml\n"
        "  - generate: {count: 2, seed: 2}\n"
    )
    with pytest.raises(ScenarioError) as info:
        load_sweep(path)
    err = info.value
    assert (err.key, err.line) == ("scenarios[2].generate.count", 4)
    assert f"make {MAX_SCENES + 1} scenes up to this one; at most {MAX_SCENES}" in str(err)
    assert no_generation == []


def test_a_glob_is_listed_only_up_to_the_limit(folder, monkeypatch):
    monkeypatch.setattr(spec_module, "MAX_RUNS", 3)
    for i in range(5):
        (folder / f"s{i}.yaml").write_text(free_scenario_text())
    path = folder / "many.yaml"
    path.write_text("scenarios: ['s*.yaml']\n")
    with pytest.raises(ScenarioError, match="'s\\*.yaml' matches more than 3 files") as info:
        load_sweep(path)
    assert (info.value.key, info.value.line) == ("scenarios[0]", 1)


@pytest.mark.parametrize(
    "entry, where",
    [
        ("{generate: {count: 0, seed: 1}}", "scenarios[0].generate.count: must be an integer >= 1"),
        (
            "{generate: {count: -1, seed: 1}}",
            "scenarios[0].generate.count: must be an integer >= 1",
        ),
        ("{generate: {count: true, seed: 1}}", "scenarios[0].generate.count: must be an integer"),
        ("{generate: {count: '5', seed: 1}}", "scenarios[0].generate.count: must be an integer"),
        ("{generate: {count: 5, sed: 1}}", "scenarios[0].generate.sed: unknown key 'sed' (did you"),
        ("{generat: {count: 5, seed: 1}}", "scenarios[0].generat: unknown key 'generat'"),
        ("{generate: 7}", "scenarios[0].generate: must be a mapping"),
        ("5", "scenarios[0]: must be a scenario file or glob (a string) or {generate:"),
        ("[a.yaml]", "scenarios[0]: must be a scenario file or glob"),
    ],
)
def test_a_bad_entry_names_its_own_key(folder, capsys, entry, where):
    path = folder / "bad.yaml"
    path.write_text(f"name: bad\nscenarios:\n  - {entry}\n")
    assert main(["sweep", str(path), "--out", str(folder / "o"), "--quiet"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert f"bad.yaml:3: {where}" in err, err
    assert ".str" not in err and "GenerateSource" not in err
    assert not (folder / "o").exists()


def test_the_grid_points_come_in_the_files_order(folder):
    path = folder / "grid.yaml"
    path.write_text(
        "scenarios: [free.yaml]\nseeds: [0, 1]\n"
        "grid:\n  potential.rho_0: [0.6, 0.8]\n  potential.xi: [0.5, 1.0, 2.0]\n"
    )
    spec = load_sweep(path)
    got = [(r.seed, r.grid["potential.rho_0"], r.grid["potential.xi"]) for r in spec.runs]
    assert got == [(s, a, b) for s in (0, 1) for a in (0.6, 0.8) for b in (0.5, 1.0, 2.0)]
    assert [r.scenario.potential.rho_0 for r in spec.runs[:3]] == [0.6] * 3


# ------------------------------------------------------------------ property
_counts = st.one_of(
    st.integers(min_value=-3, max_value=3),
    st.integers(min_value=MAX_SCENES - 2, max_value=MAX_SCENES + 2),
    st.sampled_from([True, "7", 2.5, None, [], {}]),
)
_entries = st.one_of(
    st.just("free.yaml"),
    st.just("missing.yaml"),
    st.builds(lambda c, s: {"generate": {"count": c, "seed": s}}, _counts, st.integers(-1, 3)),
    st.sampled_from([5, None, ["x"], {}, {"generate": None}, {"other": 1}]),
)
_sweeps = st.fixed_dictionaries(
    {
        "scenarios": st.lists(_entries, min_size=0, max_size=4),
        "methods": st.dictionaries(
            st.from_regex(r"[a-z]{1,6}", fullmatch=True), st.just({}), min_size=1, max_size=12
        ),
        "grid": st.dictionaries(
            st.sampled_from(GRID_KEYS),
            st.lists(st.floats(0.5, 2.0), min_size=1, max_size=25),
            max_size=len(GRID_KEYS),
        ),
    },
    optional={"seeds": st.lists(st.integers(0, 9), min_size=1, max_size=30)},
)


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(sweep=_sweeps)
def test_any_sweep_file_is_loaded_or_refused_as_bad_input(folder, no_generation, sweep):
    """Every sweep file made of good and bad entries, counts, methods, seeds and grids:
    loaded, or refused with a ScenarioError (never another exception); over MAX_RUNS,
    refused by its count before any scene is generated."""
    import yaml

    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep, sort_keys=False))
    del no_generation[:]
    entries = sweep["scenarios"]

    def size(e):
        if isinstance(e, str):
            return 1
        g = e.get("generate") if isinstance(e, dict) else None
        c = g.get("count") if isinstance(g, dict) else None
        return c if isinstance(c, int) and not isinstance(c, bool) else 0

    sizes = [size(e) for e in entries]
    runs = (
        sum(sizes)
        * len(sweep["methods"])
        * len(sweep.get("seeds") or [0])
        * math.prod(len(v) for v in sweep["grid"].values())
    )
    # A sweep that would be loaded whole takes 3 ms a run: kept small here.
    assume(not (all(e == "free.yaml" for e in entries) and 300 < runs <= MAX_RUNS))
    try:
        spec = load_sweep(path)
    except ScenarioError as exc:
        text = str(exc)
        assert ".str" not in text and "GenerateSource" not in text, text
        if "runs (" in text:
            assert runs > MAX_RUNS and no_generation == [], text
    else:
        assert runs <= MAX_RUNS and no_generation == []
        assert all(e == "free.yaml" for e in entries) and entries
        assert 0 < len(spec.runs) <= runs
