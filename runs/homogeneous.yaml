# The paper's Fig. 2 setting: one rover type (the classic tightly-coupled domain), coupling 3.
# D++ (any selector: with one type they all propose the same partners) against D and G.
name: homogeneous
seed: 0
seeds: 5
generations: 300
domain:
  rovers: 18
  pois: 10
  types: 1
  coupling: 3
  world_size: 30
  steps: 30
learner:
  name: ga
  ga:
    pop_size: 40
reward:
  shaping: dpp
  selector: standard
evaluation:
  eval_every: 10
  test_worlds: 10
parallel:
  backend: multiprocess
  workers: 2
