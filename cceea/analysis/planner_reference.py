"""``python -m cceea.plan CONFIG [--seeds N] [--set KEY=VALUE ...]``: the planner reference on a config's
test worlds.

For each seed (``seed``, ``seed + 1``, ...) it plans every test world the run of that config and seed scores
its champions on (:func:`cceea.loop.coevolution.seed_worlds`) with :func:`domains.rover.planner.plan` and prints
the mean G
and the normalised G (G over the worlds' total ``G_max``, as a run's ``champion_g_norm``), then the mean
over seeds. The planner reads what no rover senses and is a heuristic: a lower bound on the optimum, and a
measure of how much room a learned team leaves (docs/design.md#planner).

``python -m cceea.summary`` reports every run's "fraction of planner" with :func:`run_planner`, which keeps
the planner's figures per seed in the run folder's ``planner.json`` (planning takes 1-2 s a seed at 18-27
rovers: a sweep of hundreds of seed folders would otherwise replan its worlds on every summary). An entry is
used only while the seed's test worlds and the planner's source are unchanged.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from cceea.cli_args import OneLineParser, int_at_least
from cceea.running.config import ConfigError
from cceea.running.memory import check_memory

__all__ = ["PlannerScore", "seed_planner", "run_planner", "PLANNER_FILE", "build_parser", "main"]

#: The file in a run folder holding the planner's figures per seed.
PLANNER_FILE = "planner.json"

_MEMO: dict[tuple[str, str], tuple[float, float | None]] = {}  # (planner key, worlds fingerprint) -> figures


class PlannerScore(NamedTuple):
    """The planner on one seed's test worlds."""

    g: float  # mean G over the test worlds
    g_norm: float | None  # G over the worlds' total G_max (None when no POI can be satisfied)
    worlds: str  # SHA-256 fingerprint of the test worlds (cceea.running.results.worlds_fingerprint)


def _planner_key(options: dict) -> str:
    """Digest of the planner's source and options: a cached figure is reused only while both are unchanged."""
    from domains.rover import PLAN_DEFAULTS, planner_source_digest

    h = hashlib.sha256(planner_source_digest().encode())
    h.update(json.dumps({**PLAN_DEFAULTS, **options}, sort_keys=True).encode())
    return h.hexdigest()


def seed_planner(cfg: dict, seed: int, on_world: Callable[[], None] | None = None, **options) -> PlannerScore:
    """The planner on the test worlds of ``seed`` of the resolved config ``cfg`` (``options`` as
    :func:`domains.rover.planner.plan_trajectories`); ``on_world`` is called after each world is planned."""
    from cceea.loop.coevolution import seed_worlds
    from cceea.running.results import worlds_fingerprint
    from domains.rover import plan_score

    _, _, worlds = seed_worlds(cfg, seed)
    fingerprint = worlds_fingerprint(worlds)
    memo = (_planner_key(options), fingerprint)
    if memo not in _MEMO:
        _MEMO[memo] = plan_score(worlds, on_world=on_world, **options)
    elif on_world is not None:
        for _ in worlds:
            on_world()
    g, g_norm = _MEMO[memo]
    return PlannerScore(g, g_norm, fingerprint)


def run_planner(folder: str | Path, cfg: dict, seeds: list[int]) -> dict[int, PlannerScore]:
    """The planner (default options) on the test worlds of each of ``seeds`` of the run in ``folder`` whose
    resolved config is ``cfg``, read from the folder's ``planner.json`` where it holds the figure for the
    same worlds and planner, computed (and written back, when the folder is writable) otherwise."""
    from cceea.loop.coevolution import seed_worlds
    from cceea.running.results import worlds_fingerprint, write_atomic

    path = Path(folder) / PLANNER_FILE
    key = _planner_key({})
    cached: dict = {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if isinstance(data, dict) and data.get("planner") == key and isinstance(data.get("seeds"), dict):
            cached = data["seeds"]
    except (OSError, ValueError):  # missing or damaged: recomputed below
        pass
    out: dict[int, PlannerScore] = {}
    changed = False
    for seed in seeds:
        entry = cached.get(str(seed))
        fingerprint = worlds_fingerprint(seed_worlds(cfg, seed)[2])
        if (isinstance(entry, dict) and entry.get("worlds") == fingerprint and isinstance(entry.get("g"), float)
                and (entry.get("g_norm") is None or isinstance(entry.get("g_norm"), float))):
            out[seed] = PlannerScore(entry["g"], entry["g_norm"], fingerprint)
            continue
        out[seed] = seed_planner(cfg, seed)
        cached[str(seed)] = {"worlds": fingerprint, "g": out[seed].g, "g_norm": out[seed].g_norm}
        changed = True
    if changed:
        try:
            write_atomic(path, json.dumps({"planner": key, "seeds": cached}, indent=1, sort_keys=True) + "\n",
                         durable=False)
        except OSError:  # a read-only results folder: the figures are recomputed next time
            pass
    return out


# ---------------------------------------------------------------------------------------------- command line


def build_parser() -> OneLineParser:
    """The ``python -m cceea.plan`` argument parser."""
    p = OneLineParser(prog="python -m cceea.plan", description="The planner reference (a centralised heuristic "
                      "that reads what no rover senses) on a config's test worlds: its G and normalised G per seed.")
    p.add_argument("config", help="YAML config of the run whose test worlds are planned")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config key, dotted, e.g. --set domain.types=9 (repeatable)")
    p.add_argument("--seeds", type=int_at_least(1, "positive"), help="number of seeds (seed, seed+1, ...; "
                   "default: the config's seeds)")
    p.add_argument("--restarts", type=int_at_least(0, "non-negative"),
                   help="jittered greedy passes (default: the planner's; the summary uses the default)")
    p.add_argument("--iterations", type=int_at_least(0, "non-negative"),
                   help="local-search steps over the order of POIs (default: the planner's)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or timing line")
    return p


def _cell(v: float | None, digits: int) -> str:
    return "" if v is None or not math.isfinite(v) else f"{v:.{digits}f}"


def main(argv: list[str] | None = None) -> int:
    """Run ``python -m cceea.plan``; returns the exit status (0, or 2 after one ``error:`` line)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    from cceea.running.api import MAX_SEEDS
    from cceea.running.config import resolve_config
    from domains.rover import InputError

    options = {k: v for k, v in (("restarts", args.restarts), ("iterations", args.iterations)) if v is not None}
    try:
        cfg = resolve_config(args.config, [*args.overrides, *([f"seeds={args.seeds}"] if args.seeds else [])])
        if cfg["seeds"] > MAX_SEEDS:  # a figure per seed is kept: as many as one run trains
            raise ConfigError(f"seeds: {cfg['seeds']} is more than one run trains (at most {MAX_SEEDS}); plan the "
                              "seeds in parts with different seed values")
        check_memory(cfg, options)  # one seed's test worlds and the planner's tables, before any is made
        seeds = [cfg["seed"] + k for k in range(cfg["seeds"])]
        began = time.perf_counter()
        scores = _plan_seeds(cfg, seeds, options, not args.quiet)
    except (ConfigError, InputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    seconds = time.perf_counter() - began
    d = cfg["domain"]
    print(f"planner reference: {cfg['name']}, {d['rovers']} rovers of {d['types']} types, {d['pois']} POIs, "
          f"{cfg['evaluation']['test_worlds']} test worlds a seed")
    print("| seed | planner G | normalised G |")
    print("| --- | --- | --- |")
    for seed, s in scores.items():
        print(f"| {seed} | {s.g:.3f} | {_cell(s.g_norm, 3)} |")
    print(_mean_row(list(scores.values())))
    if not args.quiet:
        print(f"planned {len(scores)} seeds in {seconds:.1f} s", file=sys.stderr)
    return 0


def _plan_seeds(cfg: dict, seeds: list[int], options: dict, progress: bool) -> dict[int, PlannerScore]:
    """Each seed's planner figures, with a tqdm bar of the worlds planned on stderr when ``progress``."""
    if not progress:
        return {seed: seed_planner(cfg, seed, **options) for seed in seeds}
    from tqdm import tqdm

    worlds = cfg["evaluation"]["test_worlds"]
    with tqdm(total=len(seeds) * worlds, desc="planner", unit="world", dynamic_ncols=True, file=sys.stderr) as bar:
        scores = {}
        for seed in seeds:
            bar.set_postfix_str(f"seed {seed}", refresh=True)
            scores[seed] = seed_planner(cfg, seed, on_world=bar.update, **options)
    return scores


def _mean_row(scores: list[PlannerScore]) -> str:
    """The table's mean row; when some seeds have no normalised G (their worlds' G_max is 0), its mean is
    over the others, and the row says over how many."""
    norms = [s.g_norm for s in scores if s.g_norm is not None]
    norm = _cell(float(np.mean(norms)) if norms else None, 3)
    if norms and len(norms) < len(scores):
        norm += f" (over the {len(norms)} of {len(scores)} seeds with a G_max; planner G is over all)"
    return f"| mean | {np.mean([s.g for s in scores]):.3f} | {norm} |"


if __name__ == "__main__":
    sys.exit(main())
