"""The run's summary: one typed definition of summary.json, documented key for key, read back
whole; a run assembled once (one URDF load shared by the checks, the viewer and the runner)."""

from __future__ import annotations

import dataclasses
import json
import math
import re

import pytest
from helpers import REPO

from wmm.cli import main
from wmm.scenario import RunSummary, build, load_scenario, run_scenario
from wmm.scenario.joint_use import JointUse

FREE = """robot:
  urdf: {urdf}
start:
  platform: [0.0, 0.0]
  arm: [0.0, 0.3, -1.2]
target:
  ee: [2.0, 0.5, 0.6]
"""


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A 1 s run of a free scene (too short to arrive) through the command line."""
    folder = tmp_path_factory.mktemp("summary")
    path = folder / "free.yaml"
    path.write_text(FREE.format(urdf=REPO / "urdf" / "wmm.urdf"))
    out = folder / "r"
    code = main(["run", str(path), "--out", str(out), "--quiet", "--duration", "1.0"])
    return code, out, path


def test_docs_list_exactly_the_summary_keys():
    """docs/cli.md's summary.json item names every key of RunSummary and no other."""
    doc = (REPO / "docs" / "cli.md").read_text()
    item = doc[doc.index("* `summary.json`:") : doc.index("`success` is true only")]
    # The plant's own keys follow "`plant`:" (a run on another plant than the reduced model).
    item, plant_part = item.split("`plant`:", 1)
    documented = set(re.findall(r"`([a-z_0-9]+)`", item)) - {"summary.json"}
    # Sub-keys of joint_limit_violations are documented beside it.
    sub = {"unit", "max_excess", "time_outside_s", "max_excess_after_transient"}
    sub |= {f.name for f in dataclasses.fields(JointUse)}  # joint_use's, beside it
    assert documented - sub - {"mujoco"} == set(RunSummary.keys()) - {"plant", "route"}
    assert "max_lateral_slip_m_s" in plant_part  # the plant's keys are listed after it
    assert "`route`: the global route" in plant_part


def test_summary_json_is_the_summary_and_reads_back(short_run):
    code, out, _ = short_run
    assert code == 1  # the run finished without reaching its goal
    data = json.loads((out / "summary.json").read_text())
    # The reduced model (no plant key), guided by a route (the default of planner.guide).
    assert list(data) == [k for k in RunSummary.keys() if k != "plant"]
    assert data["route"]["length_m"] > 0 and data["route"]["events"] == []
    s = RunSummary.from_json(data)
    assert s.success is False and s.goal_reached is False and s.status == "completed"
    assert math.isinf(s.min_clearance_m)  # no obstacles: null in the file, inf in Python
    assert s.sim_time_s == pytest.approx(1.0)
    # Round trip: what is written is what is read (null is the file's spelling of inf).
    again = json.loads(json.dumps(s.to_json()).replace("Infinity", "null"))
    assert again == data


def test_a_summary_of_an_older_version_with_its_kernel_key_reads_back(short_run):
    """summary.json of versions with a compiled stage evaluation held ``kernel``: such a
    file still reads, to the same summary, and a summary written now has no such key."""
    _, out, _ = short_run
    data = json.loads((out / "summary.json").read_text())
    assert "kernel" not in data
    old = RunSummary.from_json({**data, "kernel": "compiled"})
    assert old == RunSummary.from_json(data)


def test_verdict_names_the_result_and_the_folder(short_run):
    _, out, _ = short_run
    s = RunSummary.from_json(json.loads((out / "summary.json").read_text()))
    text = s.verdict(str(out))
    assert text.startswith("FAILED: reached the end of the run at t = 1 s")
    assert "no obstacles" in text and f"results in {out}" in text


def test_a_run_uses_the_assembly_it_is_given(short_run, monkeypatch):
    """The scenario is assembled once: a run given a build loads no URDF again."""
    _, _, path = short_run
    sc = load_scenario(path)
    built = build(sc)
    import wmm.model.robot as robot_module

    def no_second_load(*args, **kwargs):
        raise AssertionError("the URDF was loaded a second time")

    monkeypatch.setattr(robot_module.Robot, "from_urdf", no_second_load)
    outcome = run_scenario(sc, duration=0.05, built=built)
    assert outcome.built is built and outcome.summary.sim_time_s == pytest.approx(0.05)


def test_reactive_qp_method_runs_on_the_same_checks(tmp_path):
    """method: reactive_qp: the baseline through the same runner, summary and files."""
    path = tmp_path / "qp.yaml"
    path.write_text(
        FREE.format(urdf=REPO / "urdf" / "wmm.urdf")
        + "method: reactive_qp\noutputs: {plots: false}\n"
    )
    out = tmp_path / "r"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--duration", "8"]) == 0
    s = RunSummary.from_json(json.loads((out / "summary.json").read_text()))
    assert s.success and s.goal_reached and s.ga_calls == 0 and not s.ga_events
    assert s.final_ee_error_m < 5e-3 and s.start_transient_s == 0.0
    assert all(math.isnan(x) for x in s.target_platform_m)  # null: no platform target


def test_ga_disabled_without_a_platform_target_places_it_once(tmp_path):
    """ga.enabled: false and no target.platform: the GA places the platform at the target
    before the run (one call) and never runs during the motion."""
    path = tmp_path / "noga.yaml"
    path.write_text(FREE.format(urdf=REPO / "urdf" / "wmm.urdf") + "ga: {enabled: false}\n")
    outcome = run_scenario(load_scenario(path), duration=1.0)
    assert outcome.summary.ga_calls == 1 and outcome.summary.ga_events == ()
    assert outcome.target_ga is not None and outcome.target_ga.success
