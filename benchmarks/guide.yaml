# Issue 12's table (docs/benchmark.md, "The final defaults"): the paper's method with the
# global route (the defaults) and as published (`planner.guide: none`), side by side on the
# 200 generated scenes with the paper's robot and 50 with TIAGo of seed 20261216. Run with
#   wmm sweep benchmarks/guide.yaml --out results/sweeps/guide
# (the same runs as the `route-ga` and `paper` methods of benchmarks/methods.yaml).
name: guide
description: >
  200 scenes (paper's robot) and 50 (TIAGo) of wmm.scenes, seed 20261216, x {route-ga, paper}.
scenarios:
  - generate: {count: 200, seed: 20261216, robot: paper}
  - generate: {count: 50, seed: 20261216, robot: tiago}
methods:
  route-ga: {}                          # planner.guide: route (the default), the GA on demand
  paper: {planner: {guide: none}}       # the paper's potential field and GA, as published
