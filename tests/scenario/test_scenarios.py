"""Scenario files: every shipped scenario validates and runs; bad files get their message and
exit code 2; results are written all or nothing; the paper's scenario meets its criteria."""

from __future__ import annotations

import csv
import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import REPO, TESTS, free_scenario_text
from shipped import RUNS, SCENARIOS

from wmm.cli import EXIT_BAD_INPUT, EXIT_OK, main
from wmm.results import PLOT_FILES

BAD = TESTS / "bad_scenarios"

#: file -> (key as printed, words of the message)
BAD_CASES = {
    "01_unknown_top_key.yaml": (
        ":3: obstacle:",
        "unknown key 'obstacle' (did you mean 'obstacles'?)",
    ),
    "02_unknown_nested_key.yaml": (":9: potential.rho0:", "did you mean 'rho_0'?"),
    "03_wrong_type.yaml": (":10: obstacles[1].radius:", "must be a number, got a string ('two')"),
    "04_out_of_range.yaml": (
        ":9: potential.rho_0:",
        "must be a finite number >= 0.001 and <= 1000 [m], got -1.0",
    ),
    "05_missing_urdf.yaml": (":2: robot.urdf:", "URDF file not found"),
    "06_start_inside_obstacle.yaml": (":3: start:", "the robot starts inside obstacles[0]"),
    "07_target_too_high.yaml": (":7: target.ee:", "z = 3 m is out of reach"),
    "08_target_inside_obstacle.yaml": (":7: target.ee:", "is inside obstacles[0]"),
    "09_not_yaml.yaml": (":4:", "not valid YAML"),
    "10_not_a_mapping.yaml": ("10_not_a_mapping.yaml:", "must hold a mapping of sections"),
    "11_missing_target.yaml": (": target:", "missing required key 'target'"),
    "12_arm_and_ee.yaml": (":3: start:", "give exactly one of 'arm'"),
    "13_arm_wrong_length.yaml": (
        ":5: start.arm:",
        "must have 3 entries, one per arm joint (joint_1, joint_2, joint_3)",
    ),
    "14_arm_outside_limits.yaml": (
        ":5: start.arm[1]:",
        "outside the limits [-1.5708, 1.5708] of joint_2",
    ),
    "15_unknown_obstacle_type.yaml": (
        ":9: obstacles[0].type:",
        "must be one of cylinder, sphere, box, mesh, got 'cone'",
    ),
    "16_control_rate.yaml": (":10: simulation.control_rate:", "must divide 1/dt"),
    "17_not_an_integer.yaml": (":9: ga.pop_size:", "must be an integer"),
    "18_ee_frame.yaml": (
        ":3: robot.ee_frame:",
        "end-effector frame 'hand' not found; the likeliest are",
    ),
    "19_vector_length.yaml": (":7: target.ee:", "must have 3 entries, got 2"),
    "20_unsafe_tag.yaml": (":2:", "could not determine a constructor for the tag"),
    "22_box_size.yaml": (
        ":9: obstacles[0].size[1]:",
        "must be a finite number >= 0.001 and <= 10000 [m], got -1.0",
    ),
    "23_mesh_missing.yaml": (":9: obstacles[0].file:", "mesh file not found"),
    "24_empty.yaml": ("24_empty.yaml:", "got nothing (null)"),
    "25_wheels.yaml": (
        ":3: robot.wheels:",
        "wheel joint 'front_wheel' not in the model; joints are:",
    ),
    "26_duplicate_key.yaml": (":10:", "key 'potential' is given twice (first on line 8)"),
    "27_unsafe_name.yaml": (":1: name:", "must be a plain file name"),
    "28_desired_start_inside.yaml": (
        ":10: desired_start.platform:",
        "puts the robot inside obstacles[0]",
    ),
    "29_platform_target_inside.yaml": (":10: target.platform:", "is inside obstacles[0]"),
    "30_target_below_ground.yaml": (":7: target.ee:", "z = -0.2 m is below the ground"),
    "31_duration_below_dt.yaml": (
        ":9: simulation.duration:",
        "0.0001 s is shorter than one step (simulation.dt = 0.001 s)",
    ),
    "32_record_period.yaml": (
        ":9: simulation.record_every:",
        "one sample every 0.5 s; at most 0.1 s",
    ),
    "33_max_task_error.yaml": (
        ":11: simulation.max_task_error:",
        "the task error at the start, 0.5659 m (the desired start minus the start), exceeds 0.01 m",
    ),
    "34_start_below_floor.yaml": (
        ":6: start.arm:",
        "the start posture puts ee_link 0.424 m below the floor (z = 0)",
    ),
}


def test_a_folder_is_not_a_scenario(capsys):
    assert main(["validate", str(BAD)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "is a folder, not a scenario file (it holds 01_" in err and "Traceback" not in err


def test_the_bad_corpus_is_complete():
    files = {p.name for p in BAD.glob("*.yaml")}
    assert files == set(BAD_CASES) and len(files) >= 15


@pytest.mark.parametrize("name", sorted(BAD_CASES))
def test_bad_scenario_message_and_exit_code(name, capsys):
    where, words = BAD_CASES[name]
    assert main(["validate", str(BAD / name)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith(f"wmm: error: {BAD / name}"), err
    assert where in err and words in err, err
    assert "Traceback" not in err and err.count("\n") == 1


def test_bad_scenario_through_a_subprocess_leaves_no_results(tmp_path):
    out = tmp_path / "results"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "wmm",
            "run",
            str(BAD / "06_start_inside_obstacle.yaml"),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == EXIT_BAD_INPUT
    assert "starts inside obstacles[0]" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_out_folder_with_other_files_is_refused_before_running(tmp_path, capsys):
    """A run never deletes files it did not write: --out must be new, empty or earlier results."""
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    code = main(["run", str(REPO / "scenarios" / "imece2014.yaml"), "--out", str(out), "--quiet"])
    assert code == EXIT_BAD_INPUT
    assert "refusing to write into" in capsys.readouterr().err
    assert (out / "thesis.tex").read_text() == "precious"


def test_unwritable_html_is_refused_before_running(tmp_path, capsys):
    code = main(
        [
            "run",
            str(REPO / "scenarios" / "imece2014.yaml"),
            "--out",
            str(tmp_path / "r"),
            "--html",
            str(tmp_path / "no" / "x.html"),
        ]
    )
    assert code == EXIT_BAD_INPUT
    assert "does not exist or is not writable" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("value", ["-1", "nan", "inf", "soon"])
def test_bad_duration(value, capsys):
    assert (
        main(["run", str(REPO / "scenarios" / "imece2014.yaml"), "--duration", value])
        == EXIT_BAD_INPUT
    )
    assert "--duration" in capsys.readouterr().err


def test_missing_scenario_file(tmp_path, capsys):
    assert main(["validate", str(tmp_path / "none.yaml")]) == EXIT_BAD_INPUT
    assert "none.yaml: scenario file not found" in capsys.readouterr().err


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_validate(path, capsys):
    assert main(["validate", str(path)]) == EXIT_OK
    assert ": ok (" in capsys.readouterr().out


@pytest.fixture(scope="module")
def runs():
    """Each shipped scenario, run once through the command line (``python -m wmm run``), in
    the background since the suite's collection (tests/shipped.py); the paper's with
    ``simulation: {integrator: reference}`` (the digest test checks it against the stored
    results, which are that integrator's; the accuracy guard, ``-m slow``, runs it with the
    default integrator too), the others with the default integrator."""
    return RUNS.results()


def _skip_without_the_plant(path: Path) -> None:
    """A scenario on the MuJoCo plant needs the optional mujoco package."""
    import yaml

    plant = (yaml.safe_load(path.read_text()).get("simulation") or {}).get("plant", "reduced")
    if plant == "mujoco":
        pytest.importorskip(
            "mujoco",
            reason='the scenario runs on MuJoCo, an optional extra: pip install "wmm[mujoco]"',
        )


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_run_and_succeed(runs, path):
    _skip_without_the_plant(path)
    code, d = runs[path.stem]
    summary = json.loads((d / "summary.json").read_text())
    assert code == EXIT_OK, summary["reason"]
    assert summary["success"] and summary["goal_reached"] and summary["collisions"] == 0
    for key in (
        "success",
        "reason",
        "final_ee_error_m",
        "min_clearance_m",
        "collisions",
        "min_manipulability",
        "ga_calls",
        "sim_time_s",
        "wall_time_s",
        "steps",
    ):
        assert key in summary
    # Every key the run writes is documented in docs/cli.md (the summary.json item).
    cli_doc = (REPO / "docs" / "cli.md").read_text()
    item = cli_doc[cli_doc.index("* `summary.json`:") : cli_doc.index("`success` is true only")]
    documented = set(re.findall(r"`([a-z_0-9]+)`", item))
    assert set(summary) <= documented, sorted(set(summary) - documented)
    for name in PLOT_FILES:
        assert (d / name).stat().st_size > 10_000, name
    with (d / "trajectory.csv").open() as f:
        header = next(csv.reader(f))
        rows = sum(1 for _ in f)
    assert (
        header[0] == "t"
        and "q_phi" in header
        and "tau_w_r" in header
        and "Xd_z_e" in header
        and header[-3:] == ["clearance", "ground_clearance", "energy"]
    )
    assert rows == summary["samples"]


def _reference_run(name: str, out: Path) -> Path:
    """The shipped scenario ``name`` run with ``simulation: {integrator: reference}`` (RK4 at
    1 ms, the controller at 1 kHz: the scheme the stored digests were made with), its
    results written to ``out`` as ``wmm run`` writes them."""
    from wmm.results import save_outcome
    from wmm.scenario import load_scenario, run_scenario

    sc = _without_the_ga_clock(load_scenario(REPO / "scenarios" / f"{name}.yaml"))
    sc = dataclasses.replace(
        sc, simulation=dataclasses.replace(sc.simulation, integrator="reference")
    )
    save_outcome(run_scenario(sc), out)
    return out


def _check_digests(name: str, d: Path) -> None:
    from digests import fingerprint, folder_digests

    stored = json.loads((TESTS / "data" / "scenario_digests.json").read_text())
    expected = stored["scenarios"][name]
    if stored["fingerprint"] == fingerprint():
        got = folder_digests(d)
        assert got["summary"] == expected["summary"], f"{name}: summary.json changed"
        assert got["trajectory"] == expected["trajectory"], f"{name}: trajectory.csv changed"
    else:
        s = json.loads((d / "summary.json").read_text())
        n = expected["numbers"]
        assert (s["success"], s["ga_calls"]) == (n["success"], n["ga_calls"]), name
        assert s["sim_time_s"] == pytest.approx(n["sim_time_s"], rel=0.05), name
        assert abs(s["final_ee_error_m"] - n["final_ee_error_m"]) < 2e-3, name
        assert abs(s["min_clearance_m"] - n["min_clearance_m"]) < 0.05, name


@pytest.mark.parametrize(
    "name",
    [
        "imece2014",
        pytest.param("cluttered", marks=pytest.mark.slow),
        pytest.param("tiago", marks=pytest.mark.slow),
    ],
)
def test_shipped_scenarios_reproduce_the_stored_digests(name, runs, tmp_path):
    """Behaviour is preserved: run with ``simulation: {integrator: reference}`` (the scheme of
    the stored results; the default integrator is now ``adaptive``), summary.json
    (machine-dependent values aside) and trajectory.csv are bit-identical to the digests stored
    in tests/data (made before the refactor of issue 10, on the commit they name). The paper's
    scenario is checked in the default run (the ``runs`` fixture runs it so), the other two
    with ``-m slow``. Floating-point results depend on the CPU and the
    numeric libraries (OpenBLAS picks its kernels by CPU; a last-bit difference can change
    which candidate the GA keeps), so on another machine or stack the test compares the run's
    numbers instead: the same success and GA calls, the duration within 5 %, the final
    end-effector error within 2 mm, the smallest clearance within 5 cm."""
    d = runs[name][1] if name == "imece2014" else _reference_run(name, tmp_path / "r")
    _check_digests(name, d)


def _csv_columns(path: Path) -> dict[str, np.ndarray]:
    with path.open() as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


@pytest.mark.slow
def test_paper_scenario_adaptive_matches_the_reference_integrator(runs, tmp_path):
    """The accuracy guard of the adaptive integrator (issue 13), on the paper's scenario run
    both ways: the same stop, goal and GA calls; the final end-effector within 1 mm of the
    reference run's; the tracking error |X_d - X| within 0.5 mm of the reference run's at every
    common sample (measured: 0.33 mm at most, in the start transient, where the zero-order hold
    of the reference integrator lags the continuous control law; 0.10 mm after t = 2 s). The
    energy criterion (a free motion) is tests/sim/test_integrator.py's. Under ``-m slow``: it
    runs the paper's scenario a second time (the ``runs`` fixture runs it with ``reference``).
    The shipped scenarios other than the paper's run with the default integrator in every run
    of the suite."""
    d = tmp_path / "adaptive"
    code = main(["run", str(REPO / "scenarios" / "imece2014.yaml"), "--out", str(d), "--quiet"])
    reference_run = runs["imece2014"][1]
    fast = json.loads((d / "summary.json").read_text())
    ref = json.loads((reference_run / "summary.json").read_text())
    assert code == EXIT_OK
    assert (fast["status"], fast["goal_reached"], fast["ga_calls"]) == (
        ref["status"],
        ref["goal_reached"],
        ref["ga_calls"],
    )
    assert fast["reason"].split(" at t = ")[0] == ref["reason"].split(" at t = ")[0]
    gap = np.linalg.norm(np.subtract(fast["final_ee_position_m"], ref["final_ee_position_m"]))
    assert gap < 1e-3, gap
    a = _csv_columns(d / "trajectory.csv")
    b = _csv_columns(reference_run / "trajectory.csv")
    common, ia, ib = np.intersect1d(np.round(a["t"], 9), np.round(b["t"], 9), return_indices=True)
    assert len(common) >= 0.99 * max(len(a["t"]), len(b["t"]))
    names = ("e_x_e", "e_y_e", "e_z_e", "e_x_c", "e_y_c")
    err_a = np.linalg.norm(np.column_stack([a[n][ia] for n in names]), axis=1)
    err_b = np.linalg.norm(np.column_stack([b[n][ib] for n in names]), axis=1)
    worst = int(np.argmax(np.abs(err_a - err_b)))
    assert abs(err_a[worst] - err_b[worst]) < 5e-4, (common[worst], err_a[worst], err_b[worst])


def test_paper_scenario_reproduction_criteria(runs):
    """Section 5 reproduced: target within 2 cm, no collision, manipulability above the floor
    after the start transient, within the paper's 100 s."""
    _, d = runs["imece2014"]
    s = json.loads((d / "summary.json").read_text())
    assert s["final_ee_error_m"] < 0.02
    assert s["min_clearance_m"] > 0.0 and s["collisions"] == 0
    assert s["start_transient_s"] < 5.0
    assert s["min_manipulability_after_transient"] >= s["manipulability_floor"]
    assert s["sim_time_s"] <= 100.0
    # The start and the target are singular (ERRATA item 5): the GA ran at both.
    assert s["min_manipulability"] < 1e-6
    assert s["ga_calls"] >= 2 and s["target_ga"]["manipulability"] >= 0.08


def test_paper_scenario_on_mujoco_meets_the_criteria(runs):
    """scenarios/imece2014-mujoco.yaml: the same run on MuJoCo's contact dynamics reaches the
    goal, tracks to 1 cm after the start transient, touches nothing, and its wheels barely
    slip once the start error is taken up (docs/reproduction.md has the numbers)."""
    _skip_without_the_plant(REPO / "scenarios" / "imece2014-mujoco.yaml")
    s = json.loads((runs["imece2014-mujoco"][1] / "summary.json").read_text())
    paper = json.loads((runs["imece2014"][1] / "summary.json").read_text())
    assert s["success"] and s["goal_reached"] and s["collisions"] == 0, s["reason"]
    assert s["max_tracking_error_after_transient_m"] <= 0.01
    assert s["final_ee_error_m"] < 0.005 and s["min_clearance_m"] > 0.9
    assert abs(s["sim_time_s"] - paper["sim_time_s"]) < 2.0
    p = s["plant"]
    assert p["name"] == "mujoco" and p["wheel_contact"] == "point"
    assert p["max_lateral_slip_after_transient_m_s"] < 0.01  # [m/s]
    assert p["max_yaw_rate_gap_after_transient_rad_s"] < 0.05  # [rad/s]
    assert p["max_tilt_rad"] < 0.01 and p["max_ee_gap_m"] < 0.002
    assert "plant" not in paper  # the reduced model's summary is as it was


def test_results_are_written_all_or_nothing(tmp_path, monkeypatch):
    """A failure while writing leaves the previous results untouched and no temporary folder."""
    from wmm.results import save as save_module

    out = tmp_path / "res"
    out.mkdir()
    (out / "summary.json").write_text('{"old": true}')  # an earlier results folder
    (out / "scenario.json").write_text("{}")
    (out / ".wmm-results.json").write_text(
        json.dumps({"written_by": "wmm", "files": ["scenario.json", "summary.json"]})
    )

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(save_module, "write_plots", boom)
    code = main(
        [
            "run",
            str(REPO / "scenarios" / "imece2014.yaml"),
            "--out",
            str(out),
            "--quiet",
            "--duration",
            "0.5",
        ]
    )
    assert code == 130
    assert json.loads((out / "summary.json").read_text()) == {"old": True}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]


def test_run_html_and_view_rebuild_the_animation(tmp_path, capsys):
    """--html on run, and 'wmm view DIR' from the results alone, write self-contained pages."""
    from wmm.viz import network_urls

    out, page = tmp_path / "res", tmp_path / "run.html"
    code = main(
        [
            "run",
            str(REPO / "scenarios" / "imece2014.yaml"),
            "--out",
            str(out),
            "--quiet",
            "--duration",
            "2",
            "--html",
            str(page),
        ]
    )
    assert code == 1  # 2 s is too short to arrive: the goal is missed, and said so
    assert "FAILED: reached the end of the run at t = 2 s" in capsys.readouterr().out
    assert page.stat().st_size > 100_000 and not network_urls(page.read_text())
    assert main(["view", str(out)]) == EXIT_OK
    view = out / "view.html"
    assert view.stat().st_size > 100_000 and not network_urls(view.read_text())
    assert f"animation: {view.resolve()}" in capsys.readouterr().out


def test_view_of_a_folder_that_is_not_results(tmp_path, capsys):
    assert main(["view", str(tmp_path)]) == EXIT_BAD_INPUT
    assert "has no scenario.json: is it the --out folder of 'wmm run'?" in capsys.readouterr().err


def test_run_with_live_view(tmp_path, capsys):
    """--view starts a server on 127.0.0.1, animates the run and closes; nothing waits for a browser."""
    out = tmp_path / "res"
    code = main(
        [
            "run",
            str(REPO / "scenarios" / "imece2014.yaml"),
            "--out",
            str(out),
            "--quiet",
            "--duration",
            "0.5",
            "--view",
        ]
    )
    assert code == 1
    err = capsys.readouterr().err
    assert "live view: http://127.0.0.1:" in err
    assert (out / "summary.json").is_file()


def _without_the_ga_clock(sc):
    """``sc`` with the GA's wall-clock budget (5 s, a hundred times a usual call) out of
    reach: results compared bit for bit must not depend on the machine's load."""
    return dataclasses.replace(sc, ga=dataclasses.replace(sc.ga, time_budget=3600.0))


def test_same_scenario_gives_bit_identical_runs():
    """The first 3 s of the paper's scenario (both GA calls, the start transient), twice."""
    from wmm.scenario import load_scenario, run_scenario

    sc = _without_the_ga_clock(load_scenario(REPO / "scenarios" / "imece2014.yaml"))
    a, b = run_scenario(sc, duration=3.0), run_scenario(sc, duration=3.0)
    assert len(a.trajectory.t) > 100
    for name in ("q", "v", "tau", "X_d"):
        assert np.array_equal(getattr(a.trajectory, name), getattr(b.trajectory, name)), name
    assert a.summary.target_ga == dataclasses.replace(
        b.summary.target_ga, wall_time_s=a.summary.target_ga.wall_time_s
    )


@pytest.mark.slow
def test_paper_scenario_is_deterministic_and_converged_in_dt(tmp_path):
    """Two runs are bit-identical; halving dt (and doubling the control rate) changes the
    arrival time by less than 0.5 s and the final end-effector position by less than 5 mm."""
    from wmm.scenario import load_scenario, run_scenario

    sc = load_scenario(REPO / "scenarios" / "imece2014.yaml")
    a, b = run_scenario(sc), run_scenario(sc)
    assert np.array_equal(a.trajectory.q, b.trajectory.q) and np.array_equal(
        a.trajectory.tau, b.trajectory.tau
    )
    fine = dataclasses.replace(
        sc,
        simulation=dataclasses.replace(
            sc.simulation, dt=5e-4, control_rate=2000.0, record_every=20
        ),
    )
    c = run_scenario(fine)
    assert c.summary.success
    assert abs(c.summary.sim_time_s - a.summary.sim_time_s) < 0.5
    assert (
        np.linalg.norm(np.array(c.summary.final_ee_position_m) - a.summary.final_ee_position_m)
        < 5e-3
    )


def _scenario(tmp_path, text, urdf=REPO / "urdf" / "wmm.urdf"):
    path = tmp_path / "s.yaml"
    path.write_text(f"robot:\n  urdf: {urdf}\n" + text)
    return path


def test_a_target_near_the_floor_inside_the_ground_zone_is_refused_then_reached(tmp_path, capsys):
    """z = 0.1 m puts the end-effector sphere 0.06 m above the floor: inside the ground's
    rho_0 of 0.1 m its repulsion would hold the end-effector short, so the run is refused
    before it starts, with the value to use; with that value the target is reached."""
    body = (
        "start:\n  platform: [0.0, 0.0]\n  arm: [0.0, 0.3, -1.2]\n"
        "target:\n  ee: [4.0, 1.0, 0.1]\nsimulation:\n  duration: 40\n"
        "outputs: {plots: false}\n"
    )
    out = tmp_path / "r"
    path = _scenario(tmp_path, body)
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert ":7: target.ee:" in err and "inside potential.ground_rho_0 = 0.1 m" in err, err
    assert "set potential.ground_rho_0 below 0.060" in err and not out.exists()
    path = _scenario(
        tmp_path, body + "potential:\n  ground_rho_0: 5e-2\n"
    )  # also: 5e-2 is a number
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == EXIT_OK
    s = json.loads((out / "summary.json").read_text())
    assert s["success"] and s["final_ee_error_m"] < 0.005 and s["ground_contacts"] == 0
    assert 0.0 < s["min_ground_clearance_m"] < 0.07


def test_continuous_arm_joints_have_no_limits(tmp_path):
    """A continuous joint_1 started at 3.1 rad may turn past pi: not a limit violation
    (the URDF's +-pi are only the range of one turn)."""
    urdf = tmp_path / "wmm_cont.urdf"
    text = (REPO / "urdf" / "wmm.urdf").read_text()
    urdf.write_text(
        text.replace(
            '<joint name="joint_1" type="revolute">', '<joint name="joint_1" type="continuous">'
        )
    )
    body = (
        "start:\n  platform: [0.0, 0.0]\n  arm: [3.1, 0.3, -1.2]\n"
        "target:\n  ee: [4.0, 1.0, 0.3]\nsimulation:\n  duration: 40\n"
        "outputs: {plots: false, csv: true}\n"
    )
    out = tmp_path / "r"
    assert (
        main(["run", str(_scenario(tmp_path, body, urdf)), "--out", str(out), "--quiet"]) == EXIT_OK
    )
    s = json.loads((out / "summary.json").read_text())
    assert s["success"] and s["joint_limit_violations"] == {}, s["reason"]
    with (out / "trajectory.csv").open() as f:
        theta1 = np.array([float(r["q_joint_1"]) for r in csv.DictReader(f)])
    assert theta1.max() > np.pi or theta1.min() < -np.pi  # it did turn past the one-turn range


# ------------------------------------------------------------ edges found by using the CLI

_FREE = free_scenario_text(extra="simulation:\n  record_every: 7\n")


def _free_scenario(folder: Path, name: str = "free.yaml") -> Path:
    path = folder / name
    path.write_text(_FREE)
    return path


def test_no_obstacles_gives_empty_clearance_cells_and_the_final_state_is_a_sample(tmp_path, capsys):
    """docs/cli.md: an empty clearance cell means no obstacles; the last row is the state at
    the end of the run (record_every 7 does not divide the 1.0 s run)."""
    out = tmp_path / "r"
    scenario = _free_scenario(tmp_path)
    code = main(["run", str(scenario), "--out", str(out), "--quiet", "--duration", "1.0"])
    assert code == 1  # too short to arrive
    with (out / "trajectory.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert {r["clearance"] for r in rows} == {""}
    assert float(rows[-1]["t"]) == pytest.approx(1.0, abs=1e-9)
    assert float(rows[-2]["t"]) == pytest.approx(0.994, abs=1e-9)  # every 7 ms before it
    summary = json.loads((out / "summary.json").read_text())
    final = [float(rows[-1][f"X_{c}"]) for c in ("x_e", "y_e", "z_e")]
    assert summary["final_ee_position_m"] == pytest.approx(final, abs=1e-8)
    assert summary["samples"] == len(rows)


def test_a_stopped_run_ends_with_the_stop_state(paper_robot, tmp_path):
    """The goal is checked by the planner between samples: the state it stopped at is the
    last sample whatever record_every."""
    from wmm.scenario import load_scenario, run_scenario

    free = load_scenario(_free_scenario(tmp_path))
    free = dataclasses.replace(
        free, simulation=dataclasses.replace(free.simulation, record_every=97)
    )
    outcome = run_scenario(free)
    traj = outcome.trajectory
    assert outcome.summary.goal_reached, outcome.summary.reason
    assert traj.t[-1] == pytest.approx(outcome.summary.sim_time_s, abs=1e-9)
    assert (traj.t[-1] * 1000) % 97 != 0  # not on the record grid: recorded because it ended
    assert outcome.summary.final_ee_error_m == pytest.approx(
        float(np.linalg.norm(paper_robot.ee_position(traj.q[-1]) - [2.0, 0.5, 0.6])), abs=1e-12
    )


def test_file_name_with_a_space_gives_a_safe_name(tmp_path, capsys):
    scenario = _free_scenario(tmp_path, "my scenario.yaml")
    assert main(["validate", str(scenario)]) == EXIT_OK
    assert "ok (my_scenario:" in capsys.readouterr().out


def test_unwritable_out_is_refused_before_running(tmp_path, capsys):
    """/proc passes a permission check but takes no new folder: refused before the run."""
    code = main(["run", str(_free_scenario(tmp_path)), "--out", "/proc/wmm-results", "--quiet"])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT, err
    assert "cannot write the results into /proc/wmm-results" in err


def test_duration_below_one_step_is_refused(tmp_path, capsys):
    code = main(["run", str(_free_scenario(tmp_path)), "--duration", "0.0001", "--quiet"])
    assert code == EXIT_BAD_INPUT
    assert "--duration 0.0001 s is shorter than one step (simulation.dt = 0.001 s" in (
        capsys.readouterr().err
    )


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "{s}", "--wait"], "--wait needs --view"),
        (["run", "{s}", "--wait", "--open"], "--wait and --open need --view"),
        (["view", "{d}", "--open"], "--open needs --live"),
    ],
)
def test_wait_and_open_need_a_live_view(tmp_path, capsys, argv, message):
    scenario = _free_scenario(tmp_path)
    argv = [a.format(s=scenario, d=tmp_path) for a in argv]
    assert main(argv) == EXIT_BAD_INPUT
    assert message in capsys.readouterr().err


def test_validate_runs_the_target_placement(tmp_path, capsys):
    """A target within the sampled reach, 2 cm outside a cylinder: no placement keeps the
    clearance margin. validate says so (it used to say ok, and run refused it)."""
    path = tmp_path / "near.yaml"
    path.write_text(
        _FREE.replace(
            "target:\n  ee: [2.0, 0.5, 0.6]",
            "obstacles:\n  - {type: cylinder, x: 5.5, y: 10.0, radius: 2.0}\n"
            "target:\n  ee: [5.5, 12.02, 0.7]",
        )
    )
    assert main(["validate", str(path)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "target.ee: [5.5, 12.02, 0.7] is out of reach: the GA at the target" in err


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda text: text[: len(text) // 2], "cells, the header has"),
        (lambda text: text.replace("\n0,", "\nabc,", 1), "'abc' is not a number"),
    ],
    ids=["cut-off", "not-a-number"],
)
def test_view_of_a_damaged_trajectory_names_the_line(tmp_path, capsys, damage, message):
    out = tmp_path / "r"
    main(["run", str(_free_scenario(tmp_path)), "--out", str(out), "--quiet", "--duration", "0.5"])
    csv_path = out / "trajectory.csv"
    csv_path.write_text(damage(csv_path.read_text()))
    capsys.readouterr()
    assert main(["view", str(out)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert f"{csv_path}:" in err and message in err and "internal error" not in err


def test_start_error_with_the_default_bound_points_at_the_desired_start(tmp_path, capsys):
    path = tmp_path / "far.yaml"
    path.write_text(_FREE.replace("target:", "desired_start:\n  ee: [2.5, 1.5, 0.7]\ntarget:"))
    assert main(["validate", str(path)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "far.yaml:6: desired_start: the task error at the start" in err
    assert "exceeds simulation.max_task_error = 2 m (the default)" in err


def test_record_every_default_follows_the_control_rate(tmp_path, capsys):
    """10 at 1 kHz (a sample every 10 ms); at 50 Hz the default is 1, not a refusal."""
    from wmm.scenario import load_scenario

    path = tmp_path / "slow.yaml"
    path.write_text(_FREE.replace("  record_every: 7", "  control_rate: 50\n  dt: 0.002"))
    assert load_scenario(path).simulation.record_every == 1
    assert load_scenario(REPO / "scenarios" / "imece2014.yaml").simulation.record_every == 10
    path.write_text(path.read_text().replace("control_rate: 50", "control_rate: 5"))
    path.write_text(path.read_text().replace("dt: 0.002", "dt: 0.01"))
    assert main(["validate", str(path)]) == EXIT_BAD_INPUT
    assert "simulation.control_rate: 5 Hz is below 10 Hz" in capsys.readouterr().err


@pytest.mark.parametrize("delay", [0.8, 3.0], ids=["during-imports", "while-serving"])
def test_ctrl_c_ends_a_live_replay(tmp_path, delay):
    """'wmm view DIR --live' serves until Ctrl-C: it ends by SIGINT after one line, also when
    the signal lands in the imports (where trimesh swallowed it and the replay served on)."""
    import signal
    import time

    from helpers import spawn_wmm

    out = tmp_path / "r"
    main(["run", str(_free_scenario(tmp_path)), "--out", str(out), "--quiet", "--duration", "0.3"])
    proc, ready = spawn_wmm(["view", out, "--live"])
    time.sleep(max(0.0, ready + delay - time.monotonic()))
    proc.send_signal(signal.SIGINT)
    try:
        stdout, stderr = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("the replay did not end on Ctrl-C")
    assert proc.returncode == -signal.SIGINT, (proc.returncode, stdout, stderr)
    assert stderr == "wmm: interrupted\n", stderr
