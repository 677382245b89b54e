# Fig. 2, sparse: rovers start within 3 of the centre (the classic D++ setting, where D is rarely
# informative). D++ against D and G, 3 seeds.
name: fig2_sparse
base: ../homogeneous.yaml
seeds: 3
set:
  generations: 600
  domain.rover_start: center
  domain.start_radius: 3
grid:
  reward.shaping: [dpp, difference, global]
