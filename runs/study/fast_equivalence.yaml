# Issue 22, item 5: does kernel.precision fast change any science? Three cells of study_learnable
# (learnable_3types.yaml: 18 rovers, skewed q [0.6, 0.3, 0.1], prefix credit, one draw, one team per
# individual), uniform, dmcs and best, each trained under exact and under fast, 10 seeds, 500 generations.
#   python -m cceea.sweep runs/study/fast_equivalence.yaml --jobs 2
#   python -m cceea.summary results/fast_equivalence --against kernel.precision=exact
name: fast_equivalence
base: ../heterogeneous.yaml

seeds: 10
set:
  seed: 0
  generations: 500
  domain.type_distribution: [0.6, 0.3, 0.1]
  reward.shaping: dpp
  reward.credit: prefix
  reward.samples: 1
  ccea.teams_per_individual: 1
  parallel.backend: serial
  parallel.workers: 1
grid:
  reward.selector: [uniform, dmcs, best]
  kernel.precision: [exact, fast]
