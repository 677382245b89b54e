"""Section 4 (``overhead``): the cost of exact DMCS over the uniform selector on (b)."""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from cceea.bench.configs import describe_config, paper_config, teams_per_generation
from cceea.bench.measure import sample_stats, timed_calls
from cceea.bench.settings import TARGETS, Settings
from cceea.bench.table import Table, fmt, verdict

__all__ = ["bench_overhead", "table_overhead"]


def bench_overhead(s: Settings) -> dict[str, Any]:
    """Section 4: the overhead of exact DMCS over the uniform selector on (b), in percent.

    The DMCS run leads; before each generation the uniform run is put in the DMCS run's state
    (populations and generation index), so both draw the same world and teams and roll out the same
    policies, and only the partner draws (and the D++ work they cause) differ. Overhead =
    median over generations of (t_dmcs - t_uniform) / median t_uniform. The selectors' own per-generation
    cost (per-team generators and draws) is timed on its own too.
    """
    from cceea.loop.coevolution import Coevolution
    from cceea.loop.evaluation import team_rng
    from cceea.loop.workers import Evaluator

    cfg_d, cfg_u = paper_config("dmcs"), paper_config("uniform")
    lead, follow = Coevolution(cfg_d, s.seed), Coevolution(cfg_u, s.seed)
    lead.warm_up()
    follow.warm_up()
    td, tu = [], []
    with Evaluator("serial") as ev:
        for g in range(s.warmup_generations + s.reps):
            follow.learner.populations = lead.learner.populations.copy()
            follow.generation = lead.generation
            order = [(lead, td), (follow, tu)]
            for run, sink in (order if g % 2 == 0 else order[::-1]):
                t0 = time.perf_counter()
                run.step(ev)
                if g >= s.warmup_generations:
                    sink.append(time.perf_counter() - t0)
    d, u = sample_stats(td, "ms"), sample_stats(tu, "ms")
    diff = statistics.median(x - y for x, y in zip(td, tu, strict=True)) * 1e3
    pct = 100.0 * diff / u["median"]

    # The selectors' own work per generation: one generator and one draw of 2 partners per team.
    teams = teams_per_generation(cfg_d)
    n_partners = cfg_d["domain"]["coupling"] - 1
    rng = np.random.default_rng(s.seed)
    dmcs_snap, uni_snap = lead.selector.snapshot(), follow.selector.snapshot()
    gen_us = timed_calls(lambda: team_rng(s.seed, 7, 3), s)
    dmcs_us = timed_calls(lambda: dmcs_snap.sample_team(n_partners, rng), s)
    uni_us = timed_calls(lambda: uni_snap.sample_team(n_partners, rng), s)
    per_gen = {
        "dmcs_ms": teams * (gen_us["median"] + dmcs_us["median"]) / 1e3,
        "uniform_ms": teams * (gen_us["median"] + uni_us["median"]) / 1e3,
    }
    isolated_pct = 100.0 * (per_gen["dmcs_ms"] - per_gen["uniform_ms"]) / u["median"]
    return {
        "config": describe_config(cfg_d),
        "generations": {"warmup": s.warmup_generations, "timed": s.reps},
        "dmcs_ms": d,
        "uniform_ms": u,
        "paired_difference_ms": diff,
        "overhead_pct": pct,
        "target_pct": TARGETS["dmcs_overhead_pct"],
        "meets_target": pct <= TARGETS["dmcs_overhead_pct"],
        "team_rng_us": gen_us,
        "dmcs_sample_team_us": dmcs_us,
        "uniform_sample_team_us": uni_us,
        "draws_per_generation": {**per_gen, "teams": teams, "partners": n_partners},
        "draw_overhead_pct": isolated_pct,
    }


def table_overhead(r: dict) -> Table:
    t = Table("4. DMCS (exact) overhead over the uniform selector on (b), identical states each generation")
    t.stat("D++ with DMCS exact", r["dmcs_ms"])
    t.stat("D++ with uniform", r["uniform_ms"])
    t.value("overhead", r["overhead_pct"], "%", f"<= {fmt(r['target_pct'])} {verdict(r['meets_target'])}",
            f"paired median difference {fmt(r['paired_difference_ms'])} ms")
    t.stat("    per-team generator (team_rng)", r["team_rng_us"])
    t.stat("    DMCS exact sample_team(2)", r["dmcs_sample_team_us"])
    t.stat("    uniform sample_team(2)", r["uniform_sample_team_us"])
    p = r["draws_per_generation"]
    t.value("    selector draws per generation: DMCS", p["dmcs_ms"], "ms", note=f"{p['teams']} teams")
    t.value("    selector draws per generation: uniform", p["uniform_ms"], "ms",
            note=f"difference {fmt(r['draw_overhead_pct'])} % of a uniform generation")
    return t
