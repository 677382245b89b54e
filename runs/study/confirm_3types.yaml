# Study (issue 13): issue 13's recommended configuration (the GA with uniform partners, best of 4 draws; until
# issue 21 this was runs/recommended.yaml) against the paper's setup (DMCS, one draw) on seeds the study
# never used for choosing (100-109), three types, q = [0.6, 0.3, 0.1], 18 rovers, 1000 generations (read
# at 500 with --horizon 500).
#   python -m cceea.sweep runs/study/confirm_3types.yaml --jobs 2
#   python -m cceea.summary results/study_confirm --against reward.selector=dmcs
#   python -m cceea.summary results/study_confirm --horizon 500 --against reward.selector=dmcs
name: study_confirm
base: ../heterogeneous.yaml

seeds: 10
set:
  seed: 100
  generations: 1000
  domain.type_distribution: [0.6, 0.3, 0.1]
  parallel.backend: serial
  parallel.workers: 1
zip:
  reward.selector: [dmcs, uniform]
  reward.samples:  [1,    4]
