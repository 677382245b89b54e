"""The Python API behind ``python -m cceea.run``: train from a config, get results back, read old ones.

>>> from cceea import train, load_results
>>> res = train("runs/quick.yaml", overrides=["generations=5"], progress=False)   # doctest: +SKIP
>>> res.seeds[0].progress["champion_g"]                                          # doctest: +SKIP
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cceea.callbacks import Callback, Checkpointer, ProgressBar, ProgressCSV, as_callbacks
from cceea.ccea import Coevolution
from cceea.config import ConfigError, inactive_keys, load_yaml, resolve_config
from cceea.evaluation import Evaluator
from cceea.provenance import now, write_provenance
from cceea.results import (
    load_checkpoint,
    read_posterior,
    read_progress,
    seed_dir,
    write_config,
    write_summary,
    write_target_posterior,
)

__all__ = ["train", "load_results", "RunResult", "SeedResult"]

# Keys that may change when a run is resumed: they do not change any number the run produces.
_RESUMABLE = ("generations", "seeds", "checkpoint_every", "parallel.")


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


def _flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    flat = {}
    for k, v in d.items():
        if isinstance(v, dict):
            flat.update(_flatten(v, f"{prefix}{k}."))
        else:
            flat[f"{prefix}{k}"] = v
    return flat


def _holds_run(folder: Path) -> bool:
    return (folder / "config.yaml").exists() or any(folder.glob("seed_*/checkpoint.pkl"))


def _free_folder(base: Path) -> Path:
    if not _holds_run(base):
        return base
    n = 1
    while _holds_run(base.with_name(f"{base.name}_{n}")):
        n += 1
    return base.with_name(f"{base.name}_{n}")


def _resolve(config, overrides, seeds, workers, out, resume) -> tuple[dict, Path]:
    extra = list(overrides or [])
    if seeds is not None:
        extra.append(f"seeds={int(seeds)}")
    if workers is not None:
        extra.append(f"parallel.workers={int(workers)}")
    if resume is not None:
        folder = Path(resume)
        if not (folder / "config.yaml").exists():
            raise ConfigError(f"--resume {str(folder)!r}: no config.yaml there; is it a results folder?")
        saved = resolve_config(load_yaml(folder / "config.yaml"))
        cfg = resolve_config(load_yaml(folder / "config.yaml"), extra)
        before, after = _flatten(saved), _flatten(cfg)
        changed = [k for k in after if after[k] != before[k] and not k.startswith(_RESUMABLE)]
        if changed:
            raise ConfigError(f"--resume: {changed[0]} cannot change when resuming (only generations, seeds, "
                              "checkpoint_every and parallel.* can)")
        return cfg, folder
    cfg = resolve_config(config, extra)
    if out is not None:
        folder = Path(out)
        if _holds_run(folder):
            raise ConfigError(f"--out {str(folder)!r} already holds a run; continue it with --resume "
                              f"{str(folder)!r} or choose another folder")
    else:
        folder = _free_folder(Path("results") / cfg["name"])
    return cfg, folder


def train(config: dict | str | Path | None = None, *, overrides: list[str] | None = None, seeds: int | None = None,
          workers: int | None = None, out: str | Path | None = None, resume: str | Path | None = None,
          progress: bool = True, callbacks: list[Callback | Callable] | None = None,
          only_seeds: list[int] | None = None) -> RunResult:
    """Train every seed of a config (or ``only_seeds`` of them) and write its results folder.

    Parameters
    ----------
    config : mapping, YAML path, or None (all defaults).
    overrides : ``key=value`` strings with dotted keys, as ``--set`` takes them.
    seeds, workers : shorthands for ``seeds=`` and ``parallel.workers=`` (workers > 1 picks the
        multiprocess backend unless one is set).
    out : results folder (default ``results/<name>``, or ``results/<name>_<n>`` if that holds a run).
    resume : a results folder to continue from its checkpoints (bit-identical to an uninterrupted run).
    progress : show a progress bar per seed.
    callbacks : :class:`cceea.callbacks.Callback` objects or functions ``fn(row, run)`` called after every
        generation, after the results-folder writers (see :mod:`cceea.callbacks`).
    only_seeds : train only these seed indices k (0 <= k < seeds) into ``seed_<k>/``, as one job of a sweep:
        each seed's files are those a full run writes; ``summary.json`` is left to the caller (jobs of one
        run may run at once) and provenance goes to ``seed_<k>/provenance.json``.

    Returns
    -------
    RunResult with the folder, the resolved config, each seed's progress columns and posteriors, and the
    summary. Bad configs raise :class:`cceea.config.ConfigError`.
    """
    started = now()
    user_callbacks = as_callbacks(callbacks)
    cfg, folder = _resolve(config, overrides, seeds, workers, out, resume)
    ks = list(range(cfg["seeds"])) if only_seeds is None else [int(k) for k in only_seeds]
    if any(not 0 <= k < cfg["seeds"] for k in ks):
        raise ConfigError(f"only_seeds {ks}: seed indices must be in 0..{cfg['seeds'] - 1} (seeds is {cfg['seeds']})")
    if workers is not None and workers > 1 and cfg["parallel"]["backend"] == "serial":
        cfg["parallel"]["backend"] = "multiprocess"  # asking for workers means a pool
    folder.mkdir(parents=True, exist_ok=True)
    write_config(folder, cfg, [f"inactive in this run: {k}" for k in inactive_keys(cfg)])
    set_but_unused = inactive_keys(cfg, changed_only=True)
    if progress and set_but_unused:
        print(f"note: set but not used in this run: {'; '.join(set_but_unused)}", file=sys.stderr)
    prov_dirs = [folder] if only_seeds is None else [seed_dir(folder, k) for k in ks]
    for d in prov_dirs:
        write_provenance(d, started)
    par = cfg["parallel"]
    summary: dict[str, Any] = {"name": cfg["name"], "folder": str(folder), "seeds": []}
    warmed = False
    with Evaluator(par["backend"], par["workers"], par["address"]) as evaluator:
        for k in ks:
            sd = seed_dir(folder, k)
            ckpt = sd / "checkpoint.pkl"
            if resume is not None and ckpt.exists():
                run = Coevolution.from_state(cfg, load_checkpoint(ckpt))
            else:
                run = Coevolution(cfg, cfg["seed"] + k)
            target = run.target_posterior()
            if target is not None:
                write_target_posterior(sd / "target_posterior.csv", target)
            if not run.done:
                if not warmed:
                    run.warm_up()  # compile before any worker is forked
                    evaluator.start()
                    warmed = True
                hooks = [ProgressCSV(), Checkpointer()] + ([ProgressBar(f"seed {k}")] if progress else [])
                _train_seed(run, evaluator, sd, hooks + user_callbacks)
            summary["seeds"].append(_seed_summary(run))
            if only_seeds is None:
                write_summary(folder, summary)
    for d in prov_dirs:
        write_provenance(d, started, now())
    if only_seeds is not None:
        return RunResult(folder, cfg, [s for s in load_results(folder).seeds if s.seed - cfg["seed"] in ks], summary)
    result = load_results(folder)
    if progress:
        _print_done(result)
    return result


def _train_seed(run: Coevolution, evaluator: Evaluator, sd: Path, callbacks: list[Callback]) -> None:
    """Run the seed's remaining generations, each followed by every callback in order."""
    for cb in callbacks:
        cb.on_seed_start(run, sd)
    try:
        while not run.done:
            row = run.step(evaluator)
            for cb in callbacks:
                cb.on_generation(row, run)
    finally:
        for cb in callbacks:
            cb.on_seed_end(run)


def _seed_summary(run: Coevolution) -> dict[str, Any]:
    scored = [r for r in run.history if r["champion_g"] is not None]
    return {
        "seed": run.seed,
        "generations": run.generation,
        "final_champion_g": scored[-1]["champion_g"] if scored else None,
        "final_champion_g_norm": scored[-1]["champion_g_norm"] if scored else None,
        "best_champion_g": max(r["champion_g"] for r in scored) if scored else None,
        "seconds": float(sum(r["seconds"] for r in run.history)),
    }


def _print_done(result: RunResult) -> None:
    finals = [s["final_champion_g"] for s in result.summary["seeds"] if s["final_champion_g"] is not None]
    norms = [s["final_champion_g_norm"] for s in result.summary["seeds"] if s["final_champion_g_norm"] is not None]
    secs = sum(s["seconds"] for s in result.summary["seeds"])
    cfg = result.config
    g = f"final champion G {np.mean(finals):.3f} (normalised {np.mean(norms):.3f})" if finals else "no score"
    print(f"{cfg['name']}: {cfg['seeds']} seed(s) x {cfg['generations']} generations in {secs:.1f} s of "
          f"training; {g}; results in {result.out}/")


def load_results(folder: str | Path) -> RunResult:
    """Read a results folder written by :func:`train` (finished or not)."""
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
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    return RunResult(folder, cfg, seeds, summary)
