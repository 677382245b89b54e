"""The evaluation map: teams in, shaped rewards and selector feedback out, on one of three backends.

One generation's work is a list of teams. It is cut into one chunk per worker; a chunk is a plain tuple of
numpy arrays, integers and the selector's small read-only snapshot (never DEAP objects, pools or pymc
models), so it pickles fast under dill. Each team draws its randomness from
``SeedSequence(seed, spawn_key=(TEAM_STREAM, generation, team))``, so any chunking on any backend gives the
same numbers.

Backends: ``serial`` (in-process), ``multiprocess`` (a fork-context pool created after the numba kernels
are compiled in the parent), ``ray`` (``ray.util.multiprocessing.Pool`` on a local or existing cluster).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from cceea.shaping import SHAPING_MODES, partner_feedback
from domains.dynamics import play_teams
from domains.world import World

__all__ = ["TEAM_STREAM", "GenerationContext", "ChunkResult", "evaluate_chunk", "Evaluator", "WorkerCrashed",
           "team_rng"]

#: First spawn-key entry of per-team random streams (the other streams of a run are in cceea.ccea).
TEAM_STREAM = 5


class WorkerCrashed(RuntimeError):
    """An evaluation worker process died; the run stops instead of waiting for it."""


def team_rng(seed: int, generation: int, team: int) -> np.random.Generator:
    """The random generator of one team in one generation."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(TEAM_STREAM, generation, team)))


@dataclass
class GenerationContext:
    """What every team of one generation shares."""

    seed: int
    generation: int
    world: World
    hidden: int
    steps: int
    dmax: float
    shaping: str
    coupling: int
    proposer: Any = None  # a selector snapshot with sample_team(n, rng), for shaping "dpp"


@dataclass
class ChunkResult:
    team_ids: np.ndarray  # (T,)
    rewards: np.ndarray  # (T, N)
    g: np.ndarray  # (T,)
    successes: np.ndarray  # (N, K) summed over the chunk's teams
    trials: np.ndarray  # (N, K)
    stepping_stones: int  # rover evaluations whose reward was a stepping stone


def evaluate_chunk(task: tuple[GenerationContext, np.ndarray, np.ndarray]) -> ChunkResult:
    """Roll out and score the teams of one chunk: ``(context, team_ids (T,), genomes (T, N, G))``."""
    ctx, team_ids, genomes = task
    w = ctx.world
    n_teams, n_rovers = genomes.shape[0], genomes.shape[1]
    n_types = w.n_types
    mode = SHAPING_MODES[ctx.shaping]
    n_partners = ctx.coupling - 1 if (mode == 2 and ctx.coupling > 1) else 0
    partners = np.zeros((n_teams, n_rovers, n_partners), dtype=np.int64)
    if n_partners:
        # A proposer that ignores its generator (own-type copies) skips building one per team.
        fixed = not getattr(ctx.proposer, "uses_rng", True)
        for j in range(n_teams):
            rng = None if fixed else team_rng(ctx.seed, ctx.generation, int(team_ids[j]))
            partners[j] = ctx.proposer.sample_team(n_partners, rng)
    rewards = np.empty((n_teams, n_rovers))
    g = np.empty(n_teams)
    n_success = np.zeros((n_teams, n_rovers), dtype=np.int64)
    play_teams(np.ascontiguousarray(genomes), ctx.hidden, w.start, w.rover_types, w.poi_xy, w.poi_value,
               w.poi_radius, w.poi_need, ctx.steps, ctx.dmax, w.world_size, mode, partners, rewards, g, n_success)
    if n_partners:
        s, t = partner_feedback(partners.reshape(-1, n_partners), n_success.ravel(), n_types)
        successes = s.reshape(n_teams, n_rovers, n_types).sum(axis=0)
        trials = t.reshape(n_teams, n_rovers, n_types).sum(axis=0)
    else:
        successes = trials = np.zeros((n_rovers, n_types), dtype=np.int64)
    return ChunkResult(np.asarray(team_ids), rewards, g, successes, trials, int(np.count_nonzero(n_success)))


class Evaluator:
    """A map over chunks on the configured backend. Use as a context manager, or call :meth:`close`."""

    def __init__(self, backend: str = "serial", workers: int = 1, address: str | None = None):
        if backend not in ("serial", "multiprocess", "ray"):
            raise ValueError(f"parallel.backend: {backend!r} is not one of serial, multiprocess, ray")
        self.backend = backend
        self.workers = int(workers)
        self.address = address
        self._pool = None
        self._pids: set[int] = set()
        self._owns_ray = False  # a local Ray started here is shut down by close()

    @property
    def n_chunks(self) -> int:
        return 1 if self.backend == "serial" else self.workers

    def start(self) -> None:
        """Create the pool. Call after the kernels are compiled in this process (see :meth:`map`)."""
        if self.backend == "multiprocess" and self._pool is None:
            import multiprocess

            self._pool = multiprocess.get_context("fork").Pool(self.workers)
            self._pids = {p.pid for p in self._pool._pool}
        elif self.backend == "ray" and self._pool is None:
            try:
                import ray
                from ray.util.multiprocessing import Pool as RayPool
            except ImportError:
                raise RuntimeError("parallel.backend ray needs Ray: pip install -e '.[ray]'") from None
            address = self.address or os.environ.get("RAY_ADDRESS")
            if not ray.is_initialized():
                self._owns_ray = True
                if address:
                    ray.init(address=address, log_to_driver=False)
                else:
                    ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False)
            self._pool = RayPool(processes=self.workers)

    def map(self, fn, tasks: list) -> list:
        """``[fn(t) for t in tasks]``, in order, on the backend."""
        if self.backend == "serial":
            return [fn(t) for t in tasks]
        self.start()
        if self.backend == "ray":
            return list(self._pool.map(fn, tasks, chunksize=1))
        return self._map_pool(fn, tasks)

    def _map_pool(self, fn, tasks: list) -> list:
        result = self._pool.map_async(fn, tasks, chunksize=1)
        while not result.ready():
            result.wait(0.1)
            if result.ready():
                break
            procs = list(self._pool._pool)
            dead = [p for p in procs if p.exitcode is not None]
            if dead or {p.pid for p in procs} != self._pids:
                code = dead[0].exitcode if dead else "unknown"
                self._pool.terminate()
                self._pool = None
                raise WorkerCrashed(
                    f"an evaluation worker died (exit code {code}) during the generation; the run stopped. "
                    "Resume it with --resume once the cause (memory, a kill signal) is fixed.")
        return result.get()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            if self.backend == "multiprocess":
                self._pool.join()
            self._pool = None
        if self._owns_ray:
            import ray

            ray.shutdown()
            self._owns_ray = False

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def split_teams(n_teams: int, n_chunks: int) -> list[np.ndarray]:
    """Contiguous, nearly equal team-index chunks (empty chunks dropped)."""
    return [c for c in np.array_split(np.arange(n_teams), max(1, n_chunks)) if c.size]
