# The paper's Fig. 5 setting: how a prior shapes the learned posteriors in a 3-type system.
# alpha: 1 is the uninformative prior; a strong prior, e.g. --set reward.dmcs.alpha=100 (symmetric) or
# --set "reward.dmcs.alpha=[100, 1, 1]" (wrong: all weight on type 0), holds the posterior near itself.
# Plot: python -m cceea.plot posterior results/prior
name: prior
seed: 0
seeds: 3
generations: 500
domain:
  rovers: 18
  pois: 10
  types: 3
  coupling: 3
  type_distribution: [0.6, 0.3, 0.1]
learner:
  name: ga
  ga:
    pop_size: 40
reward:
  shaping: dpp
  selector: dmcs
  dmcs:
    alpha: 1.0
evaluation:
  eval_every: 10
  test_worlds: 10
parallel:
  backend: multiprocess
  workers: 2
