# The learner study (issue 21), the goal's cells: the GA at 1000 generations (80 000 episodes, pop_size 40)
# against pg with its frozen defaults (REINFORCE, 10 episodes an update) at the same 80 000 episodes (8000
# updates), both with uniform D++, at 3 types (the paper's 18 rovers and 10 POIs, q = [0.6, 0.3, 0.1]: the
# setting of the goal's 0.135) and at 9 types (27 rovers, 16 POIs, uniform q: the goal's 0.018).
# Development seeds 0-9.
#   python -m cceea.sweep runs/study/pg_goal.yaml --jobs 2
#   python -m cceea.summary results/study_pg_goal --against domain.types=3 learner.name=ga
#   python -m cceea.summary results/study_pg_goal --against domain.types=9 learner.name=ga
#   python -m cceea.summary results/study_pg_goal --horizon-episodes 40000 --against domain.types=3 learner.name=ga
name: study_pg_goal
base: ../heterogeneous.yaml

seeds: 10
set:
  seed: 0
  reward.selector: uniform
  parallel.backend: serial
  parallel.workers: 1
zip:
  domain.types:             [3,               3,               9,       9]
  domain.rovers:            [18,              18,              27,      27]
  domain.pois:              [10,              10,              16,      16]
  domain.type_distribution: [[0.6, 0.3, 0.1], [0.6, 0.3, 0.1], uniform, uniform]
  learner.name:             [ga,              pg,              ga,      pg]
  generations:              [1000,            8000,            1000,    8000]
