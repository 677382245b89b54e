# Learners at equal episodes (development seeds 0-4): the paper's heterogeneous setup (18 rovers, 10 POIs,
# 3 types, uniform q), uniform D++, every learner with its documented defaults (no tuning), and pg (issue 20)
# with its tuned defaults (REINFORCE) and PPO at its own best tuning cell (learning rate 0.001, 20 episodes
# an update; runs/study/pg_tuning*.yaml; the learner.pg.* columns are pg's defaults for the other learners,
# where they are unused). Each run trains for at least 20 000 episodes (team rollouts): the GA plays 80 a
# generation (pop_size 40), openai_es and pgpe 40, snes and cma 19 (their default populations at 192
# genes), pg 10 an update (PPO 20). Compare them with
#   python -m cceea.summary results/study_learners --horizon-episodes 20000 --against learner.name=ga
#   python -m cceea.sweep runs/study/learners_3types.yaml --jobs 2
name: study_learners
base: ../heterogeneous.yaml

seeds: 5
set:
  seed: 0
  reward.selector: uniform
  parallel.backend: serial
  parallel.workers: 1
zip:
  learner.name:                   [ga,        snes,      openai_es, pgpe,      cma,       pg,        pg]
  generations:                    [250,       1053,      500,       500,       1053,      2000,      1000]
  learner.pg.algorithm:           [reinforce, reinforce, reinforce, reinforce, reinforce, reinforce, ppo]
  learner.pg.learning_rate:       [0.01,      0.01,      0.01,      0.01,      0.01,      0.01,      0.001]
  learner.pg.episodes_per_update: [10,        10,        10,        10,        10,        10,        20]
