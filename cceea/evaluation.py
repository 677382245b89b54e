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

A generation (:meth:`Evaluator.map_generation`, called by ``Coevolution.step``): fork workers keep the
parents-and-offspring of the last generation they evaluated, so each generation they receive only the
survivor indices, the world and the selector's snapshot (kilobytes, not the megabytes of genomes) and
breed the generation themselves (:class:`Breeding`: mutation and team formation are pure functions of the
seed, the generation and the parents) while the parent breeds and scores its own share. The first
generation, a resumed run, or populations replaced from outside get the full parents once. Ray workers
get the parents every generation.
"""

from __future__ import annotations

import dataclasses
import os
import pickle
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from cceea.operators import TEAM_FORMATIONS, mutate
from cceea.shaping import partner_feedback
from cceea.streams import Stream, generator
from cfselectors import PartnerDraws
from domains.counterfactuals import CREDIT_RULES, play_teams_counterfactual
from domains.dynamics import play_teams
from domains.partners import draw_partner_samples, draw_partners
from domains.rover import MODE_STEPPING_STONE_WHILE_G_ZERO
from domains.shapers import SHAPERS
from domains.world import World

__all__ = ["BACKENDS", "GenerationContext", "ChunkResult", "Breeding", "ShareTask", "evaluate_chunk", "evaluate_share",
           "team_genomes", "Evaluator", "WorkerCrashed", "team_rng", "split_teams"]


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
    stepping_stones: str = "always"  # reward.stepping_stones (domains.shapers.STEPPING_STONE_RULES)
    record_draws: bool = False  # return the draws (for selectors with needs_draws)

    @property
    def while_g_zero(self) -> bool:
        """Whether stepping stones are paid only in teams whose G is zero (``stepping_stones: while_g_zero``)."""
        return self.stepping_stones == "while_g_zero"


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


def _teams_that_tried(ctx: GenerationContext, g: np.ndarray) -> slice | np.ndarray:
    """Index of the teams whose partner draws Algorithm 1 tried: all (a slice, so no copy), or with
    ``stepping_stones: while_g_zero`` those whose G is zero (a team that scored paid D and tested no draw, so
    its draws are no evidence for a selector)."""
    return np.flatnonzero(g <= 0.0) if ctx.while_g_zero else slice(None)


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
                              CREDIT_RULES[ctx.credit].code, exhaustive, ctx.while_g_zero, rewards, g, kept,
                              n_success, credited)
    draws = None
    if exhaustive:  # best learns nothing and reports no evidence
        successes = trials = np.zeros((n_rovers, w.n_types), dtype=np.int64)
    else:  # evaluations in team order, each team's k draws in order
        tried = _teams_that_tried(ctx, g)
        t_partners, t_credited = partners[tried], credited[tried]
        n_tried = t_partners.shape[0]
        draws = PartnerDraws(t_partners.transpose(0, 2, 1, 3).reshape(n_tried * k, n_rovers, n_partners),
                             t_credited.transpose(0, 2, 1, 3).reshape(n_tried * k, n_rovers, n_partners).astype(bool))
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
    mode = MODE_STEPPING_STONE_WHILE_G_ZERO if n_partners and ctx.while_g_zero else shaper.mode
    play_teams(w.kernel_world(), np.ascontiguousarray(genomes), ctx.hidden, mode, partners, rewards, g, n_success)
    draws = None
    if n_partners:
        tried = _teams_that_tried(ctx, g)
        t_partners, t_success = partners[tried], n_success[tried]
        s, t = partner_feedback(t_partners.reshape(-1, n_partners), t_success.ravel(), n_types)
        successes = s.reshape(-1, n_rovers, n_types).sum(axis=0)
        trials = t.reshape(-1, n_rovers, n_types).sum(axis=0)
        if ctx.record_draws:
            draws = PartnerDraws(t_partners, np.arange(n_partners) < t_success[:, :, None])
    else:
        successes = trials = np.zeros((n_rovers, n_types), dtype=np.int64)
    return ChunkResult(np.asarray(team_ids), rewards, g, successes, trials, int(np.count_nonzero(n_success)),
                       draws)


@dataclass(frozen=True)
class Breeding:
    """How one generation's parents become its parents-and-offspring and its teams.

    A pure function of the parents, the seed and the generation index (the ``EVOLVE`` stream), so a worker
    that keeps the previous generation's populations can breed the next one itself, bit-identically to
    the parent, from the survivor indices alone.
    """

    seed: int
    mutation_sigma: float
    mutation_rate: float
    team_formation: str  # a name of cceea.operators.TEAM_FORMATIONS
    teams_per_individual: int

    def rng(self, generation: int) -> np.random.Generator:
        """The generation's variation, team-formation and selection generator (in that order of use)."""
        return generator(self.seed, Stream.EVOLVE, generation)

    def vary(self, parents: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Parents and one mutated offspring per parent: (N, 2 * pop_size, G)."""
        offspring = mutate(parents, rng, self.mutation_sigma, self.mutation_rate)
        return np.concatenate([parents, offspring], axis=1)

    @property
    def uses_champions(self) -> bool:
        """Whether the team formation also forms teams with the previous generation's champions."""
        return TEAM_FORMATIONS[self.team_formation].champion_teams > 0

    def n_teams(self, n_rovers: int, size: int, with_champions: bool) -> int:
        """How many teams :meth:`form_teams` forms."""
        return TEAM_FORMATIONS[self.team_formation].n_teams(n_rovers, size, self.teams_per_individual, with_champions)

    def form_teams(self, n_rovers: int, size: int, rng: np.random.Generator, with_champions: bool = False
                   ) -> np.ndarray:
        """``members`` (T, N): index in population r of team t's rover r; index ``size`` is population r's
        previous champion, when ``with_champions`` (see :meth:`pool`)."""
        return TEAM_FORMATIONS[self.team_formation].form(n_rovers, size, self.teams_per_individual, rng,
                                                         champion_slot=size if with_champions else None)

    @staticmethod
    def pool(combined: np.ndarray, champions: np.ndarray | None) -> np.ndarray:
        """The genomes team members index: parents and offspring, then the previous champions if any."""
        return combined if champions is None else np.concatenate([combined, champions[:, None, :]], axis=1)


def team_genomes(combined: np.ndarray, members: np.ndarray, team_ids: np.ndarray) -> np.ndarray:
    """Genomes (T, N, G) of the teams ``team_ids`` (a contiguous range) from (N, M, G) and members (T_all, N)."""
    lo, hi = int(team_ids[0]), int(team_ids[-1]) + 1
    return combined[np.arange(combined.shape[0])[None, :], members[lo:hi]]


@dataclass
class ShareTask:
    """One worker's share of a generation when workers keep their populations between generations.

    Exactly one of ``parents`` (the full (N, pop_size, G) parents: the first generation a worker sees of
    this run, or after the run's populations were replaced) and ``survivors`` ((N, pop_size) indices into
    the parents-and-offspring the worker kept from ``generation - 1``) is set, by :meth:`Evaluator.map_generation`.
    """

    key: str  # identifies the run (one Coevolution object) whose populations are kept
    generation: int
    breeding: Breeding
    ctx: GenerationContext
    team_ids: np.ndarray
    parents: np.ndarray | None = None
    survivors: np.ndarray | None = None
    champions: np.ndarray | None = None  # (N, G) the previous champions, for formations that use them


# What this worker process keeps of one run between generations (only ever one run: bounded memory).
_KEPT: dict[str, Any] = {}


def evaluate_share(task: ShareTask) -> ChunkResult:
    """In a worker: breed the generation from what it keeps (or the parents sent), keep it, score the share."""
    if task.parents is not None:
        parents = task.parents
    else:
        if _KEPT.get("key") != task.key or _KEPT.get("generation") != task.generation - 1:
            raise RuntimeError(f"worker holds no populations of generation {task.generation - 1} of this run")
        kept = _KEPT["combined"]
        parents = kept[np.arange(kept.shape[0])[:, None], task.survivors]
    rng = task.breeding.rng(task.generation)
    combined = task.breeding.vary(parents, rng)
    members = task.breeding.form_teams(combined.shape[0], combined.shape[1], rng, task.champions is not None)
    _KEPT.clear()
    _KEPT.update(key=task.key, generation=task.generation, combined=combined)
    pool = task.breeding.pool(combined, task.champions)
    return evaluate_chunk((task.ctx, task.team_ids, team_genomes(pool, members, task.team_ids)))


# Linux's prctl(PR_SET_PDEATHSIG): the kernel signals the worker when the thread that forked it ends.
_PR_SET_PDEATHSIG = 1
#: Seconds ``ForkWorkers.close`` waits, for all workers together, before killing those still running.
SHUTDOWN_GRACE_S = 0.25


def _set_parent_death_signal() -> None:
    """Ask the kernel to SIGKILL this process when its parent dies (Linux; elsewhere a no-op)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # no libc prctl: the closed pipe and the parent check still apply
        pass


def _worker_main(conn, parent_pid: int, inherited: list, death_signal: bool) -> None:
    """Entry point of a forked worker: detach from everything of the parent's but its own pipe, then serve.

    Never returns normally and never prints a traceback: the process ends with ``os._exit``.
    """
    code = 0
    try:
        # Ctrl-C reaches the whole process group; the parent handles it and closes the pipes, which ends us.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        for other in inherited:  # the parent's ends of every pipe: held here, they would hide its death
            other.close()
        if death_signal:
            _set_parent_death_signal()
        if os.getppid() != parent_pid:  # the parent died before the death signal was armed
            os._exit(0)
        _worker_loop(conn)
    except BaseException:  # a broken pipe or a signal while the parent goes away: leave quietly
        code = 1
    finally:
        os._exit(code)


def _worker_loop(conn) -> None:
    """A forked evaluation worker: receive (function or b"", task), send back ("ok", result) or ("error", exc).

    One message per task: the function (dill bytes) comes along only when it differs from the last one.
    """
    import dill

    fn = None
    while True:
        try:
            fn_blob, task = pickle.loads(conn.recv_bytes())
        except (EOFError, OSError):
            return  # the parent closed the pipe (or died): shut down
        try:
            if fn_blob:
                fn = dill.loads(fn_blob)
            reply = ("ok", fn(pickle.loads(task)))
        except Exception as exc:  # sent back and raised in the parent
            reply = ("error", exc)
        try:
            blob = pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:
            blob = pickle.dumps(("error", RuntimeError(f"{type(exc).__name__}: {exc}")))
        try:
            conn.send_bytes(blob)
        except OSError:
            return  # the parent is gone


def _describe_exit(code: int | None) -> str:
    if code is None:
        return "exit code unknown"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


class ForkWorkers:
    """``n`` forked worker processes, each fed through its own pipe (the multiprocess package's fork context).

    Tasks travel as plain-pickle bytes written straight into each worker's pipe before the parent starts
    its own share: a pool's feeder thread would have to win the GIL first, and dill is several times
    slower than pickle on arrays.

    Faults. Each worker holds only its own end of its own pipe, so the parent's death (however it dies)
    closes the pipe and ends an idle worker; on Linux the kernel also SIGKILLs a busy one
    (``PR_SET_PDEATHSIG``). Workers ignore SIGINT: a Ctrl-C to the process group interrupts the parent, whose
    shutdown then ends them without a traceback. A worker's death is seen at once through its pipe and its
    process sentinel, waited on together, and raises :class:`WorkerCrashed`, also when it happens while the
    parent is writing a task. :meth:`close` takes at most about ``SHUTDOWN_GRACE_S`` whatever the number of
    workers.
    """

    def __init__(self, n: int):
        import multiprocess

        ctx = multiprocess.get_context("fork")
        self.procs, self.conns = [], []
        self.bytes_sent = 0  # task bytes written to the workers so far (the benchmark reports it)
        self._last_fn: list[bytes | None] = [None] * n  # the function each worker last received
        parent_pid = os.getpid()
        # The death signal fires when the forking *thread* ends, so it is armed only when forking from the
        # main thread; there SIGINT also stays blocked across each fork until the child has chosen to
        # ignore it, so a Ctrl-C never catches a child before that.
        main = threading.current_thread() is threading.main_thread()
        try:
            for _ in range(n):
                parent, child = ctx.Pipe()
                proc = ctx.Process(target=_worker_main, args=(child, parent_pid, [*self.conns, parent], main),
                                   daemon=True)
                if main:
                    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
                try:
                    proc.start()
                    self.procs.append(proc)
                    self.conns.append(parent)
                    child.close()
                finally:
                    if main:
                        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        except BaseException:
            self.close()
            raise

    def submit(self, fn, tasks: list) -> None:
        """Send ``fn`` and one task to each of the first ``len(tasks)`` workers."""
        import dill

        fn_blob = dill.dumps(fn)
        for i, (conn, proc, task) in enumerate(zip(self.conns, self.procs, tasks, strict=False)):
            # One write per task (each write wakes the worker): the function only when it changed.
            header = b"" if self._last_fn[i] == fn_blob else fn_blob
            blob = pickle.dumps((header, pickle.dumps(task, protocol=pickle.HIGHEST_PROTOCOL)),
                                protocol=pickle.HIGHEST_PROTOCOL)
            self.bytes_sent += len(blob)
            self._last_fn[i] = None  # unknown until the write succeeds
            try:
                conn.send_bytes(blob)
            except OSError:  # BrokenPipeError, ConnectionResetError: the worker is gone
                raise self._crashed(proc) from None
            self._last_fn[i] = fn_blob

    def collect(self, n: int) -> list:
        """The replies of the first ``n`` workers, in order; raises :class:`WorkerCrashed` if one dies."""
        from multiprocess.connection import wait

        replies: dict[int, Any] = {}
        pending = {conn: i for i, conn in enumerate(self.conns[:n])}
        sentinels = {self.procs[i].sentinel: i for i in range(n)}
        while pending:
            ready = wait([*pending, *(s for s, i in sentinels.items() if self.conns[i] in pending)])
            for obj in ready:
                if obj in pending:
                    i = pending[obj]
                    try:
                        replies[i] = pickle.loads(obj.recv_bytes())
                    except (EOFError, OSError):  # the worker died while the parent waited on its pipe
                        raise self._crashed(self.procs[i]) from None
                    del pending[obj]
            for obj in ready:
                i = sentinels.get(obj)
                if i is not None and self.conns[i] in pending and not self.conns[i].poll(0):
                    raise self._crashed(self.procs[i])  # exited without a reply
        for i in range(n):
            if replies[i][0] == "error":
                self._last_fn[i] = None  # it may have failed to load the function: send it again next time
        out = []
        for i in range(n):
            kind, value = replies[i]
            if kind == "error":
                raise value
            out.append(value)
        return out

    def _crashed(self, proc) -> WorkerCrashed:
        proc.join(timeout=SHUTDOWN_GRACE_S)
        how = _describe_exit(proc.exitcode)
        self.close()
        return WorkerCrashed(
            f"an evaluation worker died ({how}) during the generation; the run stopped. "
            "Resume it with --resume once the cause (memory, a kill signal) is fixed.")

    def close(self) -> None:
        """Stop every worker: close the pipes, wait ``SHUTDOWN_GRACE_S`` for all together, kill the rest."""
        for conn in self.conns:
            conn.close()
        deadline = time.monotonic() + SHUTDOWN_GRACE_S
        for proc in self.procs:
            proc.join(timeout=max(0.0, deadline - time.monotonic()))
        for proc in self.procs:
            if proc.is_alive():
                proc.kill()  # busy on an abandoned generation: its result is not wanted
        for proc in self.procs:
            proc.join(timeout=1.0)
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
        self._held: list[tuple[str, int] | None] = []  # per fork worker: (run key, generation) it keeps
        self._bytes_closed = 0  # bytes_sent of pools already closed

    @property
    def bytes_sent(self) -> int:
        """Task bytes written to fork workers so far (0 for the other backends)."""
        return getattr(self._pool, "bytes_sent", 0) + self._bytes_closed

    @property
    def n_chunks(self) -> int:
        return 1 if self.backend == "serial" else self.workers

    def start(self) -> None:
        """Start the workers. Call after the kernels are compiled in this process (see :meth:`map`)."""
        if self.backend == "multiprocess" and self._pool is None:
            if self.workers > 1:  # the parent evaluates one chunk itself; the workers take the others
                self._pool = ForkWorkers(self.workers - 1)
                self._held = [None] * (self.workers - 1)
        elif self.backend == "ray" and self._pool is None:
            try:
                from ray.util.multiprocessing import Pool as RayPool
            except ImportError:
                raise RuntimeError("parallel.backend ray needs Ray: pip install -e '.[ray]'") from None
            from cceea.ray_support import init_ray  # the address checked, waited for; a local Ray watched

            self._owns_ray = init_ray(self.address, self.workers) or self._owns_ray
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

    def map_generation(self, tasks: list[ShareTask], parents: np.ndarray, survivors: tuple[str, int, np.ndarray] | None,
                       breed: Callable[[], tuple[np.ndarray, np.ndarray]]) -> list[ChunkResult]:
        """Score one generation's shares (``tasks``, one per chunk, in team order) on the backend.

        ``parents`` are the generation's parents; ``survivors`` ``(key, generation - 1, indices)`` says how
        they were selected from the previous generation's parents-and-offspring, when they were (None after
        a resume or a replacement of the populations). ``breed()`` makes ``(pool, members)`` in this
        process. Fork workers keep their last generation, so they receive only the survivor indices, the
        world and the selector's snapshot, and breed their share themselves while this process breeds and
        scores the first share; Ray workers receive the parents every generation.
        """
        if self.backend != "serial":
            self.start()
        if self.backend == "ray":
            pending = self._pool.map_async(evaluate_share, [_with_parents(t, parents) for t in tasks], chunksize=1)
            breed()
            return list(pending.get())
        if self._pool is None:
            pool, members = breed()
            return [evaluate_chunk((t.ctx, t.team_ids, team_genomes(pool, members, t.team_ids))) for t in tasks]
        remote = tasks[1:]
        sent = []
        for i, t in enumerate(remote):
            if survivors is not None and self._held[i] == (survivors[0], survivors[1]) == (t.key, t.generation - 1):
                sent.append(dataclasses.replace(t, survivors=survivors[2]))
            else:
                sent.append(_with_parents(t, parents))
        self._held = [None] * len(self._held)  # unknown until the replies are in
        self._pool.submit(evaluate_share, sent)
        pool, members = breed()  # while the workers breed and score theirs
        first = tasks[0]
        out = [evaluate_chunk((first.ctx, first.team_ids, team_genomes(pool, members, first.team_ids)))]
        out += self._pool.collect(len(sent))
        for i, t in enumerate(sent):
            self._held[i] = (t.key, t.generation)
        return out

    def close(self) -> None:
        if self._pool is not None:
            if self.backend == "multiprocess":
                self._bytes_closed += self._pool.bytes_sent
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


def _with_parents(task: ShareTask, parents: np.ndarray) -> ShareTask:
    return dataclasses.replace(task, parents=parents)


def split_teams(n_teams: int, n_chunks: int) -> list[np.ndarray]:
    """Contiguous, nearly equal team-index chunks (empty chunks dropped)."""
    return [c for c in np.array_split(np.arange(n_teams), max(1, n_chunks)) if c.size]
