# Study (issue 13), Fig. 5: DMCS priors (uninformative, strong symmetric, strong wrong: all weight on the
# rarest type) under both credit rules, three types, skewed q; uniform and best as the reference lines
# (their credit runs differ only in the unused key, so they are listed once each with prefix).
#   python -m cceea.sweep runs/study/fig5_priors_credit.yaml --jobs 2
name: study_fig5
base: ../prior.yaml

seeds: 10
set:
  seed: 0
  generations: 500
  parallel.backend: serial
  parallel.workers: 1
zip:
  reward.selector: [dmcs, dmcs, dmcs, dmcs, dmcs, dmcs, uniform, best]
  reward.credit: [prefix, prefix, prefix, marginal, marginal, marginal, prefix, prefix]
  reward.dmcs.alpha: [1.0, 100, [1, 1, 100], 1.0, 100, [1, 1, 100], null, null]
