# The same numbers on every CPU (issue 28): the two pg rows of learners_3types.yaml (REINFORCE and PPO at
# 20 000 episodes, 5 development seeds), re-run to compare the statistics before and after the fixed-order
# arithmetic changed pg's numbers (REPRODUCTION.md, "The same numbers on every CPU"). Run it on two checkouts
# (commit 8c6d3a7 for "before") with different --out folders:
#   python -m cceea.sweep runs/study/cpu_recheck_pg.yaml --jobs 1 --out results/cpu_recheck_pg
name: cpu_recheck_pg
base: ../heterogeneous.yaml

seeds: 5
set:
  seed: 0
  reward.selector: uniform
  parallel.backend: serial
  parallel.workers: 1
  learner.name: pg
zip:
  generations:                    [2000,      1000]
  learner.pg.algorithm:           [reinforce, ppo]
  learner.pg.learning_rate:       [0.01,      0.001]
  learner.pg.episodes_per_update: [10,        20]
