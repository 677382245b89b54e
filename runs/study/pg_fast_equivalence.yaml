# Issue 30, item 1: does kernel.precision fast change any science under pg, now that pg's exploring
# episodes play the fast team pass and its update recomputes it? runs/recommended.yaml (pg REINFORCE,
# uniform q [0.6, 0.3, 0.1], prefix credit) with one draw per rover, for 40 000 episodes (4000 updates),
# under exact and under fast, with uniform, dmcs and best partners. Development seeds 0-9.
#   python -m cceea.sweep runs/study/pg_fast_equivalence.yaml --jobs 2
#   python -m cceea.summary results/pg_fast_equivalence --baseline kernel.precision=exact
name: pg_fast_equivalence
base: ../recommended.yaml

seeds: 10
set:
  seed: 0
  generations: 4000
  reward.samples: 1
  parallel.backend: serial
  parallel.workers: 1
grid:
  reward.selector: [uniform, dmcs, best]
  kernel.precision: [exact, fast]
