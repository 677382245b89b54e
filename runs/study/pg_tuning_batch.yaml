# Tuning the policy gradient (issue 20), stage 2, after stage 1 (pg_tuning.yaml) put each algorithm's best
# initial noise at the grid's edge, 1.0 (the largest the action range allows): the batch (10, 20, 40
# episodes an update, at equal episodes: 20 000 a run) at each algorithm's best learning rate (REINFORCE
# 0.01, PPO 0.003), and PPO at a learning rate below its grid (0.001), since 0.003 was its edge; then
# REINFORCE at 5 episodes an update, when 10 came out best (the edge).
# Development seeds 0-2, uniform D++, the paper's heterogeneous setup. The batch-20 cells are stage 1's runs
# (same resolved configs): compare across both folders with
#   python -m cceea.summary results/study_pg_tuning results/study_pg_tuning_batch
#   python -m cceea.sweep runs/study/pg_tuning_batch.yaml --jobs 2
name: study_pg_tuning_batch
base: ../heterogeneous.yaml

seeds: 3
set:
  seed: 0
  learner.name: pg
  learner.pg.noise: 1.0
  reward.selector: uniform
  parallel.backend: serial
  parallel.workers: 1
zip:
  learner.pg.algorithm:           [reinforce, reinforce, ppo,   ppo,   ppo,   reinforce]
  learner.pg.learning_rate:       [0.01,      0.01,      0.003, 0.003, 0.001, 0.01]
  learner.pg.episodes_per_update: [10,        40,        10,    40,    20,    5]
  generations:                    [2000,      500,       2000,  500,   1000,  4000]
