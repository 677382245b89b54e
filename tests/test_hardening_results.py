"""Results surfaces under hostile input: the Python API's callbacks and resume, the summary and plot commands
over damaged result files, run on full or read-only disks, and the flags of run, plot and bench.

Every refusal is one ``error:`` line naming what is wrong and what is allowed, exit status 2, no traceback.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from cceea import ConfigError, train
from cceea.callbacks import Callback
from tests.configs import TINY
from tests.test_ccea import progress_without_seconds

ROOT = Path(__file__).resolve().parents[1]


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    lines = [line for line in err if line.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in "\n".join(err), err
    return lines[0]


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished two-seed TINY run (copied by tests that damage it)."""
    return train(TINY, overrides=["seeds=2"], out=tmp_path_factory.mktemp("done") / "run", progress=False).out


# ---------------------------------------------------------------------------------------------- the Python API


def test_a_single_callable_is_accepted_as_callbacks(tmp_path):
    seen = []
    train(TINY, out=tmp_path / "r", progress=False, callbacks=lambda row, run: seen.append(row["generation"]))
    assert seen == [0, 1, 2, 3]


def test_a_single_callback_object_is_accepted(tmp_path):
    class Count(Callback):
        n = 0

        def on_generation(self, row, run):
            Count.n += 1

    train(TINY, out=tmp_path / "r", progress=False, callbacks=Count())
    assert Count.n == 4


@pytest.mark.parametrize("bad", [3, "print", {"a": 1}])
def test_callbacks_of_the_wrong_kind_say_what_is_allowed(tmp_path, bad):
    with pytest.raises(TypeError, match="expected a cceea.callbacks.Callback, a function .row, run. or a list"):
        train(TINY, out=tmp_path / "r", progress=False, callbacks=bad)
    assert not (tmp_path / "r").exists()  # refused before anything was written


def test_a_callback_that_edits_its_row_changes_no_result(tmp_path):
    def vandal(row, run):
        row["champion_g"] = -1.0
        row["generation"] = 999

    runs = {}
    for name, cbs in (("clean", []), ("edited", [vandal])):
        # two generations, then resumed to four: the resumed progress.csv is rebuilt from the checkpoint
        train(TINY, overrides=["generations=2"], out=tmp_path / name, progress=False, callbacks=cbs)
        runs[name] = train(resume=tmp_path / name, overrides=["generations=4"], progress=False, callbacks=cbs)
    assert progress_without_seconds(runs["edited"].out) == progress_without_seconds(runs["clean"].out)
    summary = json.loads((runs["edited"].out / "summary.json").read_text())
    assert summary["seeds"][0]["final_champion_g"] != -1.0
    assert summary["seeds"][0]["generations"] == 4


def test_train_refuses_a_config_together_with_resume(tmp_path):
    run = train(TINY, overrides=["generations=2"], out=tmp_path / "r", progress=False)
    before = (run.out / "seed_0" / "progress.csv").read_text()
    with pytest.raises(ConfigError, match="give either config or resume, not both"):
        train(TINY, resume=run.out, progress=False)
    assert (run.out / "seed_0" / "progress.csv").read_text() == before


def test_an_old_flat_selector_key_prints_one_note_line_on_the_command_line(tmp_path):
    config = tmp_path / "old.yaml"
    config.write_text("generations: 2\nreward: {shaping: dpp, selector: dmcs, alpha: 2.0, discount: 0.5}\n"
                      "domain: {rovers: 4, pois: 4, types: 2, coupling: 2, world_size: 12, steps: 8}\n"
                      "ccea: {pop_size: 4}\nevaluation: {test_worlds: 2}\n")
    done = subprocess.run([sys.executable, "-m", "cceea.run", str(config), "--out", str(tmp_path / "r"), "--quiet"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    notes = [line for line in done.stderr.splitlines() if line.startswith("note:")]
    assert len(notes) == 1, done.stderr
    assert "reward.alpha is now reward.dmcs.alpha" in notes[0]
    assert "reward.discount is now reward.dmcs.discount" in notes[0]
    assert "alpha: 2.0" in (tmp_path / "r" / "config.yaml").read_text()
