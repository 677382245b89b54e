# Study (issue 13), Fig. 4: 1, 3, 5, 9 and 15 types (27 rovers, 16 POIs, coupling 3); uniform, best,
# standard and DMCS, and G once per setting. best tries 3^2 .. 15^2 draws per evaluation (pruned; about 15x
# one draw at 15 types: python -m cceea.bench.best_cost). Development seeds 0-9.
#   python -m cceea.sweep runs/study/fig4_types.yaml --jobs 2
#   python -m cceea.plot scalability results/study_fig4/*/ --by domain.types
name: study_fig4
base: ../scalability.yaml

seeds: 10
set:
  seed: 0
  generations: 500
  parallel.backend: serial
  parallel.workers: 1
grid:
  domain.types: [1, 3, 5, 9, 15]
zip:
  reward.shaping: [dpp, dpp, dpp, dpp, global]
  reward.selector: [uniform, best, standard, dmcs, null]
