# Fig. 2: one rover type (the classic tightly coupled domain), coupling 3. D++ (with one type every
# selector proposes the same partners; standard and dmcs both shown) against D and G.
#   python -m cceea.sweep runs/paper/fig2_homogeneous.yaml --out results/paper/fig2_homogeneous
name: fig2_homogeneous
base: ../homogeneous.yaml
seeds: 5
set:
  generations: 1000
zip:
  reward.shaping: [dpp, dpp, difference, global]
  reward.selector: [standard, dmcs, null, null]   # null: D and G use no selector
