"""The GA's placements with wmm-accel's compiled evaluations against the Python path (issue 13).

    python benchmarks/ga_compiled.py [--paper 40] [--tiago 20] [--seed 20261216] [--compare screen|engine]

For each generated scene (``wmm scenes generate``, the benchmark's seed by default): the GA
at the target as a run calls it, then a warm call for a target 5 cm away seeded with it,
once with ``WMM_COMPILED=1`` and once with ``0``. Prints, per scene, the ratios of the
chosen placements' energy and joint travel (compiled / Python) and both wall times, then
the largest deviation, the scenes beyond the issue's 10 % and the median times. Needs
``./accel`` installed (else both runs are the Python path, and it says so).

``--compare screen``: the same with the collision screen of wmm/collision/screen.py on and
off (``Scene.screen``), the kernel as installed: the ratios must be exactly 1.
``--compare engine``: the same with wmm.redundancy.nsga2's array NSGA-II (the default) and
pymoo's NSGA2 objects (``RedundancyResolver(engine="pymoo")``): the ratios must be exactly 1.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paper", type=int, default=40, help="scenes with the paper's robot")
    ap.add_argument("--tiago", type=int, default=20, help="scenes with TIAGo")
    ap.add_argument("--seed", type=int, default=20261216)
    ap.add_argument("--compare", choices=("compiled", "screen", "engine"), default="compiled")
    args = ap.parse_args()
    labels = {
        "compiled": ("compiled", "Python"),
        "screen": ("screen on", "screen off"),
        "engine": ("arrays", "pymoo"),
    }[args.compare]

    from wmm.model import compiled
    from wmm.scenario import load_scenario
    from wmm.scenario.build import build
    from wmm.scenario.runner import _resolver, _target_placement
    from wmm.scenes import write_scenes

    _, why = compiled.status()
    print(f"stages: {why}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        files = []
        for robot, count in (("paper", args.paper), ("tiago", args.tiago)):
            if count:
                files += write_scenes(Path(tmp) / robot, count, args.seed, robot)
        for f in files:
            sc = load_scenario(f)
            out = {}
            for mode in ("1", "0"):
                if args.compare == "compiled":
                    os.environ[compiled.ENV] = mode
                b = build(sc)
                b.scene.screen = args.compare != "screen" or mode == "1"
                resolver = _resolver(sc, b)
                if args.compare == "engine" and mode == "0":
                    resolver.engine = "pymoo"
                t0 = time.perf_counter()
                try:
                    res = _target_placement(sc, b, resolver)
                except Exception as exc:  # a scene refused at its target: skipped
                    out[mode] = exc
                    continue
                t1 = time.perf_counter()
                warm = resolver.solve(
                    res.q, np.array(sc.target.ee) + np.array([0.05, 0.0, 0.0]), previous=res
                )
                t2 = time.perf_counter()
                out[mode] = (res.objectives, warm.objectives, t1 - t0, t2 - t1)
            if any(isinstance(v, Exception) for v in out.values()):
                print(f"{Path(f).stem}: skipped ({out['1']})")
                continue
            (tc, wc, tct, wct), (tp, wp, tpt, wpt) = out["1"], out["0"]
            ratio = np.array([*_ratio(tc, tp), *_ratio(wc, wp)])
            rows.append((ratio, tct, tpt, wct, wpt))
            print(
                f"{Path(f).stem}: energy, travel ratios at the target {np.round(ratio[:2], 5)}, "
                f"warm {np.round(ratio[2:], 5)}; target {1e3 * tct:.1f} / {1e3 * tpt:.1f} ms, "
                f"warm {1e3 * wct:.1f} / {1e3 * wpt:.1f} ms ({labels[0]} / {labels[1]})",
                flush=True,
            )
    os.environ.pop(compiled.ENV, None)
    R = np.array([r[0] for r in rows])
    print(f"{len(rows)} scenes; largest |ratio - 1|: {np.abs(R - 1).max():.2e}")
    print(f"scenes beyond 10 %: {int((np.abs(R - 1) > 0.1).any(axis=1).sum())}")
    for k, name in ((1, "at the target"), (3, "warm")):
        c = np.median([r[k] for r in rows])
        p = np.median([r[k + 1] for r in rows])
        print(f"median GA call {name}: {1e3 * c:.1f} ms {labels[0]}, {1e3 * p:.1f} ms {labels[1]}")


def _ratio(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.where(np.abs(b) > 1e-12, a / np.where(np.abs(b) > 1e-12, b, 1.0), 1.0)


if __name__ == "__main__":
    main()
