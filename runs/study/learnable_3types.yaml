# Study (issue 13): why learnable selectors fall short of best at 3 types (skewed q, 18 rovers). One factor
# at a time against the paper's setup (DMCS, prefix credit, one draw, one team per individual):
#   credit rule (marginal), single types against pairs (dmcs_joint), best of k = 4 at equal budget (DMCS
#   and uniform both with k = 4: at most 4 Algorithm 1 evaluations per rover per team), fitness noise
#   (teams_per_individual 3, for DMCS and uniform). best, uniform, standard and G as references.
#   python -m cceea.sweep runs/study/learnable_3types.yaml --jobs 2
name: study_learnable
base: ../heterogeneous.yaml

seeds: 10
set:
  seed: 0
  generations: 500
  domain.type_distribution: [0.6, 0.3, 0.1]
  parallel.backend: serial
  parallel.workers: 1
zip:
  reward.shaping:            [dpp,    dpp,      dpp,        dpp,        dpp,  dpp,     dpp,  dpp,     dpp,  dpp,      dpp,      global]
  reward.selector:           [dmcs,   dmcs,     dmcs_joint, dmcs_joint, dmcs, uniform, dmcs, uniform, best, uniform,  standard, null]
  reward.credit:             [prefix, marginal, prefix,     marginal,   prefix, prefix, marginal, prefix, prefix, prefix, prefix, prefix]
  reward.samples:            [1,      1,        1,          1,          4,    4,       4,    1,       1,    1,        1,        1]
  ccea.teams_per_individual: [1,      1,        1,          1,          1,    1,       1,    3,       1,    1,        1,        1]
