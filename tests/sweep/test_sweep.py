"""`wmm sweep` (issue 14): a sweep file validated as strictly as a scenario, runs on local
workers or a real Dask cluster with the same results, nothing lost or run twice when a
worker dies or the user presses Ctrl-C, and the report from the run records alone."""

from __future__ import annotations

import csv
import json
import os
import signal
import time
from pathlib import Path

import pytest
from helpers import REPO, free_scenario_text, spawn_wmm

from wmm.cli import EXIT_BAD_INPUT, EXIT_OK, main
from wmm.sweep import load_sweep, read_runs, wilson_interval

#: The GA's wall-clock budget out of reach: the runs compared bit for bit (local against
#: Dask) must not depend on how loaded the machine is.
FREE = free_scenario_text(extra="outputs: {plots: false}\nga: {time_budget: 3600.0}\n")

SWEEP = """name: tiny
scenarios:
  - free.yaml
methods:
  paper: {{}}
  qp: {{method: reactive_qp}}
seeds: [0, 1]
overrides: {{simulation: {{duration: {duration}}}}}
"""

#: runs.csv columns that measure the machine, not the run.
MACHINE = {"wall_time_s", "real_time_factor", "measure_wall_time_s"}


def make_sweep(folder: Path, duration: float = 0.5) -> Path:
    (folder / "free.yaml").write_text(FREE)
    spec = folder / "sweep.yaml"
    spec.write_text(SWEEP.format(duration=duration))
    return spec


def csv_without_machine_values(path: Path) -> list[dict]:
    with path.open() as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        for k in MACHINE:
            row.pop(k, None)
        for k in ("ga_events", "target_ga"):  # their wall times
            if row.get(k):
                row[k] = json.dumps(_drop_wall(json.loads(row[k])), sort_keys=True)
    return sorted(rows, key=lambda r: r["key"])


def _drop_wall(v):
    if isinstance(v, dict):
        return {k: _drop_wall(x) for k, x in v.items() if k != "wall_time_s"}
    if isinstance(v, list):
        return [_drop_wall(x) for x in v]
    return v


def test_wilson_interval():
    lo, hi = wilson_interval(198, 200)  # 99 %: the interval is asymmetric below 1
    assert 0.964 < lo < 0.965 and 0.997 < hi < 0.998
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert wilson_interval(10, 10)[0] == pytest.approx(0.7225, abs=1e-4)  # 10 of 10 is not 100 %


def test_local_and_dask_cluster_give_the_same_runs(tmp_path):
    """A 4-run sweep on two local workers, then on a real LocalCluster (a scheduler and two
    worker processes): the same runs.csv, wall times aside."""
    distributed = pytest.importorskip("distributed")
    spec = make_sweep(tmp_path)
    local = tmp_path / "local"
    assert main(["sweep", str(spec), "--out", str(local), "--workers", "2", "--quiet"]) == EXIT_OK
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        remote = tmp_path / "remote"
        code = main(
            [
                "sweep",
                str(spec),
                "--out",
                str(remote),
                "--cluster",
                cluster.scheduler_address,
                "--quiet",
            ]
        )
    assert code == EXIT_OK
    a, b = (
        csv_without_machine_values(local / "runs.csv"),
        csv_without_machine_values(remote / "runs.csv"),
    )
    assert len(a) == 4 and a == b
    assert {r["method"] for r in a} == {"paper", "qp"} and {r["seed"] for r in a} == {"0", "1"}
    assert all(r["run"] == "done" for r in a)
    report = (local / "report.md").read_text()
    assert "| wmm | `paper` | 2 |" in report and "| wmm | `qp` | 2 |" in report
    assert "95 % interval" in report


def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d.name))
    return out


def _wait_for_runs(folder: Path, n: int, proc, timeout: float = 240.0) -> None:
    deadline = time.monotonic() + timeout
    while len(list((folder / "runs").glob("*.json"))) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the sweep did not get going"
        time.sleep(0.1)


def test_a_killed_worker_loses_nothing_and_runs_nothing_twice(tmp_path):
    spec = make_sweep(tmp_path, duration=3.0)
    out = tmp_path / "out"
    proc, _ = spawn_wmm(["sweep", spec, "--out", out, "--workers", "2", "--quiet"], cwd=tmp_path)
    _wait_for_runs(out, 1, proc)
    workers = _children(proc.pid)
    assert workers, "no worker processes"
    os.kill(workers[0], signal.SIGKILL)  # the out-of-memory killer, say
    proc.communicate(timeout=600)
    assert proc.returncode == 0
    runs = read_runs(out)
    assert len(runs) == 4 and all(r["status"] == "done" for r in runs.values())
    died = [r for r in runs.values() if r["failures"]]
    assert len(died) <= 1  # the run its worker held, if it held one, was run once more
    assert all("worker process died (SIGKILL)" in r["failures"][0]["reason"] for r in died)
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == EXIT_OK
    after = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    assert after == before  # nothing run again


def test_ctrl_c_keeps_the_finished_runs_and_the_rerun_completes(tmp_path):
    spec = make_sweep(tmp_path, duration=3.0)
    out = tmp_path / "out"
    proc, _ = spawn_wmm(["sweep", spec, "--out", out, "--workers", "1", "--quiet"], cwd=tmp_path)
    _wait_for_runs(out, 1, proc)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == -signal.SIGINT and stderr.endswith("wmm: interrupted\n"), stderr
    kept = {p.name: p.read_bytes() for p in (out / "runs").iterdir()}
    assert 1 <= len(kept) < 4
    assert not [p for p in tmp_path.rglob("*.tmp")]  # nothing half-written
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == EXIT_OK
    runs = {p.name: p.read_bytes() for p in (out / "runs").iterdir()}
    assert len(runs) == 4 and all(runs[k] == v for k, v in kept.items())
    assert all(not r["failures"] for r in read_runs(out).values())


def test_report_is_rebuilt_from_the_runs_alone(tmp_path):
    spec = make_sweep(tmp_path, duration=0.3)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"]) == EXIT_OK
    first = (out / "runs.csv").read_text()
    for name in ("runs.csv", "report.md"):
        (out / name).unlink()
    assert main(["sweep", "--report", str(out)]) == EXIT_OK
    assert (out / "runs.csv").read_text() == first and (out / "report.md").is_file()


def test_report_pairs_the_two_methods_scene_by_scene(tmp_path):
    """A sweep of two methods on two scenes (one scenario, two seeds): report.md holds the
    headline table first, then the exact McNemar test of the two methods and, per
    measure, the Wilcoxon signed-rank test with the median paired difference; every plot
    of REPORT_FILES is written."""
    from wmm.sweep import REPORT_FILES, paired

    spec = make_sweep(tmp_path, duration=0.3)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"]) == EXIT_OK
    report = (out / "report.md").read_text()
    lines = report.splitlines()
    first_table = next(ln for ln in lines if ln.startswith("| "))
    assert first_table.startswith("| robot | method | runs | success | 95 % interval |")
    with (out / "runs.csv").open() as f:
        rows = list(csv.DictReader(f))
    s = paired.paired_tests(rows, "paper", "qp").success
    assert s.pairs == 2
    mcnemar = "| `paper` | `qp` | 2 | " + f"{s.a_only} | {s.b_only} | {s.both} | {s.neither} | "
    assert any(ln.startswith(mcnemar) for ln in lines), report
    assert lines.index("### Success") < lines.index("### Measures")
    wilcoxon = [ln for ln in lines if ln.startswith("| `paper` | `qp` | ") and " [" in ln]
    labels = {paired.MEASURES[m].label for m in paired.DEFAULT_MEASURES}
    assert {ln.split(" | ")[2] for ln in wilcoxon} == labels, report
    assert "median B - A | 95 % interval | Wilcoxon p |" in report
    assert "| 10 % | 50 % | 90 % |" in report  # the quantiles
    for name in REPORT_FILES:
        assert (out / name).is_file(), name
    assert (out / "cdf_min_manipulability_after_transient.png").read_bytes()[:4] == b"\x89PNG"


def test_an_edited_scenario_is_a_new_run(tmp_path):
    spec = make_sweep(tmp_path)
    keys = {r.key for r in load_sweep(spec).runs}
    free = tmp_path / "free.yaml"
    free.write_text(free.read_text().replace("ee: [2.0, 0.5, 0.6]", "ee: [2.0, 0.6, 0.6]"))
    again = {r.key for r in load_sweep(spec).runs}
    assert len(keys) == len(again) == 4 and not keys & again


@pytest.mark.parametrize(
    "text, where",
    [
        (
            "scenarios: [free.yaml]\nmethod: {}\n",
            ":2: method: unknown key 'method' (did you mean 'methods'?)",
        ),
        ("scenarios: []\n", ":1: scenarios:"),
        ("scenarios: [nope.yaml]\n", ":1: scenarios[0]: scenario file not found"),
        ("scenarios: [free.yaml]\nseeds: [-1]\n", ":2: seeds[0]:"),
        (
            "scenarios: [free.yaml]\nmethods:\n  fast:\n    planner: {rate: -5}\n",
            ":4: methods.fast.planner.rate:",
        ),
        (
            "scenarios: [free.yaml]\nmethods:\n  bad:\n    planner: {guid: none}\n",
            ":4: methods.bad.planner.guid: unknown key",
        ),
        (
            "scenarios: [free.yaml]\ngrid:\n  potential.rho_0: [0.5, -1]\n",
            ":3: grid.potential.rho_0:",
        ),
    ],
)
def test_a_bad_sweep_file_names_its_line_and_key(tmp_path, capsys, text, where):
    make_sweep(tmp_path)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o"), "--quiet"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert f"bad.yaml{where}" in err, err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("name", sorted(path.name for path in (REPO / "benchmarks").glob("*.yaml")))
def test_the_shipped_sweep_files_resolve(name, tmp_path):
    """benchmarks/*.yaml load and resolve, their scene counts cut to one scene per block (a
    method name that cannot name a folder, say 'route+ga', is refused at load time: it once
    was, only when the sweep was started)."""
    import re

    text = (REPO / "benchmarks" / name).read_text()
    small = tmp_path / name
    small.write_text(re.sub(r"count: \d+", "count: 1", text))
    spec = load_sweep(small)
    methods = {r.method for r in spec.runs}
    assert "route-ga" in methods  # the defaults, beside other methods or alone
    blocks = text.count("- generate:")
    assert len(spec.runs) == blocks * len(methods) == len({r.key for r in spec.runs})


@pytest.mark.parametrize(
    ("reason", "cause"),
    [
        ("planner stalled (no progress) at t = 40.94 s: end-effector at ...", "stall: no progress"),
        (
            "reactive QP stalled (no progress) at t = 24.90 s: end-effector ...",
            "stall: no progress",
        ),
        ("planner stalled (local minimum) at t = 3 s", "stall: local minimum"),
        ("goal reached at t = 61.36 s: ...; joint_2 beyond their URDF limits", "joint limit"),
    ],
)
def test_failure_causes_are_the_same_for_every_method(reason, cause):
    from wmm.sweep import failure_cause

    rec = {"success": False, "status": "done", "reason": reason, "failures": []}
    assert failure_cause(rec) == cause
    assert failure_cause({**rec, "success": True}) is None


def test_a_workers_warnings_are_shown_once_above_the_bar(tmp_path):
    """TIAGo's URDF has two antenna inertias no rigid body can have (wmm.model.urdf_info
    warns once per process). A sweep of TIAGo scenes on two workers, generated on two
    processes, shows each warning once, on a line of its own: the workers return what they
    log (wmm.logrelay) and the sweep logs it above its progress bar."""
    import subprocess
    import sys

    spec = tmp_path / "tiago.yaml"
    spec.write_text(
        "name: tiago-warnings\n"
        "scenarios:\n  - generate: {count: 2, seed: 20261216, robot: tiago}\n"
        "methods:\n  paper: {planner: {guide: none}}\n"
        "overrides: {simulation: {duration: 0.2}}\n"
    )
    proc = subprocess.run(
        [sys.executable, "-m", "wmm", "sweep", str(spec), "--out", str(tmp_path / "out"),
         "--workers", "2"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode == EXIT_OK, proc.stderr
    lines = proc.stderr.splitlines()
    for link in ("base_antenna_left_link", "base_antenna_right_link"):
        said = [ln for ln in lines if f"link '{link}' has an inertia" in ln]
        assert len(said) == 1, proc.stderr
        assert said[0].startswith("WARNING wmm.model.urdf_info: "), said  # not after the bar
    assert "2 runs, " in proc.stdout
