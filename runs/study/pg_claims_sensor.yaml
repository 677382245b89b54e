# The claims where learning works (issue 31, item 4): the paper's Fig. 3 and Fig. 4 cells under pg (its frozen
# defaults) with the best sensor of study_sensors and study_memory, chosen at three types, where both finished
# first: the needs sensor reading what each POI can still add (domain.sensed_value: remaining), 1.225x the
# paper's density sensor [1.096, 1.365] under pg there (p = 0.002; REPRODUCTION.md, "What stops learning").
# The paper's sensor stays the default. The settings and budgets are those of the verdict table's pg column:
# three types in the paper's setting (18 rovers, 10 POIs, q uniform, uniform type assignment; study_pg_claims)
# for 40 000 episodes (4000 updates), five and nine types in study_fig4's setting (27 rovers, 16 POIs, q
# uniform, balanced types; study_pg_fig4) for 24 000 episodes (2400 updates). In each: D++ with uniform
# partners (one draw), DMCS (the paper's claim: DMCS against uniform), the exhaustive `best` draw (the ceiling
# of any partner choice: `best` against one draw) and the best of 4 uniform draws (the project's claim: 4
# draws against one). Development seeds 0-9.
#   python -m cceea.sweep runs/study/pg_claims_sensor.yaml --jobs 2
#   python -m cceea.summary results/study_pg_claims_sensor --by domain.types reward.selector reward.samples \
#       --against domain.types=K reward.selector=uniform reward.samples=1              (K = 3, 5, 9)
name: study_pg_claims_sensor
base: ../scalability.yaml

seeds: 10
set:
  seed: 0
  learner.name: pg
  parallel.backend: serial
  parallel.workers: 1
  domain.sensor: needs
  domain.sensed_value: remaining
zip:
  - domain.types: [3, 5, 9]
    domain.rovers: [18, 27, 27]
    domain.pois: [10, 16, 16]
    domain.type_assignment: [uniform, balanced, balanced]
    generations: [4000, 2400, 2400]
    evaluation.eval_every: [10, 25, 25]
  - reward.selector: [uniform, dmcs, uniform, best]
    reward.samples: [1, 1, 4, 1]
