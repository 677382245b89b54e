"""Section 3 (``parallel``): the multiprocess backend's speedup over serial on (b)."""

from __future__ import annotations

import statistics
import time
from typing import Any

from cceea.bench.configs import describe_config, paper_config
from cceea.bench.machine import usable_cores
from cceea.bench.measure import sample_stats
from cceea.bench.settings import TARGETS, Settings
from cceea.bench.table import Table, fmt, verdict

__all__ = ["bench_parallel", "table_parallel"]


def _progress_rows(run) -> list[tuple]:
    return [tuple(v for k, v in row.items() if k != "seconds") for row in run.history]


def bench_parallel(s: Settings, workers: int = 2) -> dict[str, Any]:
    """Section 3: speedup of the multiprocess backend with ``workers`` workers over serial on (b), under
    ``kernel.precision: exact`` (the top-level keys) and ``fast`` (under ``"fast"``)."""
    out = _bench_parallel(s, workers, "exact")
    out["fast"] = _bench_parallel(s, workers, "fast")
    return out


def _bench_parallel(s: Settings, workers: int, precision: str) -> dict[str, Any]:
    """The speedup on (b) under one precision.

    Two fresh runs of the same seed step in turn, one generation each, so they time identical generations
    under the same background load; the speedup is the ratio of their median generation times (and, as a
    check, the median of the per-generation ratios).
    """
    from cceea.loop.coevolution import Coevolution
    from cceea.loop.workers import Evaluator

    cfg = paper_config(precision=precision)
    serial_run, pooled_run = Coevolution(cfg, s.seed), Coevolution(cfg, s.seed)
    serial_run.warm_up()
    pooled_run.warm_up()  # compiled in the parent before the pool forks (on its first map)
    ts, tp, sent = [], [], []
    with Evaluator("serial") as serial, Evaluator("multiprocess", workers=workers) as pooled:
        for g in range(s.warmup_generations + s.reps):
            before = pooled.bytes_sent
            order = [(serial_run, serial, ts), (pooled_run, pooled, tp)]
            for run, ev, sink in (order if g % 2 == 0 else order[::-1]):
                t0 = time.perf_counter()
                run.step(ev)
                if g >= s.warmup_generations:
                    sink.append(time.perf_counter() - t0)
            if g >= s.warmup_generations:
                sent.append(pooled.bytes_sent - before)
    a, b = sample_stats(ts, "ms"), sample_stats(tp, "ms")
    speedup = a["median"] / b["median"]
    return {
        "config": describe_config(cfg),
        "workers": workers,
        "generations": {"warmup": s.warmup_generations, "timed": s.reps},
        "serial_ms": a,
        "pooled_ms": b,
        "speedup": speedup,
        "speedup_paired_median": statistics.median(x / y for x, y in zip(ts, tp, strict=True)),
        "target_speedup": TARGETS["speedup_2_workers"],
        "meets_target": speedup >= TARGETS["speedup_2_workers"],
        "identical_results": _progress_rows(serial_run) == _progress_rows(pooled_run),
        "bytes_sent_per_generation": statistics.median(sent) if sent else 0,
        "cpu_cores_usable": usable_cores(),
        "parent_team_fraction": pooled.first_fraction,
    }


def table_parallel(r: dict) -> Table:
    t = Table(f"3. Parallel speedup on (b): multiprocess {r['workers']} workers vs serial, same seed and generations")
    _rows(t, r, "")
    if "fast" in r:
        _rows(t, r["fast"], "fast: ")
    return t


def _rows(t: Table, r: dict, prefix: str) -> None:
    t.stat(prefix + "serial", r["serial_ms"])
    t.stat(f"{prefix}multiprocess, {r['workers']} workers", r["pooled_ms"],
           note="identical results" if r["identical_results"] else "RESULTS DIFFER from serial")
    t.value("    sent to the workers per generation", r["bytes_sent_per_generation"] / 1e3, "kB",
            note="survivor indices, world, selector snapshot; workers keep their populations")
    share = r.get("parent_team_fraction")
    t.value(f"{prefix}speedup (ratio of medians)", r["speedup"], "x",
            f">= {fmt(r['target_speedup'])} {verdict(r['meets_target'])}",
            f"paired per-generation median {fmt(r['speedup_paired_median'])}x; {r['cpu_cores_usable']} usable cores"
            + (f"; parent plays {fmt(100 * share)}% of the teams" if share is not None else ""))
