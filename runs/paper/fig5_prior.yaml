# Fig. 5: how the prior shapes DMCS's posteriors with three types and a skewed q: uninformative (1),
# strong and symmetric (100), strong and wrong (all weight on type 2, the rarest).
# reward.dmcs.alpha is the selector-owned key of the options registry (reward.alpha before it).
name: fig5_prior
base: ../prior.yaml
seeds: 3
set:
  generations: 500
grid:
  reward.dmcs.alpha: [1.0, 100, [1, 1, 100]]
