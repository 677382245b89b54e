#!/usr/bin/env bash
# Issue 13's partner-selection study: its sweeps (runs/study/*.yaml), its tables and its figures. Each sweep
# writes results/<sweep name>/ (study_learnable, study_fig5, study_fig3, study_fig4, study_horizon,
# study_confirm, study_confirm_joint, study_noise_9types, study_learners); the tables go to results/study_tables.md and the
# figures to results/study_figures/. The later sweeps: fast_equivalence (issue 22), study_pg_tuning* (issue 20),
# study_pg_claims, study_pg_fig4, study_pg_fig5, study_es_tuning, study_learners_equal and study_confirm_learners
# (issue 21); study_sensors, study_memory, study_credit_memory, study_confirm_memory, study_pg_claims_sensor,
# study_budget_9types and study_budget_9types_noise (issue 31); pg_fast_equivalence (issue 30). JOBS sets the (run, seed) jobs at once (default:
# the CPU count). Rerun to resume: finished seeds are skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
for s in learnable_3types fig5_priors_credit fig3_selectors fig4_types horizon_3types confirm_3types \
    confirm_joint noise_9types learners_3types fast_equivalence pg_tuning pg_tuning_batch pg_claims_3types \
    pg_fig4_types pg_fig5_priors es_tuning learners_equal confirm_learners sensors memory credit_memory \
    confirm_memory pg_claims_sensor budget_9types budget_9types_noise pg_fast_equivalence; do
  python -m cceea.sweep "runs/study/$s.yaml" --jobs "$JOBS" --quiet
done

R=results
T=$R/study_tables.md
F=$R/study_figures
mkdir -p "$F"
{
  echo "## study_fig3: against uniform partners in each setting"
  python -m cceea.summary $R/study_fig3 --baseline reward.selector=uniform
  echo; echo "## study_learnable: against the one run of uniform partners, one draw, one team"
  python -m cceea.summary $R/study_learnable --against reward.selector=uniform reward.samples=1 \
      ccea.teams_per_individual=1
  echo; echo "## study_learnable: against the paper's setup (DMCS, prefix credit, one draw, one team)"
  python -m cceea.summary $R/study_learnable --against reward.shaping=dpp reward.selector=dmcs \
      reward.credit=prefix reward.samples=1 ccea.teams_per_individual=1
  echo; echo "## study_fig5: against uniform partners"
  python -m cceea.summary $R/study_fig5 --against reward.selector=uniform
  for t in 1 3 5 9 15; do
    echo; echo "## study_fig4, $t types: against uniform partners"
    python -m cceea.summary $R/study_fig4 --against domain.types=$t reward.shaping=dpp reward.selector=uniform \
        reward.stepping_stones=always reward.samples=1 ccea.teams_per_individual=1
  done
  for h in 500 1000; do
    echo; echo "## study_horizon, $h generations: against the paper's setup"
    python -m cceea.summary $R/study_horizon --horizon $h --against reward.selector=dmcs \
        reward.stepping_stones=always reward.samples=1
  done
  for h in 500 1000; do
    echo; echo "## study_confirm (held-out seeds 100-109), $h generations: against the paper's setup"
    python -m cceea.summary $R/study_confirm --horizon $h --against reward.selector=dmcs
  done
  echo; echo "## study_confirm_joint (held-out seeds 100-109): dmcs_joint against uniform, q uniform, balanced"
  python -m cceea.summary $R/study_confirm_joint --against reward.selector=uniform
  echo; echo "## study_noise_9types (held-out seeds 100-109): 3 teams per individual against 1, nine types"
  python -m cceea.summary $R/study_noise_9types --against ccea.teams_per_individual=1
  echo; echo "## study_learners (development seeds 0-4): every learner against the GA at 20 000 episodes"
  python -m cceea.summary $R/study_learners --horizon-episodes 20000 --against learner.name=ga
  echo; echo "## fast_equivalence: kernel.precision fast against exact, three cells of study_learnable"
  python -m cceea.summary $R/fast_equivalence --baseline kernel.precision=exact
  echo; echo "## pg_fast_equivalence: kernel.precision fast against exact under pg (runs/recommended.yaml, one draw)"
  python -m cceea.summary $R/pg_fast_equivalence --baseline kernel.precision=exact
  echo; echo "## study_pg_tuning and study_pg_tuning_batch (development seeds 0-2): the policy gradient's defaults"
  python -m cceea.summary $R/study_pg_tuning --against learner.pg.algorithm=reinforce learner.pg.learning_rate=0.01 \
      learner.pg.noise=0.1
  python -m cceea.summary $R/study_pg_tuning_batch
  echo; echo "## study_pg_claims: Fig. 3's claims under pg, against uniform partners"
  python -m cceea.summary $R/study_pg_claims --against reward.shaping=dpp reward.selector=uniform
  for k in 1 5 9; do
    echo; echo "## study_pg_fig4, $k types: Fig. 4's claims (and at 9 the many-types question) under pg, against uniform"
    python -m cceea.summary $R/study_pg_fig4 --by domain.types reward.shaping reward.selector reward.credit reward.samples \
        --against domain.types=$k reward.shaping=dpp reward.selector=uniform reward.credit=prefix reward.samples=1
  done
  echo; echo "## study_pg_fig5: Fig. 5's priors under pg, against uniform partners; then the posteriors"
  python -m cceea.summary $R/study_pg_fig5 --against reward.selector=uniform
  python -m cceea.summary $R/study_pg_fig5/*/
  echo; echo "## study_es_tuning (development seeds 0-2): the GA's and the evolution strategies' noise scales"
  python -m cceea.summary $R/study_es_tuning --by learner.name learner.snes.sigma_init learner.openai_es.sigma \
      learner.openai_es.learning_rate learner.pgpe.sigma_init learner.ga.mutation_sigma
  for k in 3 9; do
    for n in 80000 40000; do
      echo; echo "## study_learners_equal, $k types, $n episodes: every learner against the GA with the paper's settings"
      # PPO and the 30-unit policies ran 40 000 episodes only
      where=(); [ "$n" = 80000 ] && where=(--where policy.hidden=10 learner.pg.algorithm=reinforce)
      python -m cceea.summary $R/study_learners_equal --horizon-episodes $n "${where[@]}" \
          --by domain.types learner.name learner.pg.algorithm learner.ga.mutation_sigma reward.shaping policy.hidden \
          --against domain.types=$k learner.name=ga learner.pg.algorithm=reinforce learner.ga.mutation_sigma=0.3 \
          reward.shaping=dpp policy.hidden=10
    done
    echo; echo "## study_confirm_learners (held-out seeds 100-109), $k types: runs/recommended.yaml against the GA"
    python -m cceea.summary $R/study_confirm_learners --by domain.types learner.name --against domain.types=$k learner.name=ga
  done
  for k in 3 9; do
    for l in pg ga; do
      echo; echo "## study_sensors, $k types, $l: each sensor against the paper's density sensor"
      python -m cceea.summary $R/study_sensors --where domain.types=$k learner.name=$l --by domain.sensor \
          --against domain.sensor=density
    done
  done
  for k in 3 9; do
    echo; echo "## study_sensors, $k types: where the normalised G of each sensor's champions is lost, beside the planner's"
    python -m cceea.shortfall $R/study_sensors --where domain.types=$k --by learner.name domain.sensor
    echo; echo "## study_memory with study_sensors, $k types, pg: the needs sensor reading what each POI can still add"
    python -m cceea.summary $R/study_memory $R/study_sensors --where domain.types=$k learner.name=pg \
        --by domain.sensor domain.sensed_value --against domain.sensor=density domain.sensed_value=full
    python -m cceea.shortfall $R/study_memory $R/study_sensors --where domain.types=$k learner.name=pg \
        --by domain.sensor domain.sensed_value --no-planner
  done
  for k in 3 9; do
    echo; echo "## study_credit_memory with study_memory and study_sensors, $k types, pg: D and D++, with and without the memory"
    python -m cceea.summary $R/study_credit_memory $R/study_memory $R/study_sensors --where domain.types=$k \
        learner.name=pg --by domain.sensor reward.shaping domain.sensed_value \
        --against domain.sensor=density reward.shaping=dpp domain.sensed_value=full
    python -m cceea.shortfall $R/study_credit_memory $R/study_memory $R/study_sensors --where domain.types=$k \
        learner.name=pg domain.sensor=needs --by reward.shaping domain.sensed_value --no-planner
  done
  for k in 3 9; do
    echo; echo "## study_confirm_memory (held-out seeds 100-109), $k types: the needs sensor with remaining values against runs/recommended.yaml"
    python -m cceea.summary $R/study_confirm_memory --by domain.types domain.sensor domain.sensed_value \
        reward.shaping --against domain.types=$k domain.sensor=density domain.sensed_value=full reward.shaping=dpp
  done
  for k in 3 9; do
    echo; echo "## $k types, pg: when learning stops, each budget against the one before on the same seeds"
    python -m cceea.summary $R/study_credit_memory $R/study_memory $R/study_sensors --where domain.types=$k \
        learner.name=pg --by domain.sensor reward.shaping domain.sensed_value --horizons-episodes 20000 40000 80000
  done
  for k in 3 5 9; do
    echo; echo "## study_pg_claims_sensor, $k types: DMCS, best and 4 draws against one uniform draw, with the needs sensor reading remaining values"
    python -m cceea.summary $R/study_pg_claims_sensor --by domain.types reward.selector reward.samples \
        --against domain.types=$k reward.selector=uniform reward.samples=1
  done
  echo; echo "## study_budget_9types: runs/recommended.yaml at nine types to ten times the budget, each budget against the one before"
  python -m cceea.summary $R/study_budget_9types --horizons-episodes 40000 80000 200000 400000 800000
  echo; echo "## study_budget_9types_noise: the same with a floor under pg's action noise (min_noise 0.2)"
  python -m cceea.summary $R/study_budget_9types_noise --horizons-episodes 40000 80000 200000 400000 800000
  python -m cceea.summary $R/study_budget_9types $R/study_budget_9types_noise --by learner.pg.min_noise \
      --horizon-episodes 800000 --against learner.pg.min_noise=0.01
} > "$T"

for q in uniform "[0.6, 0.3, 0.1]"; do
  for a in balanced uniform; do
    name=$(echo "q-$q" | tr -d '[], ' | sed 's/0\.6/0.6-/; s/0\.3/0.3-/')
    python -m cceea.plot curves $R/study_fig3 --by reward.shaping reward.selector \
        --where "domain.type_distribution=$q" domain.type_assignment=$a \
        --out "$F/fig3_${name}_assignment-$a.png" --title "Three types, q $q, $a type assignment, 18 rovers"
  done
done
# Fig. 4 proper: the runs without a control (gate off, one draw, one team)
python -m cceea.plot scalability $R/study_fig4 --by domain.types --where reward.stepping_stones=always \
    reward.samples=1 ccea.teams_per_individual=1 --out "$F/fig4_types.png"
python -m cceea.plot curves $R/study_fig4 --where domain.types=9 --by reward.shaping reward.selector \
    reward.stepping_stones reward.samples ccea.teams_per_individual --out "$F/fig4_9types_controls.png" \
    --title "Nine types, 27 rovers: the controls"
python -m cceea.plot curves $R/study_horizon --by reward.selector reward.stepping_stones reward.samples \
    --out "$F/horizon_3types.png" --title "Three types, q [0.6, 0.3, 0.1], 1000 generations"
python -m cceea.plot curves $R/study_fig5 --by reward.selector reward.credit --out "$F/fig5_priors_credit.png"
python -m cceea.plot curves $R/study_learners --x episodes --metric champion_g_norm --out "$F/learners_episodes.png"
python -m cceea.plot curves $R/study_pg_fig4 --where domain.types=9 --by reward.shaping reward.selector reward.credit \
    reward.samples --x episodes --metric champion_g_norm --out "$F/pg_fig4_9types.png"
for k in 3 9; do
  python -m cceea.plot curves $R/study_learners_equal --where domain.types=$k --by learner.name learner.pg.algorithm \
      learner.ga.mutation_sigma reward.shaping policy.hidden --x episodes --metric champion_g_norm \
      --out "$F/learners_equal_${k}types.png"
done
python -m cceea.plot curves $R/study_confirm_learners --by domain.types learner.name --x episodes \
    --metric champion_g_norm --out "$F/confirm_learners.png"
for k in 3 9; do
  python -m cceea.plot curves $R/study_sensors --where domain.types=$k --by learner.name domain.sensor --x episodes \
      --metric champion_g_norm --out "$F/sensors_${k}types.png"
done
python -m cceea.plot curves $R/study_budget_9types --x episodes --metric champion_g_norm \
    --out "$F/budget_9types.png" --title "Nine types, 27 rovers: runs/recommended.yaml to 800 000 episodes"
echo "tables in $T, figures in $F/"
