# The paper's Fig. 4 setting: 27 rovers, 16 POIs, coupling 3, an increasing number of rover types.
# Sweep the types and the selectors from the shell (REPRODUCTION.md has the loop), e.g.
#   python -m cceea.run runs/scalability.yaml --set domain.types=9 --set reward.selector=uniform
# and plot with: python -m cceea.plot scalability results/scal_* --by domain.types
name: scalability
seed: 0
seeds: 3
generations: 500
domain:
  rovers: 27
  pois: 16
  types: 5
  coupling: 3
  world_size: 30
  steps: 30
  type_assignment: balanced
  type_distribution: uniform
learner:
  name: ga
  ga:
    pop_size: 40
reward:
  shaping: dpp
  selector: dmcs
evaluation:
  eval_every: 25
  test_worlds: 10
parallel:
  backend: multiprocess
  workers: 2
