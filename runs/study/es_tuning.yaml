# The learner study (issue 21), item 3: a small tuning of the GA and the evolution strategies before they are
# compared at equal episodes, on development seeds 0-2, in pg's tuning setting (the paper's heterogeneous
# setup: 18 rovers, 10 POIs, 3 types, uniform q; uniform D++), 20 000 episodes a run (the GA plays 80
# episodes a generation, snes 19 at 192 genes, openai_es and pgpe 40). Each learner's noise scale, the option
# its paper leaves to the user: snes sigma_init 0.1-1.0, openai_es sigma 0.02-0.3 with Adam steps 0.01 and
# 0.03, pgpe sigma_init 0.1-1.0 (its mean step a quarter of sigma_init, as the default is); the largest value
# won each time, so the grids were widened once (snes 2.0, 3.0; openai_es 1.0; pgpe 2.0, 3.0), and the GA's
# mutation_sigma 0.1-1.0 was added (then 2.0, when 1.0 won). cma is not tuned: at 80 000 episodes one run costs about 45 minutes here
# (18 full 192 x 192 covariances), more than the comparison's budget for it. Compare with
#   python -m cceea.sweep runs/study/es_tuning.yaml --jobs 2
#   python -m cceea.summary results/study_es_tuning --by learner.name learner.snes.sigma_init \
#       learner.openai_es.sigma learner.openai_es.learning_rate learner.pgpe.sigma_init learner.ga.mutation_sigma
name: study_es_tuning
base: ../heterogeneous.yaml

seeds: 3
set:
  seed: 0
  reward.selector: uniform
  parallel.backend: serial
  parallel.workers: 1
zip:
  learner.name:                      [snes, snes, snes, openai_es, openai_es, openai_es, openai_es, openai_es, openai_es, pgpe, pgpe, pgpe, snes, snes, openai_es, pgpe, pgpe, ga, ga, ga, ga]
  generations:                       [1053, 1053, 1053, 500, 500, 500, 500, 500, 500, 500, 500, 500, 1053, 1053, 500, 500, 500, 250, 250, 250, 250]
  learner.snes.sigma_init:           [0.1, 0.3, 1.0, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 2.0, 3.0, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
  learner.openai_es.sigma:           [0.02, 0.02, 0.02, 0.02, 0.1, 0.3, 0.02, 0.1, 0.3, 0.02, 0.02, 0.02, 0.02, 0.02, 1.0, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02]
  learner.openai_es.learning_rate:   [0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.03, 0.03, 0.03, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01]
  learner.pgpe.sigma_init:           [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.1, 0.3, 1.0, 0.3, 0.3, 0.3, 2.0, 3.0, 0.3, 0.3, 0.3, 0.3]
  learner.pgpe.center_learning_rate: [0.075, 0.075, 0.075, 0.075, 0.075, 0.075, 0.075, 0.075, 0.075, 0.025, 0.075, 0.25, 0.075, 0.075, 0.075, 0.5, 0.75, 0.075, 0.075, 0.075, 0.075]
  learner.ga.mutation_sigma:         [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.1, 0.3, 1.0, 2.0]
