"""Write docs/results.md and its plots from the rows in docs/data/*.csv.

    python docs/make_results.py            # rewrite docs/results.md and docs/img/results/
    python docs/make_results.py --check    # exit 1 if docs/results.md is not what the data give

The tables and plots users read are computed here from the committed rows, never typed
by hand; tests/test_docs.py checks that the committed page is the regenerated one.

* ``benchmark-methods-*.csv``: the ``runs.csv`` of a sweep (``wmm sweep``, one row per
  run: the run's key, method, status, then summary.json's keys and the worker's
  measures). Its tables are those of the sweep's report.md (``wmm sweep --report``:
  :func:`wmm.sweep.report.sections`, every run included, a refused one as a failure),
  its plots the report's success against obstacle density and, per robot, the
  distribution of each measure (:func:`wmm.sweep.paired.cdf_plots`).
* any other CSV: shown as it is, a table of its rows.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # wmm from this checkout when it is not installed

from wmm.sweep import paired, report  # noqa: E402

#: Method names in the order of the tables, then any other in the order met.
METHOD_ORDER = ("route-ga", "no-ga", "route-qp", "paper", "qp")
METHODS = {
    "route-ga": "the paper's method following the platform's global route (the default)",
    "no-ga": "the route, with the GA placing the platform at the target only (none during the motion)",
    "route-qp": "the reactive-QP baseline following the same route (`method: reactive_qp`, `planner.guide: route`)",
    "paper": "the paper's method as published (`planner.guide: none`)",
    "qp": "the reactive-QP baseline (`method: reactive_qp`, docs/baselines.md)",
}
ROBOTS = {"wmm": "the paper's robot", "tiago": "TIAGo"}


def _methods(rows: list[dict]) -> list[str]:
    met = list(dict.fromkeys(r["method"] for r in rows))
    return [m for m in METHOD_ORDER if m in met] + [m for m in met if m not in METHOD_ORDER]


def _benchmark(path: Path) -> tuple[list[str], dict[str, bytes]]:
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    methods = _methods(rows)
    scenes = {paired.scene_of(r) for r in rows}
    robots = list(paired.groups(rows, ("robot",)))
    stem = path.stem
    plots = {f"{stem}-success_vs_density.png": report.density_plot(rows, methods)}
    images = [
        f"![success against obstacle density](img/results/{stem}-success_vs_density.png)",
        "",
    ]
    for (robot,) in robots:
        cdfs = paired.cdf_plots(
            [r for r in rows if r["robot"] == robot], methods=methods, prefix=f"{stem}-{robot}-cdf_"
        )
        plots.update(cdfs)
        images += [
            f"#### {ROBOTS.get(robot, robot)} (`{robot}`)",
            "",
            *(
                f"![{paired.MEASURES[m].label}, {robot}](img/results/{stem}-{robot}-cdf_{m}.png)"
                for m in paired.DEFAULT_MEASURES
            ),
            "",
        ]
    text = [
        f"## {stem}",
        "",
        f"`docs/data/{path.name}`: {len(rows)} runs, {len(scenes)} generated scenes x "
        f"{len(methods)} methods, on "
        + ", ".join(f"{ROBOTS.get(r, r)} (`{r}`)" for (r,) in robots)
        + ". The methods:",
        "",
        *(f"* `{m}`: {METHODS.get(m, 'as named in the sweep file')}" for m in methods),
        "",
        "The tables are those `wmm sweep --report` writes into the sweep's report.md.",
        "",
        *report.sections(rows, methods, level=3),
        "### Plots",
        "",
        "Each method's distribution of each measure (the fraction of its runs at or below "
        "a value), per robot.",
        "",
        *images,
    ]
    return text, plots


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
    for stale in sorted(set(p.name for p in img.glob("*.png")) - set(plots)):
        (img / stale).unlink()  # a plot the data no longer give: this folder is the script's
    print(
        f"wrote {page.relative_to(HERE.parent)} and {len(plots)} plots in {img.relative_to(HERE.parent)}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
