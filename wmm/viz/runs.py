"""Views of scenario runs: what ``wmm run --view/--html`` and ``wmm view DIR`` draw.

The glue between the scenario layer and the viewer: markers from a run (the
end-effector target, the GA's placements with their times, the desired and
travelled paths), a live viewer for a scenario, the recorded page of a finished
run, and the same page rebuilt from a results folder (scenario.json and
trajectory.csv) without running anything again.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..atomic import add_to_manifest, check_output_file, is_incomplete, read_manifest
from ..errors import OutputError, WmmError
from .export import Recording, write_html
from .live import LiveViewer
from .markers import Markers

__all__ = [
    "VIEW_ROWS",
    "LoadedRun",
    "html_writer_for_outcome",
    "live_viewer_for_scenario",
    "load_results",
    "markers_for_outcome",
    "write_results_html",
]


#: Most rows of a trajectory.csv a page is built from, evenly spaced through the file (a
#: run of a million samples is read in a few seconds and about ``VIEW_ROWS x columns x 8``
#: bytes): more than the page draws, at most DEFAULT_MAX_FRAMES frames
#: (:mod:`wmm.viz.export`) and MAX_PATH_POINTS points a path (:mod:`wmm.viz.scene`).
VIEW_ROWS = 10_000


def markers_for_outcome(outcome) -> Markers:
    """Markers of a finished :class:`~wmm.scenario.RunOutcome`."""
    traj = outcome.trajectory
    events = [
        (e.t, float(e.q_ga[0]), float(e.q_ga[1])) for e in outcome.planner.ga_events if e.success
    ]
    return Markers(
        ee_target=outcome.goal[:3],
        platform_targets=np.array(events) if events else None,
        desired_path=traj.X_d[:, :3] if len(traj.t) > 1 else None,
        ee_path=traj.X[:, :3] if len(traj.t) > 1 else None,
        platform_path=traj.X[:, 3:] if len(traj.t) > 1 else None,
    )


def html_writer_for_outcome(outcome) -> Callable[[Path], Path]:
    """``write(path)``: the self-contained animation of ``outcome``."""
    robot = outcome.built.robot
    markers = markers_for_outcome(outcome)
    obstacles = outcome.scenario.obstacles

    def write(path: Path) -> Path:
        return write_html(
            path,
            robot,
            outcome.trajectory,
            obstacles,
            markers,
            title=f"wmm: {outcome.scenario.name}",
        )

    return write


def live_viewer_for_scenario(
    scenario, built=None, wait: bool | float = False, open_browser: bool = False
) -> LiveViewer:
    """A live viewer of ``scenario``'s robot, obstacles and target, at its start.

    Args:
        scenario: the scenario; built: its :func:`~wmm.scenario.build` when the caller
            has it (the run then shares the robot and the scene), else it is built here.

    Raises:
        ScenarioError: the scenario does not fit its robot (as ``wmm validate``).
        ViewerError: the server cannot start (port in use, ...) or no browser connects in time.
    """
    if built is None:
        from ..scenario import build

        built = build(scenario)
    b = built
    markers = Markers(ee_target=np.array(scenario.target.ee))
    return LiveViewer(b.robot, scenario.obstacles, markers, q=b.q0, wait=wait, open=open_browser)


class LoadedRun(NamedTuple):
    """A finished run rebuilt from its results folder, for the viewer.

    Attributes:
        scenario: the run's scenario (from scenario.json); robot: the robot (its URDF
        loaded again); obstacles: the scenario's obstacles; markers: target, GA
        placements and paths; recording: the motion (t, q, X, X_d); record:
        scenario.json's content.
    """

    scenario: Any
    robot: Any
    obstacles: list
    markers: Markers
    recording: Recording
    record: dict


def load_results(results_dir: str | Path) -> LoadedRun:
    """A finished run (:class:`LoadedRun`) rebuilt from its results folder.

    Raises:
        WmmError: the folder, scenario.json or trajectory.csv is missing or malformed.
    """
    from ..model import Robot
    from ..results import RUN_RECORD_FORMAT, read_trajectory_csv
    from ..scenario import Scenario

    d = Path(results_dir)
    if not d.is_dir():
        raise WmmError(f"no results folder {d}")
    record_path = d / "scenario.json"
    if is_incomplete(d):
        raise WmmError(
            f"{d}: its results were being written when the run was interrupted, so they are "
            "incomplete; run the scenario again"
        )
    if not record_path.is_file():
        raise WmmError(f"{d} has no scenario.json: is it the --out folder of 'wmm run'?")
    try:
        record = json.loads(record_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise WmmError(f"{record_path}: not readable JSON ({type(exc).__name__}: {exc})") from None
    if not isinstance(record, dict) or record.get("format") != RUN_RECORD_FORMAT:
        found = record.get("format") if isinstance(record, dict) else None
        raise WmmError(
            f"{record_path}: not a run record of this wmm (format {found!r}, expected "
            f"{RUN_RECORD_FORMAT!r}); run the scenario again"
        )
    sc = Scenario.from_record(record.get("scenario"), source=str(record_path))
    try:
        goal = np.array(record["goal"], dtype=float)
        events = np.array(record.get("ga_events") or [], dtype=float).reshape(-1, 3)
        if goal.shape != (5,) or not np.all(np.isfinite(goal)) or not np.all(np.isfinite(events)):
            raise ValueError("goal must be 5 finite numbers, ga_events rows of 3")
    except (KeyError, TypeError, ValueError) as exc:
        raise WmmError(f"{record_path}: malformed ({type(exc).__name__}: {exc})") from None
    robot = Robot.from_urdf(
        sc.robot.urdf,
        wheels=sc.robot.wheels,
        ee_frame=sc.robot.ee_frame,
        lookahead=sc.robot.lookahead,
    )
    obstacles = list(sc.obstacles)
    cols = read_trajectory_csv(d / "trajectory.csv", max_rows=VIEW_ROWS)
    q_names = ["x_c", "y_c", "phi", *robot.arm_joint_names]
    task = ["x_e", "y_e", "z_e", "x_c", "y_c"]
    try:
        t = cols["t"]
        q = np.column_stack([cols[f"q_{n}"] for n in q_names])
        X = np.column_stack([cols[f"X_{n}"] for n in task])
        X_d = np.column_stack([cols[f"Xd_{n}"] for n in task])
    except KeyError as exc:
        raise WmmError(
            f"{d / 'trajectory.csv'}: missing column {exc} for robot {robot.name}"
        ) from exc
    paths = len(t) > 1  # a path needs two points (a run that diverged at once has one sample)
    markers = Markers(
        ee_target=goal[:3],
        platform_targets=events if len(events) else None,
        desired_path=X_d[:, :3] if paths else None,
        ee_path=X[:, :3] if paths else None,
        platform_path=X[:, 3:] if paths else None,
    )
    return LoadedRun(sc, robot, obstacles, markers, Recording.from_arrays(t, q, X, X_d), record)


def write_results_html(results_dir: str | Path, path: str | Path | None = None) -> Path:
    """Write the animation of a finished run (default: ``<results_dir>/view.html``).

    The default page is a write into wmm's own results folder, under the output rule
    (:mod:`wmm.atomic`): the folder must not be a symbolic link, and ``view.html`` must be
    new or one wmm wrote there (listed in the manifest), never a link. ``path``, a file the
    user names, is written where it resolves (:func:`~wmm.atomic.check_output_file`).

    Raises:
        OutputError: the page cannot be written there (naming why); WmmError: the folder
            is not a run's results.
    """
    given_dir = Path(results_dir)
    folder = Path(os.path.realpath(given_dir))
    if path is None:
        out = _default_page(given_dir, folder)
    else:
        results = [folder / n for n in (read_manifest(folder) or ()) if n != "view.html"]
        results += [folder / n for n in ("summary.json", "scenario.json", "trajectory.csv")]
        out = check_output_file(Path(path), "--html", protect=tuple(results))
    run = load_results(results_dir)
    if out.parent == folder:  # a page beside the results: a later run may replace it
        add_to_manifest(folder, out.name)  # listed first: a page cut short is still wmm's
    return write_html(
        out,
        run.robot,
        run.recording,
        run.obstacles,
        run.markers,
        title=f"wmm: {run.scenario.name}",
    )


def _default_page(given: Path, folder: Path) -> Path:
    """``folder/view.html``, checked against the output rule (:func:`write_results_html`)."""
    if os.path.islink(given):
        raise OutputError(
            f"{given}: is a symbolic link (wmm never writes through a link); give the folder "
            "it points to, or --html FILE"
        )
    page = folder / "view.html"
    if os.path.lexists(page):
        if os.path.islink(page):
            raise OutputError(
                f"cannot write {given / 'view.html'}: it is a symbolic link (wmm never writes "
                "through a link); remove it, or give --html FILE"
            )
        if "view.html" not in (read_manifest(folder) or ()):
            raise OutputError(
                f"cannot write {given / 'view.html'}: a file wmm did not write is there "
                "(the folder's manifest does not list it); remove it, or give --html FILE"
            )
    return check_output_file(page, "--html")
