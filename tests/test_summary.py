"""python -m cceea.summary: the table REPRODUCTION.md is made with."""

from __future__ import annotations

import numpy as np

from cceea import train
from cceea.summary import main, summarize
from tests.test_ccea import SMALL


def test_summary_averages_the_last_scored_generations(tmp_path, capsys):
    res = train(SMALL, seeds=2, out=tmp_path / "run", progress=False)
    row = summarize(res.out, last=2)
    per_seed = [s.progress["champion_g"][~np.isnan(s.progress["champion_g"])][-2:].mean() for s in res.seeds]
    assert row["seeds"] == 2 and row["label"] == "D++ dmcs"
    assert row["g"] == np.mean(per_seed)
    assert main([str(res.out), "--last", "2"]) == 0
    out = capsys.readouterr().out
    assert "| run |" in out and f"{row['g']:.2f}" in out
    assert main([str(tmp_path / "nothing")]) == 2
    assert "not a results folder" in capsys.readouterr().err
