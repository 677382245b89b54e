"""Reading what older versions of cceea wrote: every translation of an old format into the current one.

Each piece below says which old format it reads. The modules that read configs, checkpoints and results files
(:mod:`cceea.running.config`, :mod:`cceea.running.results`, :mod:`cceea.running.api`,
:mod:`cceea.loop.coevolution`) call these and hold no
compatibility code of their own, so dropping support for a format is an edit here and at its one call site.
Nothing here changes a number: an old file reads as the current file that means the same run.

This module imports nothing of the loop (only the error type, the selectors' registry and the statistics), so
every reader may import it.
"""

from __future__ import annotations

import copy
import pickle
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol

from cceea.running.errors import ConfigError
from cfselectors import SELECTORS

__all__ = ["GA_KEYS_UNDER_CCEA", "FLAT_OPTIONS_SELECTOR", "upgrade_config", "upgrade_layout", "current_key",
           "check_one_spelling", "layout_note", "with_missing_sections", "LEGACY_CHECKPOINT",
           "OLDER_CHECKPOINT_VERSIONS", "read_pickle_checkpoint", "learner_state_of", "fill_budget_columns",
           "LATER_PROGRESS_FIELDS", "upgrade_summary"]


# ---------------------------------------------------------------------------------------------- configs

#: Configs written before learners had sections of their own kept the GA's options under ``ccea``
#: (``ccea.pop_size``); they read as ``learner.ga.pop_size``.
GA_KEYS_UNDER_CCEA = ("pop_size", "n_elites", "tournament_size", "mutation_sigma", "mutation_rate", "operators")

#: Configs written before selectors had option sections (before version 0.2) kept dmcs's options flat under
#: ``reward`` (``reward.alpha``); they read as ``reward.dmcs.alpha``.
FLAT_OPTIONS_SELECTOR = "dmcs"


def upgrade_config(config: dict, notes: list[str]) -> dict:
    """A config (a YAML file's mapping, or a results folder's resolved config) in the current layout.

    Reads configs written before learners had sections (the GA's options under ``ccea``, moved to
    ``learner.ga``) and before selectors had option sections (dmcs's options flat under ``reward``, moved
    to ``reward.dmcs``). None values (an old resolved config's "default") are dropped. Appends one note per
    moved key to ``notes``; a key given in both spellings with two values is a ConfigError."""
    ccea = config.get("ccea") if isinstance(config, dict) else None
    if isinstance(ccea, dict) and any(k in ccea for k in GA_KEYS_UNDER_CCEA):
        config = copy.deepcopy(config)
        learner = config.setdefault("learner", {})
        if isinstance(learner, dict):
            ga = learner.setdefault("ga", {})
            for k in GA_KEYS_UNDER_CCEA:
                if k in config["ccea"] and isinstance(ga, dict):
                    value = config["ccea"].pop(k)
                    if value is not None:
                        if ga.get(k) is not None and ga[k] != value:
                            raise ConfigError(f"ccea.{k} (the older name of learner.ga.{k}) is {value!r} but "
                                              f"learner.ga.{k} is {ga[k]!r}: set it once, as learner.ga.{k}")
                        ga[k] = value
                        notes.append(f"ccea.{k} is now learner.ga.{k}")
    reward = config.get("reward") if isinstance(config, dict) else None
    cls = SELECTORS.get(FLAT_OPTIONS_SELECTOR)
    if not isinstance(reward, dict) or cls is None:
        return config
    flat = [k for k in reward if k in cls.options and not isinstance(reward.get(k), dict)]
    if not flat:
        return config
    config = copy.deepcopy(config)
    section = config["reward"].setdefault(FLAT_OPTIONS_SELECTOR, {})
    for k in flat:
        value = config["reward"].pop(k)
        if value is not None:
            if isinstance(section, dict) and section.get(k) is not None and section[k] != value:
                raise ConfigError(f"reward.{k} (the older name of reward.{FLAT_OPTIONS_SELECTOR}.{k}) is {value!r} "
                                  f"but reward.{FLAT_OPTIONS_SELECTOR}.{k} is {section[k]!r}: set it once, as "
                                  f"reward.{FLAT_OPTIONS_SELECTOR}.{k}")
            section.setdefault(k, value)
            notes.append(f"reward.{k} is now reward.{FLAT_OPTIONS_SELECTOR}.{k}")
    return config


def upgrade_layout(config: dict) -> dict:
    """A saved config in the current layout (:func:`upgrade_config`), quietly: for comparing a results
    folder's config with a run's."""
    return upgrade_config(config, [])


def current_key(dotted: str, notes: list[str]) -> str:
    """The current name of a ``--set`` key written in an older layout (:func:`upgrade_config`'s two):
    ``reward.alpha`` -> ``reward.dmcs.alpha`` and ``ccea.pop_size`` -> ``learner.ga.pop_size`` (with a
    note), any other key unchanged."""
    parts = dotted.split(".")
    if len(parts) == 2 and parts[0] == "ccea" and parts[1] in GA_KEYS_UNDER_CCEA:
        notes.append(f"{dotted} is now learner.ga.{parts[1]}")
        return f"learner.ga.{parts[1]}"
    cls = SELECTORS.get(FLAT_OPTIONS_SELECTOR)
    if len(parts) == 2 and parts[0] == "reward" and cls is not None and parts[1] in cls.options:
        notes.append(f"{dotted} is now reward.{FLAT_OPTIONS_SELECTOR}.{parts[1]}")
        return f"reward.{FLAT_OPTIONS_SELECTOR}.{parts[1]}"
    return dotted


def check_one_spelling(spelled: dict[str, tuple[str, Any]], key: str, current: str, value: Any) -> None:
    """Refuse ``--set`` giving one key two values under its older and its current name (as a file with both
    is refused); ``spelled`` maps each current key to how the last ``--set`` spelled it, and its value."""
    earlier = spelled.get(current)
    if earlier is not None and earlier[0] != key and earlier[1] != value:
        old = key if key != current else earlier[0]
        raise ConfigError(f"--set {old} (the older name of {current}) and --set {current} give it two values, "
                          f"{earlier[1]!r} then {value!r}: set it once, as {current}")


def layout_note(notes: list[str]) -> str | None:
    """The one line that says an older config layout was read, listing its moved keys once each; None when
    nothing moved."""
    if not notes:
        return None
    return ("note: an older config layout, read as the new one (write it so to silence this): "
            + "; ".join(dict.fromkeys(notes)))


def with_missing_sections(saved: dict, defaults: dict) -> dict:
    """``saved`` with every key it lacks taken from ``defaults``, section by section: a checkpoint's config
    saved before a section existed (a selector or learner registered since) is at that section's defaults,
    since the run could not use it."""
    out = dict(saved)
    for key, value in defaults.items():
        if key not in out:
            out[key] = value
        elif isinstance(value, dict) and isinstance(out[key], dict):
            out[key] = with_missing_sections(out[key], value)
    return out


# ---------------------------------------------------------------------------------------------- checkpoints

#: The checkpoint file of versions before the ``.npz`` checkpoint: a pickle, still read on resume (with a
#: warning, since unpickling runs whatever code the file names).
LEGACY_CHECKPOINT = "checkpoint.pkl"

#: Format versions of the ``.npz`` checkpoint that earlier versions wrote and this one still reads: version 1
#: kept the progress rows as a JSON list of mappings (version 2 stores them as one array per column), which
#: reads as the same rows.
OLDER_CHECKPOINT_VERSIONS = (1,)


def read_pickle_checkpoint(path: Path, unreadable: Callable[[Path, str], Exception]) -> Any:
    """The state pickled in a ``checkpoint.pkl`` of a version before the ``.npz`` checkpoint; a file that does
    not unpickle raises ``unreadable(path, why)``."""
    print(f"warning: {str(path)!r} is an older pickle checkpoint; reading it runs any code it names, so only "
          "resume folders you trust (the next checkpoint is written as checkpoint.npz)", file=sys.stderr)
    try:
        with open(path, "rb") as f:
            return pickle.load(f)
    except Exception as exc:  # a torn or foreign pickle raises anything from EOFError to AttributeError
        raise unreadable(path, f"it is not a readable pickle ({type(exc).__name__})") from None


def learner_state_of(state: dict[str, Any], learner_name: str) -> dict[str, Any]:
    """The learner's state in a run's checkpoint state. Reads checkpoints written before learners had a state
    of their own: they hold the GA's populations as ``state["populations"]`` and resume only under the GA.
    ValueError, one line, for a checkpoint of another learner."""
    learner_state = state.get("learner")
    if learner_state is None:  # a checkpoint of the GA alone
        if learner_name != "ga":
            raise ValueError(f"the checkpoint holds GA populations, but learner.name is {learner_name!r}")
        return {"learner": "ga", "generation": state["generation"], "populations": state["populations"]}
    if learner_state.get("learner") != learner_name:
        raise ValueError(f"the checkpoint holds the state of learner {learner_state.get('learner')!r}, but "
                         f"learner.name is {learner_name!r}")
    return learner_state


def fill_budget_columns(history: list[dict[str, Any]], episodes_through: Callable[[int], int], steps: int) -> None:
    """Give the progress rows of a checkpoint written before the budget columns existed their ``episodes`` and
    ``env_steps`` (they depend only on the config), in place."""
    for g, row in enumerate(history):
        if "episodes" not in row:
            row["episodes"] = episodes_through(g)
            row["env_steps"] = row["episodes"] * steps


# ---------------------------------------------------------------------------------------------- results files

#: progress.csv columns added after files were first written: a file written before they existed still reads
#: (NaN there), and a row kept from then writes an empty cell.
LATER_PROGRESS_FIELDS = ("episodes", "env_steps")


class _SeedProgress(Protocol):
    seed: int
    progress: dict[str, Any]


def upgrade_summary(summary: dict[str, Any], seeds: Sequence[_SeedProgress]) -> dict[str, Any]:
    """A summary.json in the current meaning of its fields. Reads summaries written before
    ``final_champion_g`` meant the mean over the last 20% of scored generations (it held the last scored
    generation's G): that value becomes ``last_champion_g`` and the final one is computed from progress.csv."""
    from cceea.analysis.stats import seed_summary

    entries = summary.get("seeds") if isinstance(summary, dict) else None
    if not isinstance(entries, list):
        return summary
    progress = {s.seed: s.progress for s in seeds}
    upgraded = []
    for entry in entries:
        if isinstance(entry, dict) and "final_champion_g" in entry and "last_champion_g" not in entry:
            seed = entry.get("seed")
            fresh = seed_summary(progress[seed], seed) if isinstance(seed, int) and seed in progress else {}
            entry = {**entry, "final_champion_g": fresh.get("final_champion_g"),
                     "final_champion_g_norm": fresh.get("final_champion_g_norm"),
                     "last_champion_g": entry.get("final_champion_g"),
                     "last_champion_g_norm": entry.get("final_champion_g_norm")}
        upgraded.append(entry)
    return {**summary, "seeds": upgraded}
