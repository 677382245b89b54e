"""Section 6 (``scaling``): generation time against rovers, POIs and types; rollout time against steps."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from cceea.bench.configs import describe_config, scaling_config, teams_per_generation
from cceea.bench.measure import sample_stats, time_generations, timed_calls
from cceea.bench.settings import (
    SCALING_LARGE_ROVERS,
    SCALING_POIS,
    SCALING_ROVERS,
    SCALING_STEPS,
    SCALING_TYPES,
    TARGETS,
    Settings,
)
from cceea.bench.table import Table, fmt, verdict

__all__ = ["bench_scaling", "table_scaling"]


def _rollout_cost(run, steps: int, s: Settings) -> dict[str, Any]:
    """Microseconds of one jitted rollout of the team ``run.learner.center()`` (the GA: each population's
    first genome) on ``run``'s first test world, and that time per step and per step and rover-object pair."""
    from domains.rover import rollout, rollout_arguments

    w = dataclasses.replace(run.test_worlds[0], steps=int(steps)).kernel_world()
    genomes = np.ascontiguousarray(run.learner.center())
    n, p = w.start.shape[0], w.poi_xy.shape[0]
    args = rollout_arguments(genomes, int(run.hidden), w)
    fig = timed_calls(lambda: rollout.jitted(*args), s)
    return {"steps": steps, "rollout_us": fig, "us_per_step": fig["median"] / steps,
            "ns_per_pair_step": fig["median"] * 1e3 / (steps * n * (n + p))}


def bench_scaling(s: Settings) -> dict[str, Any]:
    """Section 6: generation time against rovers, POIs and types, and rollout time against steps.

    Rollouts are timed with the initial (generation 0) genomes of a fresh run on its first test world.
    """
    from cceea.loop.coevolution import Coevolution
    from cceea.loop.workers import Evaluator

    points: dict[tuple[int, int, int], dict[str, Any]] = {}

    def point(n: int, p: int, k: int) -> dict[str, Any]:
        if (n, p, k) not in points:
            cfg = scaling_config(n, p, k)
            large = n >= SCALING_LARGE_ROVERS  # a second or more per generation: fewer of them
            with Evaluator("serial") as ev:
                run, times, _ = time_generations(cfg, s.seed, ev, 1 if large else s.warmup_generations,
                                                 3 if large else s.scaling_generations)
            ms = sample_stats(times, "ms")
            teams = teams_per_generation(cfg)
            roll = _rollout_cost(Coevolution(cfg, s.seed), cfg["domain"]["steps"], s)
            points[(n, p, k)] = {"rovers": n, "pois": p, "types": k, "ms_per_generation": ms,
                                 "timed_generations": len(times),
                                 "us_per_team": ms["median"] * 1e3 / teams, "rollout_us": roll["rollout_us"],
                                 "ns_per_pair_step": roll["ns_per_pair_step"]}
        return points[(n, p, k)]

    rovers = [point(n, 10, 3) for n in SCALING_ROVERS]
    pois = [point(18, p, 3) for p in SCALING_POIS]
    types = [point(18, 10, k) for k in SCALING_TYPES]
    base = Coevolution(scaling_config(18, 10, 3), s.seed)
    steps = [_rollout_cost(base, t, s) for t in SCALING_STEPS]
    at72 = next((pnt for pnt in rovers if pnt["rovers"] == 72), None)
    target = TARGETS["rollout_ns_per_pair_step_72"]
    return {
        "rollout_72_ns_per_pair_step": at72["ns_per_pair_step"] if at72 else None,
        "rollout_72_target_ns": target,
        "rollout_72_meets_target": bool(at72 and at72["ns_per_pair_step"] <= target),
        "config": {**describe_config(scaling_config()), "varied": "rovers, pois, types as listed"},
        "generations": {"warmup": s.warmup_generations, "timed": s.scaling_generations},
        "rovers": rovers,
        "pois": pois,
        "types": types,
        "steps": steps,
    }


def table_scaling(r: dict) -> Table:
    t = Table("6. Scaling: serial generation, D++ uniform, pop 20, 30 steps (ms); rollout (us), "
               "ns per step per rover-object pair = rollout / (steps N (N+P))")
    for series, key in (("rovers", "rovers"), ("POIs", "pois"), ("types", "types")):
        for pnt in r[key]:
            label = f"{series:6s} N={pnt['rovers']:<3d} P={pnt['pois']:<3d} K={pnt['types']:<3d}"
            t.stat(label, pnt["ms_per_generation"],
                   note=f"{fmt(pnt['us_per_team'])} us/team; rollout {fmt(pnt['rollout_us']['median'])} us, "
                        f"{fmt(pnt['ns_per_pair_step'])} ns/pair-step")
    if r.get("rollout_72_ns_per_pair_step") is not None:
        t.value("rollout at 72 rovers per pair-step", r["rollout_72_ns_per_pair_step"], "ns",
                f"<= {fmt(r['rollout_72_target_ns'])} {verdict(r['rollout_72_meets_target'])}",
                note="the sensor has no range limit, so a cell list would not be exact: every pair is summed")
    for pnt in r["steps"]:
        t.stat(f"rollout N=18 P=10 K=3, {pnt['steps']} steps", pnt["rollout_us"],
               note=f"{fmt(pnt['us_per_step'])} us/step, {fmt(pnt['ns_per_pair_step'])} ns/pair-step")
    return t
