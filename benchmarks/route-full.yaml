# Issue 12's measurement at its full size (docs/benchmark.md, "The full seed"): the route with
# the defaults (the `route-ga` method of benchmarks/methods.yaml) on that file's 200 scenes
# with the paper's robot and 50 with TIAGo, seed 20261216. Run with
#   wmm sweep benchmarks/route-full.yaml --out results/sweeps/route-full
name: route-full
description: >
  200 scenes (paper's robot) and 50 (TIAGo) of wmm.scenes, seed 20261216, the defaults
  (route guide, the GA on demand, hard joint limits for TIAGo).
scenarios:
  - generate: {count: 200, seed: 20261216, robot: paper}
  - generate: {count: 50, seed: 20261216, robot: tiago}
methods:
  # The defaults: since commit 95efa7a they include the passage slack and bound and the
  # singularity damper (docs/planning.md); the file's earlier second method, `route-sing`
  # (the damper while it was off by default), is the default now.
  route-ga: {}
