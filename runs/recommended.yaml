# The study's recommended configuration (issue 13; REPRODUCTION.md, "The verdicts"): the paper's three-type
# setting (runs/heterogeneous.yaml, q = [0.6, 0.3, 0.1]) with uniform partners and the best of 4 draws per
# rover per team. It uses nothing but G, D and the team's types, and at most 4 Algorithm 1 evaluations per
# rover per team. Chosen on the development seeds (0-9, study_learnable: the largest mean final G of the
# configurations within that budget), then checked on seeds 100-109 (runs/study/confirm_3types.yaml).
# Its lead (1.17x the paper's setup at 500 generations on seeds 0-9) did not hold there: 1.04x [0.87, 1.26].
# It does not reach issue 13's goal: see REPRODUCTION.md for how far it gets.
#   python -m cceea.run runs/recommended.yaml
name: recommended
seed: 0
seeds: 10
generations: 1000
domain:
  rovers: 18
  pois: 10
  types: 3
  coupling: 3
  world_size: 30
  steps: 30
  type_assignment: balanced
  type_distribution: [0.6, 0.3, 0.1]
  rover_start: uniform
learner:
  name: ga
  ga:
    pop_size: 40
reward:
  shaping: dpp
  selector: uniform
  samples: 4
  credit: prefix
  stepping_stones: always
evaluation:
  eval_every: 10
  test_worlds: 10
parallel:
  backend: multiprocess
  workers: 2
