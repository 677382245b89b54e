"""Process management of the evaluation map: the backends that carry its chunks to workers.

Backends (``parallel.backend``, :data:`BACKENDS`): ``serial`` (in-process); ``multiprocess`` with
``workers`` processes evaluating: the parent takes the first chunk while ``workers - 1`` forked worker
processes (:class:`ForkWorkers`, created after the numba kernels are compiled in the parent) take the
others; ``ray`` (``ray.util.multiprocessing.Pool`` on a local or existing cluster, every chunk remote).

A generation (:meth:`Evaluator.map_generation`, called by ``Coevolution.step``): fork workers hold the
candidates of the last generation they evaluated, so each generation they receive only the learner's small
share (the GA's survivor indices), the world and the selector's snapshot (kilobytes, not the megabytes of
genomes), and regenerate their share of the generation themselves (:class:`cceea.loop.evaluation.WorkerState`)
while the parent does the same for its own. A worker that does not hold what the share builds on (the first
generation, a resumed run, populations replaced from outside) gets the learner's self-contained share; so
do Ray workers, every generation.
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
from typing import Any

import numpy as np

from cceea.learners.base import LearnerShare
from cceea.loop.evaluation import ChunkResult, ChunkTask, WorkerState, evaluate_chunk, evaluate_share, team_genomes
from cceea.loop.teams import Bred
from cceea.running.config import BACKENDS

__all__ = ["BACKENDS", "Evaluator", "ForkWorkers", "WorkerCrashed", "SHUTDOWN_GRACE_S"]


class WorkerCrashed(RuntimeError):
    """An evaluation worker process died; the run stops instead of waiting for it."""


# The kinds of task a fork worker takes: a function applied to a task, or a share its WorkerState evaluates.
_CALL, _SHARE = "call", "share"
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
    """A forked evaluation worker: receive (kind, function or b"", task), send back ("ok", result) or
    ("error", exc).

    ``kind`` "call": apply the function (dill bytes, which come along only when they differ from the last
    ones) to the task. ``kind`` "share": evaluate a :class:`~cceea.loop.evaluation.ChunkTask` with this worker's
    :class:`~cceea.loop.evaluation.WorkerState`, which lives as long as the worker, and once the reply is sent,
    draw ahead what the next share will draw first.
    """
    import dill

    fn = None
    state = WorkerState()
    while True:
        try:
            kind, fn_blob, task = pickle.loads(conn.recv_bytes())
        except (EOFError, OSError):
            return  # the parent closed the pipe (or died): shut down
        try:
            if fn_blob:
                fn = dill.loads(fn_blob)
            reply = ("ok", state.evaluate(pickle.loads(task)) if kind == _SHARE else fn(pickle.loads(task)))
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
        if kind == _SHARE and reply[0] == "ok":
            try:
                state.work_ahead()  # idle until the parent's next task: draw what that task will draw first
            except Exception:  # an optimisation only: the next task then draws for itself
                state.ahead = None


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

        self._send(_CALL, dill.dumps(fn), tasks)

    def submit_chunks(self, tasks: list[ChunkTask]) -> None:
        """Send one share task to each of the first ``len(tasks)`` workers, for its WorkerState."""
        self._send(_SHARE, None, tasks)

    def _send(self, kind: str, fn_blob: bytes | None, tasks: list) -> None:
        for i, (conn, proc, task) in enumerate(zip(self.conns, self.procs, tasks, strict=False)):
            # One write per task (each write wakes the worker): the function only when it changed.
            header = b"" if fn_blob is None or self._last_fn[i] == fn_blob else fn_blob
            blob = pickle.dumps((kind, header, pickle.dumps(task, protocol=pickle.HIGHEST_PROTOCOL)),
                                protocol=pickle.HIGHEST_PROTOCOL)
            self.bytes_sent += len(blob)
            last, self._last_fn[i] = self._last_fn[i], None  # unknown until the write succeeds
            try:
                conn.send_bytes(blob)
            except OSError:  # BrokenPipeError, ConnectionResetError: the worker is gone
                raise self._crashed(proc) from None
            self._last_fn[i] = last if fn_blob is None else fn_blob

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
        self._processes = None  # ForkWorkers or a Ray pool, once started
        self._owns_ray = False  # a local Ray started here is shut down by close()
        self._held: list[tuple[str, int] | None] = []  # per fork worker: (run key, generation) it keeps
        self._bytes_closed = 0  # bytes_sent of pools already closed
        self.first_fraction: float | None = None  # fork pool: the parent's share of the teams (see _rebalance)

    @property
    def bytes_sent(self) -> int:
        """Task bytes written to fork workers so far (0 for the other backends)."""
        return getattr(self._processes, "bytes_sent", 0) + self._bytes_closed

    @property
    def n_chunks(self) -> int:
        return 1 if self.backend == "serial" else self.workers

    def start(self) -> None:
        """Start the workers. Call after the kernels are compiled in this process (see :meth:`map`)."""
        if self.backend == "multiprocess" and self._processes is None:
            if self.workers > 1:  # the parent evaluates one chunk itself; the workers take the others
                self._processes = ForkWorkers(self.workers - 1)
                self._held = [None] * (self.workers - 1)
        elif self.backend == "ray" and self._processes is None:
            try:
                from ray.util.multiprocessing import Pool as RayPool
            except ImportError:
                raise RuntimeError("parallel.backend ray needs Ray: pip install -e '.[ray]'") from None
            from cceea.loop.ray_pool import init_ray  # the address checked, waited for; a local Ray watched

            self._owns_ray = init_ray(self.address, self.workers) or self._owns_ray
            self._processes = RayPool(processes=self.workers)

    def map(self, fn, tasks: list) -> list:
        """``[fn(t) for t in tasks]``, in order, on the backend."""
        if self.backend == "serial":
            return [fn(t) for t in tasks]
        self.start()
        if self.backend == "ray":
            return list(self._processes.map(fn, tasks, chunksize=1))
        if self._processes is None:
            return [fn(t) for t in tasks]
        out = []
        width = self.workers  # the parent plus its workers
        for lo in range(0, len(tasks), width):
            batch = tasks[lo:lo + width]
            self._processes.submit(fn, batch[1:])
            first = fn(batch[0])  # the parent's share, while the workers compute theirs
            out += [first] + self._processes.collect(len(batch) - 1)
        return out

    def map_generation(self, tasks: list[ChunkTask], full_share: Callable[[], LearnerShare],
                       breed: Callable[[], Bred]) -> tuple[list[ChunkResult], Bred]:
        """Score one generation's shares (``tasks``, one per chunk, in team order) on the backend; returns
        the chunks' results and what ``breed()`` made in this process.

        Each task carries the learner's share for the next candidates; a worker that does not hold the
        candidates it builds on (``share.requires``) gets ``full_share()`` instead. Fork workers hold their
        last generation's candidates and regenerate their share while this process breeds and scores the
        first share; Ray workers always get the full share.
        """
        if self.backend != "serial":
            self.start()
        if self.backend == "ray":
            full = full_share()
            pending = self._processes.map_async(evaluate_share, [dataclasses.replace(t, share=full) for t in tasks],
                                                chunksize=1)
            bred = breed()
            return list(pending.get()), bred
        if self._processes is None:
            bred = breed()
            return [_evaluate_bred(t, bred) for t in tasks], bred
        tasks = self._balanced(tasks)
        sent, full = [], None
        for i, t in enumerate(tasks[1:]):
            if t.share.requires is not None and self._held[i] != (t.key, t.share.requires):
                full = full_share() if full is None else full
                t = dataclasses.replace(t, share=full)
            sent.append(t)
        self._held = [None] * len(self._held)  # unknown until the replies are in
        self._processes.submit_chunks(sent)
        t0 = time.perf_counter()
        bred = breed()  # while the workers regenerate and score theirs
        first = _evaluate_bred(tasks[0], bred)
        parent_s = time.perf_counter() - t0
        out = [first] + self._processes.collect(len(sent))
        for i, t in enumerate(sent):
            self._held[i] = (t.key, t.generation)
        self._rebalance(parent_s, out)
        return out, bred

    def _balanced(self, tasks: list[ChunkTask]) -> list[ChunkTask]:
        """``tasks`` with their teams re-cut: the first (this process's) ``first_fraction`` of them, the
        rest split evenly. Any cut gives the same numbers (a team's result depends on the team alone)."""
        if self.first_fraction is None or len(tasks) < 2:
            return tasks
        ids = np.concatenate([t.team_ids for t in tasks])
        k = len(tasks)
        n_first = min(max(1, round(self.first_fraction * ids.size)), ids.size - (k - 1))
        cuts = [ids[:n_first]] + list(np.array_split(ids[n_first:], k - 1))
        return [dataclasses.replace(t, team_ids=c) for t, c in zip(tasks, cuts, strict=True)]

    def _rebalance(self, parent_s: float, results: list[ChunkResult]) -> None:
        """Move teams between this process and the workers so both finish a generation together.

        This process also breeds and, between generations, does the serial rest (aggregate, selector
        update, tell) while the workers idle; they draw the next generation's first numbers ahead then
        (``cceea.loop.evaluation.WorkerState.work_ahead``), so balancing the busy times lets this process take
        fewer teams.
        The per-team cost is estimated from both sides' busy times (fixed costs included: a damped step).
        """
        k = len(results)
        if k < 2 or any(r.seconds <= 0.0 for r in results[1:]):
            return
        n = sum(r.team_ids.size for r in results)
        n_first, n_other = results[0].team_ids.size, (n - results[0].team_ids.size) / (k - 1)
        worker_s = max(r.seconds for r in results[1:])
        per_team = (parent_s + (k - 1) * worker_s) / n
        # parent_s = a + n_first * e, worker_s = b + n_other * e; solve a + x e = b + (n - x) / (k - 1) e
        fixed_gap = (worker_s - n_other * per_team) - (parent_s - n_first * per_team)
        target = (fixed_gap / per_team + n / (k - 1)) / (1.0 + 1.0 / (k - 1))
        current = self.first_fraction if self.first_fraction is not None else n_first / n
        self.first_fraction = min(max(current + 0.5 * (target / n - current), 0.0), 1.0)

    def close(self) -> None:
        if self._processes is not None:
            if self.backend == "multiprocess":
                self._bytes_closed += self._processes.bytes_sent
                self._processes.close()
            else:
                self._processes.terminate()
            self._processes = None
        if self._owns_ray:
            import ray

            ray.shutdown()
            self._owns_ray = False

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _evaluate_bred(task: ChunkTask, bred: Bred) -> ChunkResult:
    """Score ``task``'s teams from a generation bred in this process."""
    return evaluate_chunk((task.ctx, task.team_ids, team_genomes(bred.roster, bred.members, task.team_ids)))
