# The learner study (issue 21), items 3 and the goal: learners at equal episodes, 10 seeds a cell
# (development seeds 0-9), each run long enough for the GA's 1000 generations (80 000 episodes: team
# rollouts of training), read at that budget and at the GA's 500 (40 000) with --horizon-episodes. Two
# settings: 3 types (the paper's 18 rovers and 10 POIs, q = [0.6, 0.3, 0.1]: the setting of the goal's
# 0.135) and 9 types (27 rovers, 16 POIs, uniform q: the goal's 0.018). Uniform D++ unless the row says D.
#   - The goal's cells: the GA with the paper's settings (mutation_sigma 0.3) and pg with its frozen defaults
#     (REINFORCE, 10 episodes an update, learning rate 0.01, noise 1.0), at both settings.
#   - Each learner with the options its own tuning froze (runs/study/es_tuning.yaml, pg_tuning*.yaml): the GA
#     with mutation_sigma 1.0, pgpe with sigma_init 1.0 (mean step 0.25), snes with sigma_init 1.0, openai_es
#     with sigma 0.3; PPO at its tuning's best cell (learning rate 0.001, 20 episodes an update).
#   - D (no counterfactual partners) for the GA and pg at both settings.
#   - What bounds pg: a policy three times as wide (30 hidden units), 40 000 episodes.
# Cut to fit the study's budget: cma (one run of 80 000 episodes costs about 45 minutes here), snes and
# openai_es at 9 types, PPO beyond 40 000 episodes, D for the evolution strategies. The learner.* options of
# other learners are their defaults, unused.
#   python -m cceea.sweep runs/study/learners_equal.yaml --jobs 2
#   python -m cceea.summary results/study_learners_equal --horizon-episodes 80000 \
#       --where policy.hidden=10 learner.pg.algorithm=reinforce \
#       --by domain.types learner.name learner.pg.algorithm learner.ga.mutation_sigma reward.shaping policy.hidden \
#       --against domain.types=3 learner.name=ga learner.pg.algorithm=reinforce learner.ga.mutation_sigma=0.3 \
#       reward.shaping=dpp policy.hidden=10                 (and domain.types=9; and --horizon-episodes 40000)
name: study_learners_equal
base: ../heterogeneous.yaml

seeds: 10
set:
  seed: 0
  parallel.backend: serial
  parallel.workers: 1
zip:
  domain.types:                      [3, 3, 9, 9, 3, 3, 3, 3, 3, 3, 3, 3, 9, 9, 9, 9, 9]
  domain.rovers:                     [18, 18, 27, 27, 18, 18, 18, 18, 18, 18, 18, 18, 27, 27, 27, 27, 27]
  domain.pois:                       [10, 10, 16, 16, 10, 10, 10, 10, 10, 10, 10, 10, 16, 16, 16, 16, 16]
  domain.type_distribution:          [[0.6, 0.3, 0.1], [0.6, 0.3, 0.1], uniform, uniform, [0.6, 0.3, 0.1], [0.6, 0.3, 0.1], [0.6, 0.3, 0.1], [0.6, 0.3, 0.1], [0.6, 0.3, 0.1], [0.6, 0.3, 0.1], [0.6, 0.3, 0.1], [0.6, 0.3, 0.1], uniform, uniform, uniform, uniform, uniform]
  learner.name:                      [ga, pg, ga, pg, ga, pgpe, snes, openai_es, pg, ga, pg, pg, pg, pg, pgpe, ga, ga]
  generations:                       [1000, 8000, 1000, 8000, 1000, 2000, 4211, 2000, 2000, 1000, 8000, 4000, 8000, 4000, 2000, 1000, 1000]
  reward.shaping:                    [dpp, dpp, dpp, dpp, dpp, dpp, dpp, dpp, dpp, difference, difference, dpp, difference, dpp, dpp, dpp, difference]
  reward.selector:                   [uniform, uniform, uniform, uniform, uniform, uniform, uniform, uniform, uniform, null, null, uniform, null, uniform, uniform, uniform, null]
  policy.hidden:                     [10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 10, 30, 10, 30, 10, 10, 10]
  learner.pg.algorithm:              [reinforce, reinforce, reinforce, reinforce, reinforce, reinforce, reinforce, reinforce, ppo, reinforce, reinforce, reinforce, reinforce, reinforce, reinforce, reinforce, reinforce]
  learner.pg.learning_rate:          [0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.001, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01]
  learner.pg.episodes_per_update:    [10, 10, 10, 10, 10, 10, 10, 10, 20, 10, 10, 10, 10, 10, 10, 10, 10]
  learner.ga.mutation_sigma:         [0.3, 0.3, 0.3, 0.3, 1.0, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 1.0, 0.3]
  learner.snes.sigma_init:           [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 1.0, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
  learner.openai_es.sigma:           [0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.3, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02]
  learner.pgpe.sigma_init:           [0.3, 0.3, 0.3, 0.3, 0.3, 1.0, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 1.0, 0.3, 0.3]
  learner.pgpe.center_learning_rate: [0.075, 0.075, 0.075, 0.075, 0.075, 0.25, 0.075, 0.075, 0.075, 0.075, 0.075, 0.075, 0.075, 0.075, 0.25, 0.075, 0.075]
