"""Ctrl-C at any moment of wmm's start-up and run: one message, one exit path, nothing written.

The delay sweeps wmm's start-up (imports of Pinocchio, trimesh and yourdfpy, the URDF,
the scene, the target's GA) into the run; at every delay the program must print exactly
``wmm: interrupted`` and end by SIGINT (a shell's ``$?`` is 130), leaving no results
folder and no temporary folder. The outcome does not depend on where the signal lands,
so the test does not depend on the machine's speed or load. The longest delay lands in
the simulation of the paper's scenario on a machine like the development one; a run that has ended before the signal anyway (a much faster machine) must
have ended complete: exit 0, the verdict, every file. A run that exits 0 after the
signal was sent to it (wmm ignoring the Ctrl-C) fails.
"""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest
from helpers import spawn_wmm

from wmm.results.plots import PLOT_FILES


@pytest.fixture(autouse=True)
def _sigint_as_from_a_terminal():
    """Python's own SIGINT handler for the test, as in a program started from a terminal:
    a suite started in the background (``pytest &``, ``nohup``) inherits SIGINT ignored,
    and wmm rightly leaves an ignored SIGINT alone (so the in-process tests failed in such a
    run). The disposition the suite had is given back after."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


#: [s] after wmm is ready: from the first import to well into the simulation.
DELAYS = (0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0, 1.3, 1.7, 2.2, 3.0, 4.5)


@pytest.mark.parametrize("delay", DELAYS)
def test_ctrl_c_anywhere_ends_by_sigint_with_one_line_and_writes_nothing(repo, tmp_path, delay):
    out = tmp_path / "results"
    proc, ready = spawn_wmm(
        ["run", repo / "scenarios" / "imece2014.yaml", "--out", out, "--quiet"],
        cwd=tmp_path,
    )
    time.sleep(max(0.0, ready + delay - time.monotonic()))
    ended = proc.poll() is not None
    if not ended:
        proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    if ended:  # it ended before the signal: complete, as an uninterrupted run
        assert proc.returncode == 0, (proc.returncode, stdout, stderr)
        assert stdout.startswith("success: goal reached") and stderr == "", (stdout, stderr)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]
        assert {"summary.json", "trajectory.csv", *PLOT_FILES} <= {p.name for p in out.iterdir()}
        return
    assert proc.returncode == -signal.SIGINT, (proc.returncode, stdout, stderr)
    assert stderr == "wmm: interrupted\n", (stdout, stderr)
    # Nothing on stdout, or the verdict of a run that was over (wmm run prints it before the
    # files), never where results are: none were written.
    assert stdout == "" or _verdict_alone(stdout), stdout
    assert list(tmp_path.iterdir()) == []


def _verdict_alone(stdout: str) -> bool:
    return stdout.startswith(("success: ", "FAILED: ")) and "results in" not in stdout


@pytest.mark.parametrize("delay", (0.0, 0.05, 0.15, 0.3, 0.5))
def test_ctrl_c_after_the_verdict_leaves_the_verdict_and_writes_nothing(repo, tmp_path, delay):
    """The signal sent ``delay`` s after the verdict is read: it lands while the files and
    figures are written (0.7 s of them after a 0.6 s run). The verdict stays, `results in`
    does not come, the one line on stderr, SIGINT, no results folder and no temporary file
    (at 0.0 s it landed in the output folder's write probe, which left its file behind
    before ``probe_writable`` deferred the signal). A run that has written everything
    before the signal (a much faster machine) must have ended complete."""
    import select

    from helpers import free_scenario_text

    scenario = tmp_path / "free.yaml"
    scenario.write_text(free_scenario_text())
    out = tmp_path / "results"
    proc, _ = spawn_wmm(["run", scenario, "--out", out, "--quiet"], cwd=tmp_path)
    if not select.select([proc.stdout], [], [], 120.0)[0]:
        proc.kill()
        raise AssertionError(f"no verdict within 120 s: {proc.communicate()!r}")
    first = proc.stdout.readline()
    time.sleep(delay)
    ended = proc.poll() is not None
    if not ended:
        proc.send_signal(signal.SIGINT)
    rest, stderr = proc.communicate(timeout=120)
    stdout = first + rest
    if proc.returncode == 0:  # complete before the signal landed
        assert stdout.startswith("success: ") and f"results in {out}" in stdout, stdout
        assert (out / "summary.json").is_file()
        return
    assert not ended and proc.returncode == -signal.SIGINT, (proc.returncode, stdout, stderr)
    assert stderr == "wmm: interrupted\n" and _verdict_alone(stdout), (stdout, stderr)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["free.yaml"]


def test_in_process_main_returns_130(repo, tmp_path, monkeypatch):
    """main() called from Python returns the code instead of ending the process."""
    import wmm.scenario as scenario_module
    from wmm.cli import EXIT_INTERRUPTED, main

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(scenario_module, "run_scenario", interrupted)
    out = tmp_path / "r"
    code = main(["run", str(repo / "scenarios" / "imece2014.yaml"), "--out", str(out), "--quiet"])
    assert code == EXIT_INTERRUPTED and not out.exists()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # given back


def _wrapping_the_ctrl_c(*args, **kwargs):
    """A Ctrl-C landing in compiled code that turns it into an error of its own: the CI
    run of the Ctrl-C sweep once ended with exit 4 and pydantic-core's "SchemaError: Error
    building ... validator", raised while it built a model's validator at import."""
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt as exc:
        raise RuntimeError("SchemaError: Error building 'function-before' validator") from exc
    raise AssertionError("the latch did not raise")


@pytest.mark.parametrize("command", ["run", "validate"])
def test_ctrl_c_wrapped_by_compiled_code_is_still_an_interrupt(
    repo, tmp_path, monkeypatch, capsys, command
):
    import wmm.scenario as scenario_module
    from wmm.cli import EXIT_INTERRUPTED, main

    scenario = str(repo / "scenarios" / "imece2014.yaml")
    if command == "run":
        monkeypatch.setattr(scenario_module, "run_scenario", _wrapping_the_ctrl_c)
        argv = ["run", scenario, "--out", str(tmp_path / "r"), "--quiet"]
    else:  # validate goes on to the next file after an error, but not after a Ctrl-C
        monkeypatch.setattr(scenario_module, "load_scenario", _wrapping_the_ctrl_c)
        argv = ["validate", scenario, scenario]
    assert main(argv) == EXIT_INTERRUPTED
    captured = capsys.readouterr()
    assert (captured.out, captured.err) == ("", "wmm: interrupted\n")
    assert list(tmp_path.iterdir()) == []


def _interrupting(callback):
    """``callback`` that delivers a SIGINT to this process on its first call (as a Ctrl-C
    landing in FCL's broad-phase traversal, where the run spends much of its time)."""
    sent = []

    def wrapped(*args):
        if not sent:
            sent.append(True)
            signal.raise_signal(signal.SIGINT)
        return callback(*args)

    return wrapped


@pytest.mark.parametrize("query", ["distances", "clearance"])
def test_ctrl_c_inside_fcl_traversal_raises_once_after_it_and_prints_nothing(
    paper_robot, monkeypatch, query
):
    """FCL calls its Python callback from Cython, which prints an exception raised there
    ("Exception ignored in: 'fcl.fcl.DistanceCallBack'") and goes on: the CI run of
    the Ctrl-C sweep once printed that traceback. With the handler installed the signal
    waits until the traversal returns, then raises KeyboardInterrupt, and nothing is
    reported as unraisable."""
    import fcl

    import wmm.collision.scene as scene_module
    from wmm.collision import Cylinder, RobotGeometry, Scene
    from wmm.interrupt import latch

    geometry = RobotGeometry(paper_robot)
    scene = Scene([Cylinder(2.0, 0.0, 0.4), Cylinder(-2.0, 1.0, 0.3), Cylinder(0.0, 3.0, 0.5)])
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.3, -1.2])
    if query == "distances":
        monkeypatch.setattr(
            scene_module._Collector, "callback", _interrupting(scene_module._Collector.callback)
        )
    else:
        monkeypatch.setattr(
            fcl, "defaultDistanceCallback", _interrupting(fcl.defaultDistanceCallback)
        )
    unraisable = []
    monkeypatch.setattr("sys.unraisablehook", unraisable.append)
    latch.install(armed=True)
    try:
        with pytest.raises(KeyboardInterrupt):
            getattr(scene, query)(geometry, q, 5.0)
        assert latch.interrupted
    finally:
        latch.uninstall()
    assert unraisable == []
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_deferred_records_without_the_handler_and_nests():
    """Not installed (wmm as a library), deferred() changes nothing; nested, only the
    outermost context raises."""
    from wmm.interrupt import latch

    with latch.deferred():
        pass  # not armed: nothing to raise
    latch.install(armed=True)
    try:
        with pytest.raises(KeyboardInterrupt):
            with latch.deferred():
                with latch.deferred():
                    signal.raise_signal(signal.SIGINT)
                inner_survived = True
        assert inner_survived
    finally:
        latch.uninstall()


def test_a_swallowed_interrupt_is_not_reported_and_check_raises_it(monkeypatch):
    """A KeyboardInterrupt that Python can only report as unraisable (raised in a
    ``__del__``, where no ``deferred()`` guards it) prints nothing; the flag stays set and
    ``check()`` raises it. Other unraisable reports still reach the previous hook."""
    import gc

    from wmm.interrupt import latch

    seen = []
    monkeypatch.setattr("sys.unraisablehook", seen.append)

    class Finalised:
        def __init__(self, exc):
            self.exc = exc

        def __del__(self):
            if self.exc is KeyboardInterrupt:
                signal.raise_signal(signal.SIGINT)  # the latch's handler raises in __del__
            else:
                raise self.exc("not ours")

    latch.install(armed=True)
    try:
        Finalised(KeyboardInterrupt)
        gc.collect()
        assert latch.interrupted
        with pytest.raises(KeyboardInterrupt):
            latch.check()
        Finalised(ValueError)
        gc.collect()
    finally:
        latch.uninstall()
    assert [type(report.exc_value) for report in seen] == [ValueError]
    import sys

    assert sys.unraisablehook == seen.append  # given back (a new bound method each read)


def test_deferred_in_another_thread_leaves_the_main_thread_armed():
    """A distance query in a worker thread (the live view's) must not disarm the handler
    for the main thread, nor raise the main thread's KeyboardInterrupt in the worker."""
    import threading

    from wmm.interrupt import latch

    latch.install(armed=True)
    try:
        inside, leave, errors = threading.Event(), threading.Event(), []

        def worker():
            try:
                with latch.deferred():
                    inside.set()
                    leave.wait(10.0)
            except BaseException as exc:
                errors.append(exc)

        t = threading.Thread(target=worker)
        t.start()
        assert inside.wait(10.0)
        assert latch.armed
        with pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signal.SIGINT)  # raised here, in the main thread, at once
        leave.set()
        t.join(10.0)
        assert errors == []
    finally:
        latch.uninstall()
