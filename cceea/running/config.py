"""The one place for configuration defaults and validation.

A config is a nested mapping (read from YAML). :func:`resolve_config` merges it over :data:`DEFAULTS`,
applies dotted ``key=value`` overrides, checks every key, type and range, and returns a complete, plain
``dict`` (the "resolved config" written to every results folder). Any problem raises :class:`ConfigError`
with one line that names the key, what was given and what is allowed.
"""

from __future__ import annotations

import copy
import math
import re
import sys
from pathlib import Path
from typing import Any

import yaml

from cceea.learners import LEARNERS, LearnerError
from cceea.loop.operators import FITNESS_AGGREGATIONS, TEAM_FORMATIONS
from cceea.running.compat import check_one_spelling, current_key, layout_note, upgrade_config, upgrade_layout
from cceea.running.errors import ConfigError
from cfselectors import SELECTORS, OptionError, Selector, inactive_options, resolve_options
from cfselectors.base import did_you_mean
from domains.registry import domain_names, get_domain
from domains.rover import (
    CREDIT_NAMES,
    PRECISIONS,
    SHAPERS,
    STEPPING_STONE_RULES,
    InputError,
    RoverDomain,
    check_best_budget,
)

__all__ = ["BACKENDS", "PROGRESS_MODES", "DEFAULTS", "ConfigError", "resolve_config", "load_yaml", "parse_override",
           "read_value", "make_domain", "selector_options", "learner_options", "inactive_keys", "flatten",
           "run_difference", "RESUMABLE_KEYS", "RUNS_DIR", "config_file", "shapings", "uses_partners"]

#: Every key a config may set, with its default. Besides these, ``reward`` has one section per registered
#: selector that declares options (``reward.dmcs: {alpha: ..., ...}``), filled from the selector's own
#: declarations (cfselectors), so a config may set the options of selectors it does not use and be swept
#: over ``reward.selector``; ``learner`` likewise has one section per registered learner
#: (``learner.ga: {pop_size: ..., ...}``, from :data:`cceea.learners.LEARNERS`).
DEFAULTS: dict[str, Any] = {
    "name": "run",
    "seed": 0,
    "seeds": 1,
    "generations": 100,
    "checkpoint_every": 10,
    "domain": RoverDomain.defaults(),  # the rover domain's keys (domains.rover.DOMAIN_DEFAULTS)
    "policy": {"hidden": 10, "init_sigma": 1.0},
    "learner": {"name": "ga"},
    "ccea": {
        "teams_per_individual": 1,
        "team_formation": "random",
        "fitness_aggregation": "mean",
    },
    # then: a second shaping from the generation whose earlier generations played after_episodes training
    # episodes on (null: one shaping for the whole run); docs/guide/configs.md, "A switch of shaping"
    "reward": {"shaping": "dpp", "selector": "dmcs", "credit": "prefix", "samples": 1, "stepping_stones": "always",
               "then": {"after_episodes": None, "shaping": "difference"}},
    "evaluation": {"eval_every": 1, "test_worlds": 10},
    "parallel": {"backend": "serial", "workers": 1, "address": None},
    # exact: the library exp (bit-identical results); fast: domains.fastexp's vectorised exp in the policies
    # and partner draws from a counter-based stream inside numba (docs/guide/selectors.md, "Kernel precision")
    "kernel": {"precision": "exact"},
    # what a run shows and logs while it trains (cceea.running.loggers); changes no number it computes
    "logging": {"progress": "auto", "every": 1, "mlflow": False, "mlflow_uri": None, "mlflow_experiment": None},
}


# ---------------------------------------------------------------------------------------------- loading


class _ConfigLoader(yaml.SafeLoader):
    """PyYAML's safe loader with two changes a config needs: a repeated key in one mapping is an error
    (YAML says keys are unique; PyYAML keeps the last, so a second ``domain:`` block would silently replace
    the first), and ``1e9`` / ``1.0e9`` are numbers (YAML 1.2; YAML 1.1 wants ``1.0e+9``)."""


class _DuplicateKey(yaml.YAMLError):
    def __init__(self, key: Any, mark: Any):
        super().__init__(f"key {key!r} appears twice in one mapping")
        self.problem = f"key {key!r} appears twice in one mapping (the second would replace the first)"
        self.problem_mark = mark


def _unique_mapping(loader: _ConfigLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":  # ``<<: *anchor`` merges; keys written here override it
            continue
        key = loader.construct_object(key_node, deep=deep)
        try:
            if key in seen:
                raise _DuplicateKey(key, key_node.start_mark)
            seen.add(key)
        except TypeError:  # an unhashable key: the base constructor reports it
            break
    return loader.construct_mapping(node, deep=deep)


_ConfigLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)
# Exponent floats without a dot or an exponent sign (1e9, 2E-3, 1.0e9), which YAML 1.1 reads as strings.
_ConfigLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def read_yaml_text(text: str) -> Any:
    """Parse YAML text as configs are read (unique keys, ``1e9`` a number); raises ``yaml.YAMLError``."""
    return yaml.load(text, Loader=_ConfigLoader)  # noqa: S506 - a SafeLoader subclass


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML config file into a mapping.

    ConfigError when the file is missing, not UTF-8, not valid YAML, repeats a key, or is not a mapping.
    """
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"config file {str(p)!r} is a folder; give a YAML file (or --resume for a results folder)")
    if not p.is_file():
        raise ConfigError(f"config file {str(p)!r} does not exist")
    try:
        text = p.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"config file {str(p)!r} is not UTF-8 text (byte {exc.start}); save it as UTF-8") from None
    except OSError as exc:
        raise ConfigError(f"config file {str(p)!r} cannot be read: {exc.strerror}") from None
    try:
        data = read_yaml_text(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"config file {str(p)!r} is not valid YAML{where}: {problem}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"config file {str(p)!r} must hold a mapping of keys, got {type(data).__name__}")
    return data


#: The repository's ``runs/`` folder (run configs and sweep files): beside the packages in a checkout, which is
#: where an editable install (``pip install -e .``, as the README installs) imports them from.
RUNS_DIR = Path(__file__).resolve().parents[2] / "runs"


def config_file(name: str) -> Path:
    """The path of ``runs/<name>`` of the repository, found beside the imported packages, never in the working
    directory: ``train(config_file("quick"))`` trains ``runs/quick.yaml`` from any folder.

    ``name`` is relative to ``runs/``, with or without ``.yaml``: ``"quick"``, ``"paper/fig2_sparse"``,
    ``"study/fig3_selectors.yaml"`` (a sweep file). ConfigError, one line, for a name that is no file there
    (naming the configs there are) and when ``runs/`` is not beside the packages: they were installed from a
    wheel, which holds no ``runs/``, rather than from a clone.
    """
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(f"config_file: expected the name of a file of runs/ such as 'quick', got {name!r}"[:200])
    if not RUNS_DIR.is_dir():
        raise ConfigError("config_file: the imported cceea has no runs/ folder beside it (installed from a wheel?); "
                          "the configs come with the repository: install it from a clone with pip install -e .")
    runs = RUNS_DIR.resolve()
    for candidate in (name, f"{name}.yaml"):
        try:
            path = (runs / candidate).resolve()
            if path.is_file() and path.is_relative_to(runs):
                return path
        except (OSError, ValueError):  # a NUL byte, a name too long: no file of runs/ either
            pass
    names = sorted(p.relative_to(runs).with_suffix("").as_posix() for p in runs.rglob("*.yaml"))
    top = [n for n in names if "/" not in n]
    folders = sorted({n.split("/")[0] + "/..." for n in names if "/" in n})
    raise ConfigError(f"config_file: runs/ has no {name!r}{did_you_mean(name, names)}; it holds "
                      f"{', '.join(top + folders)}")


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``key.sub=value`` into the dotted key and the value read as YAML (so 3 is an int, [1, 2] a list)."""
    if not isinstance(text, str):
        raise ConfigError(f"overrides: expected 'key=value' strings, got {text!r}")
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected key=value, e.g. --set domain.types=5")
    key, _, raw = text.partition("=")
    key = key.strip()
    if not key:
        raise ConfigError(f"--set {text!r}: the key before '=' is empty")
    if not all(part.strip() for part in key.split(".")):
        raise ConfigError(f"--set {text!r}: the key {key!r} has an empty part; write dotted keys such as "
                          "domain.types")
    try:
        value = read_value(raw)
    except _DuplicateKey as exc:
        raise ConfigError(f"--set {text!r}: {exc.problem}") from None
    return key, value


def read_value(raw: str) -> Any:
    """A value given on the command line (``--set``, ``--where``, ``--baseline``), read as config files read
    theirs (:func:`read_yaml_text`: ``2e0`` is a number, ``[1, 2]`` a list); an empty one is None and text
    that is not YAML stays the text. Raises ``yaml.YAMLError`` only for a key repeated in a mapping."""
    if not raw.strip():
        return None
    try:
        return read_yaml_text(raw)
    except _DuplicateKey:
        raise
    except yaml.YAMLError:
        return raw


# ---------------------------------------------------------------------------------------------- merging


def _merge(base: dict, update: dict, prefix: str) -> None:
    """Merge ``update`` into ``base`` (the defaults) in place; a None value keeps the default."""
    for key, value in update.items():
        dotted = f"{prefix}{key}"
        if not isinstance(key, str) or key not in base:
            allowed = ", ".join(sorted(base))
            raise ConfigError(f"unknown key {dotted!r}{did_you_mean(key, base)}; allowed here: {allowed}")
        if isinstance(base[key], dict):
            if value is None:  # an empty section (``ga:`` with its keys commented out) keeps its defaults
                continue
            if not isinstance(value, dict):
                raise ConfigError(f"{dotted}: expected a mapping of {', '.join(sorted(base[key]))}, got {value!r}")
            _merge(base[key], value, dotted + ".")
        elif value is not None:
            base[key] = value


def _set_dotted(cfg: dict, dotted: str, value: Any, defaults: dict) -> None:
    """Set one dotted key; None restores the key's default (from ``defaults``, a tree shaped as ``cfg``)."""
    parts = dotted.split(".")
    node, default = cfg, defaults
    for i, part in enumerate(parts):
        here = ".".join(parts[: i + 1])
        if not isinstance(node, dict) or part not in node:
            if not isinstance(node, dict):
                raise ConfigError(f"unknown key {here!r}: {'.'.join(parts[:i])} is a value, not a section")
            raise ConfigError(f"unknown key {here!r}{did_you_mean(part, node)}; allowed here: "
                              f"{', '.join(sorted(node))}")
        if i == len(parts) - 1:
            if isinstance(node[part], dict):
                raise ConfigError(f"{here}: is a section; set one of its keys, e.g. {here}.{next(iter(node[part]))}")
            node[part] = copy.deepcopy(default[part]) if value is None else value
        else:
            node, default = node[part], default[part]


# ---------------------------------------------------------------------------------------------- checks


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _int(cfg: dict, key: str, section: str | None = None, lo: int | None = None) -> None:
    node = cfg[section] if section else cfg
    name = f"{section}.{key}" if section else key
    v = node[key]
    if isinstance(v, float) and v.is_integer():
        v = int(v)
        node[key] = v
    if not _is_int(v):
        raise ConfigError(f"{name}: expected an integer, got {v!r}")
    if lo is not None and v < lo:
        raise ConfigError(f"{name}: must be >= {lo}, got {v}")


def _float(cfg: dict, key: str, section: str, lo: float | None = None, lo_open: bool = False,
           hi: float | None = None) -> None:
    name = f"{section}.{key}"
    v = cfg[section][key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ConfigError(f"{name}: expected a number, got {v!r}")
    v = float(v)
    cfg[section][key] = v
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise ConfigError(f"{name}: must be {'>' if lo_open else '>='} {lo}, got {v}")
    if hi is not None and v > hi:
        raise ConfigError(f"{name}: must be <= {hi}, got {v}")


def _choice(cfg: dict, key: str, section: str, allowed) -> None:
    v = cfg[section][key]
    if v not in allowed:
        raise ConfigError(f"{section}.{key}: {v!r} is not one of {', '.join(allowed)}{did_you_mean(v, allowed)}")


#: Evaluation backends (``parallel.backend``): a config option, so the config owns the names and
#: :mod:`cceea.loop.workers`, which runs them, imports them from here.
BACKENDS = ("serial", "multiprocess", "ray")

#: Values of ``logging.progress`` (cceea.running.loggers shows them): auto is a bar on a terminal, else lines.
PROGRESS_MODES = ("auto", "bar", "lines", "none")

#: A run name is one path component of safe characters (it names the folder results/<name>).
_NAME = re.compile(r"[A-Za-z0-9._-]+")
MAX_NAME = 200
#: The largest seed: a uint64, as the kernels' counter-based streams take it.
MAX_SEED = 2**64 - 1


def check_name(name: Any, what: str = "name") -> str:
    """``name`` when it is one safe path component (ASCII letters and digits, ``.``, ``_``, ``-``; not ``.`` or
    ``..``)."""
    if not isinstance(name, str) or not _NAME.fullmatch(name) or name in (".", ".."):
        raise ConfigError(f"{what}: expected one folder name of ASCII letters (a-z, A-Z), digits (0-9), '.', '_' "
                          f"and '-' (not '.' or '..'), got {name!r}")
    if len(name) > MAX_NAME:  # a file system takes 255 bytes a name; results/<name>_<n> needs a few more
        raise ConfigError(f"{what}: at most {MAX_NAME} characters (it names a folder), got {len(name)}: "
                          f"{name[:40]!r}...")
    return name


def _check(cfg: dict) -> None:
    check_name(cfg["name"])
    _int(cfg, "seed", lo=0)
    _int(cfg, "seeds", lo=1)
    if cfg["seed"] + cfg["seeds"] - 1 > MAX_SEED:  # the counter-based draws (kernel.precision: fast) take a uint64
        raise ConfigError(f"seed: the last seed, seed + seeds - 1 = {cfg['seed'] + cfg['seeds'] - 1}, must be at "
                          f"most 2**64 - 1 = {MAX_SEED}")
    _int(cfg, "generations", lo=1)
    _int(cfg, "checkpoint_every", lo=1)

    _int(cfg, "hidden", "policy", lo=1)
    _float(cfg, "init_sigma", "policy", lo=0.0, lo_open=True)

    c = "ccea"
    _int(cfg, "teams_per_individual", c, lo=1)
    _choice(cfg, "team_formation", c, tuple(TEAM_FORMATIONS))
    _choice(cfg, "fitness_aggregation", c, tuple(FITNESS_AGGREGATIONS))
    _check_learner(cfg)

    _int(cfg, "eval_every", "evaluation", lo=1)
    _int(cfg, "test_worlds", "evaluation", lo=1)

    p = "parallel"
    _choice(cfg, "backend", p, BACKENDS)
    _int(cfg, "workers", p, lo=1)
    addr = cfg[p]["address"]
    if addr is not None and not isinstance(addr, str):
        raise ConfigError(f"parallel.address: expected a Ray address string such as 'auto', got {addr!r}")
    if addr is not None and cfg[p]["backend"] != "ray":
        raise ConfigError("parallel.address: only applies with parallel.backend: ray")

    _choice(cfg, "precision", "kernel", PRECISIONS)
    _check_domain(cfg)  # after policy.hidden and kernel.precision, which the domain reads

    _check_reward(cfg)
    _check_logging(cfg)


def _check_logging(cfg: dict) -> None:
    """The ``logging`` section: the progress display, its line interval and the MLflow logger's settings."""
    g = "logging"
    _choice(cfg, "progress", g, PROGRESS_MODES)
    _int(cfg, "every", g, lo=1)
    if not isinstance(cfg[g]["mlflow"], bool):
        raise ConfigError(f"logging.mlflow: expected true or false, got {cfg[g]['mlflow']!r}")
    for key in ("mlflow_uri", "mlflow_experiment"):
        v = cfg[g][key]
        if v is not None and (not isinstance(v, str) or not v.strip()):
            raise ConfigError(f"logging.{key}: expected a non-empty string or null (the default), got {v!r}")


def _check_domain(cfg: dict) -> None:
    """Coerce the domain section's types here; the domain (``domain.name`` of :mod:`domains.registry`)
    checks the values, and its one-line message is reported under ``domain.<key>``."""
    d = "domain"
    _choice(cfg, "name", d, domain_names())
    cls = get_domain(cfg[d]["name"])
    for key, allowed in cls.choices.items():  # here for the did-you-mean; the domain checks again
        _choice(cfg, key, d, allowed)
    _choice(cfg, "sensor", d, cls.sensors())
    for key in ("rovers", "pois", "types", "coupling", "steps"):
        _int(cfg, key, d)
    for key in ("world_size", "dmax", "start_radius"):
        _float(cfg, key, d)
    for key in ("poi_radius", "poi_value"):
        v = cfg[d][key]
        if not (isinstance(v, list | tuple) and len(v) == 2
                and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)):
            raise ConfigError(f"domain.{key}: expected [low, high], got {v!r}")
        cfg[d][key] = [float(v[0]), float(v[1])]
    try:
        make_domain(cfg)
    except InputError as exc:
        raise ConfigError(f"domain.{exc}") from None


def _learner_sections() -> dict[str, dict[str, Any]]:
    """``learner.<name>`` defaults for every registered learner that declares options."""
    return {name: {o.name: copy.deepcopy(o.default) for o in cls.options.values()}
            for name, cls in LEARNERS.items() if cls.options}


def _check_learner(cfg: dict) -> None:
    """The learner's name, and the options of every learner section, in force or not."""
    _choice(cfg, "name", "learner", tuple(LEARNERS))
    for name in _learner_sections():
        cls = LEARNERS[name]
        try:
            cfg["learner"][name] = cls.resolve_options(cfg["learner"][name])
            cls.check_options(cfg["learner"][name])
        except LearnerError as exc:
            raise ConfigError(f"learner.{name}.{exc}") from None


def learner_options(cfg: dict) -> dict[str, Any]:
    """The options of the config's learner, as :func:`cceea.learners.make_learner` takes them."""
    return dict(cfg["learner"].get(cfg["learner"]["name"], {}))


def _selector_sections() -> dict[str, dict[str, Any]]:
    """``reward.<name>`` defaults for every registered selector that declares options."""
    return {name: {o.name: copy.deepcopy(o.default) for o in cls.options.values()}
            for name, cls in SELECTORS.items() if cls.options}


def _check_reward(cfg: dict) -> None:
    """Shaping and selector names, and the options of every selector section, in force or not."""
    r = cfg["reward"]
    _choice(cfg, "shaping", "reward", tuple(SHAPERS))
    _choice(cfg, "selector", "reward", tuple(SELECTORS))
    _choice(cfg, "credit", "reward", CREDIT_NAMES)
    _int(cfg, "samples", "reward", lo=1)
    _choice(cfg, "stepping_stones", "reward", STEPPING_STONE_RULES)
    _check_switch(r)
    n_rovers, n_types = cfg["domain"]["rovers"], cfg["domain"]["types"]
    if uses_partners(cfg) and SELECTORS[r["selector"]].exhaustive:
        try:
            check_best_budget(n_types, cfg["domain"]["coupling"])
        except InputError as exc:
            raise ConfigError(f"reward.selector: {exc}") from None
    for name in _selector_sections():
        try:
            r[name] = resolve_options(name, r[name], n_rovers=n_rovers, n_types=n_types)
        except OptionError as exc:
            raise ConfigError(f"reward.{name}.{exc}") from None


def _check_switch(r: dict) -> None:
    """``reward.then``: ``after_episodes`` null (no switch) or a positive integer; ``shaping`` a shaper other
    than ``reward.shaping`` when the switch is on."""
    t = r["then"]
    after = t["after_episodes"]
    if after is not None:
        if isinstance(after, float) and after.is_integer():
            after = t["after_episodes"] = int(after)
        if not _is_int(after) or after < 1:
            raise ConfigError(f"reward.then.after_episodes: expected null (no switch) or a positive number of "
                              f"training episodes, got {after!r}")
    if not isinstance(t["shaping"], str) or t["shaping"] not in SHAPERS:
        raise ConfigError(f"reward.then.shaping: expected one of {', '.join(SHAPERS)}, got {t['shaping']!r}"
                          f"{did_you_mean(str(t['shaping']), SHAPERS)}")
    if after is not None and t["shaping"] == r["shaping"]:
        raise ConfigError(f"reward.then.shaping: {t['shaping']} is reward.shaping already; a switch must change "
                          f"the shaping (or set reward.then.after_episodes: null)")


def shapings(cfg: dict) -> list[str]:
    """The shapings a resolved config trains with, in order: ``reward.shaping``, then ``reward.then.shaping``
    when ``reward.then.after_episodes`` is set (a config saved before the switch existed has one)."""
    r = cfg["reward"]
    then = r.get("then") or {}
    return [r["shaping"]] + ([then["shaping"]] if then.get("after_episodes") is not None else [])


def uses_partners(cfg: dict) -> bool:
    """Whether some shaping of the run imagines counterfactual partners (so it has a selector)."""
    return any(SHAPERS[s].uses_partners for s in shapings(cfg))


def selector_options(cfg: dict) -> dict[str, Any]:
    """The options of the config's selector, as :func:`cfselectors.make_selector` takes them."""
    return dict(cfg["reward"].get(cfg["reward"]["selector"], {}))


def inactive_keys(cfg: dict, changed_only: bool = False) -> list[str]:
    """Dotted keys of a resolved config that change nothing in this run, each with the reason.

    The options of selectors other than ``reward.selector`` (or of every selector, when the shaper imagines
    no partners), and options the chosen selector declares out of force (dmcs's NUTS options with exact
    inference); likewise the options of learners other than ``learner.name`` and those out of force.
    ``changed_only`` keeps only sections and options that differ from their defaults (what a
    user set on purpose, and may want to know is unused).
    """
    r = cfg["reward"]
    n_rovers, n_types = cfg["domain"]["rovers"], cfg["domain"]["types"]
    out = []
    chosen = SELECTORS[r["selector"]]
    learns = chosen._absorb is not Selector._absorb or chosen._absorb_draws is not Selector._absorb_draws
    partners = uses_partners(cfg)
    no_selector = " and ".join(shapings(cfg))
    if r["then"]["after_episodes"] is None and (not changed_only or r["then"]["shaping"]
                                                != DEFAULTS["reward"]["then"]["shaping"]):
        out.append("reward.then.shaping (reward.then.after_episodes is null: no switch)")
    for key in ("credit", "samples", "stepping_stones"):
        if changed_only and r[key] == DEFAULTS["reward"][key]:
            continue
        if not partners:
            out.append(f"reward.{key} (reward.shaping {no_selector} uses no selector)")
        elif key == "stepping_stones":
            continue
        elif chosen.exhaustive:
            out.append(f"reward.{key} (selector {r['selector']} tries every draw and reports no evidence)")
        elif key == "credit" and not learns:
            out.append(f"reward.credit (selector {r['selector']} learns nothing)")
    learner = cfg["learner"]["name"]
    if LEARNERS[learner].explores:  # each episode is the team of every rover's current policy
        out += [f"ccea.{k} (learner {learner} plays one team of its current policies per episode)"
                for k in ("team_formation", "teams_per_individual", "fitness_aggregation")
                if not changed_only or cfg["ccea"][k] != DEFAULTS["ccea"][k]]
    for name, cls in LEARNERS.items():
        if not cls.options:
            continue
        section, default = cfg["learner"][name], cls.resolve_options({})
        if changed_only and section == default:
            continue
        if name != cfg["learner"]["name"]:
            out.append(f"learner.{name} (learner.name is {cfg['learner']['name']})")
        else:
            out += [f"learner.{name}.{k} (not in force with these {name} options)"
                    for k in cls.inactive_options(section) if not changed_only or section[k] != default[k]]
    out += _inactive_logging(cfg["logging"], changed_only)
    for name in _selector_sections():
        default = resolve_options(name, {}, n_rovers=n_rovers, n_types=n_types)
        if changed_only and r[name] == default:
            continue
        if not partners:
            out.append(f"reward.{name} (reward.shaping {no_selector} uses no selector)")
        elif name != r["selector"]:
            out.append(f"reward.{name} (reward.selector is {r['selector']})")
        else:
            out += [f"reward.{name}.{k} (not in force with these {name} options)"
                    for k in inactive_options(name, r[name]) if not changed_only or r[name][k] != default[k]]
    return out


def _inactive_logging(section: dict, changed_only: bool) -> list[str]:
    """The ``logging`` keys out of force: the MLflow settings without ``mlflow: true``, ``every`` with no lines."""
    defaults = DEFAULTS["logging"]
    out = []
    if not section["mlflow"]:
        out += [f"logging.{k} (logging.mlflow is false)" for k in ("mlflow_uri", "mlflow_experiment")
                if not changed_only or section[k] != defaults[k]]
    if section["progress"] in ("bar", "none") and (not changed_only or section["every"] != defaults["every"]):
        out.append(f"logging.every (logging.progress is {section['progress']})")
    return out


# ---------------------------------------------------------------------------------------------- public


def resolve_config(config: dict | str | Path | None = None, overrides: list[str] | None = None) -> dict[str, Any]:
    """Merge ``config`` (a mapping or a YAML path) and ``key=value`` overrides over :data:`DEFAULTS`.

    Returns a complete, validated plain dict; raises :class:`ConfigError` on the first problem.
    """
    if isinstance(config, str | Path):
        config = load_yaml(config)
    if config is not None and not isinstance(config, dict):
        raise ConfigError(f"config: expected a mapping, a YAML file path or None, got {type(config).__name__} "
                          f"{config!r}"[:200])
    if isinstance(overrides, str | bytes) or not (overrides is None or isinstance(overrides, list | tuple)):
        raise ConfigError(f"overrides: expected a list of 'key=value' strings, got {overrides!r}"[:200])
    notes: list[str] = []
    defaults = copy.deepcopy(DEFAULTS)
    defaults["reward"].update(_selector_sections())
    defaults["learner"].update(_learner_sections())
    cfg = copy.deepcopy(defaults)
    _merge(cfg, upgrade_config(config or {}, notes), "")
    spelled: dict[str, tuple[str, Any]] = {}  # key -> how the last --set spelled it, and its value
    for text in overrides or []:
        key, value = parse_override(text)
        current = current_key(key, notes)
        check_one_spelling(spelled, key, current, value)
        spelled[current] = (key, value)
        _set_dotted(cfg, current, value, defaults)
    _check(cfg)
    note = layout_note(notes)
    if note is not None:
        _note_once(note)
    return cfg


_NOTED: set[str] = set()


def _note_once(line: str) -> None:
    """Print ``line`` to stderr the first time this process meets it.

    Not a DeprecationWarning: Python hides those outside ``__main__``, so the command line would never show
    it, and a sweep resolving one config per run would otherwise repeat it."""
    if line not in _NOTED:
        _NOTED.add(line)
        print(line, file=sys.stderr)


#: Keys that may change when a run is resumed: they change no number the run produces.
RESUMABLE_KEYS = ("generations", "seeds", "checkpoint_every", "parallel.", "logging.")
_MISSING = "(missing)"


def flatten(cfg: dict, prefix: str = "") -> dict[str, Any]:
    """A nested config as one mapping of dotted keys to values."""
    flat: dict[str, Any] = {}
    for k, v in cfg.items():
        if isinstance(v, dict):
            flat.update(flatten(v, f"{prefix}{k}."))
        else:
            flat[f"{prefix}{k}"] = v
    return flat


def run_difference(saved: dict, cfg: dict) -> tuple[str, Any, Any] | None:
    """The first dotted key (in sorted order) outside :data:`RESUMABLE_KEYS` whose value differs between two
    resolved configs, with both values (``"(missing)"`` where a config lacks it); None when they describe the
    same run. A key one config lacks counts as its :data:`DEFAULTS` value (a key added since a run was saved,
    left at its default, changes nothing)."""
    a, b = flatten(upgrade_layout(saved)), flatten(cfg)
    defaults = flatten(DEFAULTS) | flatten({"learner": _learner_sections()})
    for key in sorted(set(a) | set(b)):
        if key.startswith(RESUMABLE_KEYS):
            continue
        # a key added to DEFAULTS after the run was saved, at its default, is the behaviour the run had
        va = a.get(key, defaults.get(key, _MISSING) if key in b else _MISSING)
        vb = b.get(key, defaults.get(key, _MISSING) if key in a else _MISSING)
        if va != vb:
            return key, a.get(key, _MISSING), b.get(key, _MISSING)
    return None


def make_domain(cfg: dict):
    """The domain of a resolved config (``domain.name``, :mod:`domains.registry`), built by its face from
    the ``domain`` section, ``policy.hidden`` and ``kernel.precision``: the one place a loop, a planner or a
    check gets its world from."""
    return get_domain(cfg["domain"].get("name", "rover")).from_config(cfg)
