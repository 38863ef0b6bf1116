"""Run a scenario file from Python and read its summary.

    python examples/run_scenario.py                      # the paper's scenario, 100 s
    python examples/run_scenario.py --duration 20        # its first 20 s only
    python examples/run_scenario.py scenarios/tiago.yaml --out results/tiago

The summary is what ``wmm run`` writes to summary.json (``wmm.scenario.RunSummary``);
``save_outcome`` writes it with trajectory.csv and the plots, all files or none.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wmm.results import save_outcome
from wmm.scenario import load_scenario, run_scenario

REPO = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(REPO / "scenarios" / "imece2014.yaml"))
    parser.add_argument("--duration", type=float, help="simulated time [s] (default: the file's)")
    parser.add_argument("--out", help="also save the results into this folder")
    args = parser.parse_args(argv)

    scenario = load_scenario(args.scenario)
    outcome = run_scenario(scenario, duration=args.duration)
    s = outcome.summary
    print(f"{scenario.name}: {'success' if s.success else 'FAILED'}: {s.reason}")
    print(f"  end-effector error at the end: {1000 * s.final_ee_error_m:.1f} mm")
    print(
        f"  smallest clearance to an obstacle: {s.min_clearance_m:.3f} m, collisions: {s.collisions}"
    )
    after = s.min_manipulability_after_transient
    print(
        f"  smallest manipulability after the start transient: {after if after is None else round(after, 4)}"
    )
    print(f"  GA calls: {s.ga_calls}; {s.sim_time_s:.2f} s simulated in {s.wall_time_s:.1f} s")
    if args.out:
        print(f"  results in {save_outcome(outcome, args.out)}")
    return 0 if s.success else 1


if __name__ == "__main__":
    raise SystemExit(main())
