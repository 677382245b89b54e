"""The Python API behind ``python -m cceea.run``: train from a config, get results back, read old ones.

>>> from cceea import train, load_results
>>> res = train("runs/quick.yaml", overrides=["generations=5"], progress=False)   # doctest: +SKIP
>>> res.seeds[0].progress["champion_g"]                                          # doctest: +SKIP
"""

from __future__ import annotations

import errno
import numbers
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cceea.loop.coevolution import Coevolution, seed_team
from cceea.loop.workers import Evaluator
from cceea.running.callbacks import Callback, Checkpointer, ProgressCSV, as_callbacks
from cceea.running.compat import LEGACY_CHECKPOINT, upgrade_layout, upgrade_summary, with_missing_sections
from cceea.running.config import ConfigError, inactive_keys, load_yaml, make_domain, resolve_config, run_difference
from cceea.running.loggers import MLflowLogger, compile_notice, mlflow_uri, progress_callback
from cceea.running.memory import check_memory
from cceea.running.provenance import now, write_provenance
from cceea.running.results import (
    CHECKPOINT,
    CheckpointError,
    FolderUnwritable,
    checkpoint_meta,
    checkpoint_path,
    lock_folder,
    project_version,
    read_checkpoint,
    read_posterior,
    read_progress,
    read_run_config,
    remove_stale_temporaries,
    seed_dir,
    write_config,
    write_summary,
    write_target_posterior,
)
from domains.rover import InputError

__all__ = ["train", "load_results", "check_seeds_satisfiable", "RunResult", "SeedResult"]



@dataclass
class SeedResult:
    seed: int
    folder: Path
    progress: dict[str, np.ndarray]  # columns of progress.csv
    posterior: np.ndarray | None  # (generations, rovers, types) posterior means, if the selector has one


@dataclass
class RunResult:
    out: Path
    config: dict[str, Any]
    seeds: list[SeedResult]
    summary: dict[str, Any]



#: The most seeds one run takes: each is drawn and checked before the first trains.
MAX_SEEDS = 100_000


def _holds_run(folder: Path) -> bool:
    """Whether ``folder`` holds results: a seed's checkpoint or progress, or a summary. A folder that a failed
    start left with only ``config.yaml`` and ``provenance.json`` holds nothing to keep: a new run reuses it."""
    return folder.is_dir() and ((folder / "summary.json").exists() or any(folder.glob(f"seed_*/{CHECKPOINT}"))
                                or any(folder.glob(f"seed_*/{LEGACY_CHECKPOINT}"))
                                or any(folder.glob("seed_*/progress.csv")))


def _free_folder(base: Path) -> Path:
    if not _holds_run(base):
        return base
    n = 1
    while _holds_run(base.with_name(f"{base.name}_{n}")):
        n += 1
    return base.with_name(f"{base.name}_{n}")


def _count(name: str, value: Any) -> int:
    """A count argument of :func:`train` (an integer >= 1, not a bool or a fraction)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral) or value < 1:
        raise ConfigError(f"{name}: expected an integer >= 1, got {value!r}")
    return int(value)


def _folder_arg(name: str, value: Any) -> Path:
    if isinstance(value, bool) or not isinstance(value, str | os.PathLike) or not os.fspath(value):
        raise ConfigError(f"{name}: expected a folder path (str or os.PathLike), got {value!r}")
    return Path(value)


def _resolve(config, overrides, seeds, workers, out, resume) -> tuple[dict, Path]:
    if isinstance(overrides, str | bytes) or not (overrides is None or isinstance(overrides, list | tuple)):
        raise ConfigError(f"overrides: expected a list of 'key=value' strings, got {overrides!r}"[:200])
    extra = list(overrides or [])
    if seeds is not None:
        extra.append(f"seeds={_count('seeds', seeds)}")
    if workers is not None:
        extra.append(f"parallel.workers={_count('workers', workers)}")
    if resume is not None:
        folder = _folder_arg("resume", resume)
        if not (folder / "config.yaml").is_file():
            raise ConfigError(f"--resume {str(folder)!r}: no config.yaml there; is it a results folder?")
        saved = read_run_config(folder)  # a damaged config.yaml is named with its line
        cfg = resolve_config(load_yaml(folder / "config.yaml"), extra)
        changed = run_difference(saved, cfg)
        if changed:
            raise ConfigError(f"--resume: {changed[0]} cannot change when resuming (only generations, seeds, "
                              "checkpoint_every, parallel.* and logging.* can)")
        for key in ("generations", "seeds"):  # shrinking would leave files that disagree with config.yaml
            if cfg[key] < saved[key]:
                raise ConfigError(f"--resume: {key} {cfg[key]} is below the run's {saved[key]}; a resumed run can "
                                  f"grow but not shrink (start a new run with --out for fewer {key})")
        return cfg, folder
    cfg = resolve_config(config, extra)
    if out is not None:
        folder = _folder_arg("out", out)
        if _holds_run(folder):
            raise ConfigError(f"--out {str(folder)!r} already holds a run; continue it with --resume "
                              f"{str(folder)!r} or choose another folder")
    else:
        folder = _free_folder(Path("results") / cfg["name"])
    return cfg, folder


def train(config: dict | str | Path | None = None, *, overrides: list[str] | None = None, seeds: int | None = None,
          workers: int | None = None, out: str | Path | None = None, resume: str | Path | None = None,
          progress: bool = True, callbacks: list[Callback | Callable] | Callback | Callable | None = None,
          only_seeds: list[int] | None = None, notes: bool | None = None) -> RunResult:
    """Train every seed of a config (or ``only_seeds`` of them) and write its results folder.

    Parameters
    ----------
    config
        mapping, YAML path, or None (all defaults).
    overrides
        ``key=value`` strings with dotted keys, as ``--set`` takes them.
    seeds, workers
        shorthands for ``seeds=`` and ``parallel.workers=`` (workers > 1 picks the
        multiprocess backend unless one is set).
    out
        results folder (default ``results/<name>``, or ``results/<name>_<n>`` if that holds a run).
    resume
        a results folder to continue from its checkpoints (bit-identical to an uninterrupted run); it
        keeps its saved config, so ``config`` must be None with it.
    progress
        show a progress bar per seed.
    callbacks
        a list of :class:`cceea.running.callbacks.Callback` objects or functions ``fn(row, run)``, or one
        alone, called after every generation, after the results-folder writers, each with its own copy of the
        row (see :mod:`cceea.running.callbacks`).
    notes
        print the ``note: set but not used`` line about keys the config sets that change nothing in this
        run (default: as ``progress``; the command line prints it under ``--quiet`` too).
    only_seeds
        train only these seed indices k (0 <= k < seeds) into ``seed_<k>/``, as one job of a sweep:
        each seed's files are those a full run writes; ``summary.json`` is left to the caller (jobs of one
        run may run at once) and provenance goes to ``seed_<k>/provenance.json``.

    Returns
    -------
    RunResult
        The folder, the resolved config, each seed's progress columns and posteriors, and the summary.

    Raises
    ------
    ConfigError
        (one line) for bad configs and arguments, as do a folder another process is using
        (:class:`cceea.running.results.FolderBusy`; the run holds ``<out>/.lock`` while it trains, a job of
        ``only_seeds`` shares it and holds ``.seed_<k>.lock``) and a checkpoint that is unreadable or from
        another run (:class:`cceea.running.results.CheckpointError`), both subclasses of
        :class:`cceea.running.config.ConfigError`; all are checked before the first seed trains.
    """
    started, clock = now(), time.perf_counter()
    user_callbacks = as_callbacks(callbacks)
    if config is not None and resume is not None:
        raise ConfigError("train: give either config or resume, not both (a resumed run keeps its saved config; "
                          "change generations, seeds, checkpoint_every or parallel.* with overrides)")
    cfg, folder = _resolve(config, overrides, seeds, workers, out, resume)
    if cfg["seeds"] > MAX_SEEDS:  # every seed is drawn and checked before training: this many would never start
        raise ConfigError(f"seeds: {cfg['seeds']} is more than one run trains (at most {MAX_SEEDS}); split the "
                          "study into runs with different seed values")
    ks = list(range(cfg["seeds"])) if only_seeds is None else _seed_indices(only_seeds, cfg["seeds"])
    if workers is not None and workers > 1 and cfg["parallel"]["backend"] == "serial":
        cfg["parallel"]["backend"] = "multiprocess"  # asking for workers means a pool
    check_seeds_satisfiable(cfg, ks)
    _check_workers(cfg)
    check_memory(cfg)  # before the folder is made and the first array allocated
    set_but_unused = inactive_keys(cfg, changed_only=True)
    if (progress if notes is None else notes) and set_but_unused:
        print(f"note: set but not used in this run: {'; '.join(set_but_unused)}", file=sys.stderr)
    if cfg["parallel"]["backend"] == "ray":  # a bad address is refused before the folder exists, not after compiling
        _check_ray_settings(cfg["parallel"]["address"])
    log = cfg["logging"]
    loggers = [MLflowLogger(mlflow_uri(cfg, folder), log["mlflow_experiment"] or cfg["name"])] if log["mlflow"] else []
    _make_folder(folder, "--resume" if resume is not None else "--out")
    with lock_folder(folder, ks if only_seeds is not None else None):
        if resume is None and _holds_run(folder):  # another run finished there since the first look
            raise ConfigError(f"--out {str(folder)!r} already holds a run; continue it with --resume "
                              f"{str(folder)!r} or choose another folder")
        # Every checkpoint is read and checked before any seed trains: never a half-resumed run.
        resumed = {k: _resume_seed(cfg, folder, k) for k in ks} if resume is not None else {}
        return _train_locked(cfg, folder, ks, resumed, _Session(started, clock, progress, loggers), user_callbacks,
                             only_seeds is not None)


#: Local worker processes allowed per usable core: more only slows a run, and each one is a process.
WORKERS_PER_CORE = 8


def _check_workers(cfg: dict) -> None:
    """ConfigError for more local workers than this machine can hold: each is a process forked (or a Ray
    actor started) here, so ``--workers 1000000`` would start processes until the machine gives out."""
    par = cfg["parallel"]
    local = par["backend"] == "multiprocess" or (par["backend"] == "ray" and not (par["address"]
                                                                                  or os.environ.get("RAY_ADDRESS")))
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if local and par["workers"] > WORKERS_PER_CORE * cores:
        raise ConfigError(f"parallel.workers: {par['workers']} local workers for {cores} usable core(s); at most "
                          f"{WORKERS_PER_CORE * cores} ({WORKERS_PER_CORE} per core) run on this machine (a Ray "
                          "cluster, parallel.address, takes more)")


def _check_ray_settings(address: str | None) -> None:
    """ConfigError for a malformed Ray address (``parallel.address``, else ``RAY_ADDRESS``) or wait limit."""
    from cceea.loop.ray_pool import RayError, check_address, ray_timeout

    try:
        if address or os.environ.get("RAY_ADDRESS"):
            check_address(address or os.environ["RAY_ADDRESS"], "parallel.address" if address else "RAY_ADDRESS")
        ray_timeout()
    except RayError as exc:
        raise ConfigError(str(exc)) from None


def _seed_indices(only_seeds: Any, n_seeds: int) -> list[int]:
    if isinstance(only_seeds, str | bytes) or not hasattr(only_seeds, "__iter__"):
        raise ConfigError(f"only_seeds: expected a list of seed indices, got {only_seeds!r}")
    ks = list(only_seeds)
    bad = [k for k in ks if isinstance(k, bool | np.bool_) or not isinstance(k, numbers.Integral)
           or not 0 <= k < n_seeds]
    if bad or not ks:
        raise ConfigError(f"only_seeds {ks}: seed indices must be integers in 0..{n_seeds - 1} (seeds is {n_seeds})")
    if len(set(ks)) != len(ks):
        raise ConfigError(f"only_seeds {ks}: a seed index is repeated")
    return [int(k) for k in ks]


def check_seeds_satisfiable(cfg: dict, ks: list[int]) -> None:
    """ConfigError naming the first seed whose rover types and q can never meet a POI's requirement.

    Draws each seed's types and q exactly as :class:`Coevolution` does (the TYPES stream), without building
    its test worlds, so an unsatisfiable seed 5 is reported before seed 0 trains.
    """
    domain = make_domain(cfg)
    for k in ks:
        try:
            seed_team(domain, cfg["seed"] + k)
        except InputError as exc:
            raise ConfigError(f"seed {cfg['seed'] + k} (seed index {k}): domain.{exc}") from None


def _make_folder(folder: Path, flag: str) -> None:
    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"{flag} {str(folder)!r} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise ConfigError(f"{flag} {str(folder)!r} cannot be created: a part of its path is a file") from None
    except OSError as exc:
        raise ConfigError(f"{flag} {str(folder)!r} cannot be created: {exc.strerror or exc}") from None


def _first_difference(saved: dict, now_: dict) -> str | None:
    # A whole section added since the checkpoint was saved (a new selector's options) is at its defaults
    # there: the run could not use it. run_difference fills single keys, not the selectors' sections.
    changed = run_difference(with_missing_sections(upgrade_layout(saved), resolve_config()), now_)
    return None if changed is None else f"{changed[0]} is {changed[1]!r} there, {changed[2]!r} in this run"


def _resume_seed(cfg: dict, folder: Path, k: int) -> Coevolution | None:
    """Seed k rebuilt from its checkpoint (None when it has none yet), checked to belong to this run."""
    sd = seed_dir(folder, k)
    if sd.exists() and not sd.is_dir():
        raise CheckpointError(f"seed folder {str(sd)!r} is not a folder; move it away to restart that seed")
    remove_stale_temporaries(sd)  # left by a killed writer; this run holds the seed, so none is being written
    for name in (CHECKPOINT, LEGACY_CHECKPOINT):
        if (sd / name).exists() and not (sd / name).is_file():
            raise CheckpointError(f"checkpoint {str(sd / name)!r} cannot be used: it is not a file; move it away")
    path = checkpoint_path(sd)
    if path is None:
        return None
    state, meta = read_checkpoint(path)
    seed = cfg["seed"] + k
    where = f"checkpoint {str(path)!r} belongs to another run"
    if meta is not None:
        if meta.get("version") != project_version():
            raise CheckpointError(f"{where}: version is {meta.get('version')!r} there, {project_version()!r} "
                                  "here (a resume is bit-identical only on the code that started it)")
        diff = _first_difference(meta.get("config") or {}, cfg)
        if diff:
            raise CheckpointError(f"{where}: {diff}")
    if state["seed"] != seed:
        raise CheckpointError(f"{where}: seed is {state['seed']} there, {seed} in this run")
    if state["generation"] > cfg["generations"]:
        raise CheckpointError(f"{where}: it is at generation {state['generation']} but generations is "
                              f"{cfg['generations']}")
    try:
        run = Coevolution.from_state(cfg, state)
    except (ValueError, TypeError, KeyError) as exc:
        raise CheckpointError(f"{where}: {' '.join(str(exc).split())[:200]}") from None
    if meta is not None:
        derived, here = meta.get("derived") or {}, checkpoint_meta(run)["derived"]
        for key in here:
            if derived.get(key) != here[key]:
                raise CheckpointError(f"{where}: {key} is {derived.get(key)!r} there, {here[key]!r} in this run")
    return run


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`train`: names the results folder and the seeds that have a checkpoint to resume."""

    def __init__(self, folder: Path, checkpointed: list[int]):
        super().__init__(str(folder))
        self.folder = folder
        self.checkpointed = checkpointed

    def message(self) -> str:
        """The one line the command line prints."""
        if not self.checkpointed:
            return (f"interrupted before the first checkpoint: {self.folder}/ holds no checkpoint yet, so a rerun "
                    "starts over")
        seeds = ", ".join(f"seed_{k}" for k in self.checkpointed)
        return f"interrupted; checkpoints kept in {self.folder}/ ({seeds}): continue with --resume {self.folder}"


@dataclass
class _Session:
    """One call of :func:`train`: when it started (UTC text, and ``time.perf_counter``), whether it shows
    progress, the loggers of the config's ``logging`` section, and the seconds spent compiling kernels."""

    started: str
    clock: float
    progress: bool
    loggers: list[Callback]
    compile_seconds: float = 0.0


def _train_locked(cfg: dict, folder: Path, ks: list[int], resumed: dict[int, Coevolution | None], session: _Session,
                  user_callbacks: list[Callback], job: bool) -> RunResult:
    """Train the seeds ``ks`` into ``folder`` (held by this process) and write its files; Ctrl-C becomes
    :class:`TrainingInterrupted`."""
    try:
        return _train_seeds(cfg, folder, ks, resumed, session, user_callbacks, job)
    except KeyboardInterrupt:
        raise TrainingInterrupted(folder, _checkpointed(cfg, folder)) from None
    except OSError as exc:
        if exc.filename is None or not _inside(Path(os.fsdecode(exc.filename)), folder):
            raise
        # A full disk or a failing write: every file is replaced atomically, so the folder holds whole files
        # from the last checkpoint and a --resume continues exactly.
        kept = _checkpointed(cfg, folder)
        fix = "free space" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else "fix that"
        resume = (f"checkpoints kept ({', '.join(f'seed_{k}' for k in kept)}): {fix} and continue with "
                  f"--resume {folder}") if kept else "no checkpoint yet, so a rerun starts over"
        raise FolderUnwritable(f"cannot write {os.fsdecode(exc.filename)!r} ({exc.strerror or exc}); the run "
                               f"stopped, {resume}") from None


def _checkpointed(cfg: dict, folder: Path) -> list[int]:
    """The seeds of ``folder`` that have a checkpoint to resume from."""
    return [k for k in range(cfg["seeds"]) if checkpoint_path(seed_dir(folder, k)) is not None]


def _inside(path: Path, folder: Path) -> bool:
    try:
        return path.resolve().is_relative_to(folder.resolve())
    except OSError:
        return False


def _train_seeds(cfg: dict, folder: Path, ks: list[int], resumed: dict[int, Coevolution | None], session: _Session,
                 user_callbacks: list[Callback], job: bool) -> RunResult:
    started, progress = session.started, session.progress
    write_config(folder, cfg, [f"inactive in this run: {k}" for k in inactive_keys(cfg)])
    prov_dirs = [folder] if not job else [seed_dir(folder, k) for k in ks]
    for d in prov_dirs:
        write_provenance(d, started)
    par = cfg["parallel"]
    summary: dict[str, Any] = {"name": cfg["name"], "folder": str(folder), "seeds": []}
    warmed = False
    with Evaluator(par["backend"], par["workers"], par["address"]) as evaluator:
        for i, k in enumerate(ks):
            sd = seed_dir(folder, k)
            run = resumed.get(k) or Coevolution(cfg, cfg["seed"] + k)
            resumed[k] = None  # let a finished seed's arrays go
            target = run.target_posterior()
            if target is not None:
                write_target_posterior(sd / "target_posterior.csv", target)
            if not run.done:
                if not warmed:
                    with compile_notice(sys.stderr if progress else None) as compiling:
                        run.warm_up()  # compile before any worker is forked
                    session.compile_seconds = compiling["seconds"]
                    evaluator.start()
                    warmed = True
                label = f"seed {run.seed}" + (f" ({i + 1}/{len(ks)})" if len(ks) > 1 else "")
                display = progress_callback(cfg["logging"]["progress"], label, cfg["logging"]["every"]) \
                    if progress else None
                hooks = [ProgressCSV(), Checkpointer(), *([display] if display else []), *session.loggers]
                _train_seed(run, evaluator, sd, hooks, user_callbacks)
            summary["seeds"].append(_seed_summary(run))
            if not job:
                write_summary(folder, summary)
    for d in prov_dirs:
        write_provenance(d, started, now())
    if job:
        return RunResult(folder, cfg, [s for s in load_results(folder).seeds if s.seed - cfg["seed"] in ks], summary)
    result = load_results(folder)
    if progress:
        _print_done(result, time.perf_counter() - session.clock, session.compile_seconds)
    return result


def _train_seed(run: Coevolution, evaluator: Evaluator, sd: Path, hooks: list[Callback],
                user_callbacks: list[Callback]) -> None:
    """Run the seed's remaining generations, each followed by the results-folder ``hooks`` and then the
    caller's callbacks, in order. The row is the seed's history entry, written to ``progress.csv`` and the
    checkpoint, so each caller's callback gets a copy of its own: editing it cannot change a result."""
    callbacks = hooks + user_callbacks
    for cb in callbacks:
        cb.on_seed_start(run, sd)
    try:
        while not run.done:
            row = run.step(evaluator)
            for cb in hooks:
                cb.on_generation(row, run)
            for cb in user_callbacks:
                cb.on_generation(dict(row), run)
    finally:
        for cb in callbacks:
            cb.on_seed_end(run)


def _seed_summary(run: Coevolution) -> dict[str, Any]:
    """The seed's summary.json entry (:func:`cceea.analysis.stats.seed_summary`) from its history."""
    from cceea.analysis.stats import seed_summary

    def column(name: str) -> np.ndarray:
        return np.array([np.nan if r[name] is None else r[name] for r in run.history], dtype=float)

    return seed_summary({c: column(c) for c in ("champion_g", "champion_g_norm", "seconds")}, run.seed)


def _print_done(result: RunResult, wall: float, compiling: float) -> None:
    """The end-of-run line: the seeds' mean final champion G (the last 20% of scored generations), the seconds
    the generations took (training and scoring the champion on the test worlds, as progress.csv's
    ``seconds`` counts them, over all generations of the folder) and this call's wall time (``wall``: with
    the ``compiling`` seconds, the set-up and the files)."""
    finals = [s["final_champion_g"] for s in result.summary["seeds"] if s["final_champion_g"] is not None]
    norms = [s["final_champion_g_norm"] for s in result.summary["seeds"] if s["final_champion_g_norm"] is not None]
    secs = sum(s["seconds"] for s in result.summary["seeds"])
    cfg = result.config
    norm = f"{np.mean(norms):.3f}" if norms else "n/a: G_max is 0"
    g = f"final champion G {np.mean(finals):.3f} (normalised {norm})" if finals else "no score"
    compiled = f", {compiling:.1f} s of it compiling kernels" if compiling > 0 else ""
    print(f"{cfg['name']}: {cfg['seeds']} seed(s) x {cfg['generations']} generations; {secs:.1f} s in the "
          f"generations (training and test-world scoring), {wall:.1f} s in all{compiled}; {g}; results in "
          f"{result.out}/")


def load_results(folder: str | Path) -> RunResult:
    """Read a results folder written by :func:`train` (finished or not); a summary.json of an older version
    is read with the current meaning of its fields (``final_champion_g`` is the mean over the last 20% of scored
    generations, ``last_champion_g`` the last scored one's)."""
    import json

    folder = Path(folder)
    cfg = resolve_config(load_yaml(folder / "config.yaml"))
    seeds = []
    for k in range(cfg["seeds"]):
        sd = seed_dir(folder, k)
        if not (sd / "progress.csv").exists():
            continue
        post = read_posterior(sd / "posterior.csv") if (sd / "posterior.csv").exists() else None
        seeds.append(SeedResult(cfg["seed"] + k, sd, read_progress(sd / "progress.csv"), post))
    summary_path = folder / "summary.json"
    try:
        summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    except (OSError, ValueError):  # cut short or garbled: it is derived from progress.csv, so derive it again
        from cceea.analysis.stats import seed_summary

        summary = {"name": cfg["name"], "folder": str(folder),
                   "seeds": [seed_summary(s.progress, s.seed) for s in seeds]}
    return RunResult(folder, cfg, seeds, upgrade_summary(summary, seeds))
