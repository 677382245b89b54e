# The budget question (issue 31, item 3): does learning at nine types flatten, and where? The best configuration
# at nine types (runs/recommended.yaml: pg REINFORCE with its frozen defaults, uniform D++, the best of 4 draws,
# the paper's density sensor: written before study_memory's nine-type cell found the needs sensor with remaining
# values 1.23x ahead there) trained to ten times the study's
# budget: 80 000 updates of 10 episodes = 800 000 episodes, 5 development seeds (0-4), 27 rovers, 16 POIs,
# uniform q. Exact kernel: fast's equivalence is established for the GA only (docs/guide/selectors.md). Its
# first 8000 updates are those of study_sensors' nine-type density pg cell, seeds 0-4 (same seed, same numbers).
# A seed resumes from its checkpoint when the sweep is rerun. Checkpoints every 1000 updates: each holds the
# seed's whole history (80 000 rows at the end), so the default 10 would write 8000 of them.
#   python -m cceea.sweep runs/study/budget_9types.yaml --jobs 2
#   python -m cceea.summary results/study_budget_9types --horizons-episodes 40000 80000 200000 400000 800000
#   python -m cceea.plot curves results/study_budget_9types --x episodes --metric champion_g_norm
name: study_budget_9types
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
  domain.sensor: [density]
