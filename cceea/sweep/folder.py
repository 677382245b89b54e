"""Reading a sweep's results folder for the statistics and the plots.

A sweep folder ``results/<sweep>/`` holds one ordinary results folder per run, ``<sweep>/<run>/config.yaml``
and ``<run>/seed_<k>/progress.csv`` (docs/design.md#sweeps). Runs are found by their ``config.yaml`` (never by
``index.csv``, which may lag behind); the *grid keys* are the dotted config keys whose values differ between
runs, leaving out ``name``, ``seed``, ``seeds``, ``parallel.*`` and ``logging.*``, which never change what a run
computes.
A seed counts once its ``progress.csv`` has every generation the config asks for and a champion G at every
generation the config scores (:func:`seed_problem`); failed (``index.csv`` says so), missing, unfinished and
damaged seeds are skipped, and :func:`read_sweep_folder` says how many in one line on stderr
(:func:`skipped_line`).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cceea.running.config import flatten, read_value
from cceea.running.results import ResultFileError, read_progress, read_text, seed_dir

__all__ = ["IGNORED_KEYS", "SweepFolderError", "SeedProgress", "SweepRun", "SweepFolder", "is_sweep_folder",
           "sweep_folders",
           "select_runs", "flatten_config", "seed_problem", "skipped_line", "failed_seeds", "finished_only",
           "format_value", "read_sweep_folder", "check_keys", "group_runs", "parse_assignment"]

#: Dotted keys (or prefixes ending in a dot) that never make runs different.
IGNORED_KEYS = ("name", "seed", "seeds", "parallel.", "logging.")


class SweepFolderError(ValueError):
    """Bad input about a sweep folder, a grid key or a value: one line saying what and what is allowed."""


@dataclass
class SeedProgress:
    """One finished seed of a run: its index ``k`` (``seed_<k>/``) and its progress columns."""

    k: int
    folder: Path
    progress: dict[str, np.ndarray]


@dataclass
class SweepRun:
    """One run of a sweep: its folder, resolved config, grid values and finished seeds."""

    folder: Path
    config: dict
    values: dict[str, Any]  # grid key -> this run's value
    seeds: list[SeedProgress] = field(default_factory=list)


@dataclass
class SweepFolder:
    """A sweep folder: its runs (sorted by folder name), grid keys and the primary ones among them.

    ``grid_keys`` are in the order of ``sweep.yaml``'s ``grid:`` when it names them, else in config order.
    ``primary_keys`` leave out every grid key whose value follows from the others' (such as a selector's
    options, set with the selector), so a default table shows the keys the sweep actually varied.
    """

    folder: Path
    runs: list[SweepRun]
    grid_keys: list[str]
    primary_keys: list[str]


def is_sweep_folder(path: str | Path) -> bool:
    """A folder of run folders (``*/config.yaml``) that is not itself a results folder."""
    p = Path(path)
    return p.is_dir() and not (p / "config.yaml").exists() and any(p.glob("*/config.yaml"))


def sweep_folders(folders: Sequence[str | Path]) -> list[str | Path]:
    """The sweep folders among a command's folder arguments: all of them, or none (results folders);
    SweepFolderError naming one of each when they are mixed."""
    sweeps = [f for f in folders if is_sweep_folder(f)]
    if sweeps and len(sweeps) < len(folders):
        other = next(f for f in folders if not is_sweep_folder(f))
        raise SweepFolderError(f"{str(sweeps[0])!r} is a sweep folder and {str(other)!r} is not: give results "
                               "folders, or sweep folders (read as one sweep)")
    return sweeps


def _hashable(v: Any) -> Any:
    return tuple(_hashable(x) for x in v) if isinstance(v, list | tuple) else v


def flatten_config(cfg: dict) -> dict[str, Any]:
    """A nested config as ``{dotted key: value}`` (:func:`cceea.running.config.flatten`), lists made tuples so that
    values can key a dict."""
    return {k: _hashable(v) for k, v in flatten(cfg).items()}


def format_value(v: Any) -> str:
    """A grid value as a user writes it on the command line (``3``, ``dmcs``, ``[1, 2]``)."""
    if isinstance(v, tuple):
        return "[" + ", ".join(format_value(x) for x in v) + "]"
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def _ignored(key: str) -> bool:
    return any(key == k or (k.endswith(".") and key.startswith(k)) for k in IGNORED_KEYS)


def seed_problem(progress: dict[str, np.ndarray], cfg: dict) -> tuple[str, str] | None:
    """Why a seed's progress columns cannot be summarised as a finished seed of the run ``cfg``, or None.

    ``("unfinished", why)`` when it has fewer generations than ``cfg["generations"]`` (a run still going, or a
    progress.csv cut short), ``("damaged", why)`` when the cumulative ``episodes`` do not grow from row to row
    (where the column is filled) or ``champion_g`` is empty or NaN at a generation the run scores (every
    ``eval_every``-th and the last row's): a run writes a number there, so the file was changed.
    """
    rows, generations = len(progress["generation"]), int(cfg["generations"])
    if rows < generations:
        return "unfinished", f"{rows} of {generations} generations"
    episodes = progress.get("episodes", np.zeros(0))
    counted = np.flatnonzero(np.isfinite(episodes))  # empty in rows written before the column existed
    steps = np.diff(np.concatenate([[0.0], episodes[counted]]))
    if steps.size and steps.min() <= 0:
        at = int(counted[int(np.argmax(steps <= 0))])
        return "damaged", (f"episodes is {episodes[at]:g} at generation {at} (line {at + 2}), expected more than "
                           "the generation before (cumulative episodes grow every generation)")
    every = int((cfg.get("evaluation") or {}).get("eval_every", 1) or 1)
    g = progress["champion_g"]
    for gen in range(rows):
        if (gen % every == 0 or gen == rows - 1) and not math.isfinite(g[gen]):
            return "damaged", (f"champion_g is empty or NaN at generation {gen} (line {gen + 2}), which the run "
                               "scores")
    return None


#: The order of the kinds of skipped seed in :func:`skipped_line`.
SKIPPED_KINDS = ("failed", "missing", "unfinished", "damaged")


def skipped_line(name: str, counts: dict[str, int], total: int, first: str = "") -> str:
    """The one line saying which seeds a table left out: ``"sweep: skipped 1 failed and 2 unfinished seed(s) of
    12"``, and the first unfinished or damaged one's file and reason (``first``) when there is one; "" when none
    was skipped."""
    parts = [f"{counts[k]} {k}" for k in SKIPPED_KINDS if counts.get(k)]
    if not parts:
        return ""
    what = parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]
    return f"{name}: skipped {what} seed(s) of {total}" + (f" ({first})" if first else "")


def finished_only(name: str, cfg: dict,
                  seeds: Sequence[tuple[int | str, dict[str, np.ndarray]]]) -> tuple[list[int], str]:
    """Of a run folder's ``(seed index, progress columns)`` pairs (the seeds that have a progress.csv), the
    positions of the finished ones (:func:`seed_problem`), and the :func:`skipped_line` about the others and
    the seeds with no progress.csv ("" when every seed of ``cfg`` is finished)."""
    counts = {"missing": int(cfg["seeds"]) - len(seeds)}
    kept, first = [], ""
    for i, (k, progress) in enumerate(seeds):
        problem = seed_problem(progress, cfg)
        if problem is None:
            kept.append(i)
            continue
        counts[problem[0]] = counts.get(problem[0], 0) + 1
        first = first or f"seed_{k}/progress.csv: {problem[1]}"
    return kept, skipped_line(name, counts, int(cfg["seeds"]), first)


def failed_seeds(folder: Path) -> set[tuple[str, int]]:
    """The ``(run folder name, seed index)`` jobs ``index.csv`` of a sweep folder records as failed; none when
    it is missing or unreadable (it may lag behind; the run folders are what is read)."""
    try:
        rows = list(csv.reader(io.StringIO(read_text(Path(folder) / "index.csv"))))
    except (ResultFileError, csv.Error):
        return set()
    if not rows or "status" not in rows[0] or "folder" not in rows[0]:
        return set()
    st, at = rows[0].index("status"), rows[0].index("folder")
    out = set()
    for r in rows[1:]:
        if len(r) > max(st, at) and r[st] == "failed":
            run, _, seed = r[at].rpartition("/seed_")
            if run and seed.isdigit():
                out.add((run, int(seed)))
    return out


def _finished_seeds(folder: Path, cfg: dict, failed: set[tuple[str, int]],
                    counts: dict[str, int]) -> tuple[list[SeedProgress], str]:
    """The finished seeds of a run; ``counts`` gains the skipped ones by kind. Also the first unfinished or
    damaged seed's file and reason ("" when none)."""
    seeds, first = [], ""
    for k in range(int(cfg.get("seeds", 1))):
        path = seed_dir(folder, k) / "progress.csv"
        if not path.is_file():
            kind = "failed" if (folder.name, k) in failed else "missing"
            counts[kind] = counts.get(kind, 0) + 1
            continue
        try:  # rows repeated or out of order are refused there, naming the line
            progress = read_progress(path)
        except ResultFileError as exc:
            raise SweepFolderError(f"{exc}; a rerun of the sweep rewrites it from its checkpoint") from None
        problem = seed_problem(progress, cfg)
        if problem is not None:
            kind = "failed" if (folder.name, k) in failed else problem[0]
            counts[kind] = counts.get(kind, 0) + 1
            first = first or f"{folder.name}/seed_{k}/progress.csv: {problem[1]}"
            continue
        seeds.append(SeedProgress(k, path.parent, progress))
    return seeds, first


def read_sweep_folder(path: str | Path | Sequence[str | Path],
                      warn: Callable[[str], None] | None = None) -> SweepFolder:
    """Read a sweep folder: every ``*/config.yaml`` run, its grid values and its finished seeds.

    ``path`` may also be several sweep folders, read as one sweep: their runs pooled, as when a later sweep
    adds cells to an earlier one on the same seeds (``python -m cceea.summary SWEEP SWEEP ...``). A key that
    some runs' saved configs have and others' lack (configs written before the key existed) reads as its
    default in the latter, which is what those runs ran with, so runs of different versions group together.
    ``warn`` receives the one line per folder about skipped seeds (default: stderr). SweepFolderError when a
    folder holds no run folder, or two folders (a copy, a link) hold the same run
    (:func:`cceea.sweep.spec.run_identity`).
    """
    folders = [Path(path)] if isinstance(path, str | Path) else [Path(p) for p in path]
    if not folders:
        raise SweepFolderError("no sweep folder given")
    from cceea.sweep.spec import run_identity

    runs, flat, lines = [], [], []
    identities: dict[str, Path] = {}
    for folder in dict.fromkeys(folders):
        if not folder.is_dir():
            raise SweepFolderError(f"{str(folder)!r}: no such folder")
        configs = sorted(folder.glob("*/config.yaml"))
        if not configs:
            raise SweepFolderError(f"{str(folder)!r}: not a sweep folder (no <run>/config.yaml inside)")
        counts: dict[str, int] = {}
        failed, first, total = failed_seeds(folder), "", 0
        for cfg_path in configs:
            try:
                cfg = yaml.safe_load(cfg_path.read_text(encoding="utf-8"))
            except (OSError, ValueError, yaml.YAMLError) as exc:  # ValueError: not UTF-8
                raise SweepFolderError(f"{str(cfg_path)!r}: cannot read the config ({type(exc).__name__})") from None
            if not isinstance(cfg, dict) or "generations" not in cfg:
                raise SweepFolderError(f"{str(cfg_path)!r}: not a resolved run config (no 'generations')")
            twin = identities.setdefault(run_identity(cfg), cfg_path.parent)
            if twin != cfg_path.parent:  # a copy or a link of a run folder: its seeds would count twice
                raise SweepFolderError(f"{str(twin)!r} and {str(cfg_path.parent)!r} hold the same run (one config "
                                       "and seeds); move one away, or its seeds count twice")
            seeds, problem = _finished_seeds(cfg_path.parent, cfg, failed, counts)
            first = first or problem
            total += int(cfg.get("seeds", 1))
            runs.append(SweepRun(cfg_path.parent, cfg, {}, seeds))
            flat.append(flatten_config(cfg))
        lines.append(skipped_line(folder.name, counts, total, first))
    order = sorted(range(len(runs)), key=lambda i: (runs[i].folder.name, str(runs[i].folder)))
    runs, flat = [runs[i] for i in order], [flat[i] for i in order]  # by run name, across the folders too
    keys = list(dict.fromkeys(k for f in flat for k in f))  # config order, first run first
    _fill_defaults(flat, keys)
    grid = [k for k in keys if not _ignored(k) and len({f.get(k) for f in flat}) > 1]
    declared = list(dict.fromkeys(k for folder in folders for k in _declared_grid(folder)))
    grid.sort(key=lambda k: declared.index(k) if k in declared else len(declared))
    for run, f in zip(runs, flat, strict=True):
        run.values = {k: f.get(k) for k in grid}
    for line in lines:
        if line:
            (warn or _stderr)(line)
    return SweepFolder(folders[0], runs, grid, _primary_keys(grid, flat))


def _fill_defaults(flat: list[dict[str, Any]], keys: Sequence[str]) -> None:
    """Give each flattened run config the default of every key in ``keys`` it lacks (a config written before
    the key existed ran with its default); keys with no default stay missing."""
    if all(len(f) == len(keys) for f in flat):
        return
    from cceea.running.config import resolve_config

    defaults = flatten_config(resolve_config({}))
    for f in flat:
        for k in keys:
            if k not in f and k in defaults:
                f[k] = defaults[k]


def _declared_grid(folder: Path) -> list[str]:
    """The keys of ``sweep.yaml``'s ``grid:`` (and ``zip:`` groups), or none when there is no readable one."""
    try:
        spec = yaml.safe_load((folder / "sweep.yaml").read_text(encoding="utf-8"))
    except (OSError, ValueError, yaml.YAMLError):  # ValueError: not UTF-8; only the keys' order is lost
        return []
    out: list[str] = []
    for section in ("grid", "zip"):
        node = spec.get(section) if isinstance(spec, dict) else None
        for item in node if isinstance(node, list) else [node]:
            if isinstance(item, dict):
                out += [str(k) for k in item]
    return out


def _primary_keys(grid: list[str], flat: list[dict[str, Any]]) -> list[str]:
    """``grid`` without the keys whose value is a function of the remaining keys' values (dropped last first)."""
    keep = list(grid)
    for key in reversed(grid):
        others = [k for k in keep if k != key]
        seen: dict[tuple, Any] = {}
        if all(seen.setdefault(tuple(f.get(k) for k in others), f.get(key)) == f.get(key) for f in flat):
            keep = others
    return keep


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


def check_keys(sweep: SweepFolder, keys: Sequence[str], option: str) -> None:
    """SweepFolderError unless every key is one of the sweep's grid keys."""
    for key in keys:
        if key not in sweep.grid_keys:
            allowed = ", ".join(sweep.grid_keys) if sweep.grid_keys else "none: every run has the same config"
            raise SweepFolderError(f"{option} {key!r}: not a grid key of {sweep.folder.name}; grid keys: {allowed}")


def group_runs(sweep: SweepFolder, by: Sequence[str]) -> dict[tuple, list[SweepRun]]:
    """The runs grouped by their values of the grid keys ``by`` (groups in order of first appearance)."""
    check_keys(sweep, by, "--by")
    groups: dict[tuple, list[SweepRun]] = {}
    for run in sweep.runs:
        groups.setdefault(tuple(run.values[k] for k in by), []).append(run)
    return groups


def select_runs(sweep: SweepFolder, where: Sequence[str], option: str = "--where") -> SweepFolder:
    """The sweep with only the runs whose grid values match ``where`` (``KEY=VALUE`` strings): values of one
    key are alternatives (``learner.name=ga learner.name=pg`` keeps both learners), different keys must all
    match."""
    wanted: dict[str, list[Any]] = {}
    for text in where:
        key, value = parse_assignment(sweep, text, option)
        wanted.setdefault(key, []).append(value)
    runs = [r for r in sweep.runs if all(r.values[k] in vs for k, vs in wanted.items())]
    if not runs:
        raise SweepFolderError(f"{option} {' '.join(where)}: no run of {sweep.folder} has all these values")
    return dataclasses.replace(sweep, runs=runs)


def parse_assignment(sweep: SweepFolder, text: str, option: str = "--baseline") -> tuple[str, Any]:
    """``KEY=VALUE`` naming a grid key and one of its values in the sweep, as ``(key, value)``."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise SweepFolderError(f"{option} {text!r}: expected KEY=VALUE, e.g. {option} reward.selector=uniform")
    check_keys(sweep, [key], option)
    values = list(dict.fromkeys(run.values[key] for run in sweep.runs))
    raw = raw.strip()
    try:
        typed = _hashable(read_value(raw))  # as --set and the sweep file read it: 2e0 is 2
    except yaml.YAMLError:
        typed = raw
    for v in values:  # true is not 1: a bool matches a bool only
        if format_value(v) == raw or (v == typed and isinstance(v, bool) == isinstance(typed, bool)):
            return key, v
    raise SweepFolderError(f"{option} {text!r}: {key} has values {', '.join(format_value(v) for v in values)}")

