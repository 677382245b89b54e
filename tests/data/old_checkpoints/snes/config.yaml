# inactive in this run: learner.ga (learner.name is snes)
# inactive in this run: learner.openai_es (learner.name is snes)
# inactive in this run: learner.pgpe (learner.name is snes)
# inactive in this run: learner.cma (learner.name is snes)
# inactive in this run: learner.pg (learner.name is snes)
# inactive in this run: reward.dmcs.draws (not in force with these dmcs options)
# inactive in this run: reward.dmcs.chains (not in force with these dmcs options)
# inactive in this run: reward.dmcs.tune (not in force with these dmcs options)
# inactive in this run: reward.dmcs.refresh_every (not in force with these dmcs options)
# inactive in this run: reward.dmcs_joint (reward.selector is dmcs)
name: quick
seed: 0
seeds: 1
generations: 6
checkpoint_every: 3
domain:
  world_size: 20.0
  rovers: 6
  pois: 8
  types: 2
  coupling: 2
  steps: 20
  dmax: 1.0
  poi_radius:
  - 2.0
  - 5.0
  poi_value:
  - 1.0
  - 5.0
  type_assignment: balanced
  type_distribution: uniform
  rover_start: uniform
  start_radius: 5.0
policy:
  hidden: 10
  init_sigma: 1.0
learner:
  name: snes
  ga:
    pop_size: 10
    n_elites: 2
    tournament_size: 3
    mutation_sigma: 0.3
    mutation_rate: 0.2
    operators: numpy
  snes:
    noise: table
    popsize: auto
    sigma_init: 0.3
    lr_mean: 1.0
    lr_sigma: auto
  openai_es:
    noise: table
    popsize: 40
    sigma: 0.02
    learning_rate: 0.01
    weight_decay: 0.005
  pgpe:
    noise: table
    popsize: 40
    sigma_init: 0.3
    center_learning_rate: 0.075
    stdev_learning_rate: 0.1
    stdev_max_change: 0.2
    optimizer: clipup
    max_speed: auto
    momentum: 0.9
  cma:
    popsize: auto
    sigma_init: 0.3
    weights: superlinear
  pg:
    algorithm: reinforce
    episodes_per_update: 10
    learning_rate: 0.01
    optimizer: adam
    credit: episode
    noise: 1.0
    learn_noise: true
    min_noise: 0.01
    entropy: 0.0
    normalize: true
    epochs: 4
    minibatches: 4
    clip: 0.2
ccea:
  teams_per_individual: 1
  team_formation: random
  fitness_aggregation: mean
reward:
  shaping: dpp
  selector: dmcs
  credit: prefix
  samples: 1
  stepping_stones: always
  dmcs:
    alpha: 1.0
    evidence: rate
    discount: 1.0
    weight: 1.0
    inference: exact
    estimate: sample
    draws: 1000
    chains: 3
    tune: 1000
    refresh_every: 1
  dmcs_joint:
    alpha: 1.0
    evidence: rate
    discount: 1.0
    weight: 1.0
    inference: exact
    estimate: sample
    draws: 1000
    chains: 3
    tune: 1000
    refresh_every: 1
evaluation:
  eval_every: 5
  test_worlds: 5
parallel:
  backend: serial
  workers: 1
  address: null
kernel:
  precision: exact
