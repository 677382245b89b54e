# Study (issue 13), Fig. 4 and the many-types question: 1, 3, 5, 9 and 15 types (27 rovers, 16 POIs,
# coupling 3, 300 generations, development seeds 0-9).
# The first 25 runs are Fig. 4: uniform, best, standard D++, DMCS and G at every number of types (best tries
# K^2 draws per evaluation, pruned: python -m cceea.bench.best_cost). The last 10 are the controls, at 3 and 9
# types: reward.stepping_stones while_g_zero (stepping stones only in teams whose G is zero) for uniform and
# best; uniform with 4 draws, with and without the gate; and at 9 types D and uniform with 3 teams per
# individual (fitness noise). One zip, so that only these cells run (a grid would run every control at
# every number of types).
#   python -m cceea.sweep runs/study/fig4_types.yaml --jobs 2
#   python -m cceea.summary results/study_fig4 --against domain.types=9 reward.selector=uniform \
#       reward.stepping_stones=always reward.samples=1 ccea.teams_per_individual=1
#   python -m cceea.plot scalability results/study_fig4/*/ --by domain.types
name: study_fig4
base: ../scalability.yaml

seeds: 10
set:
  seed: 0
  generations: 300
  parallel.backend: serial
  parallel.workers: 1
zip:
  domain.types:              [1, 1, 1, 1, 1, 3, 3, 3, 3, 3, 5, 5, 5, 5, 5, 9, 9, 9, 9, 9, 15, 15, 15, 15, 15, 3, 3, 3, 3, 9, 9, 9, 9, 9, 9]
  reward.shaping:            [dpp, dpp, dpp, dpp, global, dpp, dpp, dpp, dpp, global, dpp, dpp, dpp, dpp, global, dpp, dpp, dpp, dpp, global, dpp, dpp, dpp, dpp, global, dpp, dpp, dpp, dpp, dpp, dpp, dpp, dpp, difference, dpp]
  reward.selector:           [uniform, best, standard, dmcs, null, uniform, best, standard, dmcs, null, uniform, best, standard, dmcs, null, uniform, best, standard, dmcs, null, uniform, best, standard, dmcs, null, uniform, best, uniform, uniform, uniform, best, uniform, uniform, null, uniform]
  reward.stepping_stones:    [always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, always, while_g_zero, while_g_zero, always, while_g_zero, while_g_zero, while_g_zero, always, while_g_zero, always, always]
  reward.samples:            [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 4, 4, 1, 1, 4, 4, 1, 1]
  ccea.teams_per_individual: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 3]
