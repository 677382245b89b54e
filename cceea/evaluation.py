"""The evaluation map: teams in, shaped rewards and selector feedback out, on one of three backends.

One generation's work is a list of teams. It is cut into one chunk per worker; a chunk is a plain tuple of
numpy arrays, integers and the selector's small read-only snapshot (never DEAP objects, pools or pymc
models), so it pickles fast under dill. Each team draws its randomness from its own stream
(``cceea.streams.Stream.TEAM``, keyed by generation and team), so any chunking on any backend gives the
same numbers.

Backends: ``serial`` (in-process); ``multiprocess`` with ``workers`` processes evaluating: the parent
takes the first chunk while a fork-context pool of ``workers - 1`` processes, created after the numba
kernels are compiled in the parent, takes the others; ``ray`` (``ray.util.multiprocessing.Pool`` on a
local or existing cluster, every chunk remote).
"""

from __future__ import annotations

import os
import pickle
from dataclasses import dataclass
from typing import Any

import numpy as np

from cceea.shaping import partner_feedback
from cceea.streams import Stream, generator
from cfselectors import PartnerDraws
from domains.counterfactuals import CREDIT_RULES, play_teams_counterfactual
from domains.dynamics import play_teams
from domains.partners import draw_partner_samples, draw_partners
from domains.shapers import SHAPERS
from domains.world import World

__all__ = ["BACKENDS", "GenerationContext", "ChunkResult", "evaluate_chunk", "Evaluator", "WorkerCrashed", "team_rng"]


#: Evaluation backends (``parallel.backend``).
BACKENDS = ("serial", "multiprocess", "ray")


class WorkerCrashed(RuntimeError):
    """An evaluation worker process died; the run stops instead of waiting for it."""


def team_rng(seed: int, generation: int, team: int) -> np.random.Generator:
    """The random generator of one team in one generation (its counterfactual partners)."""
    return generator(seed, Stream.TEAM, generation, team)


@dataclass
class GenerationContext:
    """What every team of one generation shares."""

    seed: int
    generation: int
    world: World
    hidden: int
    shaping: str  # a name of domains.shapers.SHAPERS
    coupling: int
    proposer: Any = None  # a selector's read-only snapshot (domains.partners), for shapers that use partners
    # issue 13, Algorithm 1's variants (domains.counterfactuals); the defaults are today's Algorithm 1
    credit: str = "prefix"  # reward.credit
    samples: int = 1  # reward.samples
    record_draws: bool = False  # return the draws (for selectors with needs_draws)


@dataclass
class ChunkResult:
    team_ids: np.ndarray  # (T,)
    rewards: np.ndarray  # (T, N)
    g: np.ndarray  # (T,)
    successes: np.ndarray  # (N, K) summed over the chunk's teams
    trials: np.ndarray  # (N, K)
    stepping_stones: int  # rover evaluations whose reward was a stepping stone
    draws: PartnerDraws | None = None  # the draws behind successes and trials, when ctx.record_draws


def _uses_variant(ctx: GenerationContext) -> bool:
    """Whether Algorithm 1 runs in one of issue 13's variants (best, k draws, marginal credit)."""
    return bool(getattr(ctx.proposer, "exhaustive", False)) or ctx.samples != 1 or ctx.credit != "prefix"


def _evaluate_variant_chunk(ctx: GenerationContext, team_ids: np.ndarray, genomes: np.ndarray,
                            n_partners: int) -> ChunkResult:
    """:func:`evaluate_chunk` for Algorithm 1 with k draws per rover, marginal credit or the best search."""
    w = ctx.world
    n_teams, n_rovers = genomes.shape[0], genomes.shape[1]
    exhaustive = bool(getattr(ctx.proposer, "exhaustive", False))
    k = 1 if exhaustive else int(ctx.samples)
    if exhaustive:  # the kernel writes each rover's chosen draw here
        partners = np.zeros((n_teams, n_rovers, 1, n_partners), dtype=np.int64)
    else:
        partners = draw_partner_samples(ctx.proposer, n_partners, k, n_teams,
                                        lambda j: team_rng(ctx.seed, ctx.generation, int(team_ids[j])))
    rewards = np.empty((n_teams, n_rovers))
    g = np.empty(n_teams)
    kept = np.zeros((n_teams, n_rovers), dtype=np.int64)
    n_success = np.zeros((n_teams, n_rovers, k), dtype=np.int64)
    credited = np.zeros((n_teams, n_rovers, k, n_partners), dtype=np.uint8)
    play_teams_counterfactual(w.kernel_world(), np.ascontiguousarray(genomes), ctx.hidden, partners,
                              CREDIT_RULES[ctx.credit].code, exhaustive, rewards, g, kept, n_success, credited)
    draws = None
    if exhaustive:  # best learns nothing and reports no evidence
        successes = trials = np.zeros((n_rovers, w.n_types), dtype=np.int64)
    else:  # evaluations in team order, each team's k draws in order
        draws = PartnerDraws(partners.transpose(0, 2, 1, 3).reshape(n_teams * k, n_rovers, n_partners),
                             credited.transpose(0, 2, 1, 3).reshape(n_teams * k, n_rovers, n_partners).astype(bool))
        successes, trials = draws.counts(w.n_types)
    return ChunkResult(np.asarray(team_ids), rewards, g, successes, trials, int(np.count_nonzero(kept)),
                       draws if ctx.record_draws else None)


def evaluate_chunk(task: tuple[GenerationContext, np.ndarray, np.ndarray]) -> ChunkResult:
    """Roll out and score the teams of one chunk: ``(context, team_ids (T,), genomes (T, N, G))``."""
    ctx, team_ids, genomes = task
    w = ctx.world
    n_teams, n_rovers = genomes.shape[0], genomes.shape[1]
    n_types = w.n_types
    shaper = SHAPERS[ctx.shaping]
    n_partners = ctx.coupling - 1 if (shaper.uses_partners and ctx.coupling > 1) else 0
    if n_partners and _uses_variant(ctx):  # issue 13: best, reward.samples > 1, reward.credit marginal
        return _evaluate_variant_chunk(ctx, team_ids, genomes, n_partners)
    if n_partners:
        partners = draw_partners(ctx.proposer, n_partners, n_teams,
                                 lambda j: team_rng(ctx.seed, ctx.generation, int(team_ids[j])))
    else:
        partners = np.zeros((n_teams, n_rovers, 0), dtype=np.int64)
    rewards = np.empty((n_teams, n_rovers))
    g = np.empty(n_teams)
    n_success = np.zeros((n_teams, n_rovers), dtype=np.int64)
    play_teams(w.kernel_world(), np.ascontiguousarray(genomes), ctx.hidden, shaper.mode, partners, rewards, g,
               n_success)
    if n_partners:
        s, t = partner_feedback(partners.reshape(-1, n_partners), n_success.ravel(), n_types)
        successes = s.reshape(n_teams, n_rovers, n_types).sum(axis=0)
        trials = t.reshape(n_teams, n_rovers, n_types).sum(axis=0)
    else:
        successes = trials = np.zeros((n_rovers, n_types), dtype=np.int64)
    draws = None
    if n_partners and ctx.record_draws:
        draws = PartnerDraws(partners, np.arange(n_partners) < n_success[:, :, None])
    return ChunkResult(np.asarray(team_ids), rewards, g, successes, trials, int(np.count_nonzero(n_success)),
                       draws)


def _worker_loop(conn) -> None:
    """A forked evaluation worker: receive (function, task), send back ("ok", result) or ("error", exc)."""
    import dill

    while True:
        try:
            fn = dill.loads(conn.recv_bytes())
            task = conn.recv_bytes()
        except (EOFError, OSError):
            return  # the parent closed the pipe: shut down
        try:
            reply = ("ok", fn(pickle.loads(task)))
        except Exception as exc:  # sent back and raised in the parent
            reply = ("error", exc)
        try:
            blob = pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:
            blob = pickle.dumps(("error", RuntimeError(f"{type(exc).__name__}: {exc}")))
        conn.send_bytes(blob)


class ForkWorkers:
    """``n`` forked worker processes, each fed through its own pipe (the multiprocess package's fork context).

    Tasks travel as plain-pickle bytes written straight into each worker's pipe before the parent starts
    its own share: a pool's feeder thread would have to win the GIL first, and dill is several times
    slower than pickle on the megabytes of genomes a generation sends. A worker that dies is noticed
    within 0.1 s.
    """

    def __init__(self, n: int):
        import multiprocess

        ctx = multiprocess.get_context("fork")
        self.procs, self.conns = [], []
        for _ in range(n):
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_worker_loop, args=(child,), daemon=True)
            proc.start()
            child.close()
            self.procs.append(proc)
            self.conns.append(parent)

    def submit(self, fn, tasks: list) -> None:
        import dill

        fn_blob = dill.dumps(fn)
        for conn, task in zip(self.conns, tasks, strict=False):
            conn.send_bytes(fn_blob)
            conn.send_bytes(pickle.dumps(task, protocol=pickle.HIGHEST_PROTOCOL))

    def collect(self, n: int) -> list:
        out = []
        for conn, proc in zip(self.conns[:n], self.procs[:n], strict=True):
            while not conn.poll(0.1):
                if not proc.is_alive():
                    raise self._crashed(proc)
            try:
                kind, value = pickle.loads(conn.recv_bytes())
            except (EOFError, OSError):  # the worker died while the parent waited on its pipe
                raise self._crashed(proc) from None
            if kind == "error":
                raise value
            out.append(value)
        return out

    def _crashed(self, proc) -> WorkerCrashed:
        proc.join(timeout=1.0)
        code = proc.exitcode
        self.close()
        return WorkerCrashed(
            f"an evaluation worker died (exit code {code}) during the generation; the run stopped. "
            "Resume it with --resume once the cause (memory, a kill signal) is fixed.")

    def close(self) -> None:
        for conn in self.conns:
            conn.close()
        for proc in self.procs:
            proc.join(timeout=1.0)
            if proc.is_alive():
                proc.terminate()
        self.procs, self.conns = [], []


class Evaluator:
    """A map over chunks on the configured backend. Use as a context manager, or call :meth:`close`."""

    def __init__(self, backend: str = "serial", workers: int = 1, address: str | None = None):
        if backend not in BACKENDS:
            raise ValueError(f"parallel.backend: {backend!r} is not one of {', '.join(BACKENDS)}")
        self.backend = backend
        self.workers = int(workers)
        self.address = address
        self._pool = None
        self._owns_ray = False  # a local Ray started here is shut down by close()

    @property
    def n_chunks(self) -> int:
        return 1 if self.backend == "serial" else self.workers

    def start(self) -> None:
        """Start the workers. Call after the kernels are compiled in this process (see :meth:`map`)."""
        if self.backend == "multiprocess" and self._pool is None:
            if self.workers > 1:  # the parent evaluates one chunk itself; the workers take the others
                self._pool = ForkWorkers(self.workers - 1)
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
        if self._pool is None:
            return [fn(t) for t in tasks]
        out = []
        width = self.workers  # the parent plus its workers
        for lo in range(0, len(tasks), width):
            batch = tasks[lo:lo + width]
            self._pool.submit(fn, batch[1:])
            first = fn(batch[0])  # the parent's share, while the workers compute theirs
            out += [first] + self._pool.collect(len(batch) - 1)
        return out

    def close(self) -> None:
        if self._pool is not None:
            if self.backend == "multiprocess":
                self._pool.close()
            else:
                self._pool.terminate()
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
