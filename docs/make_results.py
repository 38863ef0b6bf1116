"""Write docs/results.md and its plots from the rows in docs/data/*.csv.

    python docs/make_results.py            # rewrite docs/results.md and docs/img/results/
    python docs/make_results.py --check    # exit 1 if docs/results.md is not what the data give

The tables and plots users read are computed here from the committed rows, never typed
by hand; tests/test_docs.py checks that the committed page is the regenerated one.

* ``benchmark-methods-*.csv``: the ``runs.csv`` of a sweep (``wmm sweep``, one row per
  run: the run's key, method, status, then summary.json's keys and the worker's
  measures). Tables per robot and method, by failure cause, by scene kind (the
  generator gives scene ``i`` the layout ``KINDS[i % 4]``), paired with exact McNemar
  tests; plots of success against obstacle density, the smallest manipulability and
  the time to goal.
* any other CSV: shown as it is, a table of its rows.
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import json
import math
import sys
from collections import Counter
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # wmm from this checkout when it is not installed

from wmm.scenes import KINDS  # noqa: E402
from wmm.sweep import wilson_interval  # noqa: E402

#: Method names in the order of the tables, then any other in the order met.
METHOD_ORDER = ("route-ga", "no-ga", "paper", "qp")
METHODS = {
    "route-ga": "the paper's method following the platform's global route (the default)",
    "no-ga": "the route, with the GA placing the platform at the target only (none during the motion)",
    "paper": "the paper's method as published (`planner.guide: none`)",
    "qp": "the reactive-QP baseline (`method: reactive_qp`, docs/baselines.md)",
}
ROBOTS = {"wmm": "paper's robot", "tiago": "TIAGo"}
PLOTS = ("success_vs_density.png", "min_manipulability.png", "time_to_goal.png")


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan


def _q(values: list[float], q: float) -> float:
    return float(np.quantile(values, q)) if values else math.nan


def _g(x: float, spec: str = ".3g") -> str:
    return "n/a" if not math.isfinite(x) else format(x, spec)


def _late_excess(row: dict) -> float:
    worst = 0.0
    for v in json.loads(row["joint_limit_violations"] or "{}").values():
        worst = max(worst, v.get("max_excess_after_transient") or 0.0)
    return worst


def _kind(row: dict) -> str:
    return KINDS[int(row["scenario"].rsplit("_", 1)[1]) % len(KINDS)]


def _mcnemar(b: int, c: int) -> float:
    """Exact two-sided McNemar p of ``b`` against ``c`` discordant pairs."""
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n
    return min(1.0, 2.0 * tail)


def _methods(rows: list[dict]) -> list[str]:
    met = list(dict.fromkeys(r["method"] for r in rows))
    return [m for m in METHOD_ORDER if m in met] + [m for m in met if m not in METHOD_ORDER]


def _robot_table(rows: list[dict], methods: list[str]) -> list[str]:
    lines = [
        "| robot | method | runs | success | 95 % interval (Wilson) | collisions (runs) "
        "| joint-limit excess after the transient (runs) | smallest clearance [m] "
        "| time to goal [s] median / p90 | min manipulability after the transient min / p10 / median "
        "| GA calls median |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    robots = list(dict.fromkeys(r["robot"] for r in rows))
    for robot, m in itertools.product(robots, methods):
        rs = [r for r in rows if r["robot"] == robot and r["method"] == m]
        if not rs:
            continue
        ok = [r for r in rs if r["success"] == "True"]
        lo, hi = wilson_interval(len(ok), len(rs))
        times = [_float(r["sim_time_s"]) for r in ok]
        manip = [
            _float(r["min_manipulability_after_transient"])
            for r in rs
            if r["min_manipulability_after_transient"]
        ]
        clear = min(_float(r["min_clearance_m"]) for r in rs)
        lines.append(
            f"| {ROBOTS.get(robot, robot)} | `{m}` | {len(rs)} | {len(ok)} ({100 * len(ok) / len(rs):.1f} %) "
            f"| {100 * lo:.1f}-{100 * hi:.1f} % | {sum(1 for r in rs if int(r['collisions']))} "
            f"| {sum(1 for r in rs if _late_excess(r) > 0)} | {clear:.3f} "
            f"| {_g(_q(times, 0.5), '.1f')} / {_g(_q(times, 0.9), '.1f')} "
            f"| {_g(min(manip) if manip else math.nan)} / {_g(_q(manip, 0.1))} / {_g(_q(manip, 0.5))} "
            f"| {_g(_q([_float(r['ga_calls']) for r in rs], 0.5), '.0f')} |"
        )
    return lines


def _causes_table(rows: list[dict], methods: list[str]) -> list[str]:
    causes = [
        c for c, _ in Counter(r["cause"] for r in rows if r["success"] != "True").most_common()
    ]
    if not causes:
        return ["No run failed."]
    lines = ["| method | " + " | ".join(causes) + " |", "| --- |" + " --- |" * len(causes)]
    for m in methods:
        c = Counter(r["cause"] for r in rows if r["method"] == m and r["success"] != "True")
        lines.append(f"| `{m}` | " + " | ".join(str(c.get(n, 0)) for n in causes) + " |")
    return lines


def _kind_table(rows: list[dict], methods: list[str]) -> list[str]:
    lines = [
        "| scene kind | scenes | " + " | ".join(f"`{m}`" for m in methods) + " |",
        "| --- | --- |" + " --- |" * len(methods),
    ]
    for kind in KINDS:
        scenes = {(r["robot"], r["scenario"]) for r in rows if _kind(r) == kind}
        cells = []
        for m in methods:
            rs = [r for r in rows if r["method"] == m and _kind(r) == kind]
            cells.append(f"{sum(r['success'] == 'True' for r in rs)}/{len(rs)}")
        lines.append(f"| {kind} | {len(scenes)} | " + " | ".join(cells) + " |")
    return lines


def _paired_table(rows: list[dict], methods: list[str]) -> list[str]:
    by: dict[tuple, dict[str, bool]] = {}
    for r in rows:
        by.setdefault((r["robot"], r["scenario"], r["seed"], r["grid"]), {})[r["method"]] = (
            r["success"] == "True"
        )
    lines = [
        "| A | B | scenes both ran | A succeeded, B failed | B succeeded, A failed | both | neither | exact McNemar p |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for a, b in itertools.combinations(methods, 2):
        pairs = [(v[a], v[b]) for v in by.values() if a in v and b in v]
        n10 = sum(1 for x, y in pairs if x and not y)
        n01 = sum(1 for x, y in pairs if y and not x)
        lines.append(
            f"| `{a}` | `{b}` | {len(pairs)} | {n10} | {n01} | {sum(1 for x, y in pairs if x and y)} "
            f"| {sum(1 for x, y in pairs if not x and not y)} | {_mcnemar(n10, n01):.2g} |"
        )
    return lines


def _plots(rows: list[dict], methods: list[str]) -> dict[str, bytes]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = {}
    dens = np.array([_float(r["measure_obstacle_density"]) for r in rows])
    edges = np.unique(np.quantile(dens[np.isfinite(dens)], np.linspace(0, 1, 6)))
    fig, ax = plt.subplots(figsize=(7, 4))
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
    ax.legend(loc="center right")
    figs["success_vs_density.png"] = fig
    for name, column, only_ok, label in (
        ("min_manipulability.png", "min_manipulability_after_transient", False,
         "min arm manipulability after the start transient"),
        ("time_to_goal.png", "sim_time_s", True, "time to goal [s] (runs that succeeded)"),
    ):  # fmt: skip
        data = [
            [
                _float(r[column])
                for r in rows
                if r["method"] == m and r[column] and (r["success"] == "True" or not only_ok)
            ]
            for m in methods
        ]
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.boxplot(data, tick_labels=methods)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
        figs[name] = fig
    out = {}
    for name, fig in figs.items():
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
        plt.close(fig)
        out[name] = buf.getvalue()
    return out


def _benchmark(path: Path) -> tuple[list[str], dict[str, bytes]]:
    with path.open(newline="", encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if r["run"] == "done"]
    methods = _methods(rows)
    scenes = {(r["robot"], r["scenario"]) for r in rows}
    stem = path.stem
    text = [
        f"## {stem}",
        "",
        f"`docs/data/{path.name}`: {len(rows)} runs, {len(scenes)} generated scenes x "
        f"{len(methods)} methods. The methods:",
        "",
        *(f"* `{m}`: {METHODS.get(m, 'as named in the sweep file')}" for m in methods),
        "",
        "Success is the goal reached with every check of `wmm run` passed (no collision, no "
        "joint past its URDF limits after the start transient, the manipulability above its "
        "floor); time to goal over the runs that succeeded; the smallest clearance over all "
        "runs (negative where a body went into an obstacle).",
        "",
        "### By robot and method",
        "",
        *_robot_table(rows, methods),
        "",
        "### Failures by cause",
        "",
        *_causes_table(rows, methods),
        "",
        "### By scene kind (both robots)",
        "",
        *_kind_table(rows, methods),
        "",
        "### Paired, on the same scenes",
        "",
        *_paired_table(rows, methods),
        "",
        "### Plots",
        "",
        *(f"![{name[:-4].replace('_', ' ')}](img/results/{stem}-{name})" for name in PLOTS),
        "",
    ]
    return text, {f"{stem}-{name}": png for name, png in _plots(rows, methods).items()}


def _plain(path: Path) -> list[str]:
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        return [f"## {path.stem}", "", f"`docs/data/{path.name}` has no rows.", ""]
    head, body = rows[0], rows[1:]
    return [
        f"## {path.stem}",
        "",
        f"`docs/data/{path.name}`, as it is:",
        "",
        "| " + " | ".join(head) + " |",
        "|" + " --- |" * len(head),
        *("| " + " | ".join(row) + " |" for row in body),
        "",
    ]


def render(data_dir: Path = HERE / "data") -> tuple[str, dict[str, bytes]]:
    """results.md's text and its plots (file name -> PNG bytes) from ``data_dir``'s CSVs."""
    text = [
        "# Results",
        "",
        "<!-- Written by `python docs/make_results.py` from docs/data/*.csv: edit the data "
        "or the script, not this page. -->",
        "",
        "The measured results, generated from the committed rows of `docs/data/`. "
        "How they were made, and what they say, is on the [benchmark](benchmark.md) page.",
        "",
    ]
    plots: dict[str, bytes] = {}
    for path in sorted(data_dir.glob("*.csv")):
        if path.name.startswith("benchmark-methods"):
            section, pngs = _benchmark(path)
            plots.update(pngs)
        else:
            section = _plain(path)
        text += section
    return "\n".join(text).rstrip() + "\n", plots


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare docs/results.md")
    args = parser.parse_args(argv)
    text, plots = render()
    page = HERE / "results.md"
    if args.check:
        same = page.is_file() and page.read_text(encoding="utf-8") == text
        print(
            "docs/results.md is up to date"
            if same
            else "docs/results.md differs: run python docs/make_results.py"
        )
        return 0 if same else 1
    page.write_text(text, encoding="utf-8")
    img = HERE / "img" / "results"
    img.mkdir(parents=True, exist_ok=True)
    for name, png in plots.items():
        (img / name).write_bytes(png)
    print(
        f"wrote {page.relative_to(HERE.parent)} and {len(plots)} plots in {img.relative_to(HERE.parent)}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
