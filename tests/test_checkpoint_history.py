"""The checkpoint's progress rows, stored as one array per column (format version 2): they read back as the
same rows, values and types, and a checkpoint of version 1 (rows as a JSON list) still reads."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cceea.running.results import CheckpointError, read_checkpoint, save_checkpoint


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
