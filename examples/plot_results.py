"""Plot a run's results: read trajectory.csv and summary.json of a results folder.

    wmm run scenarios/imece2014.yaml --out results/imece2014
    python examples/plot_results.py results/imece2014          # -> results/imece2014/errors.png

Without a folder, the script runs the paper's scenario for ``--duration`` seconds
first and saves it into ``--out``. The columns of trajectory.csv are listed in
docs/cli.md; ``read_trajectory_csv`` gives them as arrays by name.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt
import numpy as np

from wmm.results import read_trajectory_csv, save_outcome
from wmm.scenario import load_scenario, run_scenario

REPO = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", help="a results folder of 'wmm run'")
    parser.add_argument(
        "--duration", type=float, default=20.0, help="without a folder: run this long [s]"
    )
    parser.add_argument("--out", default="results/plot_example", help="without a folder: save here")
    args = parser.parse_args(argv)

    if args.folder is None:
        sc = load_scenario(REPO / "scenarios" / "imece2014.yaml")
        folder = save_outcome(run_scenario(sc, duration=args.duration), args.out)
    else:
        folder = Path(args.folder)
    summary = json.loads((folder / "summary.json").read_text())
    cols = read_trajectory_csv(folder / "trajectory.csv")
    t = cols["t"]
    # e_* = X_d - X, the task error of the end-effector [m]
    error = np.linalg.norm(np.column_stack([cols["e_x_e"], cols["e_y_e"], cols["e_z_e"]]), axis=1)

    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    ax1.semilogy(t, np.maximum(error, 1e-9))
    ax1.set_ylabel("end-effector error [m]")
    ax2.plot(t, cols["clearance"])
    ax2.set_ylabel("clearance [m]")
    ax2.set_xlabel("t [s]")
    fig.suptitle(f"{summary['scenario']}: {summary['reason']}", fontsize=9)
    path = folder / "errors.png"
    fig.savefig(path, dpi=100)
    print(f"{len(t)} samples, largest end-effector error {error.max():.2e} m")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
