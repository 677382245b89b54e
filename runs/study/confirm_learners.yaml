# The learner study (issue 21), item 5 and the goal: runs/recommended.yaml (pg, uniform D++, best of 4 draws)
# against the GA with the paper's settings and uniform D++ (the goal's reference), on the held-out seeds
# 100-109, at 3 types (18 rovers, 10 POIs, q = [0.6, 0.3, 0.1]) and 9 types (27 rovers, 16 POIs, uniform q),
# both for 80 000 episodes (GA: 1000 generations at pop_size 40; pg: 8000 updates of 10 episodes).
#   python -m cceea.sweep runs/study/confirm_learners.yaml --jobs 2
#   python -m cceea.summary results/study_confirm_learners --against domain.types=3 learner.name=ga
#   python -m cceea.summary results/study_confirm_learners --against domain.types=9 learner.name=ga
name: study_confirm_learners
base: ../recommended.yaml

seeds: 10
set:
  seed: 100
  learner.ga.pop_size: 40          # the GA rows: the paper's population (80 episodes a generation)
zip:
  domain.types:             [3,               3,               9,       9]
  domain.rovers:            [18,              18,              27,      27]
  domain.pois:              [10,              10,              16,      16]
  domain.type_distribution: [[0.6, 0.3, 0.1], [0.6, 0.3, 0.1], uniform, uniform]
  learner.name:             [ga,              pg,              ga,      pg]
  generations:              [1000,            8000,            1000,    8000]
  reward.samples:           [1,               4,               1,       4]
