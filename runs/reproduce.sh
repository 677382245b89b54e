#!/usr/bin/env bash
# Every experiment behind REPRODUCTION.md, then its figures. Results go to results/paper/, figures to
# results/paper/figures/, a table in results/paper/summary.md. About 50 minutes on 2 cores; set
# SEEDS=2 GENS=300 for a short version.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-results/paper}
SEEDS=${SEEDS:-5}
GENS=${GENS:-1000}
run() { local name=$1; shift; [ -d "$OUT/$name" ] || python -m cceea.run "$@" --out "$OUT/$name" --quiet; }

# Fig. 2: one type (the classic tightly coupled domain).
for s in dpp:standard dpp:dmcs difference: global:; do
  shaping=${s%%:*}; sel=${s#*:}
  run "homogeneous_${shaping}${sel:+_$sel}" runs/homogeneous.yaml --seeds "$SEEDS" --set generations="$GENS" \
      --set reward.shaping="$shaping" ${sel:+--set reward.selector=$sel}
done

# Fig. 2, sparse: rovers start within 3 of the centre (the classic D++ setting, where D is rarely informative).
for shaping in dpp difference global; do
  run "sparse_homogeneous_${shaping}" runs/homogeneous.yaml --seeds 3 --set generations=$((GENS * 6 / 10)) \
      --set reward.shaping="$shaping" --set domain.rover_start=center --set domain.start_radius=3
done

# Fig. 3: three types, requirements from a uniform q and from a skewed q.
for q in uniform skewed; do
  qset=(); [ "$q" = skewed ] && qset=(--set "domain.type_distribution=[0.6, 0.3, 0.1]")
  for s in dpp:dmcs dpp:uniform dpp:standard dpp:oracle global:; do
    shaping=${s%%:*}; sel=${s#*:}
    run "heterogeneous_${q}_${shaping}${sel:+_$sel}" runs/heterogeneous.yaml --seeds "$SEEDS" \
        --set generations="$GENS" --set reward.shaping="$shaping" ${sel:+--set reward.selector=$sel} "${qset[@]}"
  done
done

# Fig. 4: scalability in the number of types.
for k in 1 3 5 9 15; do
  for sel in dmcs uniform standard; do
    run "scalability_k${k}_${sel}" runs/scalability.yaml --set domain.types="$k" --set reward.selector="$sel" \
        --seeds 3 --set generations=$((GENS / 2))
  done
done

# Fig. 5: priors.
run prior_uniform runs/prior.yaml --set generations=$((GENS / 2))
run prior_strong_symmetric runs/prior.yaml --set reward.alpha=100 --set generations=$((GENS / 2))
run prior_strong_wrong runs/prior.yaml --set "reward.alpha=[1, 1, 100]" --set generations=$((GENS / 2))

F="$OUT/figures"
mkdir -p "$F"
python -m cceea.plot curves "$OUT"/homogeneous_* --out "$F/fig2_homogeneous.png" --title "One type, coupling 3"
python -m cceea.plot curves "$OUT"/sparse_homogeneous_* --out "$F/fig2_sparse_homogeneous.png" \
    --title "One type, coupling 3, rovers start at the centre"
for q in uniform skewed; do
  python -m cceea.plot curves "$OUT"/heterogeneous_${q}_* --out "$F/fig3_heterogeneous_${q}.png" \
      --title "Three types, q $q"
done
python -m cceea.plot scalability "$OUT"/scalability_* --by domain.types --out "$F/fig4_scalability.png"
for p in uniform strong_symmetric strong_wrong; do
  python -m cceea.plot posterior "$OUT/prior_$p" --out "$F/fig5_prior_$p.png"
done
python -m cceea.plot rollout "$OUT/heterogeneous_uniform_dpp_dmcs" --out "$F/rollout_dmcs.png"
python -m cceea.summary "$OUT"/homogeneous_* "$OUT"/sparse_homogeneous_* "$OUT"/heterogeneous_* \
    "$OUT"/scalability_* "$OUT"/prior_* > "$OUT/summary.md"
echo "figures in $F/, table in $OUT/summary.md"
