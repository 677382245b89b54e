# The paper's Fig. 3 setting: 18 rovers of 3 types, 10 POIs, each POI needing 3 rovers whose types are
# drawn from Multinomial(3, uniform). D++ with DMCS (uniform prior) against D++ with uniform and standard
# partner selection and against G. Change the comparison with --set reward.selector=... or reward.shaping=...
name: heterogeneous
seed: 0
seeds: 5
generations: 1000
domain:
  rovers: 18
  pois: 10
  types: 3
  coupling: 3
  world_size: 30
  steps: 30
  type_assignment: balanced
  type_distribution: uniform
  rover_start: uniform
learner:
  name: ga
  ga:
    pop_size: 40
reward:
  shaping: dpp
  selector: dmcs
evaluation:
  eval_every: 10
  test_worlds: 10
parallel:
  backend: multiprocess
  workers: 2
