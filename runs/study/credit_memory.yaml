# The credit question with the memory (issue 31, item 5): D (the difference reward, no stepping stones) against
# D++ with the needs sensor, reading what each POI can still add (domain.sensed_value: remaining) or the full
# values, under the recommended learner (pg REINFORCE with its frozen defaults), at three types (18 rovers, 10
# POIs, q = [0.6, 0.3, 0.1]) and nine (27 rovers, 16 POIs, uniform q), 80 000 episodes, 10 development seeds a
# cell. A pilot (seeds 50-51) gave normalised G 0.290 / 0.311 for D with the memory at three types, against
# 0.208 / 0.242 for D++ with it. The D++ cells are study_memory's and study_sensors' (the same seeds).
#   python -m cceea.sweep runs/study/credit_memory.yaml --jobs 2
#   python -m cceea.summary results/study_credit_memory results/study_memory results/study_sensors \
#       --where domain.types=3 learner.name=pg domain.sensor=needs --by reward.shaping domain.sensed_value \
#       --against reward.shaping=dpp domain.sensed_value=full                                  (and types 9)
name: study_credit_memory
base: ../recommended.yaml

seeds: 10
set:
  seed: 0
  parallel.backend: serial
  parallel.workers: 1
  domain.sensor: needs
  reward.shaping: difference
zip:
  - domain.types: [3, 9]
    domain.rovers: [18, 27]
    domain.pois: [10, 16]
    domain.type_distribution: [[0.6, 0.3, 0.1], uniform]
grid:
  domain.sensed_value: [remaining, full]
