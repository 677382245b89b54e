# The budget question's follow-up (issue 31, item 3): trained ten times the budget at nine types, runs/recommended.yaml
# falls after about 50 000 episodes while pg's learned action noise collapses (study_budget_9types, REPRODUCTION.md,
# "When learning stops"). Does a floor under the noise keep it rising? The same sweep with learner.pg.min_noise 0.2
# (default 0.01); a two-seed pilot at 80 000 episodes gave 0.072 and 0.067 against the default's 0.052 and 0.064.
# Checkpoints every 1000 updates, as study_budget_9types.
#   python -m cceea.sweep runs/study/budget_9types_noise.yaml --jobs 2
#   python -m cceea.summary results/study_budget_9types_noise --horizons-episodes 40000 80000 200000 400000 800000
#   python -m cceea.summary results/study_budget_9types results/study_budget_9types_noise --by learner.pg.min_noise \
#       --horizon-episodes 800000 --against learner.pg.min_noise=0.01
name: study_budget_9types_noise
base: ../recommended.yaml

seeds: 5
set:
  seed: 0
  generations: 80000
  checkpoint_every: 1000
  parallel.backend: serial
  parallel.workers: 1
  domain.types: 9
  domain.rovers: 27
  domain.pois: 16
  domain.type_distribution: uniform
grid:
  learner.pg.min_noise: [0.2]
