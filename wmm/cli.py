"""The ``wmm`` command line.

Exit codes (docs/cli.md):

* 0: success;
* 1: the run finished but missed its goal (``success: false`` in summary.json);
* 2: bad input: usage, a malformed or inconsistent scenario, a missing file,
  an unreachable target;
* 3: the simulation stopped abnormally (diverged, NaN, singular mass matrix);
* 4: an internal error (a bug: please report it with ``--debug`` output);
* 5: the results could not be written (a full disk, an I/O error): the
  environment, not the input; nothing half-written is left behind;
* 130: interrupted (Ctrl-C); nothing half-written is left behind. The ``wmm``
  process itself ends by SIGINT after its message, as a shell expects (``$?`` is
  130; Python's ``subprocess`` reports -2), whenever the signal lands;
  :func:`main` called in-process returns 130.

Only this module parses arguments; every command is a function of ``argv`` so
that tests call :func:`main` directly as well as through a subprocess.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import logging
import os
import sys
from collections.abc import Sequence

from . import __version__
from .errors import WmmError, WriteError
from .interrupt import EXIT_INTERRUPTED
from .interrupt import latch as _latch

__all__ = [
    "EXIT_BAD_INPUT",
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

#: [s] how long ``--wait`` waits for a browser when no time is given.
DEFAULT_WAIT = 120.0


log = logging.getLogger("wmm")


class _Parser(argparse.ArgumentParser):
    """argparse that exits with :data:`EXIT_BAD_INPUT` (argparse's own code is also 2)."""

    def error(self, message: str):  # pragma: no cover - argparse calls sys.exit
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _add_robot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("urdf", help="URDF file, or example-robot-data:<path below robots/>")
    p.add_argument("--wheels", nargs=2, metavar=("RIGHT", "LEFT"), help="wheel joint names")
    p.add_argument("--ee", dest="ee_frame", help="end-effector frame (default: ee_link or ee)")
    p.add_argument("--lookahead", type=float, help="distance d [m] of P_c ahead of the axle")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="wmm",
        description="Plan and control wheeled mobile manipulators (IMECE2014-38639 on Pinocchio).",
        epilog="Exit codes: 0 ok, 1 goal missed, 2 bad input, 3 simulation stopped, 4 internal error, "
        "130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=f"wmm {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks and debug logs")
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
    p_run.add_argument("--quiet", action="store_true", help="no progress bar")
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
    p_sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    p_sweep.set_defaults(func=_cmd_sweep)

    p_bench = sub.add_parser(
        "bench",
        help="run the benchmarks",
        description="Time wmm's hot paths "
        "against the bare Pinocchio calls they make, in the same run.",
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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``wmm`` command line with ``argv`` (``sys.argv[1:]`` when ``None``); return
    its exit code (the module docstring's)."""
    _latch.install()
    try:
        return _main(argv)
    except KeyboardInterrupt:  # landed while an error was being reported
        print("wmm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        _latch.uninstall()


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return int(exc.code or 0)
    logging.basicConfig(
        level=logging.DEBUG if args.debug else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    if not args.debug:  # its parse errors reach the user as one wmm: error: line
        logging.getLogger("yourdfpy").setLevel(logging.CRITICAL)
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


#: Whether this process is the ``wmm`` program (``wmm.__main__.run`` sets it): then
#: :func:`_imports` freezes what the imports made.
PROGRAM = False


def _collect_no_more() -> None:
    """In the ``wmm`` program, no cyclic garbage collection from here to its end: the files
    and plots make matplotlib's short-lived cycles, 0.06-0.09 s of collections in a run of
    the paper's scenario (docs/performance.md, run 16), and the process ends after them
    without a collection anyway (``wmm.__main__._exit``). Not where ``main()`` is called
    from Python: its caller's garbage would wait."""
    if PROGRAM:
        gc.disable()


@contextlib.contextmanager
def _imports():
    """A command's imports with the cyclic garbage collector paused and, in the ``wmm``
    program, the objects they made frozen after (``gc.freeze``: left out of every later
    collection). The 120,000 objects of the imports are not garbage, but each full
    collection during the run scanned them all again: 0.12 s of collections in a run of the
    paper's scenario, 0.05 s with this (docs/performance.md, run 15). Not where ``main()``
    is called from Python: a freeze also keeps the garbage not yet collected, for good."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if PROGRAM:
            gc.freeze()
        if enabled:
            gc.enable()


def _cmd_run(args: argparse.Namespace) -> int:
    with _imports():
        from pathlib import Path

        from .atomic import check_output_file
        from .progress import ProgressBar
        from .results import check_output_dir, save_outcome
        from .results.plot_workers import PlotWorkers, worker_count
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
    # The plots' first worker starts now and imports matplotlib while the run goes on (on
    # another core; none on one core), the next from the progress callback once it is
    # ready; all are ended on the way out, whichever way that is.
    workers = worker_count()  # WMM_PLOT_WORKERS checked, whether or not the run plots
    with PlotWorkers(workers if sc.outputs.plots else 0) as plot_workers:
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
            plot_workers.poll()  # the next plot worker, once the one before is ready
            bar(t, duration)

        try:
            outcome = run_scenario(
                sc, progress=progress, callback=callback, duration=args.duration, built=built
            )
        finally:
            bar.close()
            if viewer is not None:
                viewer.close()
        _latch.check()
        _collect_no_more()
        s = outcome.summary
        # The verdict before the files: the eight figures are a third of the paper's run on
        # one core (issue 13); where the results went, once they are there. A stdout that
        # takes nothing (a closed pipe, a full device) does not cost the results: they are
        # written all the same, and a success ends with EXIT_OUTPUT.
        try:
            print(s.verdict(), flush=True)
            told = True
        except OSError:
            told = False
        html_writer = None
        if args.html or sc.outputs.html:
            from .viz import html_writer_for_outcome

            html_writer = html_writer_for_outcome(outcome)
        save_outcome(
            outcome,
            out_dir,
            html_writer=html_writer if sc.outputs.html else None,
            plot_workers=plot_workers if plot_workers.count else None,
        )
        if html is not None:
            html_writer(html)
            print(f"animation: {html}", file=sys.stderr)
        if told:
            print(f"  results in {out_dir}")
        if s.diverged:
            return EXIT_SIM
        if not s.success:
            return EXIT_FAILED
        return EXIT_OK if told else EXIT_OUTPUT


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

    from .sweep import load_sweep, run_sweep, write_report

    if args.report is not None:
        if args.spec is not None:
            raise WmmError("give a sweep file or --report DIR, not both")
        folder = Path(args.report)
        if not (folder / "runs").is_dir():
            raise WmmError(f"--report {folder}: no runs/ folder: is it the --out of 'wmm sweep'?")
        print(f"report: {write_report(folder)}")
        return EXIT_OK
    if args.spec is None:
        raise WmmError("give a sweep file (or --report DIR)")
    if args.workers is not None and args.cluster is not None:
        raise WmmError("--workers and --cluster: choose one (the cluster has its own workers)")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise WmmError(f"--workers must be between 1 and 1024, got {args.workers}")
    # The scenes of generate blocks are made on the local cores the runs will use.
    spec = load_sweep(
        args.spec, duration=args.duration, workers=args.workers or os.cpu_count() or 1
    )
    out = Path(args.out) if args.out else Path("results") / "sweeps" / spec.name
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
            )
    finally:
        if bar is not None:
            bar.close()
    report = write_report(out, records)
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
