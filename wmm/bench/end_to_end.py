"""Benchmark of the paper's scenario end to end, against the bare floor of its simulated time.

``wmm run scenarios/imece2014.yaml`` is timed as a user runs it (a fresh Python
process: imports, the GA at the target and at the start, the closed-loop run with
the planner, the post-run checks, the files and the plots). The **bare floor** is
``simulated seconds x 1000 x`` the bare Pinocchio calls of one 1 kHz closed-loop
step (:func:`wmm.bench.control.bare_step`), timed in the same run: what the paper's
motion would cost if the reference integrator's 1 ms step did nothing but its
Pinocchio calls.

Then the same scenario in this process (imports done), once per integrator, split
into its phases: the simulation loop (planner and GA calls during the motion
included), the GA calls, the post-run checks and the files (summary, CSV, plots).

The section runs **on one core**, so that its ratios do not depend on what else the
machine runs: this process (each of its threads), and so the ``wmm run`` it starts, is bound
to the lowest core it may use for the section (Linux's CPU affinity; elsewhere it runs
unbound and the row says so).

The scenario file is the source checkout's (``scenarios/`` next to the package);
an installed wheel has none and the section says so.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import IO, TYPE_CHECKING, cast

from ..model import Robot
from .control import bare_step, tracking_start
from .timing import BenchResult, time_call

if TYPE_CHECKING:
    from ..sim.trajectory import Trajectory

__all__ = ["PAPER_SCENARIO", "bench_end_to_end", "on_one_core", "paper_scenario", "stale_bytecode"]

#: The paper's scenario in a source checkout.
#: The name of the paper's scenario file the section writes and runs (:func:`paper_scenario`).
PAPER_SCENARIO = "imece2014.yaml"


def paper_scenario(folder: Path) -> Path:
    """Write the paper's scenario, as wmm ships it, into ``folder`` with its robot's URDF as
    an absolute path; return the file. The shipped file names the URDF relative to the
    repository's ``scenarios/``, which an installed wheel does not have: so the section
    runs the same scenario from a wheel as from a source checkout."""
    import yaml

    from ..resources import paper_scenario_text, paper_urdf

    data = yaml.safe_load(paper_scenario_text())
    data["robot"]["urdf"] = str(paper_urdf())
    path = Path(folder) / PAPER_SCENARIO
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _threads() -> list[int]:
    """The ids of this process's threads (Linux: ``/proc/self/task``), or ``[0]``: this one."""
    try:
        return [int(t) for t in os.listdir("/proc/self/task")]
    except (OSError, ValueError):
        return [0]


@contextlib.contextmanager
def on_one_core():
    """This process, and the processes it starts, bound to one core within the block (the
    lowest it may use): each of its threads (OpenBLAS's pool too: Linux's affinity is a
    thread's), and the threads and processes started meanwhile, which inherit it. Yields
    the core, or ``None`` where the affinity cannot be set (then nothing changes). Each
    thread's affinity before is restored after."""
    get = getattr(os, "sched_getaffinity", None)
    before: dict[int, set[int]] = {}
    core = None
    if get is not None:
        try:
            before = {tid: get(tid) for tid in _threads()}
            core = min(get(0))
            for tid in before:
                os.sched_setaffinity(tid, {core})
        except OSError:
            core = None
    try:
        yield core
    finally:
        for tid, cpus in before.items():
            try:
                os.sched_setaffinity(tid, cpus)
            except OSError:  # a thread that has ended meanwhile
                pass


def stale_bytecode(root: Path | None = None) -> list[str]:
    """wmm's modules (or those under ``root``) whose cached bytecode (``__pycache__``) is missing or older than the
    source: each ``wmm run`` compiles them again when Python may not write the cache
    (``PYTHONDONTWRITEBYTECODE``, a read-only install), 0.07 s for 14 modules on the
    development machine. A fresh ``pip install`` compiles every module."""
    import importlib.util

    root = Path(__file__).resolve().parents[1] if root is None else Path(root)
    stale = []
    for src in sorted(root.rglob("*.py")):
        try:
            with open(importlib.util.cache_from_source(str(src)), "rb") as f:
                header = f.read(16)
            st = src.stat()
        except (OSError, ValueError, NotImplementedError):
            stale.append(str(src.relative_to(root.parent)))
            continue
        # PEP 552: magic, flags, then (flags == 0) the source's mtime and size, 4 bytes each
        flags = int.from_bytes(header[4:8], "little")
        ok = header[:4] == importlib.util.MAGIC_NUMBER and (
            flags != 0
            or (
                int.from_bytes(header[8:12], "little") == int(st.st_mtime) & 0xFFFFFFFF
                and int.from_bytes(header[12:16], "little") == st.st_size & 0xFFFFFFFF
            )
        )
        if not ok:
            stale.append(str(src.relative_to(root.parent)))
    return stale


def _time_cli(scenario: Path, out: str, env: dict[str, str] | None = None):
    """``wmm run`` of the paper's scenario in a fresh process: (wall [s], CPU [s] of the
    process and its children, the finished process, the time [s] at which the verdict's
    first line reached stdout, or None: ``wmm run`` prints it before it writes the files and
    draws the figures)."""
    cmd = [sys.executable, "-m", "wmm", "run", str(scenario), "--quiet", "--out", out]
    with tempfile.TemporaryFile("w+") as err:  # a file: a full stderr pipe would block it
        t0 = time.perf_counter()
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        child = subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            env=None if env is None else {**os.environ, **env},
        )
        stdout = cast(IO[str], child.stdout)  # stdout=PIPE: never None
        try:
            first = stdout.readline()
            verdict = time.perf_counter() - t0 if first else None
            rest = stdout.read()
        except BaseException:  # a Ctrl-C of the bench: the child ends with it
            child.kill()
            child.wait()
            raise
        finally:
            stdout.close()
        code = child.wait()
        wall = time.perf_counter() - t0
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        err.seek(0)
        proc = subprocess.CompletedProcess(cmd, code, first + rest, err.read())
    return wall, (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime), proc, verdict


def _bytecode_note() -> str:
    """A word in the row when the run compiled wmm's modules (stale bytecode, not rewritten)."""
    if not sys.flags.dont_write_bytecode:
        return ""
    stale = stale_bytecode()
    if not stale:
        return ""
    return (
        f"{len(stale)} wmm modules compiled at every start (stale bytecode; "
        "PYTHONDONTWRITEBYTECODE is set: python -m compileall on wmm's folder mends it); "
    )


def bench_end_to_end(robot: Robot, quick: bool = False) -> list[BenchResult]:
    """The paper's scenario, end to end and by phase, against its bare floor (the paper's
    robot only: for another robot, no rows)."""
    if robot.name != "wmm":  # the paper's robot (urdf/wmm.urdf)
        return []
    with on_one_core() as core:
        rows = _bench(robot, quick, core)
    return rows


def _bench(robot: Robot, quick: bool, core: int | None) -> list[BenchResult]:
    import numpy as np

    from ..results import save_outcome
    from ..scenario import load_scenario, run_scenario

    q0 = tracking_start(robot)
    bare = bare_step(robot, q0, 0.1 * np.random.default_rng(0).normal(size=robot.nv))
    number, repeat = (200, 3) if quick else (1000, 5)
    # The bare step is timed before the runs and after each (the minimum: on a shared machine
    # the load changes while the scenario runs).
    step = time_call(bare, number, repeat)
    rows: list[BenchResult] = []
    with tempfile.TemporaryDirectory(prefix="wmm-bench-") as tmp:
        # ---- wmm run, as a user runs it
        scenario = paper_scenario(Path(tmp))
        wall, cli_cpu, proc, verdict = _time_cli(scenario, f"{tmp}/cli")
        sc = load_scenario(scenario)
        if proc.returncode != 0:
            return [
                BenchResult(
                    "end-to-end",
                    robot.name,
                    "wmm run, paper's scenario",
                    wall,
                    "s",
                    note=f"failed (exit {proc.returncode}): {proc.stdout.strip()[-200:]}",
                )
            ]
        # ---- in this process, by integrator and phase
        # (trajectory, run [s], save [s], GA [s], target GA [s], run CPU [s], save CPU [s])
        phases: dict[str, tuple[Trajectory, float, float, float, float, float, float]] = {}
        for label in ("adaptive",) if quick else ("adaptive", "reference"):
            s = dataclasses.replace(
                sc, simulation=dataclasses.replace(sc.simulation, integrator=label)
            )
            t0, p0 = time.perf_counter(), time.process_time()
            outcome = run_scenario(s)
            t1, p1 = time.perf_counter(), time.process_time()
            save_outcome(outcome, Path(tmp) / "in-process" / str(len(phases)))
            t2, p2 = time.perf_counter(), time.process_time()
            traj = outcome.trajectory
            ga = sum(e.wall_time for e in outcome.planner.ga_events)
            target_ga = 0.0 if outcome.target_ga is None else outcome.target_ga.wall_time
            phases[label] = (traj, t1 - t0, t2 - t1, ga, target_ga, p1 - p0, p2 - p1)
            step = min(step, time_call(bare, number, repeat))
            if label == "adaptive":
                outcome_reason = outcome.summary.reason.split(":")[0]
    traj = phases["adaptive"][0]
    sim_s = float(traj.t[-1])
    floor = sim_s * 1000.0 * step
    rows.append(
        BenchResult(
            "end-to-end",
            robot.name,
            "wmm run, paper's scenario",
            wall,
            "s",
            floor,
            wall / floor,
            f"{sim_s:.2f} s simulated ({outcome_reason}), {sim_s / wall:.2g}x real time; "
            f"bare floor = {sim_s:.2f} s x 1000 x {step * 1e6:.1f} us (the bare 1 kHz step, "
            "timed before and after the runs: the least); "
            f"fresh process: imports, GA, run, checks, files, plots; CPU {cli_cpu:.1f} s; "
            + _bytecode_note()
            + (
                "not bound to one core (no CPU affinity here)"
                if core is None
                else f"on core {core}"
            ),
        )
    )
    if verdict is not None:
        rows.append(
            BenchResult(
                "end-to-end",
                robot.name,
                "  wmm run to its verdict",
                verdict,
                "s",
                floor,
                verdict / floor,
                "the same process, until the verdict's first line reached stdout: before the "
                "files and figures",
            )
        )
    for integrator, (tr, run_wall, files_wall, ga, target_ga, run_cpu, files_cpu) in phases.items():
        sim_loop = tr.wall_time
        rows += [
            BenchResult(
                "end-to-end",
                robot.name,
                f"run + files, {integrator}",
                run_wall + files_wall,
                "s",
                floor,
                (run_wall + files_wall) / floor,
                f"in-process (imports done); CPU {run_cpu + files_cpu:.1f} s (wall time counts "
                "the other processes' load; CPU time less so)",
            ),
            BenchResult(
                "end-to-end",
                robot.name,
                f"  simulation loop, {integrator}",
                sim_loop,
                "s",
                floor,
                sim_loop / floor,
                f"planner and {ga:.2f} s of GA during the motion included; "
                + (
                    ", ".join(f"{k} {v}" for k, v in tr.extras.items() if k != "integrator")
                    if integrator.startswith("adaptive")
                    else f"{tr.steps} RK4 steps of 1 ms, 4 model evaluations each"
                ),
            ),
            BenchResult(
                "end-to-end",
                robot.name,
                f"  GA at the target + checks, {integrator}",
                run_wall - sim_loop,
                "s",
                note=f"GA at the target {target_ga:.2f} s; the rest: build, clearances at every sample",
            ),
            BenchResult(
                "end-to-end",
                robot.name,
                f"  files and plots, {integrator}",
                files_wall,
                "s",
                note=f"summary.json, trajectory.csv, the PNG plots; CPU {files_cpu:.1f} s",
            ),
        ]
    return rows
