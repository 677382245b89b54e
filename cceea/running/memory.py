"""The memory a config needs, estimated before anything is allocated, and the check against what the machine has.

``python -m cceea.run``, the sweep's validation (every expanded config) and ``python -m cceea.plan`` call
:func:`check_memory` after the config is resolved and before the first array is made: a size that cannot
fit (``learner.ga.pop_size: 1e9``, ``domain.steps: 1e9``, ``plan --restarts 1e9``) is one line naming the
key(s) and the estimate, not a ``MemoryError`` or numba's "Allocation failed" minutes later.

The estimate counts the arrays a run holds at its peak, all float64/int64 (8 bytes) unless noted:

- **genomes**: the learner's state and one generation's candidates (N, M, G), the mutation draws and the
  team genomes (T, N, G), where M is the learner's candidates per rover and T the generation's teams;
  CMA-ES adds a covariance, its eigenvectors, their product and the update's temporaries per rover
  (6 x N x G x G, measured);
- **experience** (exploring learners, ``pg``): T episodes of S steps of every rover's observation, hidden
  activations, means, actions, noise and rewards-to-go, held twice while chunks are joined;
- **scratch**: the reward kernels' distance table (S, P, N), the trajectory (S, N, 2), the partner draws
  (T, N, samples, partners, 9 bytes a slot with the flags) and the per-team outcomes;
- **test worlds**: ``evaluation.test_worlds`` worlds of 3N + (4 + K)P numbers and 800 bytes of Python
  and numpy overhead each (measured);
- **NUTS draws** (a selector with ``inference: nuts``): the trace of draws x chains posteriors (N, K),
  counted four times over for pymc's copies;
- **history**: one progress row (about 2 KB with its cached CSV line) and one posterior (N, K) per
  generation, kept for the checkpoint;
- **planner** (``plan`` only, in place of the learner's parts): its jitter table (restarts, P, P) with the
  normals it is drawn from, its local search's moves (iterations, 3) and its scratch.

A pool of workers (``parallel.backend`` multiprocess, or a local Ray) holds the genomes, experience and
scratch once more per worker (the parts name ``parallel.workers`` then). On the configs of ``runs/`` the
estimate is within a small factor of the growth of the process's traced allocations
(tests/test_hardening_cli.py).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

from cceea.running.config import ConfigError, make_domain, uses_partners

__all__ = ["MemoryPart", "memory_parts", "available_memory", "check_memory", "format_bytes"]

_F8 = 8  # bytes of a float64 or an int64
_WORLD_OVERHEAD = 800  # bytes of a World's dataclass and six numpy array headers (measured: ~720)
_HISTORY_ROW = 2048  # bytes of one progress row dict and its cached progress.csv line (measured: ~1.5 KB)


@dataclass(frozen=True)
class MemoryPart:
    """One kind of array a config allocates: what it is, the keys that size it and its bytes."""

    what: str
    keys: tuple[str, ...]
    nbytes: int


def _candidates(cfg: dict, n_genes: int) -> tuple[int, str | None]:
    """M, the learner's candidates per rover, and the option that sets it (as the learners compute it)."""
    name = cfg["learner"]["name"]
    options = cfg["learner"].get(name, {})
    if "pop_size" in options:  # the GA: its parents and one offspring each
        return 2 * int(options["pop_size"]), f"learner.{name}.pop_size"
    if "episodes_per_update" in options:
        return int(options["episodes_per_update"]), f"learner.{name}.episodes_per_update"
    if "popsize" in options:
        size = options["popsize"]
        if size == "auto":  # snes and cma
            from cceea.learners.es import auto_popsize

            size = auto_popsize(n_genes)
        return int(size), f"learner.{name}.popsize"
    return 1, None


def memory_parts(cfg: dict, planner: dict[str, Any] | None = None) -> list[MemoryPart]:
    """The arrays a resolved config allocates at its peak, by kind (module docstring); ``planner`` (the
    options of :func:`domains.rover.planner.plan_trajectories`) adds the planner's and drops the learner's."""
    from cceea.learners import LEARNERS
    from cceea.loop.teams import Teams
    from domains.rover import PLAN_DEFAULTS

    d = cfg["domain"]
    n, p, k, s = int(d["rovers"]), int(d["pois"]), int(d["types"]), int(d["steps"])
    worlds = int(cfg["evaluation"]["test_worlds"])
    world_part = MemoryPart("test worlds", ("evaluation.test_worlds", "domain.pois", "domain.rovers"),
                            worlds * (_WORLD_OVERHEAD + _F8 * (3 * n + (4 + k) * p)))
    distance = _F8 * (s * p * n + p * s + 2 * s * n)  # the reward kernels' tables and one trajectory
    if planner is not None:
        restarts = int(planner.get("restarts", PLAN_DEFAULTS["restarts"]))
        iterations = int(planner.get("iterations", PLAN_DEFAULTS["iterations"]))
        # the jitters (restarts, P, P) with their normals, the local search's moves (iterations, 3) as drawn
        jitter = MemoryPart("planner jitters", ("--restarts", "domain.pois"), _F8 * (2 * restarts * p * p + 8 * n * p))
        moves = MemoryPart("planner moves", ("--iterations",), _F8 * 3 * 3 * iterations)
        return [world_part, MemoryPart("scratch", ("domain.steps", "domain.pois", "domain.rovers"), distance),
                jitter, moves]

    hidden = int(cfg["policy"]["hidden"])
    domain = make_domain(cfg)
    g = domain.genome_length
    m, size_key = _candidates(cfg, g)
    explores = LEARNERS[cfg["learner"]["name"]].explores
    c = cfg["ccea"]
    teams = Teams("aligned", 1) if explores else Teams(c["team_formation"], int(c["teams_per_individual"]))
    t = teams.n_teams(n, m, True)
    size_keys = tuple(x for x in (size_key, "domain.rovers") if x)
    genomes = _F8 * g * n * (3 * m + t)
    if cfg["learner"]["name"] == "cma":
        genomes += _F8 * 6 * n * g * g
    parts = [MemoryPart("genomes", (*size_keys, "ccea.teams_per_individual", "policy.hidden", "domain.types"),
                        genomes)]
    if explores:  # obs, activations, means, actions, noise, to-go; joined from chunks (x2)
        per_step = domain.n_inputs + hidden + 2 + 2 + 2 + 1
        parts.append(MemoryPart("experience", (*size_keys, "domain.steps"), 2 * _F8 * t * s * n * per_step))
    samples = int(cfg["reward"]["samples"])
    partners = max(int(d["coupling"]) - 1, 1)
    draws = t * n * (samples * partners * (_F8 + 1) + samples * _F8 + 3 * _F8)
    parts.append(MemoryPart("scratch", ("domain.steps", "domain.pois", "domain.rovers", "reward.samples"),
                            distance + draws))
    par = cfg["parallel"]
    local_pool = par["backend"] == "multiprocess" or (par["backend"] == "ray" and not par.get("address"))
    if local_pool and int(par["workers"]) > 1:  # each worker regenerates the candidates and plays its share
        copies = 1 + int(par["workers"])
        parts = [MemoryPart(x.what, (*x.keys, "parallel.workers"), copies * x.nbytes) for x in parts]
    selector = cfg["reward"]["selector"]
    nuts = cfg["reward"].get(selector) if uses_partners(cfg) else None
    if isinstance(nuts, dict) and nuts.get("inference") == "nuts":  # the trace of every chain's draws of p (N, K)
        parts.append(MemoryPart("NUTS draws", (f"reward.{selector}.draws", f"reward.{selector}.chains"),
                                4 * _F8 * int(nuts["draws"]) * int(nuts["chains"]) * n * k))
    parts.append(world_part)
    parts.append(MemoryPart("history", ("generations",), int(cfg["generations"]) * (_HISTORY_ROW + _F8 * n * k)))
    return parts


def available_memory() -> int | None:
    """Bytes of memory this process may still allocate: Linux's ``MemAvailable`` (or the free pages, where
    there is no /proc), capped by a cgroup v2 limit; None when neither can be read."""
    free = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    free = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if free is None:
        try:
            free = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (AttributeError, ValueError, OSError):
            try:
                free = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
            except (AttributeError, ValueError, OSError):
                free = None
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            limit = f.read().strip()
        with open("/sys/fs/cgroup/memory.current") as f:
            used = int(f.read().strip())
        if limit != "max":
            room = max(int(limit) - used, 0)
            free = room if free is None else min(free, room)
    except (OSError, ValueError):
        pass
    return free


def format_bytes(n: float) -> str:
    """``n`` bytes as a short figure with a binary unit (``1.5 GiB``)."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} PiB"  # pragma: no cover - the loop returns


def check_memory(cfg: dict, planner: dict[str, Any] | None = None, available: int | None = None,
                 prefix: str = "") -> None:
    """ConfigError, one line naming the largest part's keys and the estimate, when the arrays of the resolved
    config (:func:`memory_parts`) exceed ``available`` bytes (default: :func:`available_memory`; no check
    when that cannot be read)."""
    parts = memory_parts(cfg, planner)
    total = sum(x.nbytes for x in parts)
    room = available_memory() if available is None else available
    if room is None or total <= room:
        return
    from cceea.running.config import flatten
    from domains.rover import PLAN_DEFAULTS

    flat = flatten(cfg)
    if planner is not None:
        flat.update({f"--{k}": planner.get(k, PLAN_DEFAULTS[k]) for k in ("restarts", "iterations")})
    largest = max(parts, key=lambda x: x.nbytes)
    named = ", ".join(f"{key}={flat[key]}" if key in flat else key
                      for key in largest.keys)
    raise ConfigError(f"{prefix}memory: this config needs about {format_bytes(total)} ({largest.what} "
                      f"{format_bytes(largest.nbytes)}, sized by {named}) but this machine has "
                      f"{format_bytes(room)} available; lower one of these")

