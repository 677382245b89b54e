"""Benchmarks: ``python -m cceea.bench [--quick] [--json FILE] [--reps N] [--sections LIST] [--seed S]``.

Prints one table per section and writes every figure, the machine, the date and the exact command to a
JSON file (default ``bench.json`` in the current folder). Sections (``--sections`` picks a comma-separated
subset; all by default):

``kernels``
    Microseconds per call in a 10-rover, 18-POI, 3-type, coupling-3, 30-step world (30 x 30, radii 2..5,
    hidden 10): one rollout, G, D (one agent) and D++ (one agent, 2 partners), each through its checked
    wrapper (which validates its inputs) and through its jitted core (``.jitted``). The trajectory is the
    rollout of the first seeded random team that scores (G > 0, some rover with D > 0), so D does not
    short-circuit on a trajectory that observes nothing.
``generation``
    Milliseconds per CCEA generation, serial backend: (a) the anchor configuration (8 rovers, 10 POIs of
    observation radius 3, one type, coupling 3, 25 steps, 100 x 100 world, population 40, D++ with the
    standard selector) against its 2.9 s/generation in the lab's pure-Python code, and (b) the paper size
    (18 rovers, 10 POIs, 3 types, coupling 3, 30 steps, population 50, D++ with exact DMCS). A generation
    evaluates the parents and offspring of every population once (``teams_per_individual`` 1, so
    2 x population teams). ``evaluation.eval_every`` is set beyond the run, so scoring the champion on the
    test worlds is excluded; its cost (one :func:`cceea.ccea.score_team` on the 10 test worlds) is reported
    on its own.
``parallel``
    The speedup of the multiprocess backend with 2 workers over serial on (b).
``overhead``
    The cost of exact DMCS over the uniform selector on (b).
``nuts``
    One pymc NUTS refresh of an 18-rover DMCS posterior with some evidence (first call, which builds and
    compiles the model, and later calls), and one exact posterior draw ``sample_team(2, rng)``.
``scaling``
    Generation time (serial, D++ with the uniform selector, population 20, otherwise (b)) against rovers,
    POIs and types, and the rollout alone against steps; each rollout is also given per step and per
    rover-object pair, ``time / (steps * N * (N + P))``, which should stay about constant.

Method. Every figure is the median of several repetitions, with the count in the table (``n``) and the JSON
(``reps``). A microbenchmark repetition is a loop of calls long enough to time (the per-call time is the loop
time over its calls; the garbage collector is off during loops, as in :mod:`timeit`). Generation figures are
the median over the timed generations (20 by default, 10 with ``--quick``), after a few untimed warm-up
generations. Consecutive generations differ in workload (the trajectories change as the policies do), so
every comparison runs the same seed over the same generation range: ``parallel`` steps a serial and a pooled
copy of one run in turn, generation by generation (they compute identical generations, which is checked);
``overhead`` steps a DMCS run and, from the DMCS run's own state at the start of each generation, a uniform
one (same populations, world and teams; only the partner draws differ), so both evaluate the same
rollouts. Their ratios are paired per generation, so background load that drifts affects both sides alike.

Compile time is excluded from every figure and reported on its own as the first call in this process of each
kernel (or the ``warm_up()`` and first generation of a Coevolution; the first kernel of a process also pays
numba's one-time start-up): numba's on-disk cache (``cache=True``) makes that a load
rather than a compilation when the cache is warm, and the table says which (cache hits and misses). Timings
use :func:`time.perf_counter`. ``--quick`` runs fewer repetitions and NUTS with 200 draws, 200 tuning steps
and 2 chains (the full run uses pymc's defaults here, 1000/1000/3), in well under a minute; the full run
takes a few minutes. Bad options print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import gc
import json
import math
import os
import platform
import shlex
import statistics
import subprocess
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "SECTIONS",
    "Settings",
    "main",
    "build_parser",
    "make_settings",
    "machine_info",
    "time_calls",
    "anchor_config",
    "paper_config",
    "scaling_config",
    "bench_kernels",
    "bench_generation",
    "bench_parallel",
    "bench_overhead",
    "bench_nuts",
    "bench_scaling",
    "run_benchmarks",
]

SECTIONS: tuple[str, ...] = ("kernels", "generation", "parallel", "overhead", "nuts", "scaling")

#: Seconds per generation of the anchor configuration in the lab's pure-Python code.
ANCHOR_PYTHON_S = 2.9
TARGETS = {
    "anchor_ms": 6.0,  # >= 500x faster than ANCHOR_PYTHON_S
    "paper_ms": 40.0,
    "speedup_2_workers": 1.7,
    "dmcs_overhead_pct": 5.0,
}
NEVER = 10**9  # generations / eval_every beyond any benchmark run

SCALING_ROVERS = (9, 18, 36, 72)
SCALING_POIS = (10, 20, 40)
SCALING_TYPES = (1, 5, 15)
SCALING_STEPS = (15, 30, 60)


# ---------------------------------------------------------------------------------------------- settings


@dataclass(frozen=True)
class Settings:
    """How much to repeat each measurement."""

    quick: bool
    reps: int  # repetitions per microbenchmark, and generations timed per configuration
    warmup_generations: int  # untimed generations before the timed ones
    loop_s: float  # shortest duration of one microbenchmark repetition
    scaling_generations: int  # generations timed per scaling point
    nuts_draws: int | None  # None: the selector's default (1000)
    nuts_tune: int | None
    nuts_chains: int | None
    nuts_reps: int  # NUTS refreshes timed after the first
    seed: int


def make_settings(quick: bool = False, reps: int | None = None, seed: int = 0) -> Settings:
    """The repetition settings of a full or ``quick`` run; ``reps`` overrides the repetition count."""
    n = reps if reps is not None else (10 if quick else 20)
    return Settings(
        quick=quick,
        reps=n,
        warmup_generations=2 if quick else 3,
        loop_s=0.002 if quick else 0.01,
        scaling_generations=max(3, n // 2),
        nuts_draws=200 if quick else None,
        nuts_tune=200 if quick else None,
        nuts_chains=2 if quick else None,
        nuts_reps=2 if quick else 3,
        seed=seed,
    )


# ---------------------------------------------------------------------------------------------- measuring


def _stat(samples_s: Sequence[float], unit: str) -> dict[str, Any]:
    """Median, min and max of samples given in seconds, in ``unit`` (s, ms, us or ns)."""
    scale = {"s": 1.0, "ms": 1e3, "us": 1e6, "ns": 1e9}[unit]
    xs = [float(x) * scale for x in samples_s]
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs), "reps": len(xs), "unit": unit}


def _loop(fn: Callable[[], object], number: int) -> float:
    t0 = time.perf_counter()
    for _ in range(number):
        fn()
    return time.perf_counter() - t0


def time_calls(fn: Callable[[], object], reps: int, min_loop_s: float) -> tuple[list[float], int]:
    """Seconds per call of ``fn``, one sample per repetition, and the calls per repetition.

    Each repetition times a loop of calls lasting at least about ``min_loop_s`` (calibrated first, which
    also makes sure ``fn`` has been called before timing starts); the garbage collector is off meanwhile.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        number = 1
        while True:
            t = _loop(fn, number)
            if t >= 0.8 * min_loop_s or number >= 10**7:
                break
            number = min(10**7, max(2 * number, math.ceil(number * min_loop_s / max(t, 1e-9))))
        samples = [_loop(fn, number) / number for _ in range(reps)]
    finally:
        if enabled:
            gc.enable()
    return samples, number


def _timed_calls(fn: Callable[[], object], s: Settings, unit: str = "us") -> dict[str, Any]:
    samples, number = time_calls(fn, s.reps, s.loop_s)
    return {**_stat(samples, unit), "calls_per_rep": number}


def _numba_dispatchers() -> list[Any]:
    """Every numba dispatcher defined in the project's kernel modules."""
    import importlib

    from numba.core.dispatcher import Dispatcher

    out = []
    for name in ("domains.rover", "domains.dynamics", "cceea.operators"):
        module = importlib.import_module(name)
        out += [v for v in vars(module).values() if isinstance(v, Dispatcher)]
    return out


def _cache_counts() -> tuple[int, int]:
    """Total numba disk-cache hits and misses so far in this process over the project's kernels."""
    hits = misses = 0
    for d in _numba_dispatchers():
        st = d.stats
        hits += sum(st.cache_hits.values())
        misses += sum(st.cache_misses.values())
    return hits, misses


def _first_call(fn: Callable[[], object]) -> dict[str, Any]:
    """Time the first call of ``fn`` and say how much of numba's disk cache it used."""
    h0, m0 = _cache_counts()
    t0 = time.perf_counter()
    fn()
    seconds = time.perf_counter() - t0
    h1, m1 = _cache_counts()
    hits, misses = h1 - h0, m1 - m0
    if misses:
        how = f"compiled ({misses} cache miss{'es' if misses > 1 else ''}, {hits} hit{'s' if hits != 1 else ''})"
    elif hits:
        how = f"loaded from numba's disk cache ({hits} hit{'s' if hits != 1 else ''})"
    else:
        how = "already loaded in this process"
    return {"seconds": seconds, "cache_hits": hits, "cache_misses": misses, "how": how}


def _loadavg() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


# ---------------------------------------------------------------------------------------------- configs


def anchor_config() -> dict[str, Any]:
    """Configuration (a): the anchor of the lab's pure-Python code (2.9 s per generation there)."""
    from cceea.config import resolve_config

    return resolve_config({
        "generations": NEVER,
        "domain": {"rovers": 8, "pois": 10, "types": 1, "coupling": 3, "steps": 25, "poi_radius": [3, 3],
                   "world_size": 100},
        "policy": {"hidden": 10},
        "ccea": {"pop_size": 40, "teams_per_individual": 1},
        "reward": {"shaping": "dpp", "selector": "standard"},
        "evaluation": {"eval_every": NEVER},
    })


def paper_config(selector: str = "dmcs", pop_size: int = 50, **domain: Any) -> dict[str, Any]:
    """Configuration (b): the paper's heterogeneous size (18 rovers, 10 POIs, 3 types, coupling 3, 30 steps,
    population 50, D++ with ``selector``; exact DMCS by default). ``domain`` overrides domain keys."""
    from cceea.config import resolve_config

    dom = {"rovers": 18, "pois": 10, "types": 3, "coupling": 3, "steps": 30, **domain}
    return resolve_config({
        "generations": NEVER,
        "domain": dom,
        "ccea": {"pop_size": pop_size, "teams_per_individual": 1},
        "reward": {"shaping": "dpp", "selector": selector},
        "evaluation": {"eval_every": NEVER},
    })


def scaling_config(rovers: int = 18, pois: int = 10, types: int = 3) -> dict[str, Any]:
    """A scaling point: (b) with the uniform selector (defined for any type count), population 20 and
    balanced type assignment."""
    return paper_config("uniform", pop_size=20, rovers=rovers, pois=pois, types=types,
                        type_assignment="balanced")


def _describe(cfg: dict) -> dict[str, Any]:
    d, c, r = cfg["domain"], cfg["ccea"], cfg["reward"]
    out = {k: d[k] for k in ("rovers", "pois", "types", "coupling", "steps", "world_size", "poi_radius",
                             "type_assignment")}
    out.update(pop_size=c["pop_size"], teams_per_generation=2 * c["pop_size"] * c["teams_per_individual"],
               hidden=cfg["policy"]["hidden"], shaping=r["shaping"], selector=r["selector"])
    if r["selector"] == "dmcs":
        out["inference"] = r["inference"]
    return out


# ---------------------------------------------------------------------------------------------- section 1


def _kernel_world(seed: int, k: int):
    """World, rover types, genomes and trajectory-free inputs of kernel candidate ``k``."""
    from domains.dynamics import genome_length
    from domains.world import WorldSpec, assign_types, resolve_type_distribution, sample_world

    spec = WorldSpec(n_rovers=10, n_pois=18, n_types=3, coupling=3, steps=30)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k,)))
    types = assign_types(spec, rng)
    world = sample_world(spec, types, resolve_type_distribution(spec, rng), rng)
    genomes = rng.normal(0.0, 1.0, (spec.n_rovers, genome_length(spec.n_types, 10)))
    return spec, world, genomes


def bench_kernels(s: Settings) -> dict[str, Any]:
    """Section 1: microseconds per call of rollout, G, D and D++, checked wrappers and jitted cores."""
    from domains.dynamics import rollout
    from domains.rover import difference_reward, dpp_reward, global_reward

    hidden = 10
    spec, world, genomes = _kernel_world(s.seed, 0)

    def roll_args(w, g):
        return (g, hidden, w.start, w.rover_types, w.poi_xy, w.poi_value, w.n_types, spec.steps, spec.dmax,
                w.world_size)

    # First calls in this process (compile or cache load), before anything else touches these kernels.
    compile_ = {}
    xy_box = []
    compile_["rollout"] = _first_call(lambda: xy_box.append(rollout.jitted(*roll_args(world, genomes))))
    xy0 = xy_box[0]
    args0 = world.reward_args()
    partners0 = np.array([1, 2], dtype=np.int64)
    compile_["G"] = _first_call(lambda: global_reward.jitted(xy0, *args0))
    compile_["D"] = _first_call(lambda: difference_reward.jitted(xy0, *args0, 0))
    compile_["D++"] = _first_call(lambda: dpp_reward.jitted(xy0, *args0, 0, partners0))

    # The first seeded team that scores, and its first rover with a positive D.
    found = None
    for k in range(500):
        spec, w, g = _kernel_world(s.seed, k)
        xy = rollout(*roll_args(w, g))
        if global_reward(xy, *w.reward_args()) > 0:
            ds = [difference_reward(xy, *w.reward_args(), a) for a in range(spec.n_rovers)]
            if max(ds) > 0:
                found = (k, w, g, xy, int(np.argmax(np.array(ds) > 0)))
                break
    if found is None:  # no scoring team among the candidates: time the first one (D may short-circuit)
        found = (0, world, genomes, xy0, 0)
    k, world, genomes, xy, agent = found
    args = world.reward_args()
    own = int(world.rover_types[agent])
    partners = np.array([(own + 1) % 3, (own + 2) % 3], dtype=np.int64)
    ra = roll_args(world, genomes)
    jitted_ra = (ra[0], int(ra[1]), ra[2], ra[3], ra[4], ra[5], int(ra[6]), int(ra[7]), float(ra[8]), float(ra[9]))

    calls = {
        "rollout": (lambda: rollout(*ra), lambda: rollout.jitted(*jitted_ra)),
        "G": (lambda: global_reward(xy, *args), lambda: global_reward.jitted(xy, *args)),
        "D": (lambda: difference_reward(xy, *args, agent), lambda: difference_reward.jitted(xy, *args, agent)),
        "D++": (lambda: dpp_reward(xy, *args, agent, partners),
                lambda: dpp_reward.jitted(xy, *args, agent, partners)),
    }
    figures = {}
    for name, (wrapped, core) in calls.items():
        wr = _timed_calls(wrapped, s)
        jt = _timed_calls(core, s)
        figures[name] = {"wrapper_us": wr, "jitted_us": jt,
                         "validation_us": wr["median"] - jt["median"],
                         "first_call_s": compile_[name]["seconds"], "first_call": compile_[name]["how"]}
    return {
        "world": {"rovers": 10, "pois": 18, "types": 3, "coupling": 3, "steps": 30, "world_size": 30.0,
                  "poi_radius": [2.0, 5.0], "hidden": hidden, "candidate": k, "agent": agent,
                  "partner_types": partners.tolist()},
        "values": {"G": float(global_reward(xy, *args)), "D": float(difference_reward(xy, *args, agent)),
                   "D++": float(dpp_reward(xy, *args, agent, partners))},
        "figures": figures,
    }


# ---------------------------------------------------------------------------------------------- section 2


def _run(cfg: dict, seed: int, evaluator, warmup: int, timed: int):
    """Build a Coevolution, warm it up, run ``warmup`` (>= 1) untimed then ``timed`` timed generations.

    Returns the run, the timed seconds and the first-call record of ``warm_up()`` (with that of the first
    generation under ``"first_generation"``).
    """
    from cceea.ccea import Coevolution

    run = Coevolution(cfg, seed)
    first = _first_call(run.warm_up)
    first["first_generation"] = _first_call(lambda: run.step(evaluator))  # loads what warm_up does not use
    for _ in range(warmup - 1):
        run.step(evaluator)
    times = []
    for _ in range(timed):
        t0 = time.perf_counter()
        run.step(evaluator)
        times.append(time.perf_counter() - t0)
    return run, times, first


def bench_generation(s: Settings) -> dict[str, Any]:
    """Section 2: milliseconds per serial generation of (a) the anchor and (b) the paper-size config."""
    from cceea.ccea import score_team
    from cceea.evaluation import Evaluator

    out = {}
    for key, cfg, target in (("anchor", anchor_config(), TARGETS["anchor_ms"]),
                             ("paper", paper_config(), TARGETS["paper_ms"])):
        with Evaluator("serial") as ev:
            run, times, first = _run(cfg, s.seed, ev, s.warmup_generations, s.reps)
        ms = _stat(times, "ms")
        teams = 2 * cfg["ccea"]["pop_size"] * cfg["ccea"]["teams_per_individual"]
        champion = run.champion()
        scoring = _timed_calls(lambda r=run, c=champion: score_team(c, r.test_worlds, r.hidden, r.spec.steps,
                                                                      r.spec.dmax), s, "ms")
        fig = {
            "config": _describe(cfg),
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
        if key == "anchor":
            fig["speedup_vs_python"] = ANCHOR_PYTHON_S * 1e3 / ms["median"]
            fig["python_s_per_generation"] = ANCHOR_PYTHON_S
        out[key] = fig
    return out


# ---------------------------------------------------------------------------------------------- sections 3, 4


def _progress_rows(run) -> list[tuple]:
    return [tuple(v for k, v in row.items() if k != "seconds") for row in run.history]


def bench_parallel(s: Settings, workers: int = 2) -> dict[str, Any]:
    """Section 3: speedup of the multiprocess backend with ``workers`` workers over serial on (b).

    Two fresh runs of the same seed step in turn, one generation each, so they time identical generations
    under the same background load; the speedup is the ratio of their median generation times (and, as a
    check, the median of the per-generation ratios).
    """
    from cceea.ccea import Coevolution
    from cceea.evaluation import Evaluator

    cfg = paper_config()
    serial_run, pooled_run = Coevolution(cfg, s.seed), Coevolution(cfg, s.seed)
    serial_run.warm_up()
    pooled_run.warm_up()  # compiled in the parent before the pool forks (on its first map)
    ts, tp = [], []
    with Evaluator("serial") as serial, Evaluator("multiprocess", workers=workers) as pooled:
        for g in range(s.warmup_generations + s.reps):
            order = [(serial_run, serial, ts), (pooled_run, pooled, tp)]
            for run, ev, sink in (order if g % 2 == 0 else order[::-1]):
                t0 = time.perf_counter()
                run.step(ev)
                if g >= s.warmup_generations:
                    sink.append(time.perf_counter() - t0)
    a, b = _stat(ts, "ms"), _stat(tp, "ms")
    speedup = a["median"] / b["median"]
    return {
        "config": _describe(cfg),
        "workers": workers,
        "generations": {"warmup": s.warmup_generations, "timed": s.reps},
        "serial_ms": a,
        "pooled_ms": b,
        "speedup": speedup,
        "speedup_paired_median": statistics.median(x / y for x, y in zip(ts, tp, strict=True)),
        "target_speedup": TARGETS["speedup_2_workers"],
        "meets_target": speedup >= TARGETS["speedup_2_workers"],
        "identical_results": _progress_rows(serial_run) == _progress_rows(pooled_run),
        "cpu_cores_usable": _usable_cores(),
    }


def bench_overhead(s: Settings) -> dict[str, Any]:
    """Section 4: the overhead of exact DMCS over the uniform selector on (b), in percent.

    The DMCS run leads; before each generation the uniform run is put in the DMCS run's state
    (populations and generation index), so both draw the same world and teams and roll out the same
    policies, and only the partner draws (and the D++ work they cause) differ. Overhead =
    median over generations of (t_dmcs - t_uniform) / median t_uniform. The selectors' own per-generation
    cost (per-team generators and draws) is timed on its own too.
    """
    from cceea.ccea import Coevolution
    from cceea.evaluation import Evaluator, team_rng

    cfg_d, cfg_u = paper_config("dmcs"), paper_config("uniform")
    lead, follow = Coevolution(cfg_d, s.seed), Coevolution(cfg_u, s.seed)
    lead.warm_up()
    follow.warm_up()
    td, tu = [], []
    with Evaluator("serial") as ev:
        for g in range(s.warmup_generations + s.reps):
            follow.populations = lead.populations.copy()
            follow.generation = lead.generation
            order = [(lead, td), (follow, tu)]
            for run, sink in (order if g % 2 == 0 else order[::-1]):
                t0 = time.perf_counter()
                run.step(ev)
                if g >= s.warmup_generations:
                    sink.append(time.perf_counter() - t0)
    d, u = _stat(td, "ms"), _stat(tu, "ms")
    diff = statistics.median(x - y for x, y in zip(td, tu, strict=True)) * 1e3
    pct = 100.0 * diff / u["median"]

    # The selectors' own work per generation: one generator and one draw of 2 partners per team.
    teams = 2 * cfg_d["ccea"]["pop_size"]
    n_partners = cfg_d["domain"]["coupling"] - 1
    rng = np.random.default_rng(s.seed)
    dmcs_snap, uni_snap = lead.selector.snapshot(), follow.selector.snapshot()
    gen_us = _timed_calls(lambda: team_rng(s.seed, 7, 3), s)
    dmcs_us = _timed_calls(lambda: dmcs_snap.sample_team(n_partners, rng), s)
    uni_us = _timed_calls(lambda: uni_snap.sample_team(n_partners, rng), s)
    per_gen = {
        "dmcs_ms": teams * (gen_us["median"] + dmcs_us["median"]) / 1e3,
        "uniform_ms": teams * (gen_us["median"] + uni_us["median"]) / 1e3,
    }
    isolated_pct = 100.0 * (per_gen["dmcs_ms"] - per_gen["uniform_ms"]) / u["median"]
    return {
        "config": _describe(cfg_d),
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


# ---------------------------------------------------------------------------------------------- section 5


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
    exact_us = _timed_calls(lambda: exact.sample_team(n_types - 1, draw_rng), s)
    trace_us = _timed_calls(lambda: nuts.sample_team(n_types - 1, draw_rng), s)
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
        "refresh_s": _stat(later, "s"),
        "exact_sample_team_us": exact_us,
        "trace_sample_team_us": trace_us,
    }


# ---------------------------------------------------------------------------------------------- section 6


def _rollout_cost(run, steps: int, s: Settings) -> dict[str, Any]:
    """Microseconds of one jitted rollout of the first genome of each of ``run``'s populations on its first test
    world, and that time per step and per step and rover-object pair."""
    from domains.dynamics import rollout

    w = run.test_worlds[0]
    genomes = np.ascontiguousarray(run.populations[:, 0, :])
    n, p = w.start.shape[0], w.poi_xy.shape[0]
    fig = _timed_calls(lambda: rollout.jitted(genomes, int(run.hidden), w.start, w.rover_types, w.poi_xy,
                                              w.poi_value, int(w.n_types), int(steps), float(run.spec.dmax),
                                              float(w.world_size)), s)
    return {"steps": steps, "rollout_us": fig, "us_per_step": fig["median"] / steps,
            "ns_per_pair_step": fig["median"] * 1e3 / (steps * n * (n + p))}


def bench_scaling(s: Settings) -> dict[str, Any]:
    """Section 6: generation time against rovers, POIs and types, and rollout time against steps.

    Rollouts are timed with the initial (generation 0) genomes of a fresh run on its first test world.
    """
    from cceea.ccea import Coevolution
    from cceea.evaluation import Evaluator

    points: dict[tuple[int, int, int], dict[str, Any]] = {}

    def point(n: int, p: int, k: int) -> dict[str, Any]:
        if (n, p, k) not in points:
            cfg = scaling_config(n, p, k)
            with Evaluator("serial") as ev:
                run, times, _ = _run(cfg, s.seed, ev, s.warmup_generations, s.scaling_generations)
            ms = _stat(times, "ms")
            teams = 2 * cfg["ccea"]["pop_size"]
            roll = _rollout_cost(Coevolution(cfg, s.seed), cfg["domain"]["steps"], s)
            points[(n, p, k)] = {"rovers": n, "pois": p, "types": k, "ms_per_generation": ms,
                                 "us_per_team": ms["median"] * 1e3 / teams, "rollout_us": roll["rollout_us"],
                                 "ns_per_pair_step": roll["ns_per_pair_step"]}
        return points[(n, p, k)]

    rovers = [point(n, 10, 3) for n in SCALING_ROVERS]
    pois = [point(18, p, 3) for p in SCALING_POIS]
    types = [point(18, 10, k) for k in SCALING_TYPES]
    base = Coevolution(scaling_config(18, 10, 3), s.seed)
    steps = [_rollout_cost(base, t, s) for t in SCALING_STEPS]
    return {
        "config": {**_describe(scaling_config()), "varied": "rovers, pois, types as listed"},
        "generations": {"warmup": s.warmup_generations, "timed": s.scaling_generations},
        "rovers": rovers,
        "pois": pois,
        "types": types,
        "steps": steps,
    }


# ---------------------------------------------------------------------------------------------- machine


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith(("model name", "hardware", "cpu model")):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _git_commit() -> str | None:
    root = Path(__file__).resolve().parents[1]
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    return out.stdout.strip() or None


def machine_info() -> dict[str, Any]:
    """Platform, CPU model, core counts, library versions and the current load average."""
    import numba

    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu_model": _cpu_model(),
        "cores_logical": os.cpu_count(),
        "cores_usable": _usable_cores(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "numba_cache_dir": os.environ.get("NUMBA_CACHE_DIR") or "beside the sources (__pycache__)",
        "git_commit": _git_commit(),
        "loadavg_start": _loadavg(),
    }


# ---------------------------------------------------------------------------------------------- table


def _fmt(v: float | None) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    a = abs(v)
    if a >= 100:
        return f"{v:.0f}"
    if a >= 10:
        return f"{v:.1f}"
    if a >= 1:
        return f"{v:.2f}"
    return f"{v:.3f}"


class _Table:
    """Rows of one section: figure, median, min..max, unit, n, target, note; printed with aligned columns."""

    HEAD = ("figure", "median", "min..max", "unit", "n", "target", "note")

    def __init__(self, title: str):
        self.title = title
        self.rows: list[tuple[str, ...]] = []

    def stat(self, label: str, st: dict[str, Any], target: str = "", note: str = "") -> None:
        spread = f"{_fmt(st['min'])}..{_fmt(st['max'])}"
        self.rows.append((label, _fmt(st["median"]), spread, st["unit"], str(st["reps"]), target, note))

    def value(self, label: str, v: float | None, unit: str, target: str = "", note: str = "", n: str = "") -> None:
        self.rows.append((label, _fmt(v), "", unit, n, target, note))

    def note(self, label: str, note: str) -> None:
        self.rows.append((label, "", "", "", "", "", note))

    def render(self) -> str:
        widths = [max(len(r[i]) for r in (self.HEAD, *self.rows)) for i in range(len(self.HEAD))]
        right = {1, 2, 4}

        def line(r: tuple[str, ...]) -> str:
            cells = [c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths, strict=True))]
            return "  ".join(cells).rstrip()

        rule = "-" * len(line(self.HEAD))
        return "\n".join([self.title, rule, line(self.HEAD), rule, *map(line, self.rows), ""])


def _ok(flag: bool) -> str:
    return "met" if flag else "MISSED"


def _table_kernels(r: dict) -> _Table:
    w = r["world"]
    t = _Table(f"1. Kernels: {w['rovers']} rovers, {w['pois']} POIs, {w['types']} types, coupling {w['coupling']}, "
               f"{w['steps']} steps (us per call; D, D++ of rover {w['agent']}, D++ partners {w['partner_types']})")
    for name, f in r["figures"].items():
        t.stat(f"{name}  checked wrapper", f["wrapper_us"], note=f"validation {_fmt(f['validation_us'])} us")
        t.stat(f"{name}  jitted core", f["jitted_us"],
               note=f"first call {_fmt(f['first_call_s'] * 1e3)} ms: {f['first_call']}")
    v = r["values"]
    t.note("values on this trajectory", f"G {v['G']:.3f}, D {v['D']:.3f}, D++ {v['D++']:.3f}")
    return t


def _table_generation(r: dict) -> _Table:
    t = _Table("2. One CCEA generation, serial (ms; champion scoring excluded, reported below)")
    for key, label in (("anchor", "(a) anchor: 8 rovers, 10 POIs, 1 type, pop 40, D++ standard"),
                       ("paper", "(b) paper: 18 rovers, 10 POIs, 3 types, pop 50, D++ DMCS exact")):
        f = r[key]
        note = f"{_fmt(f['us_per_team'])} us/team, {f['config']['teams_per_generation']} teams"
        if key == "anchor":
            note += f"; {_fmt(f['speedup_vs_python'])}x the Python anchor's {ANCHOR_PYTHON_S} s"
        t.stat(label, f["ms_per_generation"], f"<= {_fmt(f['target_ms'])} {_ok(f['meets_target'])}", note)
        t.stat("    champion scoring on the test worlds", f["champion_scoring_ms"],
               note=f"one score_team on {f['champion_scoring_worlds']} worlds")
        t.value("    warm_up() (first call: compile or cache load)", f["warm_up_s"] * 1e3, "ms", note=f["warm_up"])
        t.value("    first generation after warm_up()", f["first_generation_ms"], "ms", note=f["first_generation"])
    return t


def _table_parallel(r: dict) -> _Table:
    t = _Table(f"3. Parallel speedup on (b): multiprocess {r['workers']} workers vs serial, same seed and generations")
    t.stat("serial", r["serial_ms"])
    t.stat(f"multiprocess, {r['workers']} workers", r["pooled_ms"],
           note="identical results" if r["identical_results"] else "RESULTS DIFFER from serial")
    t.value("speedup (ratio of medians)", r["speedup"], "x",
            f">= {_fmt(r['target_speedup'])} {_ok(r['meets_target'])}",
            f"paired per-generation median {_fmt(r['speedup_paired_median'])}x; {r['cpu_cores_usable']} usable cores")
    return t


def _table_overhead(r: dict) -> _Table:
    t = _Table("4. DMCS (exact) overhead over the uniform selector on (b), identical states each generation")
    t.stat("D++ with DMCS exact", r["dmcs_ms"])
    t.stat("D++ with uniform", r["uniform_ms"])
    t.value("overhead", r["overhead_pct"], "%", f"<= {_fmt(r['target_pct'])} {_ok(r['meets_target'])}",
            f"paired median difference {_fmt(r['paired_difference_ms'])} ms")
    t.stat("    per-team generator (team_rng)", r["team_rng_us"])
    t.stat("    DMCS exact sample_team(2)", r["dmcs_sample_team_us"])
    t.stat("    uniform sample_team(2)", r["uniform_sample_team_us"])
    p = r["draws_per_generation"]
    t.value("    selector draws per generation: DMCS", p["dmcs_ms"], "ms", note=f"{p['teams']} teams")
    t.value("    selector draws per generation: uniform", p["uniform_ms"], "ms",
            note=f"difference {_fmt(r['draw_overhead_pct'])} % of a uniform generation")
    return t


def _table_nuts(r: dict) -> _Table:
    how = f"draws {r['draws']}, tune {r['tune']}, chains {r['chains']}"
    how += " (reduced for --quick)" if r["reduced_for_quick"] else " (defaults)"
    t = _Table(f"5. DMCS NUTS refresh, {r['rovers']} rovers x {r['types']} types, pymc {r['pymc_version']}: {how}")
    t.value("import pymc", r["pymc_import_s"], "s")
    t.value("first refresh (model build + compile + sampling)", r["first_refresh_s"], "s", n="1")
    t.stat("later refresh", r["refresh_s"])
    t.stat("exact posterior draw sample_team(2)", r["exact_sample_team_us"])
    t.stat("draw from the NUTS trace sample_team(2)", r["trace_sample_team_us"])
    return t


def _table_scaling(r: dict) -> _Table:
    t = _Table("6. Scaling: serial generation, D++ uniform, pop 20, 30 steps (ms); rollout (us), "
               "ns per step per rover-object pair = rollout / (steps N (N+P))")
    for series, key in (("rovers", "rovers"), ("POIs", "pois"), ("types", "types")):
        for pnt in r[key]:
            label = f"{series:6s} N={pnt['rovers']:<3d} P={pnt['pois']:<3d} K={pnt['types']:<3d}"
            t.stat(label, pnt["ms_per_generation"],
                   note=f"{_fmt(pnt['us_per_team'])} us/team; rollout {_fmt(pnt['rollout_us']['median'])} us, "
                        f"{_fmt(pnt['ns_per_pair_step'])} ns/pair-step")
    for pnt in r["steps"]:
        t.stat(f"rollout N=18 P=10 K=3, {pnt['steps']} steps", pnt["rollout_us"],
               note=f"{_fmt(pnt['us_per_step'])} us/step, {_fmt(pnt['ns_per_pair_step'])} ns/pair-step")
    return t


# ---------------------------------------------------------------------------------------------- command line


_BENCHES: dict[str, tuple[Callable[[Settings], dict], Callable[[dict], _Table]]] = {
    "kernels": (bench_kernels, _table_kernels),
    "generation": (bench_generation, _table_generation),
    "parallel": (bench_parallel, _table_parallel),
    "overhead": (bench_overhead, _table_overhead),
    "nuts": (bench_nuts, _table_nuts),
    "scaling": (bench_scaling, _table_scaling),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line and status 2
        print(f"error: {message} (see python -m cceea.bench --help)", file=sys.stderr)
        raise SystemExit(2)


def _sections(text: str) -> list[str]:
    names = [x.strip() for x in text.split(",") if x.strip()]
    if names == ["all"]:
        return list(SECTIONS)
    bad = [x for x in names if x not in SECTIONS]
    if bad or not names:
        what = f"unknown section {bad[0]!r}" if bad else "no section given"
        raise argparse.ArgumentTypeError(f"{what}; choose from {', '.join(SECTIONS)} (comma-separated) or all")
    return [x for x in SECTIONS if x in names]  # in the documented order


def _int_at_least(lo: int, what: str):
    """An argparse type: an integer >= ``lo``."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {v}")
        return v

    return parse


_positive = _int_at_least(1, "positive")
_non_negative = _int_at_least(0, "non-negative")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m cceea.bench``."""
    p = _Parser(prog="python -m cceea.bench",
                description="Benchmark the rover kernels, CCEA generations, parallel evaluation, DMCS and scaling. "
                            "Prints a table and writes every figure with the machine, date and command to JSON.")
    p.add_argument("--quick", action="store_true",
                   help="fewer repetitions (10 generations, 10 reps) and NUTS with 200 draws, 200 tune, 2 chains")
    p.add_argument("--json", default="bench.json", metavar="FILE", help="where to write the figures (bench.json)")
    p.add_argument("--reps", type=_positive, metavar="N",
                   help="repetitions per figure: timed generations and microbenchmark loops (default 20, quick 10; "
                        "scaling points time max(3, N/2) generations; NUTS refreshes stay 3, quick 2)")
    p.add_argument("--sections", type=_sections, default=list(SECTIONS), metavar="LIST",
                   help=f"comma-separated subset of: {', '.join(SECTIONS)} (default all)")
    p.add_argument("--seed", type=_non_negative, default=0, help="seed of every run and world (default 0)")
    return p


def run_benchmarks(sections: Sequence[str], s: Settings, echo: Callable[[str], None] = print) -> dict[str, Any]:
    """Run ``sections`` in order, ``echo`` each section's table when it is done; return their figures."""
    out: dict[str, Any] = {}
    for name in sections:
        bench, table = _BENCHES[name]
        t0 = time.perf_counter()
        out[name] = bench(s)
        out[name]["section_seconds"] = time.perf_counter() - t0
        out[name]["loadavg_after"] = _loadavg()
        echo(table(out[name]).render())
    return out


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.integer | np.bool_):
        return x.item()
    if isinstance(x, np.floating):
        return float(x)
    return x


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark command; returns the exit status (0, or 2 for bad options)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser().parse_args(args_list)
    except SystemExit as exc:  # --help (0) or a bad option (2, message already printed)
        return int(exc.code or 0)
    json_path = Path(args.json)
    if not json_path.parent.is_dir():
        print(f"error: --json {args.json}: folder {str(json_path.parent)!r} does not exist", file=sys.stderr)
        return 2
    if not os.access(json_path.parent, os.W_OK):
        print(f"error: --json {args.json}: folder {str(json_path.parent)!r} is not writable", file=sys.stderr)
        return 2
    if json_path.is_dir():
        print(f"error: --json {args.json}: is a folder; give a file name", file=sys.stderr)
        return 2

    s = make_settings(args.quick, args.reps, args.seed)
    command = shlex.join(["python", "-m", "cceea.bench", *args_list])
    meta = {"command": command, "python_executable": sys.executable, "cwd": os.getcwd(),
            "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
            "machine": machine_info(), "settings": asdict(s), "sections": args.sections}
    m = meta["machine"]
    print(f"cceea benchmark  {meta['date']}  {command}")
    print(f"{m['cpu_model']}, {m['cores_usable']}/{m['cores_logical']} cores usable, {m['platform']}; "
          f"python {m['python']}, numpy {m['numpy']}, numba {m['numba']}; load average {m['loadavg_start']}")
    print(f"Each figure: median of n repetitions (n column); {s.reps} timed generations after "
          f"{s.warmup_generations} warm-up ones; compile time excluded (first calls shown separately).\n",
          flush=True)

    t0 = time.perf_counter()
    try:
        results = run_benchmarks(args.sections, s, echo=lambda text: print(text, flush=True))
    except KeyboardInterrupt:
        print("interrupted; nothing written", file=sys.stderr)
        return 130
    meta["total_seconds"] = time.perf_counter() - t0
    meta["machine"]["loadavg_end"] = _loadavg()
    payload = _jsonable({"meta": meta, **results})
    try:
        json_path.write_text(json.dumps(payload, indent=2, allow_nan=False) + "\n")
    except OSError as exc:
        print(f"error: --json {args.json}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        return 2
    print(f"wrote {json_path} ({meta['total_seconds']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
