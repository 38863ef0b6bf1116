"""The ``wmm`` command line.

Exit codes: :data:`EXIT_CODES` (``wmm --help`` and every command's ``--help`` list them;
docs/cli.md). An interrupted ``wmm`` process ends by SIGINT after its message, as a shell
expects (``$?`` is 130; Python's ``subprocess`` reports -2), whenever the signal lands;
:func:`main` called in-process returns 130.

``--debug``, ``-q/--quiet`` and ``-v/--verbose`` are accepted before and after the command.

Only this module parses arguments; every command is a function of ``argv`` so
that tests call :func:`main` directly as well as through a subprocess.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import sys
import textwrap
from collections.abc import Callable, Sequence

from . import __version__
from .errors import WmmError, WriteError
from .interrupt import EXIT_INTERRUPTED
from .interrupt import latch as _latch

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_CODES",
    "EXIT_FAILED",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_OUTPUT",
    "EXIT_SIM",
    "EXIT_WRITE",
    "main",
]

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_SIM = 3
EXIT_INTERNAL = 4
EXIT_WRITE = 5
#: stdout could not be written (a closed pipe, a full device) by a command that succeeded:
#: Python's own exit code for a failed flush at the end (wmm.__main__).
EXIT_OUTPUT = 120

#: Every exit code of ``wmm`` and what it means: the one list, shown by every ``--help``.
EXIT_CODES: dict[int, str] = {
    EXIT_OK: "success",
    EXIT_FAILED: "the run finished but missed its goal (success: false in summary.json); "
    "wmm check: a check warned or failed",
    EXIT_BAD_INPUT: "bad input: usage, a malformed or inconsistent scenario, a missing file, "
    "an unreachable target",
    EXIT_SIM: "the simulation stopped abnormally (diverged, NaN, singular mass matrix)",
    EXIT_INTERNAL: "an internal error (a bug: please report it with the --debug output)",
    EXIT_WRITE: "the results could not be written (a full disk, an I/O error); nothing "
    "half-written is left behind",
    EXIT_OUTPUT: "the command succeeded but its output could not be written (a closed pipe, "
    "a full device)",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C); nothing half-written is left behind",
}

#: [s] how long ``--wait`` waits for a browser when no time is given.
DEFAULT_WAIT = 120.0


log = logging.getLogger("wmm")


def _exit_codes_help() -> str:
    """The epilog of every ``--help``: :data:`EXIT_CODES`, one item each."""
    items = (
        textwrap.fill(what, 78, initial_indent=f"  {code:>3}  ", subsequent_indent=" " * 7)
        for code, what in EXIT_CODES.items()
    )
    return "exit codes:\n" + "\n".join(items)


class _Parser(argparse.ArgumentParser):
    """argparse that exits with :data:`EXIT_BAD_INPUT` (argparse's own code is also 2), and
    whose help keeps the lines of its epilog (the exit codes, one a line; the description
    is wrapped here, once).

    Args:
        more_help: text put before the exit codes in the help, computed when the help is
            shown (``wmm bench``'s sections: its modules are imported only then).
    """

    def __init__(self, *args, more_help: Callable[[], str] | None = None, **kwargs) -> None:
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        if kwargs.get("description"):
            kwargs["description"] = textwrap.fill(kwargs["description"], 78)
        super().__init__(*args, **kwargs)
        self._more_help = more_help

    def format_help(self) -> str:
        if self._more_help is not None:
            self.epilog = f"{self._more_help()}\n\n{_exit_codes_help()}"
        return super().format_help()

    def error(self, message: str):  # pragma: no cover - argparse calls sys.exit
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _add_common_args(p: argparse.ArgumentParser, default) -> None:
    """``--debug``, ``-q``, ``-v``: on the top parser with their defaults, on every command's
    with ``argparse.SUPPRESS`` (given there, they set the value; not given, they leave the
    top parser's), so that both ``wmm -q run X`` and ``wmm run X -q`` work."""
    g = p.add_argument_group("output")
    g.add_argument(
        "--debug", action="store_true", default=default, help="show tracebacks and debug logs"
    )
    g.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        default=default,
        help="no progress bar, no start line, no warnings (errors only)",
    )
    g.add_argument(
        "-v", "--verbose", action="store_true", default=default, help="also the info logs"
    )


def _bench_sections_help() -> str:
    from .bench import SECTIONS  # imports the benchmarks: only for this help

    return "sections (--section NAME):\n" + "\n".join(f"  {name}" for name in SECTIONS)


def _add_robot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("urdf", help="URDF file, or example-robot-data:<path below robots/>")
    p.add_argument("--wheels", nargs=2, metavar=("RIGHT", "LEFT"), help="wheel joint names")
    p.add_argument(
        "--ee",
        dest="ee_frame",
        help="end-effector frame, or the end of its name after a _ (default: ee_link, ee, "
        "end_effector, tcp or tool0)",
    )
    p.add_argument("--lookahead", type=float, help="distance d [m] of P_c ahead of the axle")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="wmm",
        description="Plan and control wheeled mobile manipulators (IMECE2014-38639 on Pinocchio).",
    )
    parser.add_argument("--version", action="version", version=f"wmm {__version__}")
    _add_common_args(parser, False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p_info = sub.add_parser(
        "info",
        help="summarise a robot model (URDF)",
        description="Load a URDF as a "
        "differential-drive mobile manipulator and print its model summary.",
    )
    _add_robot_args(p_info)
    p_info.add_argument("--json", action="store_true", help="print JSON instead of text")
    p_info.set_defaults(func=_cmd_info)

    p_check = sub.add_parser(
        "check",
        help="check a robot before running it (URDF)",
        description="Everything to know about a robot before running it: the drive found, "
        "the end-effector and its likeliest candidates, position/velocity/effort limits, "
        "inertias, the task Jacobian against finite differences, Eq. (5), passivity "
        "(M_dot - 2C skew), self-collision at the neutral posture and the SRDF's named "
        "postures, mass and centre of mass. Exit 0: every check passes; 1: a check warns "
        "or fails; 2: the URDF cannot be loaded as a mobile manipulator.",
    )
    _add_robot_args(p_check)
    p_check.add_argument("--srdf", help="SRDF file: disabled collision pairs, named postures")
    p_check.add_argument("--json", action="store_true", help="print JSON instead of text")
    p_check.set_defaults(func=_cmd_check)

    p_run = sub.add_parser(
        "run",
        help="run a scenario file",
        description="Run a scenario: redundancy resolution (GA), potential-field planning, computed-torque "
        "control and simulation; write summary.json, trajectory.csv and the plots into --out.",
    )
    p_run.add_argument("scenario", help="scenario YAML file (docs/scenarios.md)")
    p_run.add_argument(
        "--out", default=None, help="results folder (default: results/<scenario name>)"
    )
    p_run.add_argument(
        "--duration",
        type=_finite_positive,
        default=None,
        help="simulated time [s] (overrides the file)",
    )
    p_run.add_argument(
        "--view",
        action="store_true",
        help="animate the run live in a meshcat browser view (127.0.0.1)",
    )
    p_run.add_argument(
        "--html", metavar="FILE", help="also write a self-contained HTML animation to FILE"
    )
    p_run.add_argument(
        "--wait",
        nargs="?",
        const=DEFAULT_WAIT,
        default=None,
        type=_finite_positive,
        metavar="SECONDS",
        help=f"with --view: wait for a browser to connect first, at most SECONDS "
        f"(default {DEFAULT_WAIT:g})",
    )
    p_run.add_argument(
        "--open", dest="open_browser", action="store_true", help="with --view: open a browser"
    )
    p_run.set_defaults(func=_cmd_run)

    p_val = sub.add_parser(
        "validate",
        help="check a scenario file",
        description="Check a scenario file (keys, types, ranges, files, the start pose and clearance, "
        "the target's reach) without running it.",
    )
    p_val.add_argument("scenario", nargs="+", help="scenario YAML file(s)")
    p_val.set_defaults(func=_cmd_validate)

    p_schema = sub.add_parser(
        "schema",
        help="print the JSON Schema of scenario files",
        description="Print the JSON Schema of a scenario file (for editors: docs/scenarios.md).",
    )
    p_schema.set_defaults(func=_cmd_schema)

    p_view = sub.add_parser(
        "view",
        help="replay a finished run",
        description="Rebuild the 3-D view of a finished run from its results folder (scenario.json, "
        "trajectory.csv): write a self-contained HTML animation (default DIR/view.html), or with --live "
        "serve it in a meshcat view on 127.0.0.1 until Ctrl-C.",
    )
    p_view.add_argument("results", metavar="DIR", help="the --out folder of 'wmm run'")
    p_view.add_argument(
        "--html", metavar="FILE", help="where to write the HTML animation (default DIR/view.html)"
    )
    p_view.add_argument(
        "--live",
        action="store_true",
        help="serve the animation in a live meshcat view until Ctrl-C",
    )
    p_view.add_argument(
        "--wait",
        nargs="?",
        const=DEFAULT_WAIT,
        default=None,
        type=_finite_positive,
        metavar="SECONDS",
        help=f"with --live: wait for a browser to connect, at most SECONDS (default {DEFAULT_WAIT:g})",
    )
    p_view.add_argument(
        "--open", dest="open_browser", action="store_true", help="with --live: open a browser"
    )
    p_view.set_defaults(func=_cmd_view)

    p_scenes = sub.add_parser(
        "scenes",
        help="generate benchmark scenes",
        description="Seeded random scenes for benchmarks (docs/route.md): fields, walls with "
        "doors, U traps and corridors, each checked as a run checks it and with a route.",
    )
    scenes_sub = p_scenes.add_subparsers(
        dest="scenes_command", metavar="ACTION", parser_class=_Parser
    )
    p_gen = scenes_sub.add_parser(
        "generate", help="write N scenario files", description="Write N scenario files into DIR."
    )
    p_gen.add_argument("--count", type=int, required=True, help="how many scenes")
    p_gen.add_argument("--seed", type=int, required=True, help="the generator's seed")
    p_gen.add_argument("--out", required=True, help="the folder to write them into")
    p_gen.add_argument("--robot", choices=("paper", "tiago"), default="paper")
    p_gen.set_defaults(func=_cmd_scenes_generate)
    p_scenes.set_defaults(func=_cmd_scenes_help, scenes_parser=p_scenes)

    p_sweep = sub.add_parser(
        "sweep",
        help="run scenarios x methods x seeds, locally or on a Dask cluster",
        description="Run every (scenario, method, seed, grid point) of a sweep file as an "
        "independent run (docs/benchmark.md), on local worker processes (default: one per core) "
        "or on a Dask scheduler; each finished run is written to DIR/runs/ as it ends, a rerun "
        "skips them; then DIR/runs.csv, DIR/report.md and the plots.",
    )
    p_sweep.add_argument("spec", nargs="?", help="the sweep file (YAML)")
    p_sweep.add_argument("--out", help="the sweep folder (default: results/sweeps/<name>)")
    p_sweep.add_argument(
        "--report", metavar="DIR", help="only rebuild DIR's report from its run records"
    )
    p_sweep.add_argument("--workers", type=int, help="local worker processes (default: the cores)")
    p_sweep.add_argument(
        "--cluster", metavar="tcp://HOST:PORT", help="a Dask scheduler (pip install 'wmm[cluster]')"
    )
    p_sweep.add_argument(
        "--duration", type=_finite_positive, default=None, help="simulated time of every run [s]"
    )
    p_sweep.add_argument(
        "--retry-failed", action="store_true", help="run again the runs that ended in an error"
    )
    p_sweep.set_defaults(func=_cmd_sweep)

    p_bench = sub.add_parser(
        "bench",
        help="run the benchmarks",
        description="Time wmm's hot paths "
        "against the bare Pinocchio calls they make, in the same run.",
        more_help=_bench_sections_help,
    )
    p_bench.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p_bench.add_argument(
        "--section",
        action="append",
        dest="sections",
        metavar="NAME",
        help="run only this section (repeatable)",
    )
    p_bench.add_argument(
        "--quick", action="store_true", help="fewer repetitions (for a smoke test)"
    )
    p_bench.set_defaults(func=_cmd_bench)
    parser.epilog = _exit_codes_help()
    for p in dict.fromkeys([*sub.choices.values(), *scenes_sub.choices.values()]):
        _add_common_args(p, argparse.SUPPRESS)
        p.epilog = p.epilog or _exit_codes_help()
    return parser


class _Stdout:
    """``sys.stdout`` while a command runs. A write or flush that fails (a closed pipe, a
    full device) is remembered and what follows is dropped: the command goes on as if its
    output had been read (a run still writes its results), and :func:`main` ends a success
    with :data:`EXIT_OUTPUT`, as ``wmm.__main__`` does for the interpreter's last flush.
    Without it, the failure would be an exception in whichever ``print`` hit it: an
    "internal error" (exit 4) for ``wmm schema > /dev/full``."""

    def __init__(self, stream) -> None:
        self.stream = stream
        self.failed = False

    def write(self, text: str) -> int:
        if not self.failed:
            try:
                return self.stream.write(text)
            except OSError:
                self.failed = True
        return len(text)

    def flush(self) -> None:
        if not self.failed:
            try:
                self.stream.flush()
            except OSError:
                self.failed = True

    def __getattr__(self, name: str):  # fileno, isatty, encoding, ...: the stream's
        return getattr(self.stream, name)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``wmm`` command line with ``argv`` (``sys.argv[1:]`` when ``None``); return
    its exit code (the module docstring's): :data:`EXIT_OUTPUT` for a success whose
    standard output could not be written."""
    _latch.install()
    stdout = sys.stdout = _Stdout(sys.stdout)
    try:
        code = _main(argv)
    except KeyboardInterrupt:  # landed while an error was being reported
        print("wmm: interrupted", file=sys.stderr)
        code = EXIT_INTERRUPTED
    finally:
        sys.stdout = stdout.stream
        _latch.uninstall()
    return code or (EXIT_OUTPUT if stdout.failed else EXIT_OK)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return int(exc.code or 0)
    if args.quiet and args.verbose:
        parser.print_usage(sys.stderr)
        print("wmm: error: -q/--quiet and -v/--verbose: choose one", file=sys.stderr)
        return EXIT_BAD_INPUT
    level = (
        logging.DEBUG
        if args.debug
        else logging.INFO
        if args.verbose
        else logging.ERROR
        if args.quiet
        else logging.WARNING
    )
    logging.basicConfig(format="%(levelname)s %(name)s: %(message)s")
    root = logging.getLogger()
    before = root.level
    root.setLevel(level)
    logging.captureWarnings(True)  # Python's warnings too: once per place, silenced by -q
    if not args.debug:  # its parse errors reach the user as one wmm: error: line
        logging.getLogger("yourdfpy").setLevel(logging.CRITICAL)
    try:
        return _dispatch(parser, args)
    finally:  # main() called from Python leaves logging as it found it
        root.setLevel(before)
        logging.captureWarnings(False)


def _dispatch(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    """Run the command of ``args``; its exit code, its errors mapped to theirs."""
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        code = int(args.func(args))
        _latch.check()
        return code
    except KeyboardInterrupt:
        print("wmm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:
        if _latch.interrupted:  # the error is the Ctrl-C, wrapped by compiled code
            print("wmm: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        if args.debug:
            raise
        if isinstance(exc, WriteError):
            print(f"wmm: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_WRITE
        if isinstance(exc, WmmError):
            print(f"wmm: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_BAD_INPUT
        # a bug: say so, without a bare traceback
        print(
            f"wmm: internal error: {type(exc).__name__}: {_short(str(exc))}\n"
            "  (this is a bug in wmm; run again with --debug for the traceback)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` as one line (a file name may hold a newline)."""
    from .validation import one_line  # pydantic and numpy: not for `wmm --version`

    return one_line(str(exc))


def _short(text: str, limit: int = 300) -> str:
    """A message cut to ``limit`` characters (an exception may quote a huge value)."""
    return text if len(text) <= limit else text[: limit - 5] + " ..."


# ---------------------------------------------------------------- commands
def _load_robot(args: argparse.Namespace):
    from .model import Robot

    return Robot.from_urdf(
        args.urdf, wheels=args.wheels, ee_frame=args.ee_frame, lookahead=args.lookahead
    )


def _cmd_check(args: argparse.Namespace) -> int:
    from .check import check_robot

    if args.srdf is not None and not os.path.isfile(args.srdf):
        raise WmmError(f"--srdf {args.srdf}: no such file")
    report = check_robot(_load_robot(args), srdf=args.srdf)
    print(json.dumps(report.as_dict(), indent=2) if args.json else report.text())
    return EXIT_OK if report.status == "pass" else EXIT_FAILED


def _cmd_info(args: argparse.Namespace) -> int:
    from .model.summary import model_summary

    summary = model_summary(_load_robot(args))
    if args.json:
        print(json.dumps(summary, indent=2))
        return EXIT_OK
    d = summary["drive"]
    lines = [
        f"robot      {summary['name']}  ({summary['urdf']})",
        f"dimensions nq = {summary['nq']} (q = [{', '.join(summary['q'])}])",
        f"           nv = {summary['nv']} (v = [{', '.join(summary['v'])}])",
        f"task       X = [{', '.join(summary['task'])}]",
        f"drive      wheels {d['right_wheel']} (right), {d['left_wheel']} (left)",
        f"           R = {d['wheel_radius_R_m']:.4g} m, b = {d['half_track_b_m']:.4g} m, "
        f"d = {d['offset_d_m']:.4g} m (P_c ahead of the axle)",
        f"mass       platform {summary['platform_mass_kg']:.4g} kg, total {summary['total_mass_kg']:.4g} kg",
        f"ee frame   {summary['end_effector_frame']}",
        "arm joints name                  type        lower [rad|m] upper [rad|m]  effort  body kg",
    ]
    for j in summary["arm_joints"]:
        lines.append(
            f"           {j['name']:<21} {j['type'] or '?':<11} {j['lower']:>13.4g} {j['upper']:>13.4g} "
            f"{j['effort_limit']:>7.4g} {j['body_mass_kg']:>8.4g}"
        )
    n = summary["at_neutral"]
    lines.append(
        "at neutral ee = [{}] m, manipulability task {:.4g}, arm {:.4g}, sigma_min {:.4g}".format(
            ", ".join(f"{x:.4g}" for x in n["ee_position_m"]),
            n["task_manipulability"],
            n["arm_manipulability"],
            n["task_sigma_min"],
        )
    )
    lines.append(f"collision  {len(summary['collision_geometry'])} links with collision geometry")
    print("\n".join(lines))
    return EXIT_OK


def _finite_positive(text: str) -> float:
    """argparse type: a finite number > 0 (as the scenario's simulation.duration)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (value > 0.0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0 [s], got {text!r}")
    return value


def _needs(args: argparse.Namespace, flag: str) -> None:
    """--wait and --open only mean something with --view (run) or --live (view)."""
    given = [
        name
        for name, on in (("--wait", args.wait is not None), ("--open", args.open_browser))
        if on
    ]
    if given and not getattr(args, flag):
        raise WmmError(f"{' and '.join(given)} {'needs' if len(given) == 1 else 'need'} --{flag}")


def _cmd_validate(args: argparse.Namespace) -> int:
    from .errors import WmmError
    from .scenario import check_scenario, load_scenario

    failed = internal = 0
    for path in args.scenario:  # every file is checked, whatever the ones before it gave
        try:
            sc = load_scenario(path)
            b = check_scenario(sc).built
        except Exception as exc:
            _latch.check()  # the error is a Ctrl-C that compiled code wrapped
            if args.debug:
                raise
            if isinstance(exc, WmmError):
                print(f"wmm: error: {_one_line(exc)}", file=sys.stderr)
                failed += 1
                continue
            # a bug: say so, and check the next file
            print(f"wmm: internal error: {path}: {type(exc).__name__}: {exc}", file=sys.stderr)
            internal += 1
            continue
        print(
            f"{path}: ok ({sc.name}: {b.robot.name}, {len(sc.obstacles)} obstacles, start "
            f"{[round(float(x), 3) for x in b.q0]}, target {list(sc.target.ee)})"
        )
    return EXIT_INTERNAL if internal else EXIT_BAD_INPUT if failed else EXIT_OK


def _cmd_schema(args: argparse.Namespace) -> int:
    from .scenario import json_schema

    print(json.dumps(json_schema(), indent=2))
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    if not args.quiet:  # at once: the imports and the checks below take seconds
        print(f"wmm run {args.scenario}: loading ...", file=sys.stderr, flush=True)
    from pathlib import Path

    from .atomic import check_output_file
    from .progress import ProgressBar
    from .results import check_output_dir, save_outcome
    from .scenario import build, check_duration, load_scenario, run_scenario

    _latch.check()  # a Ctrl-C during the imports above may have been swallowed by them
    _needs(args, "view")
    sc = load_scenario(args.scenario)
    if args.duration is not None:
        check_duration(sc, args.duration)
    out_dir = Path(args.out) if args.out else Path("results") / sc.name
    # Everything that can be checked before the run is: a bad --out or --html costs no run.
    out_real = check_output_dir(out_dir)
    html = None
    if args.html:
        html = check_output_file(args.html, "--html", protect=(args.scenario, sc.robot.urdf))
        if out_real == html.parent or out_real in html.parents:
            raise WmmError(
                f"--html {args.html} is inside --out {out_dir}, which the run replaces; "
                "set outputs: {html: true} in the scenario to write view.html with the results"
            )
    built = build(sc)  # once: the live view, the checks and the run share it
    viewer = None
    callback = None
    if args.view:
        from .viz import live_viewer_for_scenario

        viewer = live_viewer_for_scenario(
            sc,
            built,
            wait=False if args.wait is None else args.wait,
            open_browser=args.open_browser,
        )
        print(f"live view: {viewer.url}", file=sys.stderr)
        callback = viewer.callback
    bar = ProgressBar(f"{sc.name} ", enabled=not args.quiet)

    def progress(t: float, duration: float) -> None:
        _latch.check()
        bar(t, duration)

    outcome = None
    try:
        outcome = run_scenario(
            sc, progress=progress, callback=callback, duration=args.duration, built=built
        )
    finally:
        # a run that ended before its duration says why beside the bar (its first clause)
        bar.close(None if outcome is None else outcome.summary.reason.split(":")[0])
        if viewer is not None:
            viewer.close()
    _latch.check()
    s = outcome.summary
    # The verdict before the files (the figures take a while); where the results went, once
    # they are there. A stdout that takes nothing (a closed pipe, a full device) does not
    # cost the results: they are written all the same, and main() ends a success with
    # EXIT_OUTPUT (its _Stdout).
    print(s.verdict(), flush=True)
    html_writer = None
    if args.html or sc.outputs.html:
        from .viz import html_writer_for_outcome

        html_writer = html_writer_for_outcome(outcome)
    save_outcome(outcome, out_dir, html_writer=html_writer if sc.outputs.html else None)
    if html is not None:
        if html_writer is None:  # built above whenever --html is given
            raise RuntimeError("no animation writer for --html")
        html_writer(html)
        print(f"animation: {html}", file=sys.stderr)
    print(f"  results in {out_dir}")
    if s.diverged:
        return EXIT_SIM
    if not s.success:
        return EXIT_FAILED
    return EXIT_OK


def _cmd_view(args: argparse.Namespace) -> int:
    from .viz import load_results, write_results_html

    _needs(args, "live")
    if not args.live:
        path = write_results_html(args.results, args.html)
        print(f"animation: {path} (open it in a browser; it needs no network)")
        return EXIT_OK
    import time

    from .viz import LiveViewer

    run = load_results(args.results)
    _latch.check()  # a Ctrl-C in the imports of load_results may have been swallowed
    recording = run.recording
    if args.html:
        path = write_results_html(args.results, args.html)
        print(f"animation: {path}")
    with LiveViewer(
        run.robot,
        run.obstacles,
        run.markers,
        q=recording.q[0],
        wait=False if args.wait is None else args.wait,
        open=args.open_browser,
    ) as viewer:
        print(f"live view: {viewer.url} (Ctrl-C to stop)")
        period = 0.0 if len(recording.t) < 2 else float(recording.t[1] - recording.t[0])
        for q in recording.q:  # replay in real time
            _latch.check()
            viewer.display(q)
            time.sleep(period)
        viewer.display(recording.q[-1], force=True)
        viewer.flush()
        while True:  # serve the last frame until Ctrl-C
            _latch.check()
            time.sleep(1.0)


def _cmd_scenes_help(args: argparse.Namespace) -> int:
    args.scenes_parser.print_help()
    return EXIT_BAD_INPUT


def _cmd_scenes_generate(args: argparse.Namespace) -> int:
    from .scenes import write_scenes

    if not 1 <= args.count <= 10_000:
        raise WmmError(f"--count must be between 1 and 10000, got {args.count}")
    if not 0 <= args.seed < 2**31:
        raise WmmError(f"--seed must be between 0 and 2^31 - 1, got {args.seed}")
    paths = write_scenes(args.out, args.count, args.seed, args.robot)
    print(f"{len(paths)} scenes ({args.robot}, seed {args.seed}) in {args.out}")
    return EXIT_OK


def _cmd_sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .sweep import (
        finished_records,
        load_sweep,
        run_sweep,
        sweep_fingerprint,
        sweep_folder,
        write_report,
    )

    if args.report is not None:
        if args.spec is not None:
            raise WmmError("give a sweep file or --report DIR, not both")
        folder = Path(args.report)
        if not os.path.islink(folder) and not (folder / "runs").is_dir():
            raise WmmError(f"--report {folder}: no runs/ folder: is it the --out of 'wmm sweep'?")
        print(f"report: {write_report(folder)}")  # checked and locked (wmm.sweep.execute)
        return EXIT_OK
    if args.spec is None:
        raise WmmError("give a sweep file (or --report DIR)")
    if args.workers is not None and args.cluster is not None:
        raise WmmError("--workers and --cluster: choose one (the cluster has its own workers)")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise WmmError(f"--workers must be between 1 and 1024, got {args.workers}")
    if args.cluster is not None:  # refused before the sweep file is read
        from .sweep.pool import parse_cluster_address

        parse_cluster_address(args.cluster)
    if args.out:  # a folder that is not wmm's costs no scene generated (docs/sweeps.md)
        sweep_folder(args.out).check()
        # Nothing left to run (the same sweep file, every run recorded): no scene is
        # generated and no run resolved again; the report is only written if it is missing.
        done = finished_records(
            args.out, sweep_fingerprint(args.spec, args.duration), args.retry_failed
        )
        if done is not None:
            report = Path(args.out) / "report.md"
            if not report.is_file():
                write_report(args.out)
            ok = sum(1 for r in done.values() if r["success"])
            print(f"nothing to run: {len(done)} runs, {ok} succeeded; report: {report}")
            return EXIT_OK
    # The scenes of generate blocks are made on the local cores the runs will use.
    spec = load_sweep(
        args.spec, duration=args.duration, workers=args.workers or os.cpu_count() or 1
    )
    out = Path(args.out) if args.out else Path("results") / "sweeps" / spec.name
    if not args.out:
        sweep_folder(out).check()  # a folder that is not wmm's costs no run
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=len(spec.runs), desc=spec.name, unit="run", file=sys.stderr)

    def progress(p) -> None:
        _latch.check()
        if bar is not None:
            if bar.initial != p.skipped:
                # The rate and the time left count this invocation's runs, not the ones a
                # rerun skips (tqdm's rate is (n - initial) / elapsed).
                bar.initial = p.skipped
                bar.reset()
            bar.n = p.done
            bar.set_postfix_str(f"failed {p.failed}, skipped {p.skipped}", refresh=False)
            bar.refresh()

    try:
        with _logging_beside(bar):
            records = run_sweep(
                spec,
                out,
                workers=args.workers,
                cluster=args.cluster,
                retry_failed=args.retry_failed,
                progress=progress,
                report=True,  # while the folder is still locked
            )
    finally:
        if bar is not None:
            bar.close()
    report = out / "report.md"
    ok = sum(1 for r in records.values() if r["success"])
    print(f"{len(records)} runs, {ok} succeeded; report: {report}")
    return EXIT_OK


def _logging_beside(bar):
    """While ``bar`` (tqdm) is drawn, log lines are written above it, not into it (the
    workers' warnings, wmm.logrelay); no bar: logging as it is."""
    if bar is None:
        return contextlib.nullcontext()
    from tqdm.contrib.logging import logging_redirect_tqdm

    return logging_redirect_tqdm()


def _cmd_bench(args: argparse.Namespace) -> int:
    from . import bench

    rows = bench.run(args.sections, quick=args.quick)
    if args.json:
        print(
            json.dumps(
                {"machine": bench.machine_info(), "results": [r.as_dict() for r in rows]}, indent=2
            )
        )
        return EXIT_OK
    print(f"wmm bench  ({', '.join(f'{k} {v}' for k, v in bench.machine_info().items())})")
    header = (
        f"{'section':<9} {'robot':<6} {'what':<34} {'value':>13} {'bare':>10} {'ratio':>7}  note"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        base = "" if r.baseline is None else f"{r.baseline:.3g} {r.unit}"
        ratio = "" if r.ratio is None else f"{r.ratio:6.2f}x"
        print(
            f"{r.section:<9} {r.robot:<6} {r.name:<34} {r.value:10.4g} {r.unit:<3}{base:>10} {ratio:>7}  {r.note}"
        )
    return EXIT_OK
