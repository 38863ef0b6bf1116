"""The plots drawn in worker processes (wmm.results.plot_workers): the same files byte for
byte as drawn in one process, a failed worker's share drawn by the caller, an error in a
figure raised as without workers, no worker left behind however the run ends, and the
count's environment variable checked."""

from __future__ import annotations

import os
import pickle
import signal
import time
import uuid
from pathlib import Path

import numpy as np
import pytest
import trimesh
from helpers import free_scenario_text, spawn_wmm

from wmm.collision import Box, Cylinder, Mesh, Sphere
from wmm.errors import WmmError
from wmm.results import PLOT_FILES, PlotData, write_plots
from wmm.results import plot_workers as pw


def _data(obstacles, n=120):
    t = np.linspace(0.0, 6.0, n)
    q = np.column_stack([0.3 * t, np.sin(t), 0.1 * t, np.cos(t), 0.3 + 0 * t, -1.2 + 0 * t])
    X = np.column_stack([q[:, 0] + 0.5, q[:, 1], 0.5 + 0 * t, q[:, 0], q[:, 1]])
    return PlotData(
        t,
        q,
        X,
        X + 0.01 * np.sin(t)[:, None],
        0.1 + 0.05 * np.cos(t),
        np.linspace(2.0, 0.3, n),
        ("joint_1", "joint_2", "joint_3"),
        obstacles,
        np.array([3.5, 0.0, 0.5, 3.0, 0.0]),
        phi_d=0.1 * t,
        ga_events=[(1.0, 0.5, 0.2)],
        thresholds={"GA threshold": 0.08, "floor": 0.02},
        rho_0=0.8,
        title="workers",
        ground_clearance=np.full(n, 0.3),
        ground_rho_0=0.1,
    )


@pytest.fixture(scope="module")
def every_kind(tmp_path_factory):
    """Plot data with an obstacle of every kind, a mesh too (its hull travels as vertices)."""
    mesh = tmp_path_factory.mktemp("mesh") / "block.stl"
    trimesh.creation.box(extents=(0.5, 0.3, 0.6)).export(mesh)
    return _data(
        [
            Cylinder(1.0, 1.5, 0.5),
            Sphere((2.0, -1.5, 0.5), 0.4),
            Box((2.5, 1.5, 0.5), (0.6, 0.4, 1.0), 0.3),
            Mesh(str(mesh), position=(-1.2, 1.6, 0.3), yaw=-0.4),
        ]
    )


@pytest.fixture(scope="module")
def alone(tmp_path_factory, every_kind):
    """The figures drawn in this process: name -> bytes."""
    out = tmp_path_factory.mktemp("alone")
    return {p.name: p.read_bytes() for p in write_plots(out, every_kind)}


def _draw(count, tmp_path, data):
    out = tmp_path / f"by{count}"
    out.mkdir()
    with pw.PlotWorkers(count) as workers:
        assert workers.wait_ready(120.0) == count
        workers.submit(out, data)
        paths = workers.collect()
    return out, paths


@pytest.mark.parametrize("count", [1, 3])
def test_workers_draw_the_same_files(tmp_path, every_kind, alone, count):
    out, paths = _draw(count, tmp_path, every_kind)
    assert [p.name for p in paths] == list(PLOT_FILES)
    assert sorted(os.listdir(out)) == sorted(PLOT_FILES)
    for p in paths:
        assert p.read_bytes() == alone[p.name], p.name


def test_plot_data_obstacles_are_plain(every_kind):
    """What travels to a worker: the obstacles' kind and fields, no FCL or trimesh object."""
    kinds = [ob.kind for ob in every_kind.obstacles]
    assert kinds == ["Cylinder", "Sphere", "Box", "Mesh"]
    mesh = every_kind.obstacles[3]
    assert isinstance(mesh.hull.vertices, np.ndarray) and mesh.hull.vertices.shape[1] == 3
    assert (every_kind.obstacles[0].x, every_kind.obstacles[0].radius) == (1.0, 0.5)


def test_an_obstacle_of_another_class_keeps_its_attributes(tmp_path):
    """A caller's own obstacle class (not a dataclass) is drawn as before the plain values:
    by its class name and attributes."""

    class Cylinder:  # a caller's class, of the same name as wmm's
        def __init__(self):
            self.x, self.y, self.radius, self.height, self.z_min = 1.0, 1.5, 0.5, 1.2, 0.0

    d = _data([Cylinder()])
    assert vars(d.obstacles[0]) == {
        "kind": "Cylinder", "x": 1.0, "y": 1.5, "radius": 0.5, "height": 1.2, "z_min": 0.0
    }  # fmt: skip
    assert len(write_plots(tmp_path, d)) == len(PLOT_FILES)


#: Workers that fail, each its own way (``sys.argv[1]``: the reply pipe's descriptor).
_REPLY = "import os, pickle, sys; f = os.fdopen(int(sys.argv[1]), 'wb', 0); f.write(b'R'); "
FAILING = {
    "dies": "import sys; sys.exit(3)",
    "garbage": _REPLY + "sys.stdin.buffer.read(); f.write(b'garbage')",
    "truncated": _REPLY + "sys.stdin.buffer.read(); f.write(pickle.dumps(('ok', ['a']))[:-3])",
    "too-few-paths": _REPLY + "sys.stdin.buffer.read(); pickle.dump(('ok', []), f)",
    "not-a-tuple": _REPLY + "sys.stdin.buffer.read(); pickle.dump(42, f)",
    "stalls-after-the-job": _REPLY + "import time; sys.stdin.buffer.read(); time.sleep(3600)",
    "takes-no-job": "import time; time.sleep(3600)",
}


@pytest.mark.parametrize("how", FAILING)
def test_a_failed_worker_s_share_is_drawn_here(tmp_path, monkeypatch, every_kind, alone, how):
    """Whatever way a worker fails (the two that stall, after REPLY_TIMEOUT, here 2 s), its
    figures are drawn here, the same bytes, and it has been ended."""
    monkeypatch.setattr(pw, "_program", lambda: FAILING[how])
    monkeypatch.setattr(pw, "REPLY_TIMEOUT", 2.0)
    monkeypatch.setattr(pw, "READY_TIMEOUT", 1.0)
    big = _data(every_kind.obstacles, n=20_000)  # a job larger than a pipe's buffer
    assert len(pickle.dumps(big)) > 1_000_000
    with pw.PlotWorkers(2) as workers:
        workers.wait_ready(2.0 if how in ("dies", "takes-no-job") else 60.0)
        procs = [w.proc for w in workers._workers]
        workers.submit(tmp_path, big if "job" in how else every_kind)
        paths = workers.collect()
    assert [p.name for p in paths] == list(PLOT_FILES)
    assert all(p.returncode is not None for p in procs)
    if "job" not in how:
        for p in paths:
            assert p.read_bytes() == alone[p.name], p.name


def test_a_worker_imports_what_the_caller_would(tmp_path, monkeypatch, every_kind, alone):
    """Started in a folder with a module that shadows the standard library's, and with a
    sitecustomize that prints at start-up: the worker imports from the caller's sys.path,
    what it prints goes to stderr, not into its reply."""
    (tmp_path / "random.py").write_text(f"open({str(tmp_path / 'shadowed')!r}, 'w').close()\n")
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text("print('Loaded site customisations')\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("PYTHONPATH", str(site))
    out = tmp_path / "out"
    out.mkdir()
    with pw.PlotWorkers(1) as workers:
        assert workers.wait_ready(120.0) == 1
        workers.submit(out, every_kind)
        assert workers._shares[0][0] is not None  # sent to the worker
        reply = pw._reply(workers._shares[0][0], len(PLOT_FILES), workers._deadline)
    assert reply is not None and [p.name for p in reply] == list(PLOT_FILES)
    assert not (tmp_path / "shadowed").exists()
    for p in reply:
        assert p.read_bytes() == alone[p.name], p.name


def test_an_error_in_a_figure_is_raised_here(tmp_path, every_kind):
    """A figure that cannot be drawn fails the worker; the caller draws it again and raises
    what write_plots raises in one process."""
    bad = _data([])
    bad.q = bad.q[:, :4]  # two arm joints missing: Fig. 3 indexes past the columns
    with pytest.raises(IndexError) as alone:
        write_plots(tmp_path, bad, PLOT_FILES[:1])
    with pw.PlotWorkers(1) as workers:
        assert workers.wait_ready(120.0) == 1
        workers.submit(tmp_path, bad)
        with pytest.raises(IndexError) as drawn:
            workers.collect()
    assert str(drawn.value) == str(alone.value)


def test_close_before_submit_ends_the_workers():
    workers = pw.PlotWorkers(2)
    workers.wait_ready(120.0)
    workers._start_one()  # a third, still importing
    procs = [w.proc for w in workers._workers]
    assert len(procs) == 3
    workers.close()
    assert all(p.poll() is not None for p in procs)
    workers.close()  # twice is harmless


def test_a_ctrl_c_while_starting_ends_the_workers_started(monkeypatch):
    """With the program's Ctrl-C latch (wmm.interrupt), a Ctrl-C while a worker is made is
    held and raised once the worker is kept, then every worker started is ended: none is
    left to finish its imports alone. (Blocking SIGINT in the main thread is not enough:
    OpenBLAS's threads take it, and Python raises it in the main thread anyway.)"""
    from wmm.interrupt import latch

    started = []
    popen = pw.subprocess.Popen

    def popen_then_ctrl_c(*args, **kwargs):
        proc = popen(*args, **kwargs)
        started.append(proc)
        if len(started) == 2:
            signal.raise_signal(signal.SIGINT)  # held: delivered when the block ends
        return proc

    monkeypatch.setattr(pw.subprocess, "Popen", popen_then_ctrl_c)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    latch.install(armed=True)
    try:
        workers = pw.PlotWorkers(3)
        with pytest.raises(KeyboardInterrupt):
            workers.start()
            workers.wait_ready(120.0)
    finally:
        latch.uninstall()
        signal.signal(signal.SIGINT, previous)
    assert len(started) == 2 and all(p.returncode is not None for p in started)
    assert workers.count == 0


def test_collect_before_submit_is_an_error():
    with pw.PlotWorkers(0) as workers, pytest.raises(RuntimeError, match="before submit"):
        workers.collect()


def test_no_workers_draws_here(tmp_path, every_kind, alone):
    _, paths = _draw(0, tmp_path, every_kind)
    assert [p.read_bytes() for p in paths] == [alone[n] for n in PLOT_FILES]


@pytest.mark.parametrize(
    ("value", "cores", "expected"),
    [(None, 1, 0), (None, 2, 2), (None, 64, 2), ("0", 8, 0), (" 3 ", 1, 3), ("8", 2, 8)],
)
def test_worker_count(monkeypatch, value, cores, expected):
    monkeypatch.setattr(pw, "_usable_cores", lambda: cores)
    if value is None:
        monkeypatch.delenv(pw.ENV, raising=False)
    else:
        monkeypatch.setenv(pw.ENV, value)
    assert pw.worker_count() == expected


@pytest.mark.parametrize("value", ["two", "-1", "9", "1.5"])
def test_a_bad_worker_count_names_the_variable(monkeypatch, value):
    monkeypatch.setenv(pw.ENV, value)
    with pytest.raises(WmmError, match=f"{pw.ENV}='{value}'.*from 0"):
        pw.worker_count()


def test_a_bad_worker_count_fails_the_run_before_it_starts(tmp_path, monkeypatch, capsys):
    from wmm.cli import EXIT_BAD_INPUT, main

    scenario = tmp_path / "s.yaml"
    scenario.write_text(free_scenario_text())
    monkeypatch.setenv(pw.ENV, "many")
    assert main(["run", str(scenario), "--out", str(tmp_path / "r"), "--quiet"]) == (EXIT_BAD_INPUT)
    assert f"{pw.ENV}='many'" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_wmm_run_with_a_worker_writes_the_same_plots(tmp_path, monkeypatch):
    from wmm.cli import main

    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        free_scenario_text(extra="obstacles:\n  - {type: cylinder, x: 1.0, y: -1.5, radius: 0.4}\n")
    )
    files = {}
    for count in ("0", "1"):
        monkeypatch.setenv(pw.ENV, count)
        out = tmp_path / f"r{count}"
        argv = ["run", str(scenario), "--out", str(out), "--quiet", "--duration", "1.0"]
        assert main(argv) in (0, 1)
        files[count] = {p.name: p.read_bytes() for p in out.iterdir() if p.suffix == ".png"}
    assert sorted(files["1"]) == sorted(PLOT_FILES)
    assert files["1"] == files["0"]


def _tagged(tag: str) -> list[int]:
    """The processes whose environment holds ``WMM_TEST_TAG=tag``."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            env = Path(f"/proc/{pid}/environ").read_bytes()
        except OSError:
            continue
        if f"WMM_TEST_TAG={tag}".encode() in env.split(b"\0"):
            found.append(int(pid))
    return found


@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="needs Linux's /proc")
@pytest.mark.parametrize("delay", [0.0, 0.5, 2.0])
def test_ctrl_c_ends_the_worker_too(repo, tmp_path, delay):
    """The worker is in its own process group (the terminal's Ctrl-C reaches only wmm);
    wmm ends it on the way out, wherever the signal lands, and writes nothing."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # as from a terminal
    try:
        _interrupt_with_a_worker(repo, tmp_path, delay)
    finally:
        signal.signal(signal.SIGINT, previous)


def _interrupt_with_a_worker(repo, tmp_path, delay):
    tag = uuid.uuid4().hex
    out = tmp_path / "results"
    proc, ready = spawn_wmm(
        ["run", repo / "scenarios" / "imece2014.yaml", "--out", out, "--quiet"],
        cwd=tmp_path,
        env={**os.environ, "WMM_COMPILED": "0", pw.ENV: "1", "WMM_TEST_TAG": tag},
    )
    time.sleep(max(0.0, ready + delay - time.monotonic()))
    ended = proc.poll() is not None
    if not ended:
        proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert _tagged(tag) == []  # wmm has reaped its worker before it ended
    if ended:
        assert proc.returncode == 0, (stdout, stderr)
        return
    assert proc.returncode == -signal.SIGINT, (proc.returncode, stdout, stderr)
    assert stderr == "wmm: interrupted\n" and stdout == "", (stdout, stderr)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="needs Linux's /proc")
def test_a_failure_while_the_worker_draws_leaves_nothing(tmp_path, monkeypatch):
    """The CSV fails while the worker draws: the worker is ended before the staging folder
    is removed (none writes into it after), the earlier results stay, nothing is left."""
    from wmm.cli import EXIT_INTERRUPTED, main
    from wmm.results import save as save_module

    out = tmp_path / "res"
    out.mkdir()
    (out / "summary.json").write_text('{"old": true}')
    (out / ".wmm-results.json").write_text('{"written_by": "wmm", "files": ["summary.json"]}')

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    tag = uuid.uuid4().hex
    monkeypatch.setenv(pw.ENV, "1")
    monkeypatch.setenv("WMM_TEST_TAG", tag)
    monkeypatch.setattr(save_module, "write_trajectory_csv", boom)
    scenario = tmp_path / "s.yaml"
    scenario.write_text(free_scenario_text())
    argv = ["run", str(scenario), "--out", str(out), "--quiet", "--duration", "0.3"]
    assert main(argv) == EXIT_INTERRUPTED
    assert _tagged(tag) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res", "s.yaml"]
    assert sorted(p.name for p in out.iterdir()) == [".wmm-results.json", "summary.json"]


def test_poll_never_fails_the_run(monkeypatch):
    """poll() runs in the simulation's progress callback: a worker that cannot be made (no
    descriptors, no process) stops the starts, and nothing is raised."""

    def no_pipe():
        raise OSError(24, "Too many open files")

    monkeypatch.setattr(pw.os, "pipe", no_pipe)
    assert pw._spawn() is None
    monkeypatch.undo()

    def broken():
        raise RuntimeError("cannot start")

    with pw.PlotWorkers(2) as workers:
        monkeypatch.setattr(pw, "_spawn", broken)
        workers._looked = -1e9
        workers._workers[0].ready = True  # as if it had said so: the next is due
        workers.poll()
        assert workers._spawn_failed and workers.count == 1
        workers._looked = -1e9
        workers.poll()  # no more tries
        assert workers.count == 1


def test_a_first_worker_never_ready_is_not_waited_for(monkeypatch, tmp_path, every_kind):
    """A run shorter than a worker's imports: submit waits READY_TIMEOUT for the first
    worker, then the caller draws every figure (not REPLY_TIMEOUT, 600 s, for a worker that
    is still importing)."""
    monkeypatch.setattr(pw, "_program", lambda: "import time; time.sleep(3600)")
    monkeypatch.setattr(pw, "READY_TIMEOUT", 0.5)
    with pw.PlotWorkers(2) as workers:
        proc = workers._workers[0].proc
        workers.submit(tmp_path, every_kind)
        assert workers._shares == [(None, list(PLOT_FILES))]
        assert proc.returncode is not None  # ended and reaped
        assert [p.name for p in workers.collect()] == list(PLOT_FILES)


def test_descriptors_past_1024(tmp_path, every_kind, alone):
    """A caller with more than 1024 descriptors open (select() refuses those): the worker's
    pipes are waited on with poll(), and it draws as usual."""
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if hard != resource.RLIM_INFINITY and hard < 1200:
        pytest.skip(f"RLIMIT_NOFILE's hard limit is {hard}")
    resource.setrlimit(resource.RLIMIT_NOFILE, (max(soft, 1200), hard))
    held = [os.open(os.devnull, os.O_RDONLY) for _ in range(1100)]
    try:
        with pw.PlotWorkers(1) as workers:
            assert workers.wait_ready(120.0) == 1
            assert workers._workers[0].reply >= 1024
            workers.submit(tmp_path, every_kind)
            assert workers._shares[0][0] is not None  # sent to the worker
            paths = workers.collect()
    finally:
        for fd in held:
            os.close(fd)
        resource.setrlimit(resource.RLIMIT_NOFILE, (soft, hard))
    for p in paths:
        assert p.read_bytes() == alone[p.name], p.name
