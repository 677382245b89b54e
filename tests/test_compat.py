"""cceea.running.compat, piece by piece: each old format reads as the current one that means the same run, and the
readers of configs, checkpoints and results keep no translation of their own."""

from __future__ import annotations

import ast
import pickle
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from cceea.running import compat
from cceea.running.config import ConfigError, resolve_config

ROOT = Path(__file__).resolve().parents[1]


def test_configs_before_learner_and_selector_sections_read_in_the_current_layout():
    notes: list[str] = []
    old = {"ccea": {"pop_size": 12, "teams_per_individual": 2}, "reward": {"alpha": 2.0, "selector": "dmcs"}}
    new = compat.upgrade_config(old, notes)
    assert new["learner"]["ga"]["pop_size"] == 12 and "pop_size" not in new["ccea"]
    assert new["reward"]["dmcs"]["alpha"] == 2.0 and "alpha" not in new["reward"]
    assert old["ccea"]["pop_size"] == 12, "the caller's mapping is left alone"
    assert notes == ["ccea.pop_size is now learner.ga.pop_size", "reward.alpha is now reward.dmcs.alpha"]
    assert compat.layout_note(notes + notes[:1]).count("ccea.pop_size") == 1
    assert compat.layout_note([]) is None
    assert compat.upgrade_layout(old) == new


def test_an_old_and_a_current_spelling_with_two_values_is_one_line():
    with pytest.raises(ConfigError, match=r"ccea\.pop_size \(the older name of learner\.ga\.pop_size\) is 12 but "):
        compat.upgrade_config({"ccea": {"pop_size": 12}, "learner": {"ga": {"pop_size": 14}}}, [])
    notes: list[str] = []
    assert compat.current_key("reward.alpha", notes) == "reward.dmcs.alpha" and notes
    assert compat.current_key("reward.shaping", []) == "reward.shaping"
    spelled = {"learner.ga.pop_size": ("ccea.pop_size", "12")}
    compat.check_one_spelling(spelled, "learner.ga.pop_size", "learner.ga.pop_size", "12")  # the same value
    with pytest.raises(ConfigError, match="give it two values, '12' then '14'"):
        compat.check_one_spelling(spelled, "learner.ga.pop_size", "learner.ga.pop_size", "14")


def test_a_checkpoint_config_from_before_a_section_gets_its_defaults():
    saved = {"reward": {"shaping": "dpp"}}
    full = compat.with_missing_sections(saved, resolve_config())
    assert full["reward"]["shaping"] == "dpp" and full["reward"]["dmcs"] == resolve_config()["reward"]["dmcs"]


def test_checkpoints_before_learner_states_resume_only_under_the_ga():
    pops = np.zeros((2, 3, 4))
    state = {"populations": pops, "generation": 5}
    assert compat.learner_state_of(state, "ga")["populations"] is pops
    with pytest.raises(ValueError, match="holds GA populations, but learner.name is 'snes'"):
        compat.learner_state_of(state, "snes")
    with pytest.raises(ValueError, match="state of learner 'ga', but learner.name is 'pg'"):
        compat.learner_state_of({"learner": {"learner": "ga"}}, "pg")


def test_rows_before_the_budget_columns_get_them_from_the_config():
    rows = [{"generation": 0}, {"generation": 1, "episodes": 7, "env_steps": 70}]
    compat.fill_budget_columns(rows, lambda g: 40 * (g + 1), 30)
    assert rows == [{"generation": 0, "episodes": 40, "env_steps": 1200}, {"generation": 1, "episodes": 7,
                                                                          "env_steps": 70}]


def test_a_pickle_checkpoint_reads_with_a_warning(tmp_path, capsys):
    path = tmp_path / compat.LEGACY_CHECKPOINT
    path.write_bytes(pickle.dumps({"seed": 3}))
    assert compat.read_pickle_checkpoint(path, lambda p, why: ValueError(why)) == {"seed": 3}
    assert "older pickle checkpoint" in capsys.readouterr().err
    path.write_bytes(b"\x80garbage")
    with pytest.raises(ValueError, match="not a readable pickle"):
        compat.read_pickle_checkpoint(path, lambda p, why: ValueError(why))


def test_a_summary_from_when_final_meant_the_last_scored_generation():
    progress = {"champion_g": np.array([1.0, 2.0, 3.0, 4.0, 5.0]), "champion_g_norm": np.full(5, 0.5),
                "generation": np.arange(5.0), "seconds": np.ones(5)}
    old = {"seeds": [{"seed": 0, "final_champion_g": 5.0, "final_champion_g_norm": 0.5}]}
    entry = compat.upgrade_summary(old, [SimpleNamespace(seed=0, progress=progress)])["seeds"][0]
    assert entry["last_champion_g"] == 5.0 and entry["final_champion_g"] == 5.0  # the last 20% of 5 is 1 row
    assert compat.upgrade_summary({"seeds": "damaged"}, []) == {"seeds": "damaged"}


def test_the_readers_hold_no_translation_of_their_own():
    """The old formats' names live in cceea.running.compat only (the readers import them from there)."""
    moved = {"_upgrade_legacy", "_legacy_key", "_LEGACY_GA_KEYS", "_LEGACY_SELECTOR", "_read_pickle",
             "_upgrade_summary", "_with_defaults"}
    for name in ("running/config", "running/api", "loop/coevolution", "running/results"):
        tree = ast.parse((ROOT / "cceea" / f"{name}.py").read_text(encoding="utf-8"))
        defined = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.ClassDef)}
        defined |= {t.id for n in ast.walk(tree) if isinstance(n, ast.Assign) for t in n.targets
                    if isinstance(t, ast.Name)}
        kept = defined & (moved | set(compat.__all__))
        assert not kept, f"cceea/{name}.py still defines {sorted(kept)}"
