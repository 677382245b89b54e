# Study (issue 13): the one lever whose mean moved at nine types in study_fig4 (3 teams per individual, 1.32x
# uniform, p = 0.16) rerun on seeds 100-109, which no choice was made on: uniform partners with 1 and 3
# random teams per individual (27 rovers, 16 POIs, 300 generations).
#   python -m cceea.sweep runs/study/noise_9types.yaml --jobs 2
#   python -m cceea.summary results/study_noise_9types --against ccea.teams_per_individual=1
name: study_noise_9types
base: ../scalability.yaml

seeds: 10
set:
  seed: 100
  generations: 300
  domain.types: 9
  reward.selector: uniform
  parallel.backend: serial
  parallel.workers: 1
grid:
  ccea.teams_per_individual: [1, 3]
