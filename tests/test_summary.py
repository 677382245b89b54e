"""python -m cceea.summary: the table REPRODUCTION.md is made with, and the statistics of a sweep folder."""

from __future__ import annotations

import csv
import io
import math
import shutil

import numpy as np
import pytest

from cceea import train
from cceea.analysis.planner_reference import PLANNER_FILE, seed_planner
from cceea.analysis.stats import (
    bootstrap_mean_ci,
    final_value,
    iqm,
    paired_ratio_of_means_ci,
    permutation_p_value,
    probability_of_improvement,
    ratio_of_means_ci,
    welch_t_test,
)
from cceea.analysis.summary import main, summarize
from cceea.loop.metrics import PROGRESS_FIELDS
from cceea.running.results import read_progress, read_run_config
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
    # beside normalised G, the fraction of the planner reference's on the same seeds' test worlds
    planner = [seed_planner(res.config, s.seed).g_norm for s in res.seeds]
    assert row["planner_g_norm"] == pytest.approx(np.mean(planner), rel=1e-12)
    assert row["planner_fraction"] == pytest.approx(row["g_norm"] / np.mean(planner), rel=1e-12)
    head, cells = out.splitlines()[0], out.splitlines()[2]
    assert "| normalised G | fraction of planner | stepping-stone rate |" in head
    assert f"| {row['planner_fraction']:.3f} |" in cells and 0 < row["planner_fraction"] < 1
    assert (res.out / PLANNER_FILE).is_file()  # kept for the next summary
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
    assert err == ("partial: skipped 1 missing and 1 unfinished seed(s) of 12 "
                   "(reward.selector-dmcs_domain.types-2/seed_1/progress.csv: 2 of 6 generations)\n")


@pytest.mark.parametrize("argv", [
    ["{sweep}", "--by", "domain.colour"],
    ["{sweep}", "--baseline", "reward.selector=bogus"],
    ["{sweep}", "--baseline", "reward.selector"],
    ["{sweep}", "--by", "domain.types", "--baseline", "reward.selector=uniform"],
    ["{sweep}", "{run}"],
    ["{run}", "--by", "domain.types"],
    ["{run}", "--csv"],
    ["{sweep}", "--last", "0"],
    # --against and --horizon
    ["{sweep}", "--against", "reward.selector=bogus", "domain.types=1"],
    ["{sweep}", "--against", "domain.colour=1"],
    ["{sweep}", "--against", "reward.selector"],
    ["{sweep}", "--against", "reward.selector=uniform", "reward.selector=dmcs"],
    ["{sweep}", "--by", "domain.types", "--against", "reward.selector=uniform"],
    ["{sweep}", "--against", "reward.selector=uniform", "domain.types=1", "--baseline", "reward.selector=uniform"],
    ["{sweep}", "--against"],
    ["{run}", "--against", "reward.selector=uniform"],
    ["{sweep}", "--horizon", "0"],
    ["{run}", "--horizon", "-3"],
])
def test_sweep_summary_bad_input_is_one_line_and_status_2(sweep, argv, capsys):
    run = str(sweep / "reward.selector-dmcs_domain.types-1")
    assert main([a.format(sweep=sweep, run=run) for a in argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("error: ") and err.count("\n") == 1, err


# ---------------------------------------------------------------------------------------------- --horizon


def write_progress(path, champion_g, stones):
    """A hand-built progress.csv: one row per generation from 0, NaN champion_g where not scored."""
    rows = []
    for g, (cg, st) in enumerate(zip(champion_g, stones, strict=True)):
        cells = {f: 0.0 for f in PROGRESS_FIELDS}
        # cumulative episodes grow every generation, as a run writes them (a file where they do not is damaged)
        cells.update(generation=g, episodes=10 * (g + 1), env_steps=120 * (g + 1), champion_g=cg,
                     champion_g_norm=cg / 10, stepping_stone_rate=st)
        rows.append(",".join("" if isinstance(v, float) and np.isnan(v) else repr(v) if isinstance(v, float)
                             else str(v) for v in (cells[f] for f in PROGRESS_FIELDS)))
    path.write_text(",".join(PROGRESS_FIELDS) + "\n" + "\n".join(rows) + "\n")


#: 20 hand-built generations: champion scored on even generations and the last, G = generation squared + seed.
HAND_GENERATIONS = 20


def hand_champion_g(k):
    return [float(g * g + k) if g % 2 == 0 or g == HAND_GENERATIONS - 1 else math.nan
            for g in range(HAND_GENERATIONS)]


@pytest.fixture
def hand_sweep(sweep, tmp_path):
    """The sweep with hand-built 20-generation progress files in every run."""
    copy = tmp_path / "hand"
    shutil.copytree(sweep, copy)
    for path in copy.glob("*/seed_*/progress.csv"):
        write_progress(path, hand_champion_g(int(path.parent.name.removeprefix("seed_"))),
                       [g / 100 for g in range(HAND_GENERATIONS)])
    return copy


HAND_RUN = "reward.selector-dmcs_domain.types-1"


@pytest.mark.parametrize("horizon, last, generations, stones", [
    # first 11 generations (0-10): scored 0, 2, ..., 10; the last 20% of 6 is 2 of them: 8 and 10
    (11, None, (8, 10), (8, 9, 10)),
    # generation 11 is not scored, so 12 generations end the same way
    (12, None, (8, 10), (8, 9, 10, 11)),
    # all 20: 11 scored (0, 2, ..., 18, 19), the last 3
    (20, None, (16, 18, 19), (16, 17, 18, 19)),
    (5, 2, (2, 4), (2, 3, 4)),
    (1, None, (0,), (0,)),
])
def test_horizon_keeps_the_first_generations_only(hand_sweep, horizon, last, generations, stones, capsys):
    expect_g = np.array([np.mean([g * g + k for g in generations]) for k in range(SEEDS)])
    extra = ["--last", str(last)] if last else []
    rows = summary_csv(capsys, str(hand_sweep), "--horizon", str(horizon), *extra)
    row = next(r for r in rows if (r["domain.types"], r["reward.selector"]) == ("1", "dmcs"))
    assert float(row["g_mean"]) == pytest.approx(expect_g.mean(), rel=1e-12)
    assert float(row["g_norm_mean"]) == pytest.approx(expect_g.mean() / 10, rel=1e-12)
    assert float(row["stepping_stone_rate"]) == pytest.approx(np.mean(stones) / 100, rel=1e-12)
    folder = summarize(hand_sweep / HAND_RUN, last=last, horizon=horizon)
    assert folder["generations"] == horizon and folder["seeds"] == SEEDS
    assert folder["g"] == pytest.approx(expect_g.mean(), rel=1e-12)


def test_horizon_at_the_full_length_changes_no_number(sweep, capsys):
    plain = summary_csv(capsys, str(sweep), "--baseline", "reward.selector=uniform")
    assert summary_csv(capsys, str(sweep), "--baseline", "reward.selector=uniform", "--horizon", "6") == plain
    run = str(sweep / "reward.selector-dmcs_domain.types-1")
    assert main([run]) == 0
    plain = capsys.readouterr().out.splitlines()
    assert main([run, "--horizon", "6"]) == 0
    cut = capsys.readouterr().out.splitlines()
    assert cut[2:] == plain[2:] and "of the first 6" in cut[0]


@pytest.mark.parametrize("target", ["sweep", "run"])
def test_horizon_beyond_a_seed_is_an_error_naming_the_run_and_seed(sweep, hand_sweep, target, capsys):
    # the trained runs stop at generation 5, the hand-built ones at 19
    folder = sweep if target == "sweep" else sweep / "reward.selector-uniform_domain.types-1"
    assert main([str(folder), "--horizon", "7"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert err.startswith("error: --horizon 7: run reward.selector-") and "seed 0 stops at generation 5" in err
    assert main([str(hand_sweep / HAND_RUN), "--horizon", "20"]) == 0
    assert main([str(hand_sweep / HAND_RUN), "--horizon", "21"]) == 2
    assert f"run {HAND_RUN} seed 0 stops at generation 19;" in capsys.readouterr().err


def test_where_keeps_the_runs_long_enough_for_a_horizon(hand_sweep, capsys):
    # the two-type runs stop at generation 5, the one-type runs at 19: a 20-generation table needs --where
    full = summary_csv(capsys, str(hand_sweep), "--horizon", "20")
    for path in hand_sweep.glob("*domain.types-2/seed_*/progress.csv"):
        k = int(path.parent.name.removeprefix("seed_"))
        cut = hand_champion_g(k)[:5] + [25.0 + k]  # a 6-generation run scores its last generation
        write_progress(path, cut, [g / 100 for g in range(6)])
    assert main([str(hand_sweep), "--horizon", "20"]) == 2
    assert "stops at generation 5" in capsys.readouterr().err
    kept = summary_csv(capsys, str(hand_sweep), "--horizon", "20", "--where", "domain.types=1")
    assert kept == [row for row in full if row["domain.types"] == "1"] and len(kept) == 2
    against = summary_csv(capsys, str(hand_sweep), "--horizon", "20", "--where", "domain.types=1",
                          "--against", "reward.selector=uniform")
    assert [r["ratio"] for r in against if r["reward.selector"] == "uniform"] == [""]
    assert float(next(r for r in against if r["reward.selector"] == "dmcs")["ratio"]) > 0
    for argv, said in [([str(hand_sweep), "--where", "domain.types=7"], "--where 'domain.types=7': domain.types has"),
                       ([str(hand_sweep / HAND_RUN), "--where", "domain.types=1"], "--where: only for a sweep folder")]:
        assert main(argv) == 2
        out, err = capsys.readouterr()
        assert out == "" and err.count("\n") == 1 and said in err, err


# ---------------------------------------------------------------------------------------------- --horizons-episodes


def _hand_final(generations, k):
    return np.mean([g * g + k for g in generations])


def test_horizons_compare_each_horizon_with_the_one_before_on_the_same_seeds(hand_sweep, capsys):
    # episodes are 10 (g + 1): 60 episodes keep generations 0-5 (scored 0, 2, 4: the last one, 4), 120 keep 0-11
    # (scored 0-10 even: the last 2, 8 and 10), 200 keep all 20 (the last 3 scored: 16, 18, 19)
    rows = summary_csv(capsys, str(hand_sweep), "--where", "domain.types=1", "--by", "reward.selector",
                       "--horizons-episodes", "60", "120", "200")
    assert [(r["reward.selector"], r["horizon_episodes"]) for r in rows] == [
        ("dmcs", "60"), ("dmcs", "120"), ("dmcs", "200"), ("uniform", "60"), ("uniform", "120"), ("uniform", "200")]
    finals = {h: np.array([_hand_final(gens, k) for k in range(SEEDS)])
              for h, gens in [(60, (4,)), (120, (8, 10)), (200, (16, 18, 19))]}
    for r in rows:
        h = int(r["horizon_episodes"])
        assert int(r["seeds"]) == SEEDS
        assert float(r["g_mean"]) == pytest.approx(finals[h].mean(), rel=1e-12)
        assert float(r["g_norm_mean"]) == pytest.approx(finals[h].mean() / 10, rel=1e-12)
        if h == 60:
            assert r["ratio_to_previous"] == r["seeds_rose"] == r["p_sign_flip"] == ""
            continue
        before = finals[60 if h == 120 else 120]
        ci = paired_ratio_of_means_ci(finals[h], before)
        assert float(r["ratio_to_previous"]) == pytest.approx(finals[h].mean() / before.mean(), rel=1e-12)
        assert (float(r["ratio_ci_low"]), float(r["ratio_ci_high"])) == pytest.approx((ci.low, ci.high), rel=1e-12)
        assert r["seeds_rose"] == f"{SEEDS} of {SEEDS}"
        assert float(r["p_sign_flip"]) == pytest.approx(2 / 2 ** SEEDS)  # every seed rose: the two extremes
    # a results folder is one group, named by its folder; markdown names the comparison
    assert main([str(hand_sweep / HAND_RUN), "--horizons-episodes", "60", "200"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "ratio to the previous horizon, paired [95% CI]" in out[0] and len(out) == 4
    assert out[2].startswith(f"| {HAND_RUN} | 60 | {SEEDS} |") and "first horizon" in out[2]
    assert f"| {SEEDS} of {SEEDS} |" in out[3]


@pytest.mark.parametrize("extra, said", [
    (["--horizons-episodes", "60"], "give at least two horizons to compare, got 1"),
    (["--horizons-episodes", "120", "60"], "each larger than the one before"),
    (["--horizons-episodes", "0", "60"], "horizons must be positive"),
    (["--horizons-episodes", "60", "120", "--horizon", "5"], "not with --horizon or --horizon-episodes"),
    (["--horizons-episodes", "60", "120", "--against", "reward.selector=uniform"], "--against: not with"),
    (["--horizons-episodes", "60", "300"], "--horizon-episodes 300: run reward.selector-"),
    (["--horizons-episodes", "5", "60"], "--horizon-episodes 5 is shorter than the first generation (10 episodes)"),
])
def test_horizons_bad_input_is_one_line_and_status_2(hand_sweep, extra, said, capsys):
    assert main([str(hand_sweep), "--where", "domain.types=1", *extra]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("error: ") and err.count("\n") == 1 and said in err, err


# ---------------------------------------------------------------------------------------------- --against


def test_against_compares_every_group_with_the_chosen_one(sweep, capsys):
    rows = summary_csv(capsys, str(sweep), "--against", "reward.selector=uniform", "domain.types=1")
    y = finals(sweep, "uniform", 1)
    assert len(rows) == 4
    for r in rows:
        selector, types = r["reward.selector"], int(r["domain.types"])
        x = finals(sweep, selector, types)
        assert float(r["g_mean"]) == x.mean() and r["seeds"] == str(SEEDS)
        if (selector, types) == ("uniform", 1):
            assert r["ratio"] == r["p_improvement"] == r["p_permutation"] == ""
            continue
        ratio = ratio_of_means_ci(x, y)
        assert (float(r["ratio"]), float(r["ratio_ci_low"]), float(r["ratio_ci_high"])) == (
            ratio.estimate, ratio.low, ratio.high)
        assert float(r["p_improvement"]) == probability_of_improvement(x, y)
        assert float(r["p_permutation"]) == permutation_p_value(x, y)
        welch = welch_t_test(x, y)[1]
        assert (r["p_welch"] == "") if np.isnan(welch) else float(r["p_welch"]) == welch
    assert main([str(sweep), "--against", "domain.types=1", "reward.selector=uniform"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "| ratio to domain.types=1 reward.selector=uniform [95% CI] | P(improvement) |" in out[0]
    marked = [line for line in out[2:] if "| baseline |" in line]
    assert marked == [line for line in out[2:] if line.startswith("| 1 | uniform |")] and len(marked) == 1


def test_against_one_key_pooled_is_the_baseline_table(sweep, capsys):
    by = ["--by", "reward.selector"]
    against = summary_csv(capsys, str(sweep), *by, "--against", "reward.selector=uniform")
    assert against == summary_csv(capsys, str(sweep), *by, "--baseline", "reward.selector=uniform")
    assert main([str(sweep), *by, "--against", "reward.selector=uniform", "--horizon", "4"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "final champion G, first 4 generations [95% CI]" in out[0] and "| baseline |" in out[3]


def test_against_naming_several_or_no_group_lists_the_values(sweep, tmp_path, capsys):
    assert main([str(sweep), "--against", "reward.selector=uniform"]) == 2
    err = capsys.readouterr().err
    assert err == ("error: --against reward.selector=uniform: 2 groups match, name exactly one; "
                   "add one of domain.types=1|2\n")
    copy = tmp_path / "three"
    shutil.copytree(sweep, copy)
    shutil.rmtree(copy / "reward.selector-dmcs_domain.types-2")
    assert main([str(copy), "--against", "reward.selector=dmcs", "domain.types=2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --against reward.selector=dmcs domain.types=2: 0 groups match; the groups have ")
    assert "reward.selector=uniform domain.types=2" in err and err.count("\n") == 1


# ---------------------------------------------------------------------------------------------- no new flag


def test_sweep_csv_without_the_new_flags_is_todays_table(sweep, capsys):
    assert main([str(sweep), "--csv"]) == 0
    lines = capsys.readouterr().out.splitlines()
    # the columns of before, then the planner reference's normalised G and the fraction of it the runs reach
    assert lines[0] == ("domain.types,reward.selector,runs,seeds,g_mean,g_ci_low,g_ci_high,g_iqm,g_norm_mean,"
                        "stepping_stone_rate,ratio,ratio_ci_low,ratio_ci_high,p_improvement,p_permutation,p_welch,"
                        "planner_g_norm,planner_fraction")
    for line, (types, selector) in zip(lines[1:], [(1, "dmcs"), (2, "dmcs"), (1, "uniform"), (2, "uniform")],
                                       strict=True):
        run = sweep / f"reward.selector-{selector}_domain.types-{types}"
        progress = [read_progress(run / f"seed_{k}" / "progress.csv") for k in range(SEEDS)]
        x = finals(sweep, selector, types)
        ci = bootstrap_mean_ci(x)
        norm = np.mean([final_value(p, "champion_g_norm") for p in progress])
        stones = np.mean([final_value(p, "stepping_stone_rate") for p in progress])
        cfg = read_run_config(run)
        planner = np.mean([seed_planner(cfg, cfg["seed"] + k).g_norm for k in range(SEEDS)])
        assert line == (f"{types},{selector},1,{SEEDS},{ci.estimate!r},{ci.low!r},{ci.high!r},{iqm(x)!r},"
                        f"{float(norm)!r},{float(stones)!r},,,,,,,{float(planner)!r},{float(norm / planner)!r}")


# ---------------------------------------------------------------------------------------------- several sweep folders


def _split_sweep(sweep, tmp_path, older: bool):
    """The fixture sweep's uniform runs in one folder and its dmcs runs in another; ``older``: the uniform
    runs' configs lack ``domain.sensed_value``, as configs written before that key existed do."""
    import yaml

    first, second = tmp_path / "first", tmp_path / "second"
    for run in sorted(sweep.glob("*/config.yaml")):
        dest = (first if "uniform" in run.parent.name else second) / run.parent.name
        shutil.copytree(run.parent, dest)
        if older and dest.parent == first:
            cfg = yaml.safe_load((dest / "config.yaml").read_text())
            del cfg["domain"]["sensed_value"]
            (dest / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    return first, second


@pytest.mark.parametrize("older", [False, True])
def test_several_sweep_folders_read_as_one_sweep(sweep, tmp_path, older, capsys):
    first, second = _split_sweep(sweep, tmp_path, older)
    pooled = read_sweep_folder([first, second])
    assert pooled.grid_keys == read_sweep_folder(sweep).grid_keys  # a key the older configs lack is its default
    assert len(pooled.runs) == 4 and all(len(r.seeds) == SEEDS for r in pooled.runs)
    whole = summary_csv(capsys, str(sweep), "--baseline", "reward.selector=uniform")
    assert summary_csv(capsys, str(first), str(second), "--baseline", "reward.selector=uniform") == whole


def test_several_sweep_folders_refuse_a_run_twice_and_results_folders_among_them(sweep, tmp_path, capsys):
    first, second = _split_sweep(sweep, tmp_path, False)
    run = second / "reward.selector-dmcs_domain.types-1"
    for argv, message in (([first, run], "is a sweep folder and"), ([first, second, sweep], "hold the same run")):
        assert main([str(a) for a in argv]) == 2
        out, err = capsys.readouterr()
        assert out == "" and err.startswith("error: ") and err.count("\n") == 1 and message in err, err
