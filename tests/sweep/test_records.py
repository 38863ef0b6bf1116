"""A sweep folder's run records and sweep.json read as untrusted input: a record that lacks
a field the resume or the report uses, or has it with another type, is taken as missing
(or refused, strict) naming the file and the key; one that passes the check is one the
report can be written from."""

from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import pytest
from helpers import free_scenario_text
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wmm.cli import EXIT_OK, main
from wmm.errors import WmmError
from wmm.sweep import read_runs
from wmm.sweep import report as report_module
from wmm.sweep.records import validate_record, validate_sweep_json


@pytest.fixture(scope="module")
def sweep_folder(tmp_path_factory) -> Path:
    """A real sweep's folder: two runs (the paper's method and the reactive QP) of 0.3 s."""
    d = tmp_path_factory.mktemp("sweep")
    (d / "free.yaml").write_text(free_scenario_text(extra="outputs: {plots: false}\n"))
    (d / "tiny.yaml").write_text(
        "name: tiny\nscenarios: [free.yaml]\nmethods: {paper: {}, qp: {method: reactive_qp}}\n"
        "overrides: {simulation: {duration: 0.3}}\n"
    )
    out = d / "out"
    argv = ["sweep", str(d / "tiny.yaml"), "--out", str(out), "--workers", "1", "--quiet"]
    assert main(argv) == EXIT_OK
    return out


@pytest.fixture(scope="module")
def records(sweep_folder) -> dict[str, dict]:
    runs = read_runs(sweep_folder)
    assert len(runs) == 2
    return runs


def _report_tables(recs: list[dict]) -> None:
    """What write_report computes from the records, but the plots (matplotlib)."""
    recs = sorted(recs, key=lambda r: (r["method"], r["scenario"], str(r["seed"]), r["key"]))
    methods = list(dict.fromkeys(r["method"] for r in recs))
    header, rows = report_module._rows(recs)
    report_module.sections(report_module._dicts(header, rows), methods)


def test_the_records_of_a_real_sweep_pass(sweep_folder, records):
    for key, rec in records.items():
        path = sweep_folder / "runs" / f"{key}.json"
        assert validate_record(rec, path, strict=True) is rec
    sweep = json.loads((sweep_folder / "sweep.json").read_text())
    assert validate_sweep_json(sweep, sweep_folder / "sweep.json", strict=True) is sweep


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda r: r.pop("method"), "method: missing required key 'method'"),
        (lambda r: r.update(success="yes"), "success: Input should be a valid boolean"),
        (lambda r: r.update(seed="0"), "seed"),
        (lambda r: r.update(status="finished"), "status: Input should be 'done', 'refused'"),
        (lambda r: r.update(summary=[1, 2]), "summary"),
        (lambda r: r["summary"].pop("collisions"), "summary.collisions: missing required key"),
        (lambda r: r["summary"].update(sim_time_s="1 s"), "summary.sim_time_s"),
        (lambda r: r["measures"].update(wall_time_s=None), "measures.wall_time_s"),
        (lambda r: r.update(key="0" * 16), "is not the file's name"),
        (lambda r: r.update(key=["k"]), "key: Input should be a valid string"),
        (lambda r: r.update(grid=[]), "grid"),
        (lambda r: r.pop("measures"), "measures: missing required key 'measures'"),
        (
            lambda r: r.update(success=True, summary=None),
            "summary: a run that succeeded must have its summary",
        ),
        (lambda r: r.update(failures={"a": 1}), "failures"),
        (
            lambda r: r["summary"].update(joint_limit_violations={"j": 3}),
            "summary.joint_limit_violations.j",
        ),
    ],
)
def test_a_tampered_record_is_named_with_its_file_and_key(
    sweep_folder, records, caplog, change, words
):
    key, rec = next(iter(records.items()))
    bad = copy.deepcopy(rec)
    change(bad)
    path = sweep_folder / "runs" / f"{key}.json"
    with caplog.at_level("WARNING", logger="wmm.sweep.records"):
        assert validate_record(bad, path) is None
    assert str(path) in caplog.text and words in caplog.text, caplog.text
    with pytest.raises(WmmError, match="not a run record of a wmm sweep") as info:
        validate_record(bad, path, strict=True)
    assert str(path) in str(info.value) and words in str(info.value)


@pytest.mark.parametrize(
    "data, words",
    [
        ({"name": "tiny", "spec": "methods"}, "spec: must be a mapping"),
        ({"name": "tiny", "spec": {"methods": ["paper"]}}, "spec.methods: must be a mapping"),
        ({"name": 5, "spec": {}}, "name: Input should be a valid string"),
        ({"spec": {}}, "name: missing required key 'name'"),
        ([1, 2], "a list, not a mapping"),
        ("sweep", "a str, not a mapping"),
    ],
)
def test_a_tampered_sweep_json_is_named(tmp_path, data, words):
    path = tmp_path / "sweep.json"
    assert validate_sweep_json(data, path) is None
    with pytest.raises(WmmError, match="not the sweep.json of a wmm sweep") as info:
        validate_sweep_json(data, path, strict=True)
    assert str(path) in str(info.value) and words in str(info.value)


def test_the_report_is_written_from_the_records_that_pass(sweep_folder, records, tmp_path):
    """A folder with one good and one tampered record: the report, from the one that
    passes, is written whole."""
    folder = tmp_path / "copy"
    shutil.copytree(sweep_folder, folder)
    (bad_key, bad), (good_key, _) = list(records.items())
    tampered = copy.deepcopy(bad)
    del tampered["method"]
    (folder / "runs" / f"{bad_key}.json").write_text(json.dumps(tampered))
    kept = {
        k: r
        for k, r in read_runs(folder).items()
        if validate_record(r, folder / "runs" / f"{k}.json") is not None
    }
    assert list(kept) == [good_key]
    report = report_module.write_report(folder, kept)
    assert "1 runs: 1 scenes x 1 methods" in report.read_text()


# ------------------------------------------------------------------ property
_values = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)
_TOP = ["key", "scenario", "source", "method", "seed", "grid", "status", "reason", "success"]
_TOP += ["failures", "worker", "measures", "summary"]
_SUMMARY = ["success", "status", "reason", "collisions", "sim_time_s", "joint_limit_violations"]
_SUMMARY += ["min_manipulability_after_transient"]
_edits = st.lists(
    st.tuples(
        st.one_of(
            st.sampled_from(_TOP).map(lambda k: (k,)),
            st.sampled_from(_SUMMARY).map(lambda k: ("summary", k)),
            st.sampled_from(["obstacle_density", "wall_time_s", "platform_path_m"]).map(
                lambda k: ("measures", k)
            ),
        ),
        st.one_of(st.just("delete"), _values),
    ),
    min_size=1,
    max_size=4,
)


@settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(edits=_edits, which=st.integers(0, 1))
def test_a_record_that_passes_is_one_the_report_can_use(sweep_folder, records, edits, which):
    """Any record edited at the fields the resume and the report read (deleted, or any
    JSON value): taken as missing, or one the report's tables are computed from without
    an exception."""
    key, rec = list(records.items())[which]
    bad = copy.deepcopy(rec)
    for where, value in edits:
        holder = bad
        for part in where[:-1]:
            holder = holder.get(part) if isinstance(holder, dict) else None
        if not isinstance(holder, dict):
            continue
        if value == "delete":
            holder.pop(where[-1], None)
        else:
            holder[where[-1]] = value
    got = validate_record(bad, sweep_folder / "runs" / f"{key}.json")
    if got is None:
        return
    assert got is bad
    _report_tables([got, records[list(records)[1 - which]]])
    cause = report_module.failure_cause(got)
    assert cause is None or isinstance(cause, str)
    assert isinstance(got["success"], bool) and isinstance(got["method"], str)
