# Fig. 4: scalability in the number of rover types (27 rovers, 16 POIs, coupling 3), three selectors.
#   python -m cceea.plot scalability results/paper/fig4_scalability/*/ --by domain.types
name: fig4_scalability
base: ../scalability.yaml
seeds: 3
set:
  generations: 500
grid:
  domain.types: [1, 3, 5, 9, 15]
  reward.selector: [dmcs, uniform, standard]
