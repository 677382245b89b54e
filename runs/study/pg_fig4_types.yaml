# The learner study (issue 21): Fig. 4 and the many-types question under pg with its frozen defaults, in
# study_fig4's setting (runs/scalability.yaml: 27 rovers, 16 POIs, coupling 3, uniform q, balanced types) at
# study_fig4's budget in episodes (its 300 GA generations at pop_size 40: 24 000 episodes, 2400 pg updates).
# Nine types first: D++ with uniform, DMCS, standard and best partners (Fig. 4's cells), then the partner
# choices of the many-types question (item 4): dmcs_joint, DMCS with marginal credit, uniform with 4 draws
# (the most Algorithm 1 evaluations the goal allows), and G. Then one type (uniform, DMCS, G: with a single
# type every selector imagines the same partners) and five types (uniform, DMCS, best, standard, G).
# Development seeds 0-9.
#   python -m cceea.sweep runs/study/pg_fig4_types.yaml --jobs 2
#   python -m cceea.summary results/study_pg_fig4 --against domain.types=9 reward.shaping=dpp \
#       reward.selector=uniform reward.credit=prefix reward.samples=1      (and types 1, 5)
name: study_pg_fig4
base: ../scalability.yaml

seeds: 10
set:
  seed: 0
  generations: 2400
  learner.name: pg
  parallel.backend: serial
  parallel.workers: 1
zip:
  domain.types:    [9,       9,    9,        9,    9,          9,        9,       9,      1,       1,    1,      5,       5,    5,    5,        5]
  reward.shaping:  [dpp,     dpp,  dpp,      dpp,  dpp,        dpp,      dpp,     global, dpp,     dpp,  global, dpp,     dpp,  dpp,  dpp,      global]
  reward.selector: [uniform, dmcs, standard, best, dmcs_joint, dmcs,     uniform, null,   uniform, dmcs, null,   uniform, dmcs, best, standard, null]
  reward.credit:   [prefix,  prefix, prefix, prefix, prefix,   marginal, prefix,  prefix, prefix,  prefix, prefix, prefix, prefix, prefix, prefix, prefix]
  reward.samples:  [1,       1,    1,        1,    1,          1,        4,       1,      1,       1,    1,      1,       1,    1,    1,        1]
