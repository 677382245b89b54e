"""Section 1 (``kernels``): microseconds per rollout, G, D and D++ call, checked and jitted, and per random
stream generator made (one per team and per ``pg`` episode), the run's against numpy's own."""

from __future__ import annotations

from typing import Any

import numpy as np

from cceea.bench.measure import first_call, timed_calls
from cceea.bench.settings import Settings
from cceea.bench.table import Table, fmt

__all__ = ["bench_kernels", "table_kernels"]


def _kernel_world(seed: int, k: int):
    """World, rover types, genomes and trajectory-free inputs of kernel candidate ``k``."""
    from domains.rover import RoverDomain, WorldSpec

    domain = RoverDomain(WorldSpec(n_rovers=10, n_pois=18, n_types=3, coupling=3, steps=30), hidden=10)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k,)))
    types, q = domain.draw_team(rng)
    world = domain.sample_world(types, q, rng)
    genomes = rng.normal(0.0, 1.0, (domain.n_rovers, domain.genome_length))
    return domain.spec, world, genomes


def bench_kernels(s: Settings) -> dict[str, Any]:
    """Section 1: microseconds per call of rollout, G, D and D++, checked wrappers and jitted cores."""
    from domains.rover import difference_reward, dpp_reward, global_reward, rollout, rollout_arguments

    hidden = 10
    spec, world, genomes = _kernel_world(s.seed, 0)

    def roll_args(w, g):
        return (g, hidden, w.kernel_world())

    # First calls in this process (compile or cache load), before anything else touches these kernels.
    compile_ = {}
    xy_box = []
    compile_["rollout"] = first_call(lambda: xy_box.append(rollout.jitted(*rollout_arguments(*roll_args(world,
                                                                                                 genomes)))))
    xy0 = xy_box[0]
    args0 = world.reward_args()
    partners0 = np.array([1, 2], dtype=np.int64)
    compile_["G"] = first_call(lambda: global_reward.jitted(xy0, *args0))
    compile_["D"] = first_call(lambda: difference_reward.jitted(xy0, *args0, 0))
    compile_["D++"] = first_call(lambda: dpp_reward.jitted(xy0, *args0, 0, partners0))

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
    ja = rollout_arguments(*ra)

    calls = {
        "rollout": (lambda: rollout(*ra), lambda: rollout.jitted(*ja)),
        "G": (lambda: global_reward(xy, *args), lambda: global_reward.jitted(xy, *args)),
        "D": (lambda: difference_reward(xy, *args, agent), lambda: difference_reward.jitted(xy, *args, agent)),
        "D++": (lambda: dpp_reward(xy, *args, agent, partners),
                lambda: dpp_reward.jitted(xy, *args, agent, partners)),
    }
    figures = {}
    for name, (wrapped, core) in calls.items():
        wr = timed_calls(wrapped, s)
        jt = timed_calls(core, s)
        figures[name] = {"wrapper_us": wr, "jitted_us": jt,
                         "validation_us": wr["median"] - jt["median"],
                         "first_call_s": compile_[name]["seconds"], "first_call": compile_[name]["how"]}
    from cceea.loop.streams import Stream, generator, seed_sequence

    generator(s.seed, Stream.EXPLORE, 1, 2)  # compile or load the state kernel before timing it
    streams = {"run_us": timed_calls(lambda: generator(s.seed, Stream.EXPLORE, 1, 2), s),
               "numpy_us": timed_calls(lambda: np.random.default_rng(seed_sequence(s.seed, Stream.EXPLORE, 1, 2)), s)}
    return {
        "streams": streams,
        "world": {"rovers": 10, "pois": 18, "types": 3, "coupling": 3, "steps": 30, "world_size": 30.0,
                  "poi_radius": [2.0, 5.0], "hidden": hidden, "candidate": k, "agent": agent,
                  "partner_types": partners.tolist()},
        "values": {"G": float(global_reward(xy, *args)), "D": float(difference_reward(xy, *args, agent)),
                   "D++": float(dpp_reward(xy, *args, agent, partners))},
        "figures": figures,
    }


def table_kernels(r: dict) -> Table:
    w = r["world"]
    t = Table(f"1. Kernels: {w['rovers']} rovers, {w['pois']} POIs, {w['types']} types, coupling {w['coupling']}, "
               f"{w['steps']} steps (us per call; D, D++ of rover {w['agent']}, D++ partners {w['partner_types']})")
    for name, f in r["figures"].items():
        t.stat(f"{name}  checked wrapper", f["wrapper_us"], note=f"validation {fmt(f['validation_us'])} us")
        t.stat(f"{name}  jitted core", f["jitted_us"],
               note=f"first call {fmt(f['first_call_s'] * 1e3)} ms: {f['first_call']}")
    if "streams" in r:
        t.stat("stream generator  cceea.loop.streams.generator", r["streams"]["run_us"],
               note="the same numbers as numpy's, state words from numba")
        t.stat("stream generator  numpy default_rng(SeedSequence)", r["streams"]["numpy_us"])
    v = r["values"]
    t.note("values on this trajectory", f"G {v['G']:.3f}, D {v['D']:.3f}, D++ {v['D++']:.3f}")
    return t
