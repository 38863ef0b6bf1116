"""Every script of examples/ runs, as a user runs it, and prints what it says it does
(pymoo's tests/test_examples.py habit). Short durations keep each run to seconds."""

from __future__ import annotations

import csv
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = sorted(p.name for p in (REPO / "examples").glob("*.py"))


def _run(script: str, *args: str, cwd: Path, expect: int = 0) -> str:
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.run(
        [sys.executable, str(REPO / "examples" / script), *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == expect, (proc.returncode, proc.stdout, proc.stderr[-3000:])
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    return proc.stdout


def test_every_example_is_tested():
    tested = {"run_scenario.py", "own_urdf.py", "obstacle_field.py", "sweep.py", "plot_results.py"}
    assert set(EXAMPLES) == tested, "a script of examples/ has no test here"


def test_run_scenario(tmp_path):
    out = _run("run_scenario.py", "--duration", "10", "--out", "r", cwd=tmp_path, expect=1)
    assert out.splitlines()[0] == "imece2014: FAILED: reached the end of the run at t = 10 s"
    assert "collisions: 0" in out
    assert re.search(r"GA calls: [1-9]", out), out  # the target placement at least
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["sim_time_s"] == pytest.approx(10.0)


def test_own_urdf(tmp_path):
    out = _run("own_urdf.py", cwd=tmp_path)
    assert "configuration: 13 coordinates, 12 velocities" in out
    assert "task Jacobian at the neutral posture: (5, 12)" in out
    assert re.search(r"run: success: goal reached at t = \d+\.\d+ s", out), out


def test_obstacle_field(tmp_path):
    out = _run("obstacle_field.py", "--duration", "12", cwd=tmp_path, expect=1)
    assert out.splitlines()[0] == "5 obstacles: Cylinder, Box, Cylinder, Box, Sphere"
    clearance = float(re.search(r"smallest clearance (\S+) m, collisions 0", out).group(1))
    assert clearance > 0.0


def test_sweep(tmp_path):
    out = _run("sweep.py", "--out", "sw", "--count", "2", "--duration", "2", cwd=tmp_path)
    assert out.splitlines()[0] == "4 runs"
    with (tmp_path / "sw" / "runs.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert sorted(r["method"] for r in rows) == ["paper", "paper", "route-ga", "route-ga"]
    assert all(r["run"] == "done" for r in rows), [r["error"] for r in rows]
    assert (tmp_path / "sw" / "report.md").is_file()
    written = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "sw" / "runs").glob("*.json")}
    assert len(written) == 4
    again = _run("sweep.py", "--out", "sw", "--count", "2", "--duration", "2", cwd=tmp_path)
    assert again.splitlines()[1:] == out.splitlines()[1:]
    # the rerun found the folder's runs and ran none of them again
    assert {
        p.name: p.stat().st_mtime_ns for p in (tmp_path / "sw" / "runs").glob("*.json")
    } == written


def test_plot_results(tmp_path):
    out = _run("plot_results.py", "--duration", "5", "--out", "r", cwd=tmp_path)
    assert out.splitlines()[0].startswith("501 samples")
    png = tmp_path / "r" / "errors.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # and on a folder given by name, as after `wmm run`
    again = _run("plot_results.py", "r", cwd=tmp_path)
    assert again.splitlines()[0] == out.splitlines()[0]
