"""The command line's conventions: --debug, -q and -v before or after the command; every
--help lists every exit code; bench --help its sections; the progress bar ends at 100 % or
says why; `wmm run` says it is loading before its heavy imports; each warning once per
process, silenced by -q."""

from __future__ import annotations

import argparse
import io
import subprocess
import sys
import textwrap

import pytest
from helpers import free_scenario_text

from wmm.cli import EXIT_BAD_INPUT, EXIT_CODES, EXIT_OK, build_parser, main
from wmm.errors import ModelError
from wmm.progress import ProgressBar

TIAGO = [
    "info",
    "example-robot-data:tiago_description/robots/tiago_no_hand.urdf",
    "--wheels",
    "wheel_right_joint",
    "wheel_left_joint",
    "--ee",
    "arm_tool_link",
]
INERTIA_WARNING = "has an inertia no rigid body can have"


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=300
    )


@pytest.fixture
def scenario(tmp_path):
    path = tmp_path / "free.yaml"
    path.write_text(free_scenario_text(extra="outputs: {plots: false}\n"))
    return path


@pytest.mark.parametrize("where", ["before", "after"])
@pytest.mark.parametrize(
    ("flag", "attr"),
    [("--debug", "debug"), ("-q", "quiet"), ("--quiet", "quiet"), ("-v", "verbose")],
)
def test_the_common_options_are_taken_before_or_after_any_command(flag, attr, where):
    parser = build_parser()
    commands = [
        ["info", "x.urdf"],
        ["run", "x.yaml"],
        ["validate", "x.yaml"],
        ["schema"],
        ["view", "dir"],
        ["scenes", "generate", "--count", "1", "--seed", "0", "--out", "d"],
        ["sweep", "x.yaml"],
        ["bench"],
    ]
    for argv in commands:
        full = [flag, *argv] if where == "before" else [*argv, flag]
        args = parser.parse_args(full)
        assert getattr(args, attr) is True, full
        others = {"debug", "quiet", "verbose"} - {attr}
        assert not any(getattr(args, o) for o in others), full
    plain = parser.parse_args(["run", "x.yaml"])
    assert (plain.debug, plain.quiet, plain.verbose) == (False, False, False)


@pytest.mark.parametrize("argv", [["--debug", *TIAGO[:2]], [*TIAGO[:2], "--debug"]])
def test_debug_after_the_command_shows_the_error_itself(tmp_path, argv):
    """--debug lets the error through (its traceback), wherever it is given; without it,
    one line and exit 2."""
    argv = [
        a if not a.startswith("example-robot-data") else str(tmp_path / "no.urdf") for a in argv
    ]
    with pytest.raises(ModelError, match="URDF file not found"):
        main(argv)
    assert main([a for a in argv if a != "--debug"]) == EXIT_BAD_INPUT


def test_quiet_and_verbose_together_are_refused(capsys):
    assert main(["-q", "schema", "-v"]) == EXIT_BAD_INPUT
    assert "-q/--quiet and -v/--verbose: choose one" in capsys.readouterr().err


def _commands(parser: argparse.ArgumentParser):
    """Every command's parser below ``parser`` (argparse's own records of them)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                yield sub
                yield from _commands(sub)


def _helps():
    parser = build_parser()
    yield "wmm", parser
    for sub in _commands(parser):
        yield sub.prog, sub


def test_every_help_lists_every_exit_code(capsys):
    assert set(EXIT_CODES) == {0, 1, 2, 3, 4, 5, 120, 130}
    progs = []
    for prog, _ in _helps():
        argv = [*prog.split()[1:], "--help"]
        assert main(argv) == EXIT_OK, argv
        out = " ".join(capsys.readouterr().out.split())  # the wrapping undone
        assert "exit codes:" in out, prog
        for code, what in EXIT_CODES.items():
            assert f"{code} {what}" in out, (prog, code)
        progs.append(prog)
    assert {"wmm", "wmm run", "wmm bench", "wmm scenes generate"} <= set(progs)


def test_bench_help_lists_its_sections(capsys):
    from wmm.bench import SECTIONS

    assert main(["bench", "--help"]) == EXIT_OK
    out = capsys.readouterr().out
    listed = out.split("sections (--section NAME):\n")[1].split("\n\n")[0].split()
    assert listed == list(SECTIONS)


def test_the_bar_ends_at_100_percent_or_says_why_it_stopped():
    early = io.StringIO()
    bar = ProgressBar("demo", stream=early)
    bar(10.0, 100.0)
    bar(42.7, 100.0)
    bar.close("goal reached at t = 42.7 s")
    last = early.getvalue().splitlines()[-1]
    assert " 42.7% t =   42.7/100 s" in last and last.endswith(", goal reached at t = 42.7 s")
    full = io.StringIO()
    bar = ProgressBar("demo", stream=full)
    bar(100.0, 100.0)
    bar.close("the duration ran out")  # at its total: no note
    last = full.getvalue().splitlines()[-1]
    assert "100.0% t =  100.0/100 s" in last and "duration" not in last


def test_a_run_that_reaches_its_goal_early_says_so_on_its_bar(scenario, tmp_path, capsys):
    assert main(["run", str(scenario), "--out", str(tmp_path / "r")]) == EXIT_OK
    captured = capsys.readouterr()
    assert captured.out.startswith("success: goal reached at t = ")
    t = captured.out.split("goal reached at t = ")[1].split(" s")[0]
    bar = [line for line in captured.err.splitlines() if "%" in line][-1]
    assert bar.endswith(f", goal reached at t = {t} s"), captured.err


_IMPORT_WATCH = """
    import sys
    class Watch:
        def find_spec(self, name, path=None, target=None):
            if name == "pinocchio":
                sys.stderr.write("IMPORT pinocchio\\n")
                sys.stderr.flush()
                sys.meta_path.remove(self)
            return None
    sys.meta_path.insert(0, Watch())
    from wmm.cli import main
    sys.exit(main({argv!r}))
"""


def test_run_says_it_is_loading_before_the_heavy_imports(tmp_path):
    """The first line comes before Pinocchio (and the rest of the start-up) is imported: at
    once, whatever the machine's speed; -q leaves it out."""
    missing = str(tmp_path / "missing.yaml")
    proc = _python(_IMPORT_WATCH.format(argv=["run", missing]))
    assert proc.returncode == EXIT_BAD_INPUT, proc
    lines = proc.stderr.splitlines()
    assert lines[0] == f"wmm run {missing}: loading ...", proc.stderr
    assert lines[1] == "IMPORT pinocchio" and "scenario file not found" in lines[2], proc.stderr
    quiet = _python(_IMPORT_WATCH.format(argv=["run", missing, "-q"]))
    assert quiet.returncode == EXIT_BAD_INPUT and ": loading ..." not in quiet.stderr, quiet


def test_tiagos_inertia_warnings_come_once_per_process_and_not_with_q():
    """Two loads of TIAGo in one process: its two antenna links named once each; -q (before
    or after the command): none."""
    proc = _python(
        f"""
        from wmm.cli import main
        assert main({TIAGO!r}) == 0
        assert main({TIAGO!r}) == 0
        """
    )
    assert proc.returncode == 0, proc
    assert proc.stderr.count(INERTIA_WARNING) == 2, proc.stderr
    assert proc.stderr.count("'base_antenna_left_link'") == 1, proc.stderr
    for argv in (["-q", *TIAGO], [*TIAGO, "-q"]):
        quiet = _python(f"from wmm.cli import main\nassert main({argv!r}) == 0\n")
        assert quiet.returncode == 0 and quiet.stderr == "", quiet
        assert "robot      tiago" in quiet.stdout, quiet
