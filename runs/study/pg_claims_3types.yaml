# The learner study (issue 21): the paper's Fig. 3 claims under the paper's learner. pg with its frozen
# defaults (REINFORCE, 10 episodes an update; runs/study/pg_tuning*.yaml) in the paper's setting (18 rovers,
# 10 POIs, 3 types, uniform q, uniform type assignment), for 40 000 episodes (4000 updates: the episodes of
# the GA's 500 generations at pop_size 40, as in study_fig3): D++ with uniform, DMCS, standard and the
# exhaustive best partners, and G. Development seeds 0-9.
#   python -m cceea.sweep runs/study/pg_claims_3types.yaml --jobs 2
#   python -m cceea.summary results/study_pg_claims --against reward.shaping=dpp reward.selector=uniform
name: study_pg_claims
base: ../heterogeneous.yaml

seeds: 10
set:
  seed: 0
  generations: 4000
  learner.name: pg
  domain.type_assignment: uniform
  parallel.backend: serial
  parallel.workers: 1
zip:
  reward.shaping: [dpp, dpp, dpp, dpp, global]
  reward.selector: [uniform, dmcs, standard, best, null]
