"""The floor of one generation: its arithmetic counted, each kind of operation at its cost measured on this CPU.

A generation of T teams, S steps, N rovers, P POIs, K types and H hidden units does at least

- sensor distances (a square root and a division each): ``T * S * (N * P + N * (N - 1) / 2)``,
- reward distances (a square root each, the POI value table): ``T * S * N * P``,
- policy multiply-adds: ``T * S * N * ((4 + 4K) * H + 2H)`` (dense; the kernel skips zero inputs),
- exponentials (tanh and sigmoid through ``exp``): ``T * S * N * (H + 2)``;

the counterfactual evaluations of D and D++ depend on the trajectories (they re-score only states a rover
observes) and are left out, so the floor is a lower bound. The costs are throughputs of tight jitted loops
over independent inputs (square roots, divisions and multiply-adds vectorised), so the floor is what this
arithmetic costs on one core with nothing else: no memory traffic, branches, selection or Python. The
``exp`` is the C library's, scalar, under ``kernel.precision: exact`` (a vector ``exp`` would change
results), and :func:`domains.fastexp.exp_fast` in a vectorised loop under ``fast`` (``exp_fast``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from cceea.bench.configs import teams_per_generation
from cceea.bench.measure import timed_calls
from cceea.bench.settings import Settings
from domains.fastexp import exp_fast

__all__ = ["op_costs_ns", "generation_ops", "anchor_floor"]

_N_OPS = 1 << 14


@njit(cache=True)
def _exp_loop(x, y):
    for i in range(x.shape[0]):
        y[i] = math.exp(x[i])


@njit(cache=True, error_model="numpy")
def _exp_fast_loop(x, y):
    for i in range(x.shape[0]):
        y[i] = exp_fast(x[i])


@njit(cache=True, error_model="numpy")
def _inverse_distance_loop(a, b, y):
    for i in range(a.shape[0]):
        y[i] = 1.0 / math.sqrt(a[i] * a[i] + b[i] * b[i])


@njit(cache=True)
def _distance_loop(a, b, y):
    for i in range(a.shape[0]):
        y[i] = math.sqrt(a[i] * a[i] + b[i] * b[i])


@njit(cache=True)
def _multiply_add_loop(x, w, y):
    for i in range(x.shape[0]):
        y[i] += x[i] * w[i]


def op_costs_ns(s: Settings) -> dict[str, float]:
    """Nanoseconds per operation (median throughput) of exp (the library's and ``exp_fast``), sqrt+division,
    sqrt and multiply-add here."""
    rng = np.random.default_rng(0)
    a, b = rng.uniform(-3, 3, _N_OPS), rng.uniform(-3, 3, _N_OPS)
    y = np.zeros(_N_OPS)
    cost = {}
    for name, fn, args in (("exp", _exp_loop, (a, y)), ("exp_fast", _exp_fast_loop, (a, y)),
                           ("sqrt_div", _inverse_distance_loop, (a, b, y)),
                           ("sqrt", _distance_loop, (a, b, y)), ("multiply_add", _multiply_add_loop, (a, b, y))):
        fn(*args)  # compile or load before timing
        cost[name] = timed_calls(lambda f=fn, x=args: f(*x), s, "ns")["median"] / _N_OPS
    return cost


def generation_ops(teams: int, steps: int, rovers: int, pois: int, types: int, hidden: int) -> dict[str, float]:
    """Operation counts of one generation (see the module docstring)."""
    per_rover_step = teams * steps * rovers
    return {
        "sqrt_div": teams * steps * (rovers * pois + rovers * (rovers - 1) / 2),
        "sqrt": teams * steps * rovers * pois,
        "multiply_add": per_rover_step * ((4 + 4 * types) * hidden + 2 * hidden),
        "exp": per_rover_step * (hidden + 2),
    }


def anchor_floor(run, s: Settings, precision: str = "exact", cost: dict[str, float] | None = None) -> dict[str, Any]:
    """The floor of one generation of ``run``'s configuration under ``precision``: counts, costs (measured
    unless ``cost`` gives them), and their total in ms."""
    cfg = run.cfg
    d = cfg["domain"]
    teams = teams_per_generation(cfg)
    ops = generation_ops(teams, d["steps"], d["rovers"], d["pois"], d["types"], cfg["policy"]["hidden"])
    cost = dict(op_costs_ns(s) if cost is None else cost)
    exp_cost = cost["exp_fast"] if precision == "fast" else cost["exp"]
    parts = {k: ops[k] * (exp_cost if k == "exp" else cost[k]) / 1e6 for k in ops}
    return {"ops": ops, "ns_per_op": cost, "precision": precision, "parts_ms": parts,
            "floor_ms": sum(parts.values()),
            "excluded": "counterfactual evaluations (data-dependent), memory traffic, selection, Python"}
