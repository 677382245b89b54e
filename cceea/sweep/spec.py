"""Sweep files: read one, expand its grid into runs, name the runs, and validate every run's config.

A sweep file::

    name: selectors               # results/<name>/ unless --out
    base: runs/quick.yaml         # a config path (relative to the sweep file, else the working directory)
                                  # or an inline mapping of config keys
    seeds: 2                      # seeds of every run (default: the base config's)
    set:                          # dotted keys every run gets (optional)
      generations: 20
    grid:                         # the product of these lists (optional)
      reward.selector: [uniform, dmcs]
      domain.types: [2, 3]
    zip:                          # keys that vary together: equal-length lists, one factor of the product
      reward.shaping: [dpp, global]
      evaluation.eval_every: [1, 5]
    slurm: {partition: cpu}       # options of the slurm backend (see cceea.sweep.runner)

``zip`` may also be a list of such groups. Unless the sweep sets a ``parallel.*`` key, every run is serial
with one worker: a sweep's parallelism is its jobs.

A run's identity is its resolved config (:func:`run_identity`), not its folder name: grid values that
resolve to one config (``100`` and ``1e2``, ``15`` and ``15.0``) are refused as duplicates, and a rerun finds
a run trained before under another folder name. ``name`` and ``seeds`` are the sweep's own: they cannot
be set or varied like config keys.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import itertools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from cceea.running.config import (
    DEFAULTS,
    RESUMABLE_KEYS,
    ConfigError,
    check_name,
    flatten,
    load_yaml,
    parse_override,
    read_yaml_text,
    resolve_config,
)
from cceea.running.memory import available_memory, check_memory

__all__ = ["SweepError", "Sweep", "Run", "load_sweep", "grid_sweep", "parse_grid", "expand", "run_names",
           "run_identity", "SWEEP_KEYS", "MAX_JOBS"]

SWEEP_KEYS = ("name", "base", "seeds", "set", "grid", "zip", "slurm")
_SERIAL = {"backend": "serial", "workers": 1, "address": None}
_SAFE = re.compile(r"[^A-Za-z0-9._+-]")
_MAX_NAME = 64
#: The most (run, seed) jobs one sweep may have: the job list, index.csv and --dry-run are held in memory.
MAX_JOBS = 1_000_000
_MAX_ERRORS = 20  # lines of run errors printed; the rest are counted


class SweepError(ValueError):
    """Problems with a sweep: one line each (``lines``), so the CLI prints them all and exits 2."""

    def __init__(self, lines: list[str] | str):
        self.lines = [lines] if isinstance(lines, str) else list(lines)
        super().__init__("; ".join(self.lines))


@dataclass
class Run:
    """One expanded run: its folder name, its grid values, its resolved config (``seeds`` set) and its
    identity (:func:`run_identity` of the config)."""

    name: str
    values: dict[str, Any]
    config: dict[str, Any]
    identity: str = ""


@dataclass
class Sweep:
    """A sweep file, expanded."""

    name: str
    source: Path | None  # the sweep file, if there is one
    base: dict[str, Any] | str  # the inline mapping, or the base config's path as resolved
    seeds: int | None
    fixed: dict[str, Any]
    grid: dict[str, list]
    zips: list[dict[str, list]]
    runs: list[Run] = field(default_factory=list)
    slurm: dict[str, Any] = field(default_factory=dict)
    cli_keys: list[str] = field(default_factory=list)  # the keys of ``fixed`` that came from --set

    @property
    def keys(self) -> list[str]:
        """The dotted keys that vary between runs, grid first, in the file's order."""
        return list(self.grid) + [k for z in self.zips for k in z]

    def expanded(self) -> dict[str, Any]:
        """The sweep as written to ``sweep.yaml``: the file's fields plus every run with its values."""
        return {"name": self.name, "source": str(self.source) if self.source else None, "base": self.base,
                "seeds": self.seeds, "set": self.fixed, "grid": self.grid, "zip": self.zips,
                "runs": [{"run": r.name, "folder": r.name, "seeds": r.config["seeds"], "values": r.values,
                          "identity": r.identity} for r in self.runs]}


def _list_of_values(key: str, where: str, values: Any) -> list:
    if not isinstance(key, str) or not all(key.split(".")):
        raise SweepError(f"{where}: keys must be dotted config keys such as domain.types, got {key!r}")
    if not isinstance(values, list) or not values:
        raise SweepError(f"{where}.{key}: expected a non-empty list of values, got {values!r}")
    return values


def _run_config_given(source: Path | None) -> str:
    """The line for a run config given where a sweep file goes: how to sweep it from the command line."""
    sweep = _program()
    run = "cceea run" if sweep.startswith("cceea ") else "python -m cceea.run"
    path = str(source) if source is not None else "CONFIG"
    return (f"{path} is a run config, not a sweep file: sweep it with {sweep} {path} --grid KEY=A,B [--grid ...] "
            f"[--seeds N] (e.g. --grid reward.selector=uniform,dmcs), or train it alone with {run} {path}")


def _sweep_only_keys(data: dict) -> list[str]:
    """The keys of ``data`` only a sweep file has (``base``, ``grid``, ...: not ``name`` or ``seeds``)."""
    return [k for k in data if k in SWEEP_KEYS and k not in DEFAULTS]


def _parse(data: dict, source: Path | None) -> Sweep:
    unknown = [k for k in data if k not in SWEEP_KEYS]
    if any(k in DEFAULTS for k in unknown) and not _sweep_only_keys(data):  # run config keys and none of a sweep's own
        raise SweepError(_run_config_given(source))
    if unknown:
        raise SweepError(f"sweep: unknown key {unknown[0]!r}; allowed: {', '.join(SWEEP_KEYS)}")
    try:
        name = check_name(data.get("name"), "sweep name")  # it names the folder results/<name>
    except ConfigError as exc:
        raise SweepError(str(exc)) from None
    seeds = data.get("seeds")
    if isinstance(seeds, float) and seeds.is_integer():  # 1e1, as a config's seeds: 1e1 is read
        seeds = int(seeds)
    if seeds is not None and (isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1):
        raise SweepError(f"sweep seeds: expected an integer >= 1, got {seeds!r}")
    base = data.get("base", {})
    if isinstance(base, str):
        candidates = ([source.parent / base] if source else []) + [Path(base)]
        found = next((p for p in candidates if p.is_file()), None)
        if found is None:
            raise SweepError(f"sweep base: config file {base!r} not found next to the sweep file nor in the "
                             "working directory")
        base = str(found.resolve())
    elif base is None:
        base = {}
    elif not isinstance(base, dict):
        raise SweepError(f"sweep base: expected a config path or a mapping of config keys, got {base!r}")
    fixed = data.get("set") or {}
    if not isinstance(fixed, dict):
        raise SweepError(f"sweep set: expected a mapping of dotted keys to values, got {fixed!r}")
    grid = data.get("grid") or {}
    if not isinstance(grid, dict):
        raise SweepError(f"sweep grid: expected a mapping of dotted keys to lists of values, got {grid!r}")
    for k, v in grid.items():
        _list_of_values(k, "grid", v)
    zips = data.get("zip") or []
    zips = [zips] if isinstance(zips, dict) else zips
    if not isinstance(zips, list) or not all(isinstance(z, dict) and z for z in zips):
        raise SweepError("sweep zip: expected a mapping of dotted keys to equal-length lists (or a list of them)")
    for z in zips:
        lengths = {k: len(_list_of_values(k, "zip", v)) for k, v in z.items()}
        if len(set(lengths.values())) > 1:
            raise SweepError(f"sweep zip: the lists of a group vary together and must have one length, got "
                             f"{', '.join(f'{k}: {n}' for k, n in lengths.items())}")
    seen: dict[str, str] = {}
    for where, keys in [("set", fixed), ("grid", grid)] + [("zip", z) for z in zips]:
        for k in keys:
            _check_own_field(k, f"sweep {where}")
            if k in seen:
                raise SweepError(f"sweep: key {k!r} is in both {seen[k]} and {where}; give it in one place")
            seen[k] = where
    slurm = data.get("slurm") or {}
    if not isinstance(slurm, dict):
        raise SweepError(f"sweep slurm: expected a mapping of submitit options, got {slurm!r}")
    return Sweep(name, source, base, seeds, dict(fixed), dict(grid), [dict(z) for z in zips], slurm=dict(slurm))


def _check_own_field(key: Any, where: str) -> None:
    """SweepError for ``name`` and ``seeds``: the sweep sets them itself, so a value here would be lost."""
    if key == "name":
        raise SweepError(f"{where}: 'name' cannot be set or varied: each run is named after its grid values "
                         "(the sweep's own name: names its folder)")
    if key == "seeds":
        raise SweepError(f"{where}: 'seeds' is the sweep's own field: write seeds: N at the top of the sweep file "
                         "or pass --seeds N")


@functools.cache
def _defaults() -> dict[str, Any]:
    return resolve_config()  # every key, with the selectors' option sections


def _check_key(base: dict, dotted: str, where: str) -> None:
    """SweepError when ``dotted`` goes below a value (``domain.rovers.x``) or names a whole section, as
    ``cceea.run --set`` refuses them; unknown keys are left to :func:`cceea.running.config.resolve_config`."""
    parts = dotted.split(".")
    node: Any = base
    default: Any = _defaults()
    for i, part in enumerate(parts):
        here = ".".join(parts[: i + 1])
        default = default.get(part) if isinstance(default, dict) else None
        node = node.get(part) if isinstance(node, dict) else None
        last = i == len(parts) - 1
        if not last and ((default is not None and not isinstance(default, dict))
                         or (node is not None and not isinstance(node, dict))):
            shown = node if node is not None and not isinstance(node, dict) else default
            raise SweepError(f"{where} {dotted}: unknown key: {here} is a value ({shown!r}), not a section")
        if last and isinstance(default, dict):
            example = f", e.g. {here}.{next(iter(default))}" if default else ""
            raise SweepError(f"{where} {dotted}: is a section; set one of its keys{example}")


def _set_in(mapping: dict, dotted: str, value: Any) -> None:
    node = mapping
    parts = dotted.split(".")
    for part in parts[:-1]:
        if node.get(part) is None:
            node[part] = {}
        node = node[part]  # _check_key has made sure this is a mapping
    node[parts[-1]] = copy.deepcopy(value)


def _canonical(v: Any) -> Any:
    """A value with numbers normalised: 15.0 is 15 and 1e2 is 100 (bools stay bools)."""
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, float):
        return int(v) if v.is_integer() else v
    if isinstance(v, int):
        return v
    if isinstance(v, list | tuple):
        return [_canonical(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _canonical(x) for k, x in v.items()}
    return repr(v)


def run_identity(cfg: dict[str, Any]) -> str:
    """The identity of a resolved run config: a hash of every key that changes what the run computes.

    ``name`` and the keys a resume may change (generations, seeds, checkpoint_every, parallel.*, logging.*) are
    left out, and numbers are normalised (``15 == 15.0``), so two configs with the same identity are one run.
    """
    flat = {k: _canonical(v) for k, v in flatten(cfg).items() if k != "name" and not k.startswith(RESUMABLE_KEYS)}
    text = json.dumps(sorted(flat.items()), separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------------------------- names


def _value_text(v: Any) -> tuple[str, bool]:
    """A filesystem-safe rendering of one grid value, and whether it is faithful (no information lost)."""
    if isinstance(v, bool) or v is None:
        return yaml.safe_dump(v).split("\n")[0], True
    if isinstance(v, int | float):
        text = repr(v)
    elif isinstance(v, str):
        text = v
        try:
            reads_as_string = bool(v) and isinstance(yaml.safe_load(v), str)
        except yaml.YAMLError:
            reads_as_string = False
        if not reads_as_string:  # "3" the string is not 3 the number
            return _SAFE.sub("", v) or "x", False
    elif isinstance(v, list) and all(isinstance(x, int | float | str) and not isinstance(x, bool) for x in v):
        parts = [_value_text(x) for x in v]
        return "-".join(p for p, _ in parts), all(ok for _, ok in parts) and len(v) > 0
    else:
        return "x", False
    safe = _SAFE.sub("", text)
    return safe or "x", safe == text


def short_key(key: str) -> str:
    """A dotted key's last part, or its section's name for a key that is a section's ``name``
    (``learner.name`` is ``learner``): what run names and legends call a key."""
    parts = key.split(".")
    return parts[-2] if parts[-1] == "name" and len(parts) > 1 else parts[-1]


def _key_labels(keys: list[str]) -> dict[str, str]:
    """The shortest dotted suffix of each key that no other key of the sweep shares (a section's ``name`` is
    called by its section, :func:`short_key`)."""
    labels = {}
    for k in keys:
        parts = k.split(".")
        short = short_key(k)
        if short != parts[-1] and sum(1 for other in keys if short_key(other) == short) == 1:
            labels[k] = _SAFE.sub("", short)
            continue
        for n in range(1, len(parts) + 1):
            label = ".".join(parts[-n:])
            if sum(1 for other in keys if other == label or other.endswith("." + label)) == 1:
                break
        labels[k] = _SAFE.sub("", label.replace(".", "-"))
    return labels


def _hash(values: dict[str, Any]) -> str:
    text = json.dumps(sorted(values.items()), default=repr, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:8]


def run_names(keys: list[str], assignments: list[dict[str, Any]]) -> list[str]:
    """Folder names for runs with these grid values: ``label-value`` pairs joined by ``_`` (e.g.
    ``selector-dmcs_types-3``), a hash added when a value cannot be written faithfully and used alone
    when the name would be long. A name depends only on the keys and its own values, so it stays the same
    when the grid gains values."""
    labels = _key_labels(keys)
    names = []
    for values in assignments:
        if not values:
            names.append("base")
            continue
        pieces, faithful = [], True
        for k in keys:
            text, ok = _value_text(values[k])
            pieces.append(f"{labels[k]}-{text}")
            faithful &= ok
        name = "_".join(pieces)
        if len(name) > _MAX_NAME:
            name = f"{name[:_MAX_NAME - 9].rstrip('_-.')}_{_hash(values)}"
        elif not faithful:
            name = f"{name}_{_hash(values)}"
        names.append(name)
    # Distinct values with equal names (possible only through separators inside values): add the hash.
    counts: dict[str, int] = {}
    for n in names:
        counts[n] = counts.get(n, 0) + 1
    return [f"{n}_{_hash(v)}" if counts[n] > 1 else n for n, v in zip(names, assignments, strict=True)]


# ---------------------------------------------------------------------------------------------- expansion


def _run_count(sweep: Sweep) -> int:
    n = 1
    for vals in sweep.grid.values():
        n *= len(vals)
    for z in sweep.zips:
        n *= len(next(iter(z.values())))
    return n


def _load_base(sweep: Sweep) -> dict[str, Any]:
    if not isinstance(sweep.base, str):
        return copy.deepcopy(sweep.base)
    try:
        return load_yaml(sweep.base)
    except ConfigError as exc:
        raise SweepError(f"sweep base: {exc}") from None


def _unsatisfiable(cfg: dict[str, Any], memo: dict[tuple[str, int], str | None]) -> str | None:
    """Why some seed of the run can never score (its rover types cannot meet a POI's needs), or None."""
    from cceea.running.api import check_seeds_satisfiable

    world = json.dumps(_canonical(cfg["domain"]), sort_keys=True)
    for k in range(cfg["seeds"]):
        key = (world, cfg["seed"] + k)  # the draw depends on the world and the seed only
        if key not in memo:
            try:
                check_seeds_satisfiable(cfg, [k])
                memo[key] = None
            except ConfigError as exc:
                memo[key] = str(exc)
        if memo[key]:
            return memo[key]
    return None


def expand(sweep: Sweep) -> list[Run]:
    """Every run of the sweep with its config resolved and every seed checked to be satisfiable;
    SweepError lists every run whose config is bad and every two runs that are the same run."""
    n_runs = _run_count(sweep)
    seeds = sweep.seeds
    if n_runs * (seeds or 1) > MAX_JOBS:
        raise SweepError(f"sweep: {n_runs} run(s) x {seeds or 1} seed(s) is {n_runs * (seeds or 1)} jobs; at most "
                         f"{MAX_JOBS} are allowed (split the sweep, or use fewer values or seeds)")
    base = _load_base(sweep)
    for where, keys in [("set", sweep.fixed), ("grid", sweep.grid)] + [("zip", z) for z in sweep.zips]:
        for k in keys:
            _check_key(base, k, "--set" if where == "set" and k in sweep.cli_keys else f"sweep {where}")
    factors: list[list[dict[str, Any]]] = [[{k: v} for v in vals] for k, vals in sweep.grid.items()]
    for z in sweep.zips:
        keys = list(z)
        factors.append([dict(zip(keys, row, strict=True)) for row in zip(*z.values(), strict=True)])
    assignments = [dict(kv for part in combo for kv in part.items()) for combo in itertools.product(*factors)]
    names = run_names(sweep.keys, assignments)
    sets_parallel = any(k == "parallel" or k.startswith("parallel.") for k in [*sweep.fixed, *sweep.keys])
    runs: list[Run] = []
    errors: list[str] = []
    seen: dict[str, dict] = {}
    identities: dict[str, Run] = {}
    memo: dict[tuple[str, int], str | None] = {}
    room = available_memory()
    for name, values in zip(names, assignments, strict=True):
        if name in seen:
            errors.append(f"run {name}: the grid gives the same values twice ({values})")
            continue
        seen[name] = values
        mapping = copy.deepcopy(base)
        if not sets_parallel:
            mapping["parallel"] = dict(_SERIAL)  # a sweep's parallelism is its jobs
        for k, v in [*sweep.fixed.items(), *values.items()]:
            _set_in(mapping, k, v)
        mapping["name"] = name
        if seeds is not None:
            mapping["seeds"] = seeds
        try:
            cfg = resolve_config(mapping)
            check_memory(cfg, available=room)  # each run's job holds one run's arrays
        except ConfigError as exc:
            errors.append(f"run {name}: {exc}")
            continue
        if seeds is None and n_runs * cfg["seeds"] > MAX_JOBS:
            raise SweepError(f"sweep: {n_runs} run(s) x {cfg['seeds']} seed(s) of the base config is more than "
                             f"{MAX_JOBS} jobs (split the sweep, or use fewer values or seeds)")
        run = Run(name, values, cfg, run_identity(cfg))
        twin = identities.get(run.identity)
        if twin is not None:
            errors.append(_same_run(twin, run))
            continue
        identities[run.identity] = run
        why = _unsatisfiable(cfg, memo)
        if why:
            errors.append(f"run {name}: {why}")
            continue
        runs.append(run)
    if errors:
        more = len(errors) - _MAX_ERRORS
        raise SweepError(errors[:_MAX_ERRORS] + ([f"... and {more} more error(s) like these"] if more > 0 else []))
    return runs


def _same_run(first: Run, second: Run) -> str:
    """The line for two runs of a sweep that are one run."""
    a, b = flatten(first.config), flatten(second.config)
    differ = [k for k in a if k != "name" and _canonical(a[k]) != _canonical(b.get(k))]
    if differ:  # only keys a resume may change: the longer run holds the shorter
        return (f"runs {first.name} and {second.name} differ only in {', '.join(differ)}, which change no number a "
                "run computes (a longer run extends a shorter one: train the longest; summary --horizon GEN "
                "reports a shorter horizon)")
    return (f"runs {first.name} and {second.name} are the same run: {_shown(first.values)} and "
            f"{_shown(second.values)} resolve to one config; give each value once")


def _shown(values: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in values.items())


def load_sweep(source: str | Path | dict[str, Any], overrides: list[str] | None = None,
               seeds: int | None = None) -> Sweep:
    """Read a sweep file (or mapping), expand it and validate every run; raises :class:`SweepError`.

    ``overrides`` (``key=value``, as ``--set``) join the file's ``set:`` for every run, and ``seeds``
    replaces its ``seeds``; neither may name a key the grid varies.
    """
    if isinstance(source, dict):
        data, path = source, None
    else:
        path = Path(source)
        data = _read_file(path, "sweep file")
    if not data and path is not None:
        raise SweepError(f"sweep file {str(path)!r} is empty; a sweep needs at least name: and base: (a config "
                         "path or mapping)")
    sweep = _parse(data, path)
    for text in overrides or []:
        try:
            key, value = parse_override(text)
        except ConfigError as exc:
            raise SweepError(str(exc)) from None
        if key in sweep.keys:
            raise SweepError(f"--set {key}: the sweep's grid varies this key; change its values in the sweep file")
        _check_own_field(key, f"--set {key}")
        sweep.fixed[key] = value
        sweep.cli_keys.append(key)
    if seeds is not None:
        sweep.seeds = seeds
    sweep.runs = expand(sweep)
    return sweep


def _read_file(path: Path, what: str) -> dict[str, Any]:
    """The mapping of the YAML file given on the command line (``what``: "sweep file" or "config file");
    SweepError, one line, for a folder (how to continue the sweep it may hold) or a file that is not one."""
    if path.is_dir():
        raise SweepError(_folder_given(path))
    try:
        return load_yaml(path)
    except ConfigError as exc:
        raise SweepError(str(exc).replace("config file", what, 1)) from None


def _folder_given(path: Path) -> str:
    """The line for a folder given where the sweep file goes: how to continue the sweep it may hold."""
    try:
        source = yaml.safe_load((path / "sweep.yaml").read_text()).get("source")
    except (OSError, yaml.YAMLError, AttributeError):
        source = None
    if source:
        return (f"sweep file {str(path)!r} is a folder; to continue the sweep it holds, rerun its sweep file: "
                f"{_program()} {source} --out {path}")
    return (f"sweep file {str(path)!r} is a folder; give a sweep YAML file (a sweep is continued by rerunning "
            "the same command)")


# ---------------------------------------------------------------------------------------------- --grid


def parse_grid(texts: list[str]) -> dict[str, list]:
    """``--grid KEY=A,B`` arguments as a sweep file's ``grid:`` (key -> values, in the order given). The
    values are read as one YAML flow list, as config values are read: ``domain.types=3,9`` is [3, 9], and
    brackets keep a list value whole (``reward.dmcs.alpha=[1,1,1],[100,1,1]``)."""
    grid: dict[str, list] = {}
    for text in texts:
        key, sep, raw = text.partition("=")
        key = key.strip()
        if not sep or not key or not all(part.strip() for part in key.split(".")):
            raise SweepError(f"--grid {text!r}: expected KEY=A,B with a dotted config key, e.g. --grid "
                             "reward.selector=uniform,dmcs")
        try:
            values = read_yaml_text(f"[{raw}]") if raw.strip() else None
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise SweepError(f"--grid {text!r}: the values are not a comma-separated list ({problem}); quote a "
                             "list value in brackets, e.g. --grid 'reward.dmcs.alpha=[1,1,1],[100,1,1]'") from None
        if not values:
            raise SweepError(f"--grid {text!r}: give one or more comma-separated values after '='")
        if key in grid:
            raise SweepError(f"--grid {key}: given twice; give all its values in one --grid {key}=A,B")
        grid[key] = values
    return grid


def grid_sweep(config: str | Path, grid: list[str], overrides: list[str] | None = None,
               seeds: int | None = None) -> Sweep:
    """The sweep of ``cceea sweep CONFIG --grid KEY=A,B ... [--seeds N]``: exactly the sweep file ``{name:
    <config's name>_by_<grid labels>, base: CONFIG, seeds: N, grid: {KEY: [A, B], ...}}`` would give (its
    runs, their folder names and identities), with ``overrides`` as its ``--set``."""
    path = Path(config)
    data = _read_file(path, "config file")
    own = _sweep_only_keys(data)
    if own:
        raise SweepError(f"--grid takes a run config; {str(path)!r} is a sweep file (it has {own[0]}:): put the "
                         f"values in its grid: and run {_program()} {path}")
    values = parse_grid(grid)
    try:
        name = resolve_config(path)["name"]
    except ConfigError as exc:
        raise SweepError(f"{path}: {exc}") from None
    known = flatten(_defaults())
    for key, vals in values.items():  # an unknown key is one line, not one per run
        if key not in known:
            try:
                resolve_config(path, [f"{key}={json.dumps(_canonical(vals[0]))}"])
            except ConfigError as exc:
                raise SweepError(f"--grid {key}: {exc}") from None
    sweep_name = f"{name}_by_{'-'.join(_key_labels(list(values)).values())}"
    if len(sweep_name) > _MAX_NAME:
        sweep_name = f"{sweep_name[:_MAX_NAME - 9].rstrip('_-.')}_{_hash(values)}"
    return load_sweep({"name": sweep_name, "base": str(path), "seeds": seeds, "grid": values}, overrides)


def _program() -> str:
    """How the user called the sweep command (``cceea sweep`` or ``python -m cceea.sweep``), for its hints."""
    from cceea.cli_args import program_name

    return program_name("python -m cceea.sweep")
