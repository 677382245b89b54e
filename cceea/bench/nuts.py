"""Section 5 (``nuts``): one pymc NUTS refresh of a DMCS posterior, and one exact posterior draw."""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from cceea.bench.measure import sample_stats, timed_calls
from cceea.bench.settings import Settings
from cceea.bench.table import Table

__all__ = ["bench_nuts", "table_nuts"]


def _evidence_feedback(rng: np.random.Generator, n_rovers: int, n_types: int) -> tuple[np.ndarray, np.ndarray]:
    trials = rng.integers(20, 60, size=(n_rovers, n_types))
    rate = np.linspace(0.1, 0.5, n_types)[None, :]
    return rng.binomial(trials, rate), trials


def bench_nuts(s: Settings) -> dict[str, Any]:
    """Section 5: one pymc NUTS refresh of an 18-rover DMCS posterior, and one exact posterior draw."""
    from cfselectors import make_selector

    n_rovers, n_types, updates = 18, 3, 5
    types = np.arange(n_rovers) % n_types
    options = {"draws": s.nuts_draws, "tune": s.nuts_tune, "chains": s.nuts_chains}
    nuts = make_selector("dmcs", types, n_types, seed=s.seed, inference="nuts", **options)
    exact = make_selector("dmcs", types, n_types, seed=s.seed)
    rng = np.random.default_rng(np.random.SeedSequence(s.seed, spawn_key=(11,)))
    for _ in range(updates):
        succ, trials = _evidence_feedback(rng, n_rovers, n_types)
        nuts.update(succ, trials)
        exact.update(succ, trials)

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        import pymc
    import_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    nuts.refresh()
    first_s = time.perf_counter() - t0
    later = []
    for _ in range(s.nuts_reps):
        succ, trials = _evidence_feedback(rng, n_rovers, n_types)
        nuts.update(succ, trials)  # new evidence, as between two generations (not timed)
        t0 = time.perf_counter()
        nuts.refresh()
        later.append(time.perf_counter() - t0)

    draw_rng = np.random.default_rng(s.seed)
    exact_us = timed_calls(lambda: exact.sample_team(n_types - 1, draw_rng), s)
    trace_us = timed_calls(lambda: nuts.sample_team(n_types - 1, draw_rng), s)
    return {
        "rovers": n_rovers,
        "types": n_types,
        "evidence": f"{updates} updates of seeded rate feedback before the first refresh, one more before each",
        "draws": nuts.draws,
        "tune": nuts.tune,
        "chains": nuts.chains,
        "reduced_for_quick": s.quick,
        "pymc_version": pymc.__version__,
        "pymc_import_s": import_s,
        "first_refresh_s": first_s,
        "refresh_s": sample_stats(later, "s"),
        "exact_sample_team_us": exact_us,
        "trace_sample_team_us": trace_us,
    }


def table_nuts(r: dict) -> Table:
    how = f"draws {r['draws']}, tune {r['tune']}, chains {r['chains']}"
    how += " (reduced for --quick)" if r["reduced_for_quick"] else " (defaults)"
    t = Table(f"5. DMCS NUTS refresh, {r['rovers']} rovers x {r['types']} types, pymc {r['pymc_version']}: {how}")
    t.value("import pymc", r["pymc_import_s"], "s")
    t.value("first refresh (model build + compile + sampling)", r["first_refresh_s"], "s", n="1")
    t.stat("later refresh", r["refresh_s"])
    t.stat("exact posterior draw sample_team(2)", r["exact_sample_team_us"])
    t.stat("draw from the NUTS trace sample_team(2)", r["trace_sample_team_us"])
    return t
