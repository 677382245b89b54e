# The learner study (issue 21): Fig. 4's claims at nine types under pg with its frozen defaults, in
# study_fig4's setting (runs/scalability.yaml: 27 rovers, 16 POIs, uniform q, balanced types) at study_fig4's
# budget in episodes (its 300 GA generations at pop_size 40: 24 000 episodes, 2400 pg updates): D++ with
# uniform, DMCS, standard and best partners. Development seeds 0-9.
#   python -m cceea.sweep runs/study/pg_claims_9types.yaml --jobs 2
#   python -m cceea.summary results/study_pg_claims_9types --against reward.selector=uniform
name: study_pg_claims_9types
base: ../scalability.yaml

seeds: 10
set:
  seed: 0
  generations: 2400
  domain.types: 9
  learner.name: pg
  parallel.backend: serial
  parallel.workers: 1
zip:
  reward.selector: [uniform, dmcs, standard, best]
