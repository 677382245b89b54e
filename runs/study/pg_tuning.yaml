# Tuning the policy gradient (issue 20), stage 1: learning rate x initial noise (0.05-0.2 first; 0.3 and 0.5
# added when 0.2 came out best, then 0.7 and 1.0 when 0.5 did: the grid edge) for REINFORCE and PPO at 20
# episodes an update, on development seeds 0-2, in the paper's heterogeneous setup (18 rovers, 10 POIs,
# 3 types, uniform q) with uniform D++ only, 20 000 episodes a run (1000 updates). Stage 2 is
# pg_tuning_batch.yaml. Compare with
#   python -m cceea.summary results/study_pg_tuning --against learner.pg.algorithm=reinforce \
#       learner.pg.learning_rate=0.01 learner.pg.noise=0.1
#   python -m cceea.sweep runs/study/pg_tuning.yaml --jobs 2
name: study_pg_tuning
base: ../heterogeneous.yaml

seeds: 3
set:
  seed: 0
  generations: 1000
  learner.name: pg
  learner.pg.episodes_per_update: 20
  reward.selector: uniform
  parallel.backend: serial
  parallel.workers: 1
grid:
  learner.pg.algorithm: [reinforce, ppo]
  learner.pg.learning_rate: [0.003, 0.01, 0.03]
  learner.pg.noise: [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0]
