"""``python -m cceea.summary DIR [DIR ...] [--last N]``: a markdown table of finished runs.

One row per results folder: the seeds, the champion's G and normalised G averaged over the last ``N``
scored generations of each seed (mean and standard deviation over seeds), the mean stepping-stone rate
over the same generations, and (dmcs) the L1 distance between each rover's final posterior mean and the
oracle's target, averaged over rovers and seeds. REPRODUCTION.md's tables are made with it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cceea.api import load_results
from cceea.config import ConfigError
from cceea.results import read_target_posterior

__all__ = ["summarize", "main"]


def _label(cfg: dict) -> str:
    r = cfg["reward"]
    return f"D++ {r['selector']}" if r["shaping"] == "dpp" else {"global": "G", "difference": "D"}[r["shaping"]]


def summarize(folder: str | Path, last: int = 10) -> dict:
    """Figures of one results folder (see the module docstring)."""
    res = load_results(folder)
    per_seed = []
    for s in res.seeds:
        p = s.progress
        scored = ~np.isnan(p["champion_g"])
        if not scored.any():
            continue
        idx = np.flatnonzero(scored)[-last:]
        lo = idx[0]
        stones = p["stepping_stone_rate"][lo:]
        per_seed.append((p["champion_g"][idx].mean(), p["champion_g_norm"][idx].mean(),
                         np.nanmean(stones) if np.isfinite(stones).any() else np.nan, len(p["generation"]),
                         _posterior_distance(s)))
    if not per_seed:
        raise ConfigError(f"{folder}: no scored generation in any seed's progress.csv")
    a = np.array(per_seed)
    stones = a[:, 2][np.isfinite(a[:, 2])]
    dist = a[:, 4][np.isfinite(a[:, 4])]
    return {"folder": Path(folder).name, "label": _label(res.config), "seeds": len(a),
            "generations": int(a[:, 3].min()), "g": float(a[:, 0].mean()), "g_sd": _sd(a[:, 0]),
            "g_norm": float(a[:, 1].mean()), "g_norm_sd": _sd(a[:, 1]),
            "stones": float(stones.mean()) if stones.size else float("nan"),
            "posterior_l1": float(dist.mean()) if dist.size else float("nan")}


def _posterior_distance(seed) -> float:
    """Mean over rovers of the L1 distance between the final posterior mean and the oracle's target."""
    target = read_target_posterior(seed.folder / "target_posterior.csv")
    if seed.posterior is None or target is None or seed.posterior.shape[0] == 0:
        return float("nan")
    return float(np.abs(seed.posterior[-1] - target).sum(axis=1).mean())


def _sd(x: np.ndarray) -> float:
    return float(x.std(ddof=1)) if len(x) > 1 else 0.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cceea.summary", description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", help="results folders")
    parser.add_argument("--last", type=int, default=10, help="scored generations averaged per seed (default 10)")
    args = parser.parse_args(argv)
    if args.last < 1:
        print("error: --last must be at least 1", file=sys.stderr)
        return 2
    rows = []
    try:
        for f in args.folders:
            if not (Path(f) / "config.yaml").exists():
                raise ConfigError(f"{f}: not a results folder (no config.yaml)")
            rows.append(summarize(f, args.last))
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"| run | reward | seeds x generations | champion G (last {args.last} scored) | normalised G | "
          "stepping-stone rate | posterior L1 to target |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        stones = "" if np.isnan(r["stones"]) else f"{r['stones']:.3f}"
        dist = "" if np.isnan(r["posterior_l1"]) else f"{r['posterior_l1']:.3f}"
        print(f"| {r['folder']} | {r['label']} | {r['seeds']} x {r['generations']} | {r['g']:.2f} ± {r['g_sd']:.2f} "
              f"| {r['g_norm']:.3f} ± {r['g_norm_sd']:.3f} | {stones} | {dist} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
