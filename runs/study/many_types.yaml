# Study (issue 13): why nothing helps at 9 and 15 types. Hypothesis: once most evaluations pay a stepping
# stone, fitness rewards going to any POI rather than to where real teammates are, so the missing signal is
# real coordination. Control: the learner, not the reward: hall_of_fame teams (each individual also plays
# with last generation's champions, the leniency of cooperative coevolution, fitness the mean over its
# teams) and 3 random teams per individual, for uniform, best and standard D++, with D and G as the
# no-stepping-stone references. hall_of_fame costs 1 + 27 / teams_per_individual times random's
# evaluations per generation (28x here). Measured at 9 types (serial, shared 2-core machine, 10 generations):
# uniform 60 ms, best 150 ms, hall_of_fame 1.4 s per generation, so the six hall_of_fame cells alone are
# about 7 CPU-hours at 300 generations x 10 seeds: cut them (fewer seeds or generations, a smaller
# ccea.pop_size) before running this inside a 2-3 hour budget.
#   python -m cceea.sweep runs/study/many_types.yaml --jobs 2
name: study_many_types
base: ../scalability.yaml

seeds: 10
set:
  seed: 0
  generations: 300
  parallel.backend: serial
  parallel.workers: 1
grid:
  domain.types: [9, 15]
zip:
  reward.shaping:            [dpp,     dpp,          dpp,     dpp,          dpp,      dpp,          dpp,     difference, global]
  reward.selector:           [uniform, uniform,      best,    best,         standard, standard,     uniform, null,       null]
  ccea.team_formation:       [random,  hall_of_fame, random,  hall_of_fame, random,   hall_of_fame, random,  random,     random]
  ccea.teams_per_individual: [1,       1,            1,       1,            1,        1,            3,       1,          1]
