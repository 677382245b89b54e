"""Running a sweep: the folder layout, each job's state on disk, the index, and the three backends.

Layout of ``results/<sweep>/``::

    sweep.yaml          the sweep as expanded: its fields and every run with its grid values
    index.csv           one row per (run, seed): see INDEX_FIELDS
    provenance.json     the sweep's command line, machine and times
    <run>/              an ordinary ``cceea.run`` results folder (config.yaml with ``seeds: N``,
                        summary.json, provenance.json, seed_<k>/... with its own provenance.json)

A job is one seed k of one run: ``train(resume=<run>, only_seeds=[k])``. Whether it is done is read from its
checkpoint, so a rerun skips finished seeds and resumes the others from their checkpoints, whatever
happened to the sweep process before. Backends: ``local`` (one forked process per job, ``jobs`` at once;
numba is compiled in the parent first), ``ray`` (one task per job with one CPU) and ``slurm`` (a submitit
job array, one array task per job).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from cceea.provenance import now, write_provenance
from cceea.results import (
    CheckpointError,
    checkpoint_path,
    load_checkpoint,
    read_progress,
    seed_dir,
    write_atomic,
    write_config,
    write_summary,
)
from cceea.stats import final_value
from cceea.sweep.spec import Run, Sweep, SweepError

__all__ = ["INDEX_FIELDS", "BACKENDS", "Job", "SweepResult", "job_states", "run_sweep", "run_job",
           "final_metrics"]

BACKENDS = ("local", "ray", "slurm")
#: index.csv columns; the grid keys go between ``seed`` and ``status``.
INDEX_FIELDS = ("run", "seed", "status", "error", "final_champion_g", "final_champion_g_norm", "seconds",
                "folder")


@dataclass
class Job:
    """Seed index ``k`` of ``run``; ``status`` is done, running, failed or pending."""

    run: Run
    k: int
    status: str = "pending"
    error: str = ""
    metrics: dict[str, float | None] | None = None  # final_metrics of a done job, read once

    @property
    def key(self) -> tuple[str, int]:
        return self.run.name, self.k


@dataclass
class SweepResult:
    out: Path
    jobs: list[Job]

    @property
    def failed(self) -> list[Job]:
        return [j for j in self.jobs if j.status == "failed"]


def run_job(folder: str, k: int) -> int:
    """Train seed ``k`` of the run in ``folder`` (resuming from its checkpoint if there is one)."""
    from cceea.api import train

    train(resume=folder, only_seeds=[k], progress=False)
    return k


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or "(no message)"
    return f"{type(exc).__name__}: {text}"[:500]


def final_metrics(progress_csv: Path) -> dict[str, float | None]:
    """Final champion G and normalised G (:func:`cceea.stats.final_value`: the mean over the last 20% of scored
    generations) and the training seconds of one seed."""
    p = read_progress(progress_csv)

    def final(col: str) -> float | None:
        v = final_value(p, col)
        return None if math.isnan(v) else v

    return {"final_champion_g": final("champion_g"), "final_champion_g_norm": final("champion_g_norm"),
            "seconds": float(sum(p["seconds"]))}


def _seed_summary(cfg: dict, folder: Path, k: int) -> dict[str, Any]:
    # The entry cceea.run's summary.json has for this seed, read back from progress.csv.
    p = read_progress(seed_dir(folder, k) / "progress.csv")
    scored = [i for i, g in enumerate(p["champion_g"]) if not math.isnan(g)]
    return {"seed": cfg["seed"] + k, "generations": len(p["generation"]),
            "final_champion_g": float(p["champion_g"][scored[-1]]) if scored else None,
            "final_champion_g_norm": float(p["champion_g_norm"][scored[-1]]) if scored else None,
            "best_champion_g": float(max(p["champion_g"][i] for i in scored)) if scored else None,
            "seconds": float(sum(p["seconds"]))}


# ---------------------------------------------------------------------------------------------- state


def _is_done(run_dir: Path, k: int, generations: int) -> bool:
    ckpt = checkpoint_path(seed_dir(run_dir, k))
    if ckpt is None:
        return False
    try:
        return load_checkpoint(ckpt)["generation"] >= generations
    except CheckpointError:  # a checkpoint that cannot be read is redone from scratch by its job
        return False


def _check_existing(run: Run, run_dir: Path) -> str | None:
    """Why the run folder cannot take this run (its experiment changed), or None."""
    if not (run_dir / "config.yaml").is_file():
        return None
    from cceea.config import ConfigError, load_yaml, resolve_config, run_difference

    try:
        before = resolve_config(load_yaml(run_dir / "config.yaml"))
    except ConfigError as exc:
        return f"run {run.name}: {run_dir}/config.yaml is unreadable ({exc}); move the folder away"
    changed = run_difference(before, run.config)
    if changed:
        k, old, new = changed
        return (f"run {run.name}: {run_dir} holds a run with {k}={old!r}, the sweep now gives "
                f"{new!r} (only generations, seeds, checkpoint_every and parallel.* may change); move the "
                "folder away or use another --out")
    return None


def job_states(sweep: Sweep, out: Path) -> list[Job]:
    """Every (run, seed) job of the sweep, done when its checkpoint has all generations, else pending."""
    jobs = []
    for run in sweep.runs:
        for k in range(run.config["seeds"]):
            done = _is_done(out / run.name, k, run.config["generations"])
            jobs.append(Job(run, k, "done" if done else "pending"))
    return jobs


# ---------------------------------------------------------------------------------------------- writing


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list | dict):
        return json.dumps(v)
    return str(v)


def write_index(sweep: Sweep, out: Path, jobs: list[Job]) -> None:
    """Write ``index.csv``: one row per job, metrics for the done ones."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    keys = sweep.keys
    writer.writerow(["run", "seed", *keys, *INDEX_FIELDS[2:]])
    for j in jobs:
        folder = f"{j.run.name}/seed_{j.k}"
        metrics = {"final_champion_g": None, "final_champion_g_norm": None, "seconds": None}
        progress = out / folder / "progress.csv"
        if j.status == "done" and j.metrics is None and progress.is_file():
            j.metrics = final_metrics(progress)
        if j.status == "done" and j.metrics is not None:
            metrics = j.metrics
        writer.writerow([j.run.name, j.run.config["seed"] + j.k, *(_cell(j.run.values[k]) for k in keys), j.status,
                         j.error, *(_cell(metrics[m]) for m in INDEX_FIELDS[4:7]), folder])
    write_atomic(out / "index.csv", buf.getvalue(), durable=False)


def _write_run_summary(run: Run, run_dir: Path, jobs: list[Job], started: str) -> None:
    done = [j.k for j in jobs if j.run is run and j.status == "done"]
    summary = {"name": run.name, "folder": str(run_dir),
               "seeds": [_seed_summary(run.config, run_dir, k) for k in sorted(done)]}
    write_summary(run_dir, summary)
    if len(done) == run.config["seeds"]:
        write_provenance(run_dir, started, now())


def prepare(sweep: Sweep, out: Path, started: str) -> list[Job]:
    """Check the folders against the sweep, write sweep.yaml and each run's config.yaml; return the jobs."""
    problems = [p for r in sweep.runs if (p := _check_existing(r, out / r.name))]
    if problems:
        raise SweepError(problems)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "sweep.yaml", yaml.safe_dump(sweep.expanded(), sort_keys=False), durable=False)
    for r in sweep.runs:
        write_config(out / r.name, r.config)
        if not (out / r.name / "provenance.json").is_file():
            write_provenance(out / r.name, started)  # ended is written when its last seed finishes
    return job_states(sweep, out)


# ---------------------------------------------------------------------------------------------- backends


def _die_with_parent() -> None:
    # A job must not outlive a sweep killed with SIGKILL, or its rerun would race it for the same files.
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except OSError:
            pass


def _local_child(conn, folder: str, k: int) -> None:
    _die_with_parent()
    try:
        run_job(folder, k)
        conn.send(("done", ""))
    except BaseException as exc:  # noqa: B036 - every failure becomes the job's one-line error
        conn.send(("failed", _one_line(exc)))
    finally:
        conn.close()


def _warm_up(run: Run) -> None:
    # Compile every kernel once in the parent, so forked jobs start with them loaded.
    from cceea.ccea import Coevolution

    Coevolution(run.config, run.config["seed"]).warm_up()


def _run_local(todo: list[Job], out: Path, n_jobs: int, finished) -> None:
    import multiprocessing as mp
    from multiprocessing.connection import wait

    ctx = mp.get_context("fork")
    _warm_up(todo[0].run)
    queue = list(todo)
    running: dict[int, tuple[Job, Any, Any]] = {}
    try:
        while queue or running:
            while queue and len(running) < n_jobs:
                job = queue.pop(0)
                parent_end, child_end = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_local_child, args=(child_end, str(out / job.run.name), job.k),
                                   daemon=False)  # a job may start its own evaluation pool
                proc.start()
                child_end.close()
                running[proc.sentinel] = (job, proc, parent_end)
                finished(job, "running", "")
            for sentinel in wait(list(running), timeout=1.0):
                job, proc, conn = running.pop(sentinel)
                proc.join()
                status, error = ("failed", f"job process died with exit code {proc.exitcode}")
                if conn.poll():
                    try:
                        status, error = conn.recv()
                    except EOFError:
                        pass
                conn.close()
                finished(job, status, error)
    finally:
        for job, proc, conn in running.values():
            proc.terminate()
            proc.join()
            conn.close()
            job.status = "pending"


def _run_ray(todo: list[Job], out: Path, n_jobs: int, address: str | None, finished) -> None:
    try:
        import ray
    except ImportError:
        raise SweepError("--backend ray needs Ray: pip install -e '.[ray]'") from None
    from cceea.ray_support import init_ray  # the address checked, waited for; a local Ray watched

    root = str(Path(__file__).resolve().parents[2])  # a local Ray's workers import this checkout of cceea
    path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
    owns = init_ray(address, n_jobs, {"env_vars": {"PYTHONPATH": path}}, error=SweepError, flag="--address")
    task = ray.remote(num_cpus=1, max_retries=0)(run_job)
    try:
        refs = {}
        for job in todo:
            refs[task.remote(str(out / job.run.name), job.k)] = job
            finished(job, "running", "")
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=1.0)
            for ref in ready:
                job = refs.pop(ref)
                try:
                    ray.get(ref)
                    finished(job, "done", "")
                except Exception as exc:
                    cause = getattr(exc, "cause", None)
                    finished(job, "failed", _one_line(cause if isinstance(cause, BaseException) else exc))
    finally:
        for job in todo:
            if job.status == "running":
                job.status = "pending"
        if owns:
            ray.shutdown()


def _run_slurm(todo: list[Job], out: Path, n_jobs: int, options: dict[str, Any], finished) -> None:
    try:
        import submitit
    except ImportError:
        raise SweepError("--backend slurm needs submitit: pip install -e '.[slurm]'") from None
    opts = dict(options)
    cluster = opts.pop("cluster", "slurm")  # "local" runs the array on this machine (tests, trials)
    executor = submitit.AutoExecutor(folder=out / ".submitit" / "%j", cluster=cluster)
    params = {"timeout_min": 24 * 60, "cpus_per_task": 1, "nodes": 1, "tasks_per_node": 1,
              "slurm_array_parallelism": n_jobs}
    params.update(opts)
    try:
        executor.update_parameters(**params)
    except Exception as exc:
        raise SweepError(f"sweep slurm: {_one_line(exc)}") from None
    with executor.batch():
        handles = [(executor.submit(run_job, str(out / job.run.name), job.k), job) for job in todo]
    for _, job in handles:
        finished(job, "running", "")
    try:
        while handles:
            still = []
            for handle, job in handles:
                if not handle.done():
                    still.append((handle, job))
                    continue
                try:
                    handle.result()
                    finished(job, "done", "")
                except Exception as exc:
                    lines = [ln for ln in str(exc).splitlines() if ln.strip()]
                    finished(job, "failed", (lines[-1].strip() if lines else _one_line(exc))[:500])
            handles = still
            if handles:
                time.sleep(0.5)
    finally:
        for job in todo:
            if job.status == "running":
                job.status = "pending"


# ---------------------------------------------------------------------------------------------- driver


def _check_backend(backend: str) -> None:
    import importlib.util

    needs = {"ray": ("ray", "ray"), "slurm": ("submitit", "slurm")}.get(backend)
    if needs and importlib.util.find_spec(needs[0]) is None:
        raise SweepError(f"--backend {backend} needs {needs[0]}: pip install -e '.[{needs[1]}]'")


def run_sweep(sweep: Sweep, out: str | Path, *, jobs: int | None = None, backend: str = "local",
              address: str | None = None, progress: bool = True) -> SweepResult:
    """Run every job of ``sweep`` not yet done into ``out``; failures are recorded and the others go on.

    ``jobs``: jobs at once (local processes; the CPUs of a local Ray; the array parallelism on Slurm).
    None means the CPU count, and no limit on Slurm. A Ray cluster (``address``) schedules by its own CPUs.
    """
    from tqdm import tqdm

    if backend not in BACKENDS:
        raise SweepError(f"--backend {backend!r} is not one of {', '.join(BACKENDS)}")
    out = Path(out).resolve()
    started = now()
    _check_backend(backend)
    all_jobs = prepare(sweep, out, started)
    write_provenance(out, started)
    todo = [j for j in all_jobs if j.status != "done"]
    if jobs is None:
        jobs = max(1, len(todo)) if backend == "slurm" else (os.cpu_count() or 1)
    write_index(sweep, out, all_jobs)
    tqdm.monitor_interval = 0  # no monitor thread: the local backend forks
    bar = tqdm(total=len(all_jobs), initial=len(all_jobs) - len(todo), desc=f"sweep {sweep.name}", unit="run",
               disable=not progress, dynamic_ncols=True, file=sys.stderr)
    failures = 0

    def finished(job: Job, status: str, error: str) -> None:
        nonlocal failures
        job.status, job.error, job.metrics = status, error, None
        if status in ("done", "failed"):
            bar.update(1)
            failures += status == "failed"
            bar.set_postfix_str(f"{failures} failed" if failures else "", refresh=True)
            _report(job, all_jobs, out, started, progress, bar)
        write_index(sweep, out, all_jobs)

    try:
        if todo and backend == "local":
            _run_local(todo, out, jobs, finished)
        elif todo and backend == "ray":
            _run_ray(todo, out, jobs, address, finished)
        elif todo:
            _run_slurm(todo, out, jobs, sweep.slurm, finished)
    finally:
        bar.close()
        write_index(sweep, out, all_jobs)
        write_provenance(out, started, now())
    return SweepResult(out, all_jobs)


def _report(job: Job, all_jobs: list[Job], out: Path, started: str, progress: bool, bar) -> None:
    """Keep the run's summary.json current; print a line when a job fails or a run's last seed ends."""
    from tqdm import tqdm

    run_dir = out / job.run.name
    mine = [j for j in all_jobs if j.run is job.run]
    if job.status == "done":
        _write_run_summary(job.run, run_dir, all_jobs, started)
    if not progress:
        return
    if job.status == "failed":
        tqdm.write(f"{job.run.name} seed {job.k}: failed: {job.error}", file=sys.stderr)
    elif all(j.status == "done" for j in mine):
        finals = [final_metrics(seed_dir(run_dir, j.k) / "progress.csv")["final_champion_g"] for j in mine]
        finals = [f for f in finals if f is not None]
        g = f"final champion G {sum(finals) / len(finals):.3f}" if finals else "no score"
        tqdm.write(f"{job.run.name}: {len(mine)} seed(s) done, {g}; {run_dir}/", file=sys.stdout)
