# A seed nobody looked at: 30 scenes with the paper's robot (the route guide's joint guard
# serves robots without a null space), the defaults. Run it with each version of wmm,
#   wmm sweep benchmarks/fresh-20261225.yaml --out results/sweeps/fresh-guard
# and compare the two runs.csv (the run keys are the same).
name: fresh-20261225
description: >
  30 scenes (paper's robot) of wmm.scenes, seed 20261225, route-ga.
scenarios:
  - generate: {count: 30, seed: 20261225, robot: paper}
methods:
  route-ga: {}
