# A sweep: DMCS against uniform partners, with 2 and 3 rover types, 2 seeds each, on quick.yaml's small
# world (8 jobs, well under a minute on 2 cores):
#   python -m cceea.sweep runs/selectors.yaml              # results/selectors/<run>/seed_<k>/, index.csv
#   python -m cceea.sweep runs/selectors.yaml --dry-run    # the runs and their folders
name: selectors
base: quick.yaml          # relative to this file
seeds: 2
grid:
  reward.selector: [uniform, dmcs]
  domain.types: [2, 3]
