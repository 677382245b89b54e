# The learner study (issue 21): Fig. 5's priors under pg with its frozen defaults, in study_fig5's setting
# (runs/prior.yaml: 18 rovers, 10 POIs, 3 types, q = [0.6, 0.3, 0.1]): DMCS from the uninformative prior and
# from the strong wrong one (all weight on the rarest type) under both credit rules, and uniform partners as
# the reference. Cut to fit the study's budget: study_fig5's strong symmetric prior and its best line, and
# the budget itself, 20 000 episodes (2000 pg updates, each one posterior update) instead of study_fig5's
# 40 000: pg's three-type curves flatten by about 15 000 episodes (study_learners_equal). Development seeds 0-9.
#   python -m cceea.sweep runs/study/pg_fig5_priors.yaml --jobs 2
#   python -m cceea.summary results/study_pg_fig5 --against reward.selector=uniform
#   python -m cceea.summary results/study_pg_fig5/*/
name: study_pg_fig5
base: ../prior.yaml

seeds: 10
set:
  seed: 0
  generations: 2000
  learner.name: pg
  parallel.backend: serial
  parallel.workers: 1
zip:
  reward.selector:   [dmcs,   dmcs,        dmcs,     dmcs,        uniform]
  reward.credit:     [prefix, prefix,      marginal, marginal,    prefix]
  reward.dmcs.alpha: [1.0,    [1, 1, 100], 1.0,      [1, 1, 100], null]
