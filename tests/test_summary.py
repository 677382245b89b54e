"""python -m cceea.summary: the table REPRODUCTION.md is made with, and the statistics of a sweep folder."""

from __future__ import annotations

import csv
import io
import shutil

import numpy as np
import pytest

from cceea import train
from cceea.results import read_progress
from cceea.stats import final_value, permutation_p_value, probability_of_improvement, ratio_of_means_ci, welch_t_test
from cceea.summary import main, summarize
from cceea.sweep.folder import read_sweep_folder
from tests.sweeps import SEEDS, make_sweep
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


# ---------------------------------------------------------------------------------------------- sweep folders



@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    return make_sweep(tmp_path_factory.mktemp("sweeps") / "grid")


def finals(sweep, selector, types):
    """Final champion G of every seed of one run, straight from its progress.csv files."""
    run = sweep / f"reward.selector-{selector}_domain.types-{types}"
    return np.array([final_value(read_progress(run / f"seed_{k}" / "progress.csv")) for k in range(SEEDS)])


def summary_csv(capsys, *argv):
    assert main([*argv, "--csv"]) == 0
    out = capsys.readouterr().out
    return list(csv.DictReader(io.StringIO(out)))


def test_sweep_grid_keys_are_the_varied_config_keys(sweep):
    s = read_sweep_folder(sweep)
    assert s.primary_keys == ["domain.types", "reward.selector"]
    assert set(s.grid_keys) == {"domain.types", "reward.selector"}  # selector options stay at their defaults
    assert not any(k in ("name", "seed", "seeds") or k.startswith("parallel.") for k in s.grid_keys)
    assert all(len(r.seeds) == SEEDS for r in s.runs)


def test_sweep_summary_per_group_and_against_the_baseline(sweep, capsys):
    rows = summary_csv(capsys, str(sweep), "--baseline", "reward.selector=uniform")
    assert [(r["domain.types"], r["reward.selector"]) for r in rows] == [
        ("1", "dmcs"), ("2", "dmcs"), ("1", "uniform"), ("2", "uniform")]
    by_key = {(r["domain.types"], r["reward.selector"]): r for r in rows}
    for types in (1, 2):
        x, y = finals(sweep, "dmcs", types), finals(sweep, "uniform", types)
        row, base = by_key[(str(types), "dmcs")], by_key[(str(types), "uniform")]
        assert row["seeds"] == str(SEEDS) and row["runs"] == "1"
        assert float(row["g_mean"]) == x.mean()
        assert float(row["g_ci_low"]) <= x.mean() <= float(row["g_ci_high"])
        assert float(row["ratio"]) == ratio_of_means_ci(x, y).estimate
        assert float(row["p_improvement"]) == probability_of_improvement(x, y)
        assert float(row["p_permutation"]) == permutation_p_value(x, y)
        welch = welch_t_test(x, y)[1]
        assert (row["p_welch"] == "") if np.isnan(welch) else float(row["p_welch"]) == welch
        assert base["ratio"] == "" and float(base["g_mean"]) == y.mean()
    assert summary_csv(capsys, str(sweep), "--baseline", "reward.selector=uniform") == rows  # reproducible


def test_sweep_summary_markdown_and_pooling_by_one_key(sweep, capsys):
    assert main([str(sweep), "--by", "reward.selector", "--baseline", "reward.selector=uniform"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("| reward.selector | runs | seeds | final champion G [95% CI] | IQM |")
    assert len(out) == 4 and out[1].startswith("| --- |")
    pooled = np.concatenate([finals(sweep, "dmcs", 1), finals(sweep, "dmcs", 2)])
    assert out[2].startswith(f"| dmcs | 2 | {2 * SEEDS} | {pooled.mean():.3f} [")
    assert "| baseline |" in out[3]


def test_sweep_summary_skips_missing_and_unfinished_seeds(sweep, tmp_path, capsys):
    copy = tmp_path / "partial"
    shutil.copytree(sweep, copy)
    run = copy / "reward.selector-dmcs_domain.types-2"
    (run / "seed_0" / "progress.csv").unlink()
    lines = (run / "seed_1" / "progress.csv").read_text().splitlines(keepends=True)
    (run / "seed_1" / "progress.csv").write_text("".join(lines[:3]))
    rows = summary_csv(capsys, str(copy))
    err = capsys.readouterr().err
    row = next(r for r in rows if (r["domain.types"], r["reward.selector"]) == ("2", "dmcs"))
    assert row["seeds"] == "1" and float(row["g_mean"]) == finals(sweep, "dmcs", 2)[2]
    assert main([str(copy)]) == 0
    err = capsys.readouterr().err
    assert err == "partial: skipped 1 missing and 1 unfinished seed(s) of 12\n"


@pytest.mark.parametrize("argv", [
    ["{sweep}", "--by", "domain.colour"],
    ["{sweep}", "--baseline", "reward.selector=bogus"],
    ["{sweep}", "--baseline", "reward.selector"],
    ["{sweep}", "--by", "domain.types", "--baseline", "reward.selector=uniform"],
    ["{sweep}", "{run}"],
    ["{run}", "--by", "domain.types"],
    ["{run}", "--csv"],
    ["{sweep}", "--last", "0"],
])
def test_sweep_summary_bad_input_is_one_line_and_status_2(sweep, argv, capsys):
    run = str(sweep / "reward.selector-dmcs_domain.types-1")
    assert main([a.format(sweep=sweep, run=run) for a in argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("error: ") and err.count("\n") == 1, err
