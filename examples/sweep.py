"""A sweep from Python: generated scenes x methods, then the report.

    python examples/sweep.py --out results/sweeps/example --count 2 --duration 10

The same as ``wmm sweep FILE --out DIR`` on the sweep file this script writes beside
``DIR`` (``DIR.yaml``; the sweep folder holds only what wmm writes there, docs/sweeps.md):
a rerun skips the runs the folder has.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml

from wmm.sweep import load_sweep, run_sweep, write_report

SWEEP = {
    "name": "example",
    "scenarios": [{"generate": {"count": 2, "seed": 7, "robot": "paper"}}],
    "methods": {"route-ga": {}, "paper": {"planner": {"guide": "none"}}},
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/sweeps/example", help="the sweep folder")
    parser.add_argument("--count", type=int, default=2, help="how many generated scenes")
    parser.add_argument("--duration", type=float, default=None, help="simulated time of a run [s]")
    parser.add_argument("--workers", type=int, default=1, help="local worker processes")
    args = parser.parse_args(argv)

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    SWEEP["scenarios"][0]["generate"]["count"] = args.count
    spec_file = out.with_name(out.name + ".yaml")
    spec_file.write_text(yaml.safe_dump(SWEEP, sort_keys=False))

    spec = load_sweep(spec_file, duration=args.duration)
    print(f"{len(spec.runs)} runs")
    records = run_sweep(spec, out, workers=args.workers)
    for rec in sorted(records.values(), key=lambda r: (r["scenario"], r["method"])):
        summary = rec.get("summary") or {}
        print(f"  {rec['scenario']} {rec['method']}: {summary.get('reason', rec.get('error'))}")
    print(f"report: {write_report(out, records)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
