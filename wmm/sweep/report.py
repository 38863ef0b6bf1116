"""The report of a sweep, from its run records alone: runs.csv, report.md and its plots.

* ``runs.csv``: one row per run: its key, scenario, method, seed, grid point,
  status (``done``, ``refused`` before the run, ``error``), then the summary's keys
  (nested values as JSON text) and the worker's measures (path lengths, obstacle
  density, wall time).
* ``report.md``, made from runs.csv's rows alone (:func:`sections`; docs/make_results.py
  makes the results page with the same functions): first, per robot and method, the
  success rate with its 95 % Wilson score interval, collisions, joint-limit excess
  after the start transient, the smallest clearance, the time to goal and the path
  length (median, 90th percentile, of the runs that succeeded), the smallest
  manipulability after the start transient (smallest, 10th percentile, median), GA
  calls and wall time; then the failures by cause, success by scene kind, and the
  paired comparison of every two methods on the scenes both ran (exact McNemar test of
  success; Wilcoxon signed-rank test, median paired difference and its interval for
  each measure; by robot too) and each measure's quantiles. Every statistic is
  :mod:`wmm.sweep.paired`'s (scipy.stats).
* ``success_vs_density.png`` and ``cdf_MEASURE.png``, the empirical distribution of
  each measure of :data:`wmm.sweep.paired.DEFAULT_MEASURES` per method.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import itertools
import json
import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OutputError
from ..scenario import RunSummary
from . import paired
from .paired import Row, wilson_interval
from .records import validate_sweep_json

__all__ = [
    "REPORT_FILES",
    "causes_table",
    "density_plot",
    "failure_cause",
    "method_table",
    "runs_table",
    "sections",
    "wilson_interval",
    "write_report",
]

REPORT_FILES = (
    "runs.csv",
    "report.md",
    "success_vs_density.png",
    *(f"cdf_{m}.png" for m in paired.DEFAULT_MEASURES),
)

#: Causes of failure, in the order they are tried on a run's reason (first match wins).
_CAUSES = (
    ("no route", "no route"),
    ("stalled (local minimum)", "stall: local minimum"),  # the planner's or the reactive QP's
    ("stalled (no progress)", "stall: no progress"),
    ("stalled", "stall"),
    ("in collision", "collision"),
    ("in the ground", "arm in the ground"),
    ("beyond their URDF limits", "joint limit"),
    ("manipulability fell", "manipulability floor"),
    ("start transient never ended", "start transient never ended"),
    ("reached the end of the run", "time ran out"),
)


def failure_cause(rec: dict) -> str | None:
    """Why a run failed, in a word or two (None: it succeeded). The first failed check
    counts; a diverged simulation and a run refused or crashed are causes of their own."""
    if rec.get("success"):
        return None
    if rec["status"] == "error":
        return "error"
    reason = rec.get("reason") or ""
    if rec["status"] == "refused":
        return "no route" if "no collision-free way" in reason else "refused"
    if (rec.get("summary") or {}).get("status") == "diverged":
        return "diverged"
    # The summary's reason is why the run ended, then every failed check.
    parts = [p.strip() for p in reason.split(";")]
    goal = parts[0].startswith("goal reached")
    for part in parts[1:] if goal else parts:
        for needle, cause in _CAUSES:
            if needle in part:
                return cause
    return "other"


#: runs.csv's first columns: the run's identity; ``run`` is ``done``, ``refused`` (before
#: the run: no route, a target out of reach) or ``error`` (it raised, or its worker died),
#: ``error`` the message of the last two; then the summary's keys.
_CSV_HEAD = ("key", "source", "method", "seed", "grid", "run", "error", "cause")


def _rows(records: list[dict]) -> tuple[list[str], list[list[str]]]:
    keys = list(RunSummary.keys())
    measure_keys = sorted({k for r in records for k in r.get("measures", {})})
    header = [*_CSV_HEAD, *keys, *(f"measure_{k}" for k in measure_keys), "attempts"]
    out = []
    for r in records:
        s = r.get("summary") or {}
        row = [
            r["key"],
            r["source"],
            r["method"],
            "" if r["seed"] is None else str(r["seed"]),
            json.dumps(r["grid"], sort_keys=True) if r["grid"] else "",
            r["status"],
            "" if r["status"] == "done" else (r.get("reason") or ""),
            failure_cause(r) or "",
        ]
        for k in keys:
            v = s.get(k)
            row.append(
                ""
                if v is None
                else json.dumps(v, sort_keys=True)
                if isinstance(v, (dict, list))
                else repr(v)
                if isinstance(v, float)
                else str(v)
            )
        m = r.get("measures", {})
        row += [("" if m.get(k) is None else repr(m[k])) for k in measure_keys]
        row.append(str(1 + len(r.get("failures", []))))
        out.append(row)
    return header, out


def _dicts(header: list[str], rows: list[list[str]]) -> list[dict[str, str]]:
    return [dict(zip(header, row, strict=True)) for row in rows]


def _late_excess(row: Row) -> float:
    """The largest joint-limit excess after the start transient [rad or m], 0 for none."""
    worst = 0.0
    for v in json.loads(row.get("joint_limit_violations") or "{}").values():
        worst = max(worst, v.get("max_excess_after_transient") or 0.0)
    return worst


#: The headline table's measures: time to goal and platform path over the runs that
#: succeeded (a stalled run's path says where it stopped, not how it went).
_HEADLINE = (
    paired.MEASURES["min_clearance_m"],
    paired.MEASURES["time_to_goal_s"],
    dataclasses.replace(paired.MEASURES["platform_path_m"], success_only=True),
    paired.MEASURES["min_manipulability_after_transient"],
    paired.MEASURES["ga_calls"],
    paired.MEASURES["wall_time_s"],
)


def method_table(rows: Sequence[Row], methods: Sequence[str]) -> list[str]:
    """The headline table's Markdown lines, one row per robot and method: runs, success
    with its 95 % Wilson interval, collisions, joint-limit excess after the transient,
    the smallest clearance [m], time to goal [s] and platform path [m] (median, 90th
    percentile, of the runs that succeeded), the smallest manipulability after the start
    transient (smallest, 10th percentile, median), GA calls (median), wall time [s]
    (median, largest).

    ``rows``: runs.csv's rows (every value a string); a run refused before it started
    counts as a failure of its scene's robot."""
    num = paired.fmt_number
    lines = [
        "| robot | method | runs | success | 95 % interval | collisions (runs) "
        "| joint-limit excess after the transient (runs, largest) | smallest clearance [m] "
        "| time to goal [s] median / p90 | platform path [m] median / p90 "
        "| min manipulability after the transient smallest / p10 / median "
        "| GA calls median | wall time [s] median / largest |",
        "|" + " --- |" * 13,
    ]
    success = paired.success_table(rows, ("robot", "method"), methods)
    grouped = paired.groups(rows, ("robot", "method"), methods)
    for s in success.rows:
        robot, method = s.group
        rs = grouped[s.group]
        q = {
            t.measure: dict(t.quantiles)
            for t in paired.quantile_table(rs, _HEADLINE, [method], q=(0.0, 0.1, 0.5, 0.9, 1.0))
        }
        excess = [e for e in map(_late_excess, rs) if e > 0]
        clear, time, path, manip, ga, wall = (q[m.name] for m in _HEADLINE)
        lines.append(
            f"| {robot} | `{method}` | {s.runs} "
            f"| {s.successes} ({num(100 * s.rate)} %) "
            f"| {paired.fmt_interval(100 * s.low, 100 * s.high, ' %')} "
            f"| {sum(1 for r in rs if int(r.get('collisions') or 0))} "
            f"| {len(excess)}, {num(max(excess, default=0.0))} | {num(clear[0.0])} "
            f"| {num(time[0.5])} / {num(time[0.9])} | {num(path[0.5])} / {num(path[0.9])} "
            f"| {num(manip[0.0])} / {num(manip[0.1])} / {num(manip[0.5])} | {num(ga[0.5])} "
            f"| {num(wall[0.5])} / {num(wall[1.0])} |"
        )
    return lines


def causes_table(rows: Sequence[Row], methods: Sequence[str]) -> list[str]:
    """The Markdown lines of the failures by cause (:func:`failure_cause`) per method."""
    failed = [r for r in rows if r["success"] != "True"]
    names = [c for c, _ in Counter(r["cause"] for r in failed).most_common()]
    if not names:
        return ["No run failed."]
    lines = ["| method | " + " | ".join(names) + " |", "| --- |" + " --- |" * len(names)]
    for m in methods:
        c = Counter(r["cause"] for r in failed if r["method"] == m)
        lines.append(f"| `{m}` | " + " | ".join(str(c.get(n, 0)) for n in names) + " |")
    return lines


def sections(rows: Sequence[Row], methods: Sequence[str], level: int = 2) -> list[str]:
    """report.md's tables as Markdown lines, headings at ``level``: the headline table
    (:func:`method_table`), failures by cause, success by scene kind, the paired
    comparison of every two methods (exact McNemar test of success, Wilcoxon signed-rank
    test of each measure with the median paired difference and its 95 % interval; by
    robot too when the rows hold several robots) and each measure's quantiles.

    ``rows``: runs.csv's rows (every value a string, :class:`csv.DictReader`'s), refused
    runs included; ``methods``: the methods in the order of the tables.
    """
    h = "#" * level
    pairs = [paired.paired_tests(rows, a, b) for a, b in itertools.combinations(methods, 2)]
    robots = {g for (g,) in paired.groups(rows, ("robot",))}
    text = [
        f"{h} Per robot and method",
        "",
        *method_table(rows, methods),
        "",
        "Success: goal reached and every check of `wmm run` passed (no collision, no joint "
        "past its URDF limits after the start transient, the manipulability above its "
        "floor); a run refused before it started is a failure. The interval is the 95 % "
        "Wilson score interval. Time to goal and platform path are over the runs that "
        "succeeded; the manipulability is the arm's position-Jacobian manipulability "
        "[m^3] after the start transient; the smallest clearance is over the runs with "
        "obstacles (negative where a body went into one).",
        "",
        f"{h} Failures by cause",
        "",
        *causes_table(rows, methods),
        "",
        f"{h} Success by scene kind",
        "",
        *paired.markdown_success(paired.success_table(rows, ("kind", "method"), methods)),
        "",
        f"{h} Paired: the same scenes",
        "",
    ]
    if not pairs:
        return [*text, "One method: nothing to pair.", ""]
    text += [
        "Method B against method A on the scenes both ran. Success: the exact McNemar "
        "test (two-sided) of the scenes only A and only B succeeded on. Each measure: "
        "the median of the paired differences B - A with its exact distribution-free "
        "95 % interval, and the two-sided Wilcoxon signed-rank test of the differences "
        "(pairs with a missing or infinite value left out; time to goal over the pairs "
        "where both succeeded). Control effort is the norm of the joints' peak torques.",
        "",
        f"{h}# Success",
        "",
        *paired.markdown_mcnemar(pairs),
        "",
        f"{h}# Measures",
        "",
        *paired.markdown_measures(pairs),
        "",
    ]
    if len(robots) > 1:
        by_robot = [
            c
            for a, b in itertools.combinations(methods, 2)
            for c in paired.paired_by(rows, a, b, ("robot",))
        ]
        text += [
            f"{h}# Success per robot",
            "",
            *paired.markdown_mcnemar(by_robot, group=("robot",)),
            "",
            f"{h}# Measures per robot",
            "",
            *paired.markdown_measures(by_robot, group=("robot",)),
            "",
        ]
    return [
        *text,
        f"{h} Distributions",
        "",
        "Each method over all its runs, unpaired (time to goal: the runs that succeeded).",
        "",
        *paired.markdown_quantiles(paired.quantile_table(rows, methods=methods)),
        "",
    ]


def density_plot(rows: Sequence[Row], methods: Sequence[str]) -> bytes:
    """A PNG of each method's success rate [%] against the scenes' obstacle density, in
    five bins of equal counts; the same bytes for the same rows."""
    from matplotlib.figure import Figure

    dens = np.array([_float(r.get("measure_obstacle_density", "")) for r in rows], float)
    finite = dens[np.isfinite(dens)]
    edges = (
        np.unique(np.quantile(finite, np.linspace(0, 1, 6)))
        if len(finite)
        else np.array([0.0, 1.0])
    )
    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
    for m in methods:
        xs, ys = [], []
        for lo, hi in itertools.pairwise(edges):
            sel = [r for r, d in zip(rows, dens, strict=True) if r["method"] == m and lo <= d <= hi]
            if sel:
                xs.append(0.5 * (lo + hi))
                ys.append(100.0 * sum(r["success"] == "True" for r in sel) / len(sel))
        ax.plot(xs, ys, marker="o", label=m)
    ax.set_xlabel("obstacle density (footprint area / start-target area)")
    ax.set_ylabel("success [%]")
    ax.set_ylim(-5, 105)
    ax.grid(True, alpha=0.3)
    if ax.lines:
        ax.legend(loc="best")
    return paired.figure_png(fig)


def _float(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def _plots(rows: Sequence[Row], methods: Sequence[str]) -> dict[str, bytes]:
    """REPORT_FILES' plots: success against density, the CDF of each measure."""
    return {
        "success_vs_density.png": density_plot(rows, methods),
        **paired.cdf_plots(rows, methods=methods),
    }


def write_report(folder, records: dict[str, dict] | None = None) -> Path:
    """Write runs.csv, report.md and the plots into ``folder`` from its run records (read
    from ``folder/runs`` when not given); return report.md's path.

    ``folder``: a sweep folder's path (``wmm sweep --report DIR``: checked, and locked
    while the report is written, as :func:`~wmm.sweep.execute.run_sweep` does), or the
    open :class:`~wmm.atomic.OwnedFolder` of a running sweep. Only files wmm wrote there
    are replaced (the output rule of :mod:`wmm.atomic`).

    Raises:
        OutputError: the folder is not a sweep folder of wmm's, holds what wmm did not
            write there, or another process is writing into it.
    """
    from ..atomic import OwnedFolder
    from .execute import sweep_folder

    if isinstance(folder, OwnedFolder):
        return _write_report(folder, records)
    owned = sweep_folder(folder, "--report")
    owned.check()
    if not owned.exists():
        raise OutputError(f"--report {folder}: no such folder")
    with owned.open():
        return _write_report(owned, records)


def _write_report(owned, records: dict[str, dict] | None) -> Path:
    from .execute import read_runs

    folder = owned.path
    records = read_runs(folder) if records is None else records
    try:
        text = json.loads((folder / "sweep.json").read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        text = None
    # Untrusted input: a tampered sweep.json is named in a warning and not used.
    sweep = (None if text is None else validate_sweep_json(text, folder / "sweep.json")) or {
        "name": folder.name
    }
    recs = sorted(
        records.values(), key=lambda r: (r["method"], r["scenario"], str(r["seed"]), r["key"])
    )
    methods = list(
        dict.fromkeys((sweep.get("spec") or {}).get("methods", {}) or [r["method"] for r in recs])
    )
    methods = [m for m in methods if any(r["method"] == m for r in recs)]
    header, rows = _rows(recs)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    owned.write("runs.csv", buf.getvalue())
    table = _dicts(header, rows)
    scenes = len({paired.scene_of(r) for r in table})
    text = [
        f"# Sweep {sweep.get('name', folder.name)}",
        "",
        f"{len(recs)} runs: {scenes} scenes x {len(methods)} methods"
        + (f" ({', '.join(methods)})" if methods else "")
        + f". Sweep file: `{sweep.get('file', '?')}`. Written by `wmm sweep --report` from the run records alone.",
        "",
        *sections(table, methods),
        "Plots: " + ", ".join(f"`{n}`" for n in REPORT_FILES[2:]) + ".",
        "",
    ]
    path = owned.write("report.md", "\n".join(text))
    if recs:
        for name, png in _plots(table, methods).items():
            owned.write(name, png)
    return path


def runs_table(records: dict[str, dict]) -> list[dict[str, Any]]:
    """The rows of runs.csv as dicts (for tests and notebooks)."""
    header, rows = _rows(sorted(records.values(), key=lambda r: r["key"]))
    return [dict(zip(header, row, strict=True)) for row in rows]
