"""Cost of the `best` search per rover evaluation at 3, 9 and 15 types, against one Algorithm 1 draw.

``python -m cceea.bench.best_cost [--repeats N]`` prints a markdown table. Setting: Fig. 4's world (27
rovers, 16 POIs, coupling 3, 30 steps), trajectories of random policies on fresh worlds, the team kernel
only (the POI value table, D and the counterfactuals; no rollout). Each figure is the median over the
repeats of the mean time per rover evaluation over 20 worlds; the machine is shared, so expect +-30%.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np

from cceea.cli_args import OneLineParser, int_at_least

__all__ = ["measure", "main"]


def measure(n_types: int, repeats: int = 5, worlds: int = 20, seed: int = 0) -> dict[str, float]:
    """Microseconds per rover evaluation: one uniform draw (Algorithm 1), 4 draws, and the `best` search."""
    from domains.rover import MODE_STEPPING_STONE, RewardRule, RoverDomain, WorldSpec, score_trajectory

    domain = RoverDomain(WorldSpec(n_rovers=27, n_pois=16, n_types=n_types, coupling=3, steps=30), hidden=10)
    rng = np.random.default_rng(seed)
    types, q = domain.draw_team(rng)
    cases = []
    for _ in range(worlds):
        w = domain.sample_world(types, q, rng)
        xy = domain.rollout(rng.normal(0.0, 1.0, (27, domain.genome_length)), w)
        cases.append((xy, w.kernel_world(), rng.integers(0, n_types, (27, 4, 2))))
    out = {}
    for label, k, exhaustive in (("one draw", 1, False), ("4 draws", 4, False), ("best", 1, True)):
        def run(k=k, exhaustive=exhaustive):
            rule = RewardRule(MODE_STEPPING_STONE, 0, exhaustive, False)
            for xy, world, partners in cases:
                score_trajectory(xy, world, rule, np.ascontiguousarray(partners[:, :k]))
        run()  # compile or load from the cache
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            run()
            times.append((time.perf_counter() - t0) / (worlds * 27) * 1e6)
        out[label] = statistics.median(times)
    return out


def main(argv: list[str] | None = None) -> int:
    """Print the table of :func:`measure` at 3, 9 and 15 types; returns the exit status (2 for a bad option)."""
    parser = OneLineParser(prog="python -m cceea.bench.best_cost", description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int_at_least(1, "positive"), default=5,
                        help="timed repeats per figure, at least 1 (default 5)")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a bad option (2, message already printed)
        return int(exc.code or 0)
    print("| types | one draw (us / rover eval) | 4 draws | best | best / one draw |")
    print("| --- | --- | --- | --- | --- |")
    for k in (3, 9, 15):
        m = measure(k, args.repeats)
        print(f"| {k} | {m['one draw']:.2f} | {m['4 draws']:.2f} | {m['best']:.2f} | "
              f"{m['best'] / m['one draw']:.1f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
