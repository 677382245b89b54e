"""The checkpoint's progress rows, stored as one array per column (format version 2): they read back as the
same rows, values and types, and a checkpoint of version 1 (rows as a JSON list) still reads."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cceea.running.results import (
    CheckpointError,
    HistoryColumns,
    _history_columns,
    read_checkpoint,
    save_checkpoint,
)


def _state(history):
    return {"seed": 0, "generation": len(history), "history": history, "posteriors": [],
            "learner": {"x": np.arange(3.0)}}


ROWS = [{"generation": g, "episodes": 10 * (g + 1), "champion_g": None if g % 2 else 1.5 + g,
         "g_mean": [0.1, math.nan, 1e-300, -0.0][g % 4], "seconds": 0.01 * g} for g in range(9)]


def _same(a, b):
    # equal values (NaN equal to NaN), equal types, keys in the same order
    return json.dumps(a) == json.dumps(b) and all(
        list(x) == list(y) and all(type(x[k]) is type(y[k]) for k in x) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("rows", [ROWS, [], ROWS[:1]])
def test_progress_rows_read_back_as_written(tmp_path, rows):
    save_checkpoint(tmp_path / "c.npz", _state(rows))
    state, _ = read_checkpoint(tmp_path / "c.npz")
    assert _same(state["history"], rows)
    if rows:
        with np.load(tmp_path / "c.npz") as z:  # stored as columns, not as JSON text
            doc = json.loads(z["__meta__"].tobytes().decode())
        assert doc["format_version"] == 2 and "__columns__" in doc["state"]["history"]


def test_rows_that_are_not_columns_are_kept_as_a_list(tmp_path):
    mixed = [{"generation": 0, "note": "a"}, {"generation": 1, "note": "b"}]  # a string column
    uneven = [{"generation": 0}, {"generation": 1, "extra": 2.0}]
    for rows in (mixed, uneven):
        save_checkpoint(tmp_path / "c.npz", _state(rows))
        assert _same(read_checkpoint(tmp_path / "c.npz")[0]["history"], rows)


def test_a_version_1_checkpoint_still_reads(tmp_path):
    doc = {"format": "cceea-checkpoint", "format_version": 1, "meta": None, "state": {**_state(ROWS),
                                                                                      "learner": {}}}
    np.savez(tmp_path / "old.npz", __meta__=np.frombuffer(json.dumps(doc).encode(), dtype=np.uint8))
    assert _same(read_checkpoint(tmp_path / "old.npz")[0]["history"], ROWS)


def test_columns_of_different_lengths_are_one_line(tmp_path):
    save_checkpoint(tmp_path / "c.npz", _state(ROWS))
    with np.load(tmp_path / "c.npz") as z:
        members = {k: z[k] for k in z.files}
    doc = json.loads(members["__meta__"].tobytes().decode())
    first = doc["state"]["history"]["ints"][0]["__array__"]
    members[first] = members[first][:-1]  # one column a row short
    np.savez(tmp_path / "bad.npz", **members)
    with pytest.raises(CheckpointError, match="cannot be used"):
        read_checkpoint(tmp_path / "bad.npz")


def _columns_equal(a, b):
    if isinstance(a, list) or isinstance(b, list):
        return a is b or (isinstance(a, list) and isinstance(b, list) and _same(a, b))
    if a["__columns__"] != b["__columns__"]:
        return False
    for kind in ("ints", "floats", "none"):
        for x, y in zip(a[kind], b[kind], strict=True):
            if (x is None) != (y is None) or (x is not None and (x.dtype != y.dtype or
                                                                 not np.array_equal(x, y, equal_nan=True))):
                return False
    return True


def _kept_cache_agrees(history, cache, grow):
    # a run's checkpoints: the history grows, each checkpoint converting only the rows since the last
    for end in grow:
        cache.extend(history[:end])
        if not _columns_equal(cache.columns(history[:end]), _history_columns(history[:end])):
            return False
    return True


def test_a_kept_cache_converts_as_a_fresh_one():
    grow = [0, 1, 2, 5, 5, 9]
    assert _kept_cache_agrees(ROWS, HistoryColumns(), grow)
    # a column that stops being all ints or all floats later on: the rows go back to a list, as uncached
    later = ROWS[:5] + [dict(ROWS[5], generation=5.5)] + ROWS[6:]
    mixed = ROWS[:4] + [dict(ROWS[4], champion_g="x")] + ROWS[5:]
    uneven = ROWS[:3] + [{"generation": 3}] + ROWS[4:]
    for rows in (later, mixed, uneven):
        assert _kept_cache_agrees(rows, HistoryColumns(), grow)
        assert isinstance(_history_columns(rows), list)


def test_a_cache_given_another_history_starts_again():
    cache = HistoryColumns()
    cache.extend(ROWS)
    other = [dict(r, seconds=r["seconds"] + 1.0) for r in ROWS]  # same length, other rows (a resumed run's)
    assert _kept_cache_agrees(other, cache, [9])
    assert _kept_cache_agrees(ROWS[:4], cache, [4])  # shorter


def test_checkpoints_of_a_run_read_back_its_rows(tmp_path):
    # the Checkpointer keeps one cache for the seed: every checkpoint along the run holds every row so far
    from cceea.running.api import train

    seen = []

    def after(row, run):
        if run.generation % 3 == 0:
            state, _ = read_checkpoint(tmp_path / "w" / "seed_0" / "checkpoint.npz")
            seen.append(_same(state["history"], run.history) and len(state["history"]) == run.generation)

    train("runs/quick.yaml", overrides=["generations=8", "checkpoint_every=3", "seeds=1"], out=tmp_path / "w",
          progress=False, notes=False, callbacks=[after])
    assert seen == [True, True]
