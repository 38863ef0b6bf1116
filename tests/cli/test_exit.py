"""How the ``wmm`` program ends: ``sys.exit`` with the command's code, 120 for a success
whose output could not be written, and the garbage collector left as Python has it."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest


def _wmm(args: list[str], **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "wmm", *args], capture_output=True, text=True, timeout=120, **kwargs
    )


def test_the_programs_code_is_the_commands():
    assert _wmm(["--version"]).returncode == 0
    proc = _wmm(["info", "no-such-file.urdf"])
    assert proc.returncode == 2 and proc.stderr.startswith("wmm: error: "), proc
    assert _wmm(["no-such-command"]).returncode == 2


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full here")
def test_a_success_whose_output_cannot_be_written_is_120_and_says_nothing_more():
    """stdout on /dev/full: the flush at the end fails; 120 (Python's own code for it) and
    no "Exception ignored" on stderr from the interpreter's last flush. (Buffered: argparse
    drops a failed write of the version itself.)"""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "wmm", "--version"],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            timeout=120,
        )
    assert proc.returncode == 120 and proc.stderr == "", proc


REPO = Path(__file__).resolve().parents[2]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full here")
@pytest.mark.parametrize("unbuffered", ["", "1"])
@pytest.mark.parametrize(
    "args", [["schema"], ["check", str(REPO / "urdf" / "wmm.urdf")]], ids=["schema", "check"]
)
def test_every_command_whose_output_cannot_be_written_ends_with_120(args, unbuffered):
    """A command whose output fails in its own ``print`` (the schema is larger than
    stdout's buffer; unbuffered, every write fails at once) ends as ``wmm run`` does: 120,
    nothing on stderr, not an "internal error" (4)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = unbuffered
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "wmm", *args],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            timeout=300,
        )
    assert proc.returncode == 120 and proc.stderr == "", proc


def test_main_from_python_gives_back_stdout_and_says_120(monkeypatch):
    """In-process: :func:`wmm.cli.main` returns 120 for a stdout that takes nothing, and
    leaves ``sys.stdout`` as it found it."""
    import io

    from wmm.cli import EXIT_OUTPUT, main

    class Full(io.StringIO):
        def write(self, text):
            raise OSError(28, "No space left on device")

    full = Full()
    monkeypatch.setattr(sys, "stdout", full)
    assert main(["schema"]) == EXIT_OUTPUT
    assert sys.stdout is full


def test_a_failed_command_keeps_its_code_when_stdout_takes_nothing():
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "wmm", "info", "no-such-file.urdf"],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
    assert proc.returncode == 2 and proc.stderr.startswith("wmm: error: "), proc


def test_a_run_leaves_the_collector_as_python_has_it(tmp_path):
    """Nothing frozen, the collector on, after ``wmm run`` in the program (atexit handlers
    run after it) and after ``main()`` called from Python."""
    from helpers import free_scenario_text

    scenario = tmp_path / "free.yaml"
    scenario.write_text(
        free_scenario_text(extra="simulation: {duration: 0.2}\noutputs: {plots: false}\n")
    )
    code = f"""
        import atexit, gc, sys
        import wmm.cli as cli
        run = ["run", {str(scenario)!r}, "--quiet", "--out"]
        cli.main([*run, {str(tmp_path / "a")!r}])
        print("from Python:", gc.isenabled(), gc.get_freeze_count())
        atexit.register(lambda: print("program:", gc.isenabled(), gc.get_freeze_count()))
        sys.argv = ["wmm", *run, {str(tmp_path / "b")!r}]
        from wmm.__main__ import run
        run()
        """
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode in (0, 1), proc  # the goal is not reached in 0.2 s: exit 1
    assert "from Python: True 0\n" in proc.stdout, proc
    assert proc.stdout.endswith("program: True 0\n"), proc
    assert (tmp_path / "b" / "summary.json").is_file()
