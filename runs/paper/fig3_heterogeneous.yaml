# Fig. 3: three types; POI requirements from a uniform q and from a skewed q. D++ with DMCS against D++
# with uniform, standard and oracle partners, and against G.
name: fig3_heterogeneous
base: ../heterogeneous.yaml
seeds: 5
set:
  generations: 1000
grid:
  domain.type_distribution: [uniform, [0.6, 0.3, 0.1]]
zip:
  reward.shaping: [dpp, dpp, dpp, dpp, global]
  reward.selector: [dmcs, uniform, standard, oracle, null]
