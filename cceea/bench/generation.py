"""Section 2 (``generation``): milliseconds per serial CCEA generation of (a) the anchor and (b) the paper size,
under ``kernel.precision: exact`` and ``fast`` side by side (keys ``anchor``, ``paper`` and ``anchor_fast``,
``paper_fast``)."""

from __future__ import annotations

import statistics
from typing import Any

from cceea.bench.configs import anchor_config, describe_config, paper_config, teams_per_generation
from cceea.bench.floor import anchor_floor
from cceea.bench.measure import sample_stats, time_generations_paired, timed_calls
from cceea.bench.settings import ANCHOR_PYTHON_S, ANCHOR_PYTHON_SOURCE, ANCHOR_PYTHON_TEAMS, TARGETS, Settings
from cceea.bench.table import Table, fmt, verdict

__all__ = ["bench_generation", "table_generation"]


def bench_generation(s: Settings) -> dict[str, Any]:
    """Section 2: milliseconds per serial generation of (a) the anchor and (b) the paper-size config, each
    under both kernel precisions."""
    from cceea.bench.floor import op_costs_ns
    from cceea.loop.workers import Evaluator

    out = {}
    costs = None
    timed = {}
    for key, configs in (("anchor", [anchor_config(), anchor_config("fast")]),
                         ("paper", [paper_config(), paper_config(precision="fast")])):
        with Evaluator("serial") as ev:  # exact and fast in turn, generation by generation
            exact, fast = time_generations_paired(configs, s.seed, ev, s.warmup_generations, s.reps)
        timed[key], timed[f"{key}_fast"] = exact, fast
    for key, target in (("anchor", TARGETS["anchor_ms"]), ("paper", TARGETS["paper_ms"]),
                        ("anchor_fast", TARGETS["anchor_ms"]), ("paper_fast", TARGETS["paper_ms"])):
        run, times, first = timed[key]
        cfg = run.cfg
        ms = sample_stats(times, "ms")
        teams = teams_per_generation(cfg)
        champion = run.champion()
        scoring = timed_calls(lambda r=run, c=champion: r.domain.score(c, r.test_worlds), s, "ms")
        fig = {
            "config": describe_config(cfg),
            "precision": cfg["kernel"]["precision"],
            "generations": {"warmup": s.warmup_generations, "timed": s.reps,
                            "range": [s.warmup_generations, s.warmup_generations + s.reps - 1]},
            "ms_per_generation": ms,
            "us_per_team": ms["median"] * 1e3 / teams,
            "target_ms": target,
            "meets_target": ms["median"] <= target,
            "warm_up_s": first["seconds"],
            "warm_up": first["how"],
            "first_generation_ms": first["first_generation"]["seconds"] * 1e3,
            "first_generation": first["first_generation"]["how"],
            "champion_scoring_ms": scoring,
            "champion_scoring_worlds": len(run.test_worlds),
        }
        if key.startswith("anchor"):
            fig["python_s_per_generation"] = ANCHOR_PYTHON_S
            fig["python_teams_per_generation"] = ANCHOR_PYTHON_TEAMS
            fig["python_source"] = ANCHOR_PYTHON_SOURCE
            fig["speedup_vs_python"] = ANCHOR_PYTHON_S * 1e3 / ms["median"]  # per generation
            fig["speedup_vs_python_per_team"] = (ANCHOR_PYTHON_S * 1e6 / ANCHOR_PYTHON_TEAMS) / fig["us_per_team"]
            costs = op_costs_ns(s) if costs is None else costs  # one measurement serves both precisions
            fig["floor"] = anchor_floor(run, s, cfg["kernel"]["precision"], costs)
            fig["floor"]["fraction_of_floor"] = fig["floor"]["floor_ms"] / ms["median"]
        out[key] = fig
    for key in ("anchor", "paper"):
        e, f = timed[key][1], timed[f"{key}_fast"][1]
        out[f"{key}_fast"]["exact_over_fast"] = (out[key]["ms_per_generation"]["median"]
                                                 / out[f"{key}_fast"]["ms_per_generation"]["median"])
        paired = statistics.median(a / b for a, b in zip(e, f, strict=True))
        out[f"{key}_fast"]["exact_over_fast_paired_median"] = paired
    return out


def table_generation(r: dict) -> Table:
    t = Table("2. One CCEA generation, serial (ms; champion scoring excluded, reported below), "
              "kernel.precision exact and fast")
    for key, label in (("anchor", "(a) anchor: 8 rovers, 10 POIs, 1 type, pop 40, D++ standard"),
                       ("anchor_fast", "(a) anchor, fast"),
                       ("paper", "(b) paper: 18 rovers, 10 POIs, 3 types, pop 50, D++ DMCS exact"),
                       ("paper_fast", "(b) paper, fast")):
        if key not in r:  # a bench.json written before the fast kernel
            continue
        f = r[key]
        note = f"{fmt(f['us_per_team'])} us/team, {f['config']['teams_per_generation']} teams"
        if "exact_over_fast" in f:
            note += (f"; exact is {fmt(f['exact_over_fast'])}x it "
                     f"(paired per generation {fmt(f['exact_over_fast_paired_median'])}x)")
        t.stat(label, f["ms_per_generation"], f"<= {fmt(f['target_ms'])} {verdict(f['meets_target'])}", note)
        if key.startswith("anchor"):
            t.value("    ratio to the Python peer per generation", f["speedup_vs_python"], "x",
                    note=f"peer {ANCHOR_PYTHON_S} s/generation, {ANCHOR_PYTHON_TEAMS} teams ({ANCHOR_PYTHON_SOURCE})")
            t.value("    ratio to the Python peer per team evaluated", f["speedup_vs_python_per_team"], "x",
                    ">= 1000 " + verdict(f["speedup_vs_python_per_team"] >= 1000),
                    note=f"peer {fmt(ANCHOR_PYTHON_S * 1e6 / ANCHOR_PYTHON_TEAMS)} us/team")
            fl = f["floor"]
            t.value("    floor: the generation's arithmetic at measured op costs", fl["floor_ms"], "ms",
                    note=f"measured time is {fmt(1 / fl['fraction_of_floor'])}x it; "
                         f"exp alone {fmt(fl['parts_ms']['exp'])} ms "
                         f"({'exp_fast, vectorised' if fl.get('precision') == 'fast' else 'library, scalar'})")
        t.stat("    champion scoring on the test worlds", f["champion_scoring_ms"],
               note=f"one champion scoring on {f['champion_scoring_worlds']} worlds")
        t.value("    warm_up() (first call: compile or cache load)", f["warm_up_s"] * 1e3, "ms", note=f["warm_up"])
        t.value("    first generation after warm_up()", f["first_generation_ms"], "ms", note=f["first_generation"])
    return t
