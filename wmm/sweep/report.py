"""The report of a sweep, from its run records alone: runs.csv, report.md and three plots.

* ``runs.csv``: one row per run: its key, scenario, method, seed, grid point,
  status (``done``, ``refused`` before the run, ``error``), then the summary's keys
  (nested values as JSON text) and the worker's measures (path lengths, obstacle
  density, wall time).
* ``report.md``: per method, the success rate with its 95 % Wilson score interval
  (Wilson 1927: better than the normal approximation near 0 and 1 and for small
  samples), the failures by cause, collisions, joint-limit excess after the start
  transient, the time to goal and the path length (median, 90th percentile, of the
  runs that succeeded), the smallest manipulability after the start transient
  (median, 10th percentile), the wall time; and the paired comparison of every two
  methods on the scenes both ran.
* ``success_vs_density.png``, ``min_manipulability.png``, ``time_to_goal.png``.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OutputError
from ..scenario import RunSummary

__all__ = ["REPORT_FILES", "failure_cause", "wilson_interval", "write_report"]

REPORT_FILES = (
    "runs.csv",
    "report.md",
    "success_vs_density.png",
    "min_manipulability.png",
    "time_to_goal.png",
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


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The 95 % Wilson score interval of the rate ``successes / n`` (``(nan, nan)`` for 0)."""
    if n <= 0:
        return math.nan, math.nan
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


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


def _q(values, q) -> float:
    return float(np.quantile(values, q)) if len(values) else math.nan


def _fmt(x, spec=".3g") -> str:
    return (
        "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)
    )


def _late_excess(s: dict) -> float:
    worst = 0.0
    for v in (s.get("joint_limit_violations") or {}).values():
        late = v.get("max_excess_after_transient")
        worst = max(worst, late or 0.0)
    return worst


def _method_table(records: list[dict], methods: list[str]) -> list[str]:
    lines = [
        "| method | runs | success | 95 % interval | collisions (runs) | joint-limit excess after the transient (runs, max) | time to goal [s] median / p90 | platform path [m] median / p90 | min manipulability after the transient median / p10 | wall [s] median / total |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for m in methods:
        rs = [r for r in records if r["method"] == m]
        n = len(rs)
        ok = [r for r in rs if r["success"]]
        lo, hi = wilson_interval(len(ok), n)
        sums = [r["summary"] for r in rs if r.get("summary")]
        coll = sum(1 for s in sums if s["collisions"])
        excess = [_late_excess(s) for s in sums]
        late = [e for e in excess if e > 0]
        times = [r["summary"]["sim_time_s"] for r in ok]
        paths = [r["measures"].get("platform_path_m", math.nan) for r in ok]
        manip = [
            s["min_manipulability_after_transient"]
            for s in sums
            if s.get("min_manipulability_after_transient") is not None
        ]
        walls = [r["measures"].get("wall_time_s", math.nan) for r in rs]
        lines.append(
            f"| {m} | {n} | {len(ok)} ({100 * len(ok) / n if n else math.nan:.1f} %) | "
            f"{100 * lo:.1f}-{100 * hi:.1f} % | {coll} | {len(late)}, {_fmt(max(late) if late else 0.0)} | "
            f"{_fmt(_q(times, 0.5), '.1f')} / {_fmt(_q(times, 0.9), '.1f')} | "
            f"{_fmt(_q(paths, 0.5), '.1f')} / {_fmt(_q(paths, 0.9), '.1f')} | "
            f"{_fmt(_q(manip, 0.5), '.3f')} / {_fmt(_q(manip, 0.1), '.3f')} | "
            f"{_fmt(_q(walls, 0.5), '.1f')} / {_fmt(float(np.nansum(walls)), '.0f')} |"
        )
    return lines


def _causes_table(records: list[dict], methods: list[str]) -> list[str]:
    causes = Counter(failure_cause(r) for r in records if not r["success"])
    names = [c for c, _ in causes.most_common()]
    if not names:
        return ["No run failed."]
    lines = ["| method | " + " | ".join(names) + " |", "| --- |" + " --- |" * len(names)]
    for m in methods:
        c = Counter(failure_cause(r) for r in records if r["method"] == m and not r["success"])
        lines.append(f"| {m} | " + " | ".join(str(c.get(n, 0)) for n in names) + " |")
    return lines


def _paired(records: list[dict], methods: list[str]) -> list[str]:
    """For every two methods: on the scenes both ran, how often each succeeded where the
    other failed (the comparison that does not depend on which scenes a method ran)."""
    by = defaultdict(dict)
    for r in records:
        by[(r["scenario"], r["seed"], json.dumps(r["grid"], sort_keys=True))][r["method"]] = r[
            "success"
        ]
    lines = [
        "| A | B | scenes both ran | A succeeded, B failed | B succeeded, A failed | both | neither |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for i, a in enumerate(methods):
        for b in methods[i + 1 :]:
            pairs = [(v[a], v[b]) for v in by.values() if a in v and b in v]
            if not pairs:
                continue
            ab = sum(1 for x, y in pairs if x and not y)
            ba = sum(1 for x, y in pairs if y and not x)
            both = sum(1 for x, y in pairs if x and y)
            lines.append(
                f"| {a} | {b} | {len(pairs)} | {ab} | {ba} | {both} | {len(pairs) - ab - ba - both} |"
            )
    return lines


def _plots(records: list[dict], methods: list[str]) -> dict[str, bytes]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = {}
    dens = np.array(
        [r.get("measures", {}).get("obstacle_density", math.nan) for r in records], float
    )
    finite = dens[np.isfinite(dens)]
    edges = (
        np.unique(np.quantile(finite, np.linspace(0, 1, 6)))
        if len(finite)
        else np.array([0.0, 1.0])
    )
    fig, ax = plt.subplots(figsize=(7, 4))
    for m in methods:
        xs, ys = [], []
        for lo, hi in itertools.pairwise(edges):
            sel = [
                r for r, d in zip(records, dens, strict=True) if r["method"] == m and lo <= d <= hi
            ]
            if sel:
                xs.append(0.5 * (lo + hi))
                ys.append(100.0 * sum(r["success"] for r in sel) / len(sel))
        ax.plot(xs, ys, marker="o", label=m)
    ax.set_xlabel("obstacle density (footprint area / start-target area)")
    ax.set_ylabel("success [%]")
    ax.set_ylim(-5, 105)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower left")
    out["success_vs_density.png"] = fig
    for name, values, label in (
        (
            "min_manipulability.png",
            lambda m: [
                r["summary"]["min_manipulability_after_transient"]
                for r in records
                if r["method"] == m
                and r.get("summary")
                and r["summary"].get("min_manipulability_after_transient") is not None
            ],
            "min arm manipulability after the start transient",
        ),
        (
            "time_to_goal.png",
            lambda m: [
                r["summary"]["sim_time_s"] for r in records if r["method"] == m and r["success"]
            ],
            "time to goal [s] (runs that succeeded)",
        ),
    ):
        fig, ax = plt.subplots(figsize=(7, 4))
        data = [values(m) for m in methods]
        keep = [i for i, d in enumerate(data) if d]
        if keep:
            ax.boxplot([data[i] for i in keep], tick_labels=[methods[i] for i in keep])
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
        out[name] = fig
    pngs = {}
    for name, fig in out.items():
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        plt.close(fig)
        pngs[name] = buf.getvalue()
    return pngs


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
        sweep = json.loads((folder / "sweep.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        sweep = {"name": folder.name}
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
    scenes = len({(r["scenario"], r["source"]) for r in recs})
    text = [
        f"# Sweep {sweep.get('name', folder.name)}",
        "",
        f"{len(recs)} runs: {scenes} scenes x {len(methods)} methods"
        + (f" ({', '.join(methods)})" if methods else "")
        + f". Sweep file: `{sweep.get('file', '?')}`. Written by `wmm sweep --report` from the run records alone.",
        "",
        "## Per method",
        "",
        *_method_table(recs, methods),
        "",
        "Success: goal reached and every check of docs/cli.md passed. Time to goal and path length are over the runs that succeeded; the manipulability is the arm's position-Jacobian manipulability after the start transient.",
        "",
        "## Failures by cause",
        "",
        *_causes_table(recs, methods),
        "",
        "## Paired: the same scenes",
        "",
        *_paired(recs, methods),
        "",
        "Plots: `success_vs_density.png`, `min_manipulability.png`, `time_to_goal.png`.",
        "",
    ]
    path = owned.write("report.md", "\n".join(text))
    if recs:
        for name, png in _plots(recs, methods).items():
            owned.write(name, png)
    return path


def runs_table(records: dict[str, dict]) -> list[dict[str, Any]]:
    """The rows of runs.csv as dicts (for tests and notebooks)."""
    header, rows = _rows(sorted(records.values(), key=lambda r: r["key"]))
    return [dict(zip(header, row, strict=True)) for row in rows]
