"""Timing primitives: loops of calls, first calls against numba's disk cache, timed generations."""

from __future__ import annotations

import gc
import math
import os
import statistics
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from cceea.bench.settings import Settings

__all__ = ["sample_stats", "time_calls", "timed_calls", "first_call", "loadavg", "time_generations",
           "time_generations_paired", "run_counted_generations"]


def sample_stats(samples_s: Sequence[float], unit: str) -> dict[str, Any]:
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


def timed_calls(fn: Callable[[], object], s: Settings, unit: str = "us") -> dict[str, Any]:
    samples, number = time_calls(fn, s.reps, s.loop_s)
    return {**sample_stats(samples, unit), "calls_per_rep": number}


def _numba_dispatchers() -> list[Any]:
    """Every numba dispatcher defined in the project's kernel modules."""
    import importlib

    from numba.core.dispatcher import Dispatcher

    out = []
    for name in ("domains.rover.rewards", "domains.rover.sensors", "domains.rover.policy", "domains.rover.rollout",
                 "domains.rover.teams", "cceea.loop.operators", "cceea.loop.streams"):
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


def first_call(fn: Callable[[], object]) -> dict[str, Any]:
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


def loadavg() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def time_generations(cfg: dict, seed: int, evaluator, warmup: int, timed: int):
    """Build a Coevolution, warm it up, run ``warmup`` (>= 1) untimed then ``timed`` timed generations.

    Returns the run, the timed seconds and the first-call record of ``warm_up()`` (with that of the first
    generation under ``"first_generation"``).
    """
    from cceea.loop.coevolution import Coevolution

    run = Coevolution(cfg, seed)
    first = first_call(run.warm_up)
    first["first_generation"] = first_call(lambda: run.step(evaluator))  # loads what warm_up does not use
    for _ in range(warmup - 1):
        run.step(evaluator)
    times = []
    for _ in range(timed):
        t0 = time.perf_counter()
        run.step(evaluator)
        times.append(time.perf_counter() - t0)
    return run, times, first


def time_generations_paired(cfgs: list[dict], seed: int, evaluator, warmup: int, timed: int) -> list[tuple]:
    """:func:`time_generations` for several configs at once, stepping their runs in turn one generation each
    (the order reversed every generation), so they time the same stretch of background load: what a
    side-by-side comparison (exact against fast) needs on a shared machine. Returns one
    ``(run, times, first)`` per config."""
    from cceea.loop.coevolution import Coevolution

    runs = [Coevolution(cfg, seed) for cfg in cfgs]
    firsts = [first_call(run.warm_up) for run in runs]
    for run, first in zip(runs, firsts, strict=True):
        first["first_generation"] = first_call(lambda r=run: r.step(evaluator))
    times: list[list[float]] = [[] for _ in runs]
    for g in range(warmup - 1 + timed):
        order = list(range(len(runs))) if g % 2 == 0 else list(range(len(runs)))[::-1]
        for i in order:
            t0 = time.perf_counter()
            runs[i].step(evaluator)
            if g >= warmup - 1:
                times[i].append(time.perf_counter() - t0)
    return list(zip(runs, times, firsts, strict=True))


def run_counted_generations(cfg: dict, seed: int, warmup: int, timed: int,
                            between: Callable[[], object] | None = None) -> dict[str, Any]:
    """Seconds per generation as a ``cceea run`` counts them: ``cfg`` trained through the public entry point
    (:func:`cceea.running.api.train`, what ``python -m cceea.run`` calls; serial backend, 1 worker, one seed,
    progress off) into a temporary folder, and its ``progress.csv`` ``seconds`` column read back.

    That column times all of :meth:`~cceea.loop.coevolution.Coevolution.step` (the learner, team formation,
    evaluation, fitness, the champion's scoring when the generation is scored, and the row's bookkeeping).
    The run is ``warmup`` + ``timed`` + 1 generations: the first ``warmup`` are dropped, and so is the last,
    which a run always scores on the test worlds. ``between``, if given, is called after every generation
    (a callback of the run, outside its ``seconds``), so that a measurement stepped there shares each
    generation's stretch of background load. Returns the timed seconds and which generations they are, and
    every generation's ``episodes`` and ``env_steps`` (cumulative, as progress.csv has them).
    """
    import copy
    import tempfile

    from cceea.running.api import train

    n = warmup + timed + 1
    overrides = [f"generations={n}", "seeds=1", "parallel.backend=serial", "parallel.workers=1", f"seed={seed}"]
    callbacks = [lambda row, run: between()] if between is not None else None
    with tempfile.TemporaryDirectory(prefix="cceea-bench-run-") as folder:
        res = train(copy.deepcopy(cfg), overrides=overrides, out=Path(folder) / "run", progress=False, notes=False,
                    callbacks=callbacks)
        progress = res.seeds[0].progress
    seconds = [float(x) for x in progress["seconds"]]
    if len(seconds) != n:
        raise RuntimeError(f"the run wrote {len(seconds)} generations to progress.csv, not {n}")
    scored = [int(g) for g, c in zip(progress["generation"], progress["champion_g"], strict=True) if math.isfinite(c)]
    window = range(warmup, warmup + timed)
    return {"times": [seconds[g] for g in window], "range": [window.start, window.stop - 1],
            "scored_generations": scored, "all_seconds": seconds,
            "episodes": [int(x) for x in progress["episodes"]], "env_steps": [int(x) for x in progress["env_steps"]]}
