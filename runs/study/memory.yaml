# The memory question (issue 31, item 5's next suspect): rovers that cannot tell a paid POI from an unpaid one
# park at the first POI they reach (python -m cceea.shortfall: about half of a learned team's rovers end the
# episode on a POI, and most of the normalised G it misses is in POIs reached by too few rovers at once or by
# the wrong types). Here the sensor reads what each POI can still add to G this episode
# (domain.sensed_value: remaining, docs/design.md#sensor) instead of its value, with the needs sensor, under
# the recommended learner and rewards (pg REINFORCE with its frozen defaults; uniform D++, the best of 4
# draws), at three types (18 rovers, 10 POIs, q = [0.6, 0.3, 0.1]) and nine (27 rovers, 16 POIs, uniform q),
# 80 000 episodes, 10 development seeds a cell. Its comparisons are study_sensors' pg cells (the same seeds,
# domain.sensed_value: full): needs, and density (runs/recommended.yaml).
#   python -m cceea.sweep runs/study/memory.yaml --jobs 2
#   python -m cceea.summary results/study_memory results/study_sensors --where domain.types=3 learner.name=pg \
#       --by domain.sensor domain.sensed_value --against domain.sensor=density domain.sensed_value=full
name: study_memory
base: ../recommended.yaml

seeds: 10
set:
  seed: 0
  parallel.backend: serial
  parallel.workers: 1
  domain.sensor: needs
  domain.sensed_value: remaining
zip:
  - domain.types: [3, 9]
    domain.rovers: [18, 27]
    domain.pois: [10, 16]
    domain.type_distribution: [[0.6, 0.3, 0.1], uniform]
