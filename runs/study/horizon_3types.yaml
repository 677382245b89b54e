# Study (issue 13), three types (skewed q, 18 rovers, 10 POIs) to 1000 generations: the second horizon, and
# the stepping-stone gate at three types. The paper's setup (DMCS, one draw, random teams), uniform, best,
# uniform with reward.stepping_stones while_g_zero, and uniform with 4 draws (at most 4 Algorithm 1
# evaluations per rover per team). Development seeds 0-9. Standard D++ and G are left out to fit the study's
# budget (study_fig3 has them at 500 generations), and so are best and 4 draws with the gate, which
# study_fig4 found below uniform at 3 types.
#   python -m cceea.sweep runs/study/horizon_3types.yaml --jobs 2
#   python -m cceea.summary results/study_horizon --horizon 500 --against reward.selector=dmcs \
#       reward.stepping_stones=always reward.samples=1
#   python -m cceea.summary results/study_horizon --against reward.selector=dmcs reward.stepping_stones=always \
#       reward.samples=1
name: study_horizon
base: ../heterogeneous.yaml

seeds: 10
set:
  seed: 0
  generations: 1000
  domain.type_distribution: [0.6, 0.3, 0.1]
  parallel.backend: serial
  parallel.workers: 1
zip:
  reward.selector:        [dmcs,   uniform, best,   uniform,      uniform]
  reward.stepping_stones: [always, always,  always, while_g_zero, always]
  reward.samples:         [1,      1,       1,      1,            4]
