# Learners at equal episodes (development seeds 0-4): the paper's heterogeneous setup (18 rovers, 10 POIs,
# 3 types, uniform q), uniform D++, every learner with its documented defaults (no tuning). Each run trains
# for at least 20 000 episodes (team rollouts): the GA plays 80 a generation (pop_size 40), openai_es and
# pgpe 40, snes and cma 19 (their default populations at 192 genes). Compare them with
#   python -m cceea.summary results/study_learners --horizon-episodes 20000 --against learner.name=ga
#   python -m cceea.sweep runs/study/learners_3types.yaml --jobs 2
name: study_learners
base: ../heterogeneous.yaml

seeds: 5
set:
  seed: 0
  reward.selector: uniform
  parallel.backend: serial
  parallel.workers: 1
zip:
  learner.name: [ga, snes, openai_es, pgpe, cma]
  generations:  [250, 1053, 500, 500, 1053]
