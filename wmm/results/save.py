"""Save a scenario run: summary.json, trajectory.csv, plots, the resolved scenario; atomically."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from ..atomic import atomic_output_dir
from .plots import PlotData, write_plots
from .writer import write_json, write_trajectory_csv

__all__ = ["RUN_RECORD_FORMAT", "plot_data", "run_record", "save_outcome"]


#: The layout of scenario.json (``format``): the resolved scenario and what the run added.
RUN_RECORD_FORMAT = "wmm-run/2"


def run_record(outcome) -> dict:
    """scenario.json: the resolved scenario (:meth:`~wmm.scenario.Scenario.to_record`, what
    ``wmm view`` rebuilds the scene from) and what the run decided: the goal (the GA's
    platform target) and the GA's placements during the motion."""
    return {
        "format": RUN_RECORD_FORMAT,
        "scenario": outcome.scenario.to_record(),
        "goal": [float(x) for x in outcome.goal],
        "ga_events": [
            [e.t, float(e.q_ga[0]), float(e.q_ga[1])]
            for e in outcome.planner.ga_events
            if e.success
        ],
    }


def plot_data(outcome) -> PlotData:
    """:class:`PlotData` of a finished run."""
    traj, rec, sc = outcome.trajectory, outcome.planner, outcome.scenario
    phi_d = np.interp(traj.t, rec.t, np.unwrap(rec.phi_d)) if len(rec.t) else None
    return PlotData(
        traj.t,
        traj.q,
        traj.X,
        traj.X_d,
        traj.arm_manipulability,
        outcome.clearance,
        outcome.built.robot.arm_joint_names,
        sc.obstacles,
        outcome.goal,
        phi_d,
        [(e.t, float(e.q_ga[0]), float(e.q_ga[1])) for e in rec.ga_events if e.success],
        {
            "GA threshold": sc.ga.manipulability_threshold,
            "GA trigger": sc.planner.ga_trigger,
            "floor": sc.planner.manipulability_floor,
        },
        sc.potential.rho_0,
        sc.name,
        [
            outcome.built.robot.urdf.joint_type(n) or "revolute"
            for n in outcome.built.robot.arm_joint_names
        ],
        outcome.ground_clearance,
        sc.potential.ground_rho_0,
    )


def save_outcome(outcome, out_dir: str | Path, html_writer=None) -> Path:
    """Write a run's results into ``out_dir`` (replacing it), all or nothing.

    Args:
        outcome: a :class:`~wmm.scenario.RunOutcome`.
        out_dir: the results folder.
        html_writer: ``write(path)`` for view.html, or None.
    """
    sc = outcome.scenario
    with atomic_output_dir(out_dir) as tmp:
        write_json(tmp / "summary.json", outcome.summary.to_json())
        write_json(tmp / "scenario.json", run_record(outcome))
        if sc.path is not None:
            shutil.copyfile(sc.path, tmp / "scenario.yaml")
        if sc.outputs.csv:
            write_trajectory_csv(
                tmp / "trajectory.csv",
                outcome.built.robot,
                outcome.trajectory,
                outcome.clearance,
                outcome.ground_clearance,
            )
        if sc.outputs.plots:
            write_plots(tmp, plot_data(outcome))
        if html_writer is not None:
            html_writer(tmp / "view.html")
    return Path(out_dir).resolve()
