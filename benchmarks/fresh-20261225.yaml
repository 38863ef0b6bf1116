# The route guide's joint guard compiled (wmm-accel 0.4.0, StageKernel.task_inverse) against
# the code before it, on a seed nobody looked at (docs/performance.md, run 18;
# docs/benchmark.md): 30 scenes with the paper's robot (the guard serves robots without a
# null space), the defaults. Run it with each version,
#   wmm sweep benchmarks/fresh-20261225.yaml --out results/sweeps/fresh-guard
# and compare the two runs.csv (the run keys are the same).
name: fresh-20261225
description: >
  30 scenes (paper's robot) of wmm.scenes, seed 20261225, route-ga: the guard compiled
  against the Python guard.
scenarios:
  - generate: {count: 30, seed: 20261225, robot: paper}
methods:
  route-ga: {}
