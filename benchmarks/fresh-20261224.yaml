# The compiled path (./accel, wmm.model.compiled) against the Python path on a seed nobody
# looked at (docs/performance.md, run 11; docs/benchmark.md): 12 scenes with the paper's
# robot and 4 with TIAGo, the defaults and the paper's method as published. Run it twice,
#   WMM_COMPILED=1 wmm sweep benchmarks/fresh-20261224.yaml --out results/sweeps/fresh-c1
#   WMM_COMPILED=0 wmm sweep benchmarks/fresh-20261224.yaml --out results/sweeps/fresh-c0
# and compare the two runs.csv (the run keys are the same; the column kernel differs).
name: fresh-20261224
description: >
  12 scenes (paper's robot) and 4 (TIAGo) of wmm.scenes, seed 20261224, x {route-ga, paper}:
  the compiled path against the Python path.
scenarios:
  - generate: {count: 12, seed: 20261224, robot: paper}
  - generate: {count: 4, seed: 20261224, robot: tiago}
methods:
  route-ga: {}
  paper: {planner: {guide: none}}
