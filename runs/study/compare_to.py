"""Every run of a sweep folder against one baseline run, by final champion G (DESIGN.md section 8).

    python runs/study/compare_to.py results/study_learnable reward.selector=uniform reward.samples=1 \\
        ccea.teams_per_individual=1

``python -m cceea.summary SWEEP --baseline KEY=VALUE`` compares each group with the baseline that shares its
other grid values; this compares every run with one chosen run, as the study's one-factor-at-a-time sweeps need.
"""

from __future__ import annotations

import math
import sys

from cceea.stats import (
    bootstrap_mean_ci,
    final_value,
    iqm,
    permutation_p_value,
    probability_of_improvement,
    ratio_of_means_ci,
)
from cceea.sweep.folder import SweepRun, read_sweep_folder


def finals(run: SweepRun, metric: str = "champion_g") -> list[float]:
    """Each finished seed's final value of ``metric``."""
    return [final_value(s.progress, metric) for s in run.seeds]


def main(argv: list[str]) -> int:
    if len(argv) < 2 or any("=" not in a for a in argv[1:]):
        print("usage: compare_to.py SWEEP_FOLDER KEY=VALUE [KEY=VALUE ...]", file=sys.stderr)
        return 2
    sweep = read_sweep_folder(argv[0])
    baseline = dict(kv.split("=", 1) for kv in argv[1:])
    runs = [r for r in sweep.runs if r.seeds]
    base = [r for r in runs if all(str(r.values.get(k)) == v for k, v in baseline.items())]
    if len(base) != 1:
        print(f"error: {len(base)} runs match {baseline}; name exactly one", file=sys.stderr)
        return 2
    b = finals(base[0])
    print("| run | seeds | final G [95% CI] | IQM | norm. G | stones | ratio to baseline [95% CI] | P(impr.) "
          "| perm. p |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in runs:
        x = finals(r)
        m = bootstrap_mean_ci(x)
        label = ", ".join(f"{k.split('.')[-1]}={v}" for k, v in r.values.items())
        norm = sum(finals(r, "champion_g_norm")) / len(x)
        stones = finals(r, "stepping_stone_rate")
        stones_text = "" if any(math.isnan(v) for v in stones) else f"{sum(stones) / len(stones):.3f}"
        if r is base[0]:
            against = "baseline | | "
        else:
            q = ratio_of_means_ci(x, b)
            against = (f"{q.estimate:.3f} [{q.low:.3f}, {q.high:.3f}] | {probability_of_improvement(x, b):.2f} | "
                       f"{permutation_p_value(x, b):.3f}")
        print(f"| {label} | {len(x)} | {m.estimate:.3f} [{m.low:.3f}, {m.high:.3f}] | {iqm(x):.3f} | {norm:.3f} | "
              f"{stones_text} | {against} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
