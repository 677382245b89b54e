# Study (issue 13), Fig. 3: three types, uniform and skewed q, balanced and uniform type assignment (the
# paper's). The ceiling (best), the paper's baseline (uniform), standard D++, DMCS, the joint posterior, and G
# once per setting. 500 generations is where best's lead peaked on a prototype; extend to the flat horizon
# with `--set generations=1000` and the same --out (sweeps resume). Development seeds 0-9.
#   python -m cceea.sweep runs/study/fig3_selectors.yaml --jobs 2
name: study_fig3
base: ../heterogeneous.yaml

seeds: 10
set:
  seed: 0
  generations: 500
  parallel.backend: serial
  parallel.workers: 1
grid:
  domain.type_distribution: [uniform, [0.6, 0.3, 0.1]]
  domain.type_assignment: [balanced, uniform]
zip:
  reward.shaping: [dpp, dpp, dpp, dpp, dpp, global]
  reward.selector: [uniform, best, standard, dmcs, dmcs_joint, null]
