"""Section 6 (``scaling``): generation time against rovers, POIs, types and steps under both precisions, with
the fitted exponent of each axis; rollout time per rover-object pair and step."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from cceea.bench.configs import describe_config, scaling_config, teams_per_generation
from cceea.bench.measure import sample_stats, time_generations_paired, timed_calls
from cceea.bench.settings import SCALING_POIS, SCALING_ROVERS, SCALING_STEPS, SCALING_TYPES, TARGETS, Settings
from cceea.bench.table import Table, fmt, verdict

__all__ = ["bench_scaling", "table_scaling", "fitted_exponent", "AXES"]

#: The axes of the scaling table: (the point's field that varies, also the series' key in the JSON; label).
AXES = (("rovers", "rovers"), ("pois", "POIs"), ("types", "types"), ("steps", "steps"))
PRECISIONS = ("exact", "fast")


def fitted_exponent(sizes: Sequence[float], times: Sequence[float]) -> float | None:
    """The slope ``b`` of the least-squares line ``log time = a + b log size``: time grows as size^b.
    None with fewer than two distinct sizes."""
    size, time = np.asarray(sizes, dtype=float), np.asarray(times, dtype=float)
    if size.shape != time.shape or size.ndim != 1:
        raise ValueError(f"sizes and times must be two lists of one length, got {size.shape} and {time.shape}")
    if not (np.all(np.isfinite(size)) and np.all(np.isfinite(time)) and np.all(size > 0) and np.all(time > 0)):
        raise ValueError("sizes and times must be positive and finite")
    x, y = np.log(size), np.log(time)
    if np.unique(x).size < 2:
        return None
    xc = x - x.mean()
    return float(np.dot(xc, y - y.mean()) / np.dot(xc, xc))


def _rollout_cost(run, steps: int, s: Settings) -> dict[str, Any]:
    """Microseconds of one jitted rollout of the team ``run.learner.center()`` (the GA: each population's
    first genome) on ``run``'s first test world, and that time per step and per step and rover-object pair."""
    from domains.rover import rollout, rollout_arguments

    w = dataclasses.replace(run.test_worlds[0], steps=int(steps)).kernel_world()
    genomes = np.ascontiguousarray(run.learner.center())
    n, p = w.start.shape[0], w.poi_xy.shape[0]
    args = rollout_arguments(genomes, int(run.hidden), w)
    fig = timed_calls(lambda: rollout.jitted(*args), s)
    return {"rollout_us": fig, "us_per_step": fig["median"] / steps,
            "ns_per_pair_step": fig["median"] * 1e3 / (steps * n * (n + p))}


def bench_scaling(s: Settings) -> dict[str, Any]:
    """Section 6: serial generation time against rovers, POIs, types and steps, exact and fast stepped in
    turn at each point (:func:`~cceea.bench.measure.time_generations_paired`), the exponent fitted to each
    axis, and the exact rollout per rover-object pair and step.

    Rollouts are timed with the initial (generation 0) genomes of a fresh run on its first test world.
    """
    from cceea.loop.coevolution import Coevolution
    from cceea.loop.workers import Evaluator

    points: dict[tuple[int, int, int, int], dict[str, Any]] = {}

    def point(n: int, p: int, k: int, t: int) -> dict[str, Any]:
        if (n, p, k, t) not in points:
            cfgs = [scaling_config(n, p, k, t, precision) for precision in PRECISIONS]
            with Evaluator("serial") as ev:
                timed = time_generations_paired(cfgs, s.seed, ev, s.warmup_generations, s.scaling_generations)
            teams = teams_per_generation(cfgs[0])
            figs = {}
            for precision, (_, times, _) in zip(PRECISIONS, timed, strict=True):
                ms = sample_stats(times, "ms")
                figs[precision] = {"ms_per_generation": ms, "us_per_team": ms["median"] * 1e3 / teams,
                                   "timed_generations": len(times)}
            roll = _rollout_cost(Coevolution(cfgs[0], s.seed), t, s)
            points[(n, p, k, t)] = {"rovers": n, "pois": p, "types": k, "steps": t, **figs["exact"],
                                    "fast": figs["fast"], **roll}
        return points[(n, p, k, t)]

    series = {"rovers": [point(n, 10, 3, 30) for n in SCALING_ROVERS],
              "pois": [point(18, p, 3, 30) for p in SCALING_POIS],
              "types": [point(18, 10, k, 30) for k in SCALING_TYPES],
              "steps": [point(18, 10, 3, t) for t in SCALING_STEPS]}
    exponents = {precision: {key: fitted_exponent([pnt[key] for pnt in series[key]],
                                                  [_ms(pnt, precision) for pnt in series[key]])
                             for key, _ in AXES}
                 for precision in PRECISIONS}
    at72 = next((pnt for pnt in series["rovers"] if pnt["rovers"] == 72), None)
    target = TARGETS["rollout_ns_per_pair_step_72"]
    return {
        "rollout_72_ns_per_pair_step": at72["ns_per_pair_step"] if at72 else None,
        "rollout_72_target_ns": target,
        "rollout_72_meets_target": bool(at72 and at72["ns_per_pair_step"] <= target),
        "config": {**describe_config(scaling_config()), "varied": "rovers, pois, types, steps as listed"},
        "generations": {"warmup": s.warmup_generations, "timed": s.scaling_generations},
        "exponents": exponents,
        "exponent_fit": "least squares of log(ms per generation) against log(size), per axis, the other "
                        "sizes at 18 rovers, 10 POIs, 3 types, 30 steps",
        **series,
    }


def _ms(pnt: dict, precision: str) -> float:
    return (pnt if precision == "exact" else pnt["fast"])["ms_per_generation"]["median"]


def table_scaling(r: dict) -> Table:
    t = Table("6. Scaling: serial generation, D++ uniform, pop 20 (ms), exact and fast in turn; exact rollout (us), "
              "ns per step per rover-object pair = rollout / (steps N (N+P)); time ~ size^b fitted per axis")
    for key, label in AXES:
        for pnt in r[key]:
            name = f"{label:6s} N={pnt['rovers']:<3d} P={pnt['pois']:<3d} K={pnt['types']:<3d} S={pnt['steps']:<3d}"
            t.stat(name, pnt["ms_per_generation"],
                   note=f"{fmt(pnt['us_per_team'])} us/team; rollout {fmt(pnt['rollout_us']['median'])} us, "
                        f"{fmt(pnt['ns_per_pair_step'])} ns/pair-step")
            fast = pnt.get("fast")
            if fast is not None:
                t.stat("    fast", fast["ms_per_generation"],
                       note=f"{fmt(fast['us_per_team'])} us/team; exact is "
                            f"{fmt(pnt['ms_per_generation']['median'] / fast['ms_per_generation']['median'])}x it")
        sizes = [pnt[key] for pnt in r[key]]
        for precision, b in ((p, r.get("exponents", {}).get(p, {}).get(key)) for p in PRECISIONS):
            if b is not None:
                t.value(f"exponent b, {label} {min(sizes)}..{max(sizes)}, {precision}", b, "",
                        note="least squares of log time against log size")
    if r.get("rollout_72_ns_per_pair_step") is not None:
        t.value("rollout at 72 rovers per pair-step", r["rollout_72_ns_per_pair_step"], "ns",
                f"<= {fmt(r['rollout_72_target_ns'])} {verdict(r['rollout_72_meets_target'])}",
                note="the sensor has no range limit, so a cell list would not be exact: every pair is summed")
    return t
