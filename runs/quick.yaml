# A small heterogeneous run that finishes in well under a minute on 2 cores: D++ with DMCS.
name: quick
seed: 0
seeds: 1
generations: 30
domain:
  rovers: 6
  pois: 8
  types: 2
  coupling: 2
  world_size: 20
  steps: 20
learner:
  name: ga
  ga:
    pop_size: 10
reward:
  shaping: dpp
  selector: dmcs
evaluation:
  eval_every: 5
  test_worlds: 5
parallel:
  backend: multiprocess
  workers: 2
