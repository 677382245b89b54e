# The memory on held-out seeds (issue 31, item 5): the needs sensor reading what each POI can still add
# (domain.sensed_value: remaining), under D++ (1.225x the paper's density sensor at three types on the
# development seeds: study_memory with study_sensors) and under D (1.598x: study_credit_memory), against
# runs/recommended.yaml itself (the density sensor, full values, D++) on seeds 100-109, which no choice here
# has seen, at three types (18 rovers, 10 POIs, q = [0.6, 0.3, 0.1]) and nine (27 rovers, 16 POIs, uniform
# q), 80 000 episodes.
#   python -m cceea.sweep runs/study/confirm_memory.yaml --jobs 2
#   python -m cceea.summary results/study_confirm_memory --by domain.types domain.sensor domain.sensed_value \
#       reward.shaping --against domain.types=K domain.sensor=density domain.sensed_value=full \
#       reward.shaping=dpp                                                                (K = 3, 9)
name: study_confirm_memory
base: ../recommended.yaml

seeds: 10
set:
  seed: 100
  parallel.backend: serial
  parallel.workers: 1
zip:
  - domain.types: [3, 9]
    domain.rovers: [18, 27]
    domain.pois: [10, 16]
    domain.type_distribution: [[0.6, 0.3, 0.1], uniform]
  - domain.sensor: [density, needs, needs]
    domain.sensed_value: [full, remaining, remaining]
    reward.shaping: [dpp, dpp, difference]
