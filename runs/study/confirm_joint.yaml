# Study (issue 13): the one learned-selector lead of study_fig3 (dmcs_joint 1.12x uniform, p = 0.025, with a
# uniform q and balanced types) rerun on seeds 100-109, which no choice was made on.
#   python -m cceea.sweep runs/study/confirm_joint.yaml --jobs 2
#   python -m cceea.summary results/study_confirm_joint --against reward.selector=uniform
name: study_confirm_joint
base: ../heterogeneous.yaml

seeds: 10
set:
  seed: 100
  generations: 500
  domain.type_distribution: uniform
  domain.type_assignment: balanced
  parallel.backend: serial
  parallel.workers: 1
zip:
  reward.selector: [uniform, dmcs_joint]
