#!/usr/bin/env bash
# Every experiment behind REPRODUCTION.md, as sweeps (runs/paper/*.yaml), then its figures. Results go to
# results/paper/<sweep>/<run>/, figures to results/paper/figures/, a table in results/paper/summary.md.
# Set SEEDS=2 GENS=300 for a short version, JOBS for the (run, seed) jobs at once (default: the CPU count),
# BACKEND=ray or BACKEND=slurm to send the jobs elsewhere. Rerun to resume: finished seeds are skipped and
# killed ones continue from their checkpoints.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-results/paper}
SEEDS=${SEEDS:-5}
GENS=${GENS:-1000}
JOBS=${JOBS:-$(nproc)}
BACKEND=${BACKEND:-local}
sweep() { local file=$1; shift; python -m cceea.sweep "runs/paper/$file.yaml" --out "$OUT/$file" --jobs "$JOBS" \
              --backend "$BACKEND" --quiet "$@"; }

sweep fig2_homogeneous --seeds "$SEEDS" --set generations="$GENS"          # Fig. 2: one type
sweep fig2_sparse --seeds 3 --set generations=$((GENS * 6 / 10))           # Fig. 2: rovers start at the centre
sweep fig3_heterogeneous --seeds "$SEEDS" --set generations="$GENS"        # Fig. 3: three types, q uniform, skewed
sweep fig4_scalability --seeds 3 --set generations=$((GENS / 2))           # Fig. 4: 1 to 15 types
sweep fig5_prior --set generations=$((GENS / 2))                           # Fig. 5: priors

# Each run of a sweep is an ordinary results folder, so the plots take them by glob (*/ : folders only).
F="$OUT/figures"
mkdir -p "$F"
python -m cceea.plot curves "$OUT"/fig2_homogeneous/*/ --out "$F/fig2_homogeneous.png" --title "One type, coupling 3"
python -m cceea.plot curves "$OUT"/fig2_sparse/*/ --out "$F/fig2_sparse_homogeneous.png" \
    --title "One type, coupling 3, rovers start at the centre"
for q in uniform 0.6-0.3-0.1; do
  python -m cceea.plot curves "$OUT"/fig3_heterogeneous/type_distribution-${q}_*/ \
      --out "$F/fig3_heterogeneous_${q}.png" --title "Three types, q $q"
done
python -m cceea.plot scalability "$OUT"/fig4_scalability/*/ --by domain.types --out "$F/fig4_scalability.png"
for p in 1.0 100 1-1-100; do
  python -m cceea.plot posterior "$OUT/fig5_prior/alpha-$p" --out "$F/fig5_prior_alpha-$p.png"
done
python -m cceea.plot rollout "$OUT/fig3_heterogeneous/type_distribution-uniform_shaping-dpp_selector-dmcs" \
    --out "$F/rollout_dmcs.png"
python -m cceea.summary "$OUT"/fig2_homogeneous/*/ "$OUT"/fig2_sparse/*/ "$OUT"/fig3_heterogeneous/*/ \
    "$OUT"/fig4_scalability/*/ "$OUT"/fig5_prior/*/ > "$OUT/summary.md"
echo "figures in $F/, table in $OUT/summary.md"
