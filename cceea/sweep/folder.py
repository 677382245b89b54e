"""Reading a sweep's results folder for the statistics and the plots.

A sweep folder ``results/<sweep>/`` holds one ordinary results folder per run, ``<sweep>/<run>/config.yaml``
and ``<run>/seed_<k>/progress.csv`` (DESIGN.md section 7). Runs are found by their ``config.yaml`` (never by
``index.csv``, which may lag behind); the *grid keys* are the dotted config keys whose values differ between
runs, leaving out ``name``, ``seed``, ``seeds`` and ``parallel.*``, which never change what a run computes.
A seed counts once its ``progress.csv`` has every generation the config asks for; missing and unfinished
seeds are skipped, and :func:`read_sweep_folder` says how many in one line on stderr.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cceea.config import flatten, read_value
from cceea.results import ResultFileError, read_progress, seed_dir

__all__ = ["IGNORED_KEYS", "SweepFolderError", "SeedProgress", "SweepRun", "SweepFolder", "is_sweep_folder",
           "select_runs", "flatten_config",
           "format_value", "read_sweep_folder", "check_keys", "group_runs", "parse_assignment"]

#: Dotted keys (or prefixes ending in a dot) that never make runs different.
IGNORED_KEYS = ("name", "seed", "seeds", "parallel.")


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


def _hashable(v: Any) -> Any:
    return tuple(_hashable(x) for x in v) if isinstance(v, list | tuple) else v


def flatten_config(cfg: dict) -> dict[str, Any]:
    """A nested config as ``{dotted key: value}`` (:func:`cceea.config.flatten`), lists made tuples so that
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


def _finished_seeds(folder: Path, cfg: dict) -> tuple[list[SeedProgress], int, int]:
    """The finished seeds of a run, and how many were missing and unfinished."""
    seeds, missing, unfinished = [], 0, 0
    for k in range(int(cfg.get("seeds", 1))):
        path = seed_dir(folder, k) / "progress.csv"
        if not path.is_file():
            missing += 1
            continue
        try:  # rows repeated or out of order are refused there, naming the line
            progress = read_progress(path)
        except ResultFileError as exc:
            raise SweepFolderError(f"{exc}; a rerun of the sweep rewrites it from its checkpoint") from None
        if len(progress["generation"]) < int(cfg["generations"]):
            unfinished += 1
            continue
        seeds.append(SeedProgress(k, path.parent, progress))
    return seeds, missing, unfinished


def read_sweep_folder(path: str | Path, warn: Callable[[str], None] | None = None) -> SweepFolder:
    """Read a sweep folder: every ``*/config.yaml`` run, its grid values and its finished seeds.

    ``warn`` receives the one line about skipped seeds (default: stderr). SweepFolderError when ``path`` holds no
    run folder.
    """
    folder = Path(path)
    if not folder.is_dir():
        raise SweepFolderError(f"{str(folder)!r}: no such folder")
    configs = sorted(folder.glob("*/config.yaml"))
    if not configs:
        raise SweepFolderError(f"{str(folder)!r}: not a sweep folder (no <run>/config.yaml inside)")
    runs, flat = [], []
    missing = unfinished = 0
    for cfg_path in configs:
        try:
            cfg = yaml.safe_load(cfg_path.read_text())
        except (OSError, yaml.YAMLError) as exc:
            raise SweepFolderError(f"{str(cfg_path)!r}: cannot read the config ({type(exc).__name__})") from None
        if not isinstance(cfg, dict) or "generations" not in cfg:
            raise SweepFolderError(f"{str(cfg_path)!r}: not a resolved run config (no 'generations')")
        seeds, m, u = _finished_seeds(cfg_path.parent, cfg)
        missing, unfinished = missing + m, unfinished + u
        runs.append(SweepRun(cfg_path.parent, cfg, {}, seeds))
        flat.append(flatten_config(cfg))
    keys = list(dict.fromkeys(k for f in flat for k in f))  # config order, first run first
    grid = [k for k in keys if not _ignored(k) and len({f.get(k) for f in flat}) > 1]
    declared = _declared_grid(folder)
    grid.sort(key=lambda k: declared.index(k) if k in declared else len(declared))
    for run, f in zip(runs, flat, strict=True):
        run.values = {k: f.get(k) for k in grid}
    if missing or unfinished:
        (warn or _stderr)(f"{folder.name}: skipped {missing} missing and {unfinished} unfinished seed(s) "
                          f"of {sum(int(r.config.get('seeds', 1)) for r in runs)}")
    return SweepFolder(folder, runs, grid, _primary_keys(grid, flat))


def _declared_grid(folder: Path) -> list[str]:
    """The keys of ``sweep.yaml``'s ``grid:`` (and ``zip:`` groups), or none when there is no readable one."""
    try:
        spec = yaml.safe_load((folder / "sweep.yaml").read_text())
    except (OSError, yaml.YAMLError):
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
    """The sweep with only the runs whose grid values match every ``KEY=VALUE`` of ``where``."""
    pairs = [parse_assignment(sweep, text, option) for text in where]
    runs = [r for r in sweep.runs if all(r.values[k] == v for k, v in pairs)]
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

