# A seed nobody looked at: 12 scenes with the paper's robot and 4 with TIAGo, the defaults
# and the paper's method as published. Run it with each version of wmm,
#   wmm sweep benchmarks/fresh-20261224.yaml --out results/sweeps/fresh-mixed
# and compare the two runs.csv (the run keys are the same).
name: fresh-20261224
description: >
  12 scenes (paper's robot) and 4 (TIAGo) of wmm.scenes, seed 20261224, x {route-ga, paper}.
scenarios:
  - generate: {count: 12, seed: 20261224, robot: paper}
  - generate: {count: 4, seed: 20261224, robot: tiago}
methods:
  route-ga: {}
  paper: {planner: {guide: none}}
