"""python -m cceea.shortfall and domains.rover.poi_outcomes: where a team's normalised G is lost."""

from __future__ import annotations

import csv
import io
import math
import shutil

import numpy as np
import pytest

from cceea import train
from cceea.analysis.planner_reference import seed_planner
from cceea.analysis.shortfall import COLUMNS, champion_shortfall, episode_sums, main
from cceea.running.results import read_progress, read_run_config
from domains.rover import InputError, World, poi_outcomes, poi_value_table
from tests.test_ccea import SMALL

SHARES = ("satisfied", "never_observed", "too_few", "wrong_mix")


# ---------------------------------------------------------------------------------------------- one episode


def reference_outcomes(xy, types, poi_xy, poi_radius, poi_need):
    """Plain-Python poi_outcomes (but the best value): observes = max(|rover - poi|, 1) <= R_i."""
    n_steps, n_rovers = xy.shape[:2]
    observed, most, satisfied = [], [], []
    for i in range(poi_xy.shape[0]):
        seen, top, met = False, 0, False
        for t in range(n_steps):
            counts = [0] * poi_need.shape[1]
            for r in range(n_rovers):
                d = max(math.hypot(xy[t, r, 0] - poi_xy[i, 0], xy[t, r, 1] - poi_xy[i, 1]), 1.0)
                if d <= poi_radius[i]:
                    counts[types[r]] += 1
            seen = seen or sum(counts) > 0
            top = max(top, sum(counts))
            met = met or (poi_need[i].sum() > 0 and all(c >= n for c, n in zip(counts, poi_need[i], strict=True)))
        observed.append(seen)
        most.append(top)
        satisfied.append(met)
    return np.array(observed), np.array(most), np.array(satisfied)


def random_world(rng):
    n_steps, n_rovers, n_pois, n_types = (int(rng.integers(1, 7)), int(rng.integers(1, 7)), int(rng.integers(1, 6)),
                                          int(rng.integers(1, 4)))
    poi_xy = rng.uniform(0, 6, (n_pois, 2))
    xy = rng.uniform(0, 6, (n_steps, n_rovers, 2))
    on_poi = rng.uniform(size=(n_steps, n_rovers)) < 0.2  # some rovers right on a POI: the clamp at 1
    xy[on_poi] = poi_xy[rng.integers(0, n_pois, int(on_poi.sum()))]
    types = rng.integers(0, n_types, n_rovers)
    value = rng.uniform(0.5, 5, n_pois)
    radius = rng.uniform(0.5, 4, n_pois)  # below 1 nothing observes: every distance is clamped to 1
    need = rng.integers(0, 3, (n_pois, n_types))
    return xy, types, poi_xy, value, radius, need


def test_poi_outcomes_agree_with_a_plain_reference_and_the_value_table():
    rng = np.random.default_rng(7)
    kinds = set()
    for _ in range(300):
        xy, types, poi_xy, value, radius, need = random_world(rng)
        out = poi_outcomes(xy, types, poi_xy, value, radius, need)
        observed, most, satisfied = reference_outcomes(xy, types, poi_xy, radius, need)
        table = poi_value_table(xy, types, poi_xy, value, radius, need)
        np.testing.assert_array_equal(out.observed, observed)
        np.testing.assert_array_equal(out.most_observers, most)
        np.testing.assert_array_equal(out.satisfied, satisfied)
        np.testing.assert_array_equal(out.best, table.max(axis=1))
        np.testing.assert_array_equal(out.satisfied, table.max(axis=1) > 0)  # the kernels' own rule
        kinds.update(zip(out.observed, out.satisfied, out.most_observers >= need.sum(axis=1), strict=True))
        if len(kinds) < 3:  # the core's pure-Python version reads the same (a few worlds: it is slow)
            py = poi_outcomes.py_func(xy, types, poi_xy, value, radius, need.astype(np.int64))
            for a, b in zip(py, out, strict=True):
                np.testing.assert_array_equal(a, b)
    assert kinds >= {(False, False, False), (True, True, True), (True, False, False), (True, False, True)}


def test_observing_at_exactly_the_radius_counts_as_the_kernels_count_it():
    # rovers at distance exactly R (2 and sqrt(2)): the kernels' tolerance keeps both in range
    poi_xy = np.array([[5.0, 5.0], [10.0, 10.0]])
    xy = np.array([[[7.0, 5.0], [11.0, 11.0]]])
    out = poi_outcomes(xy, [0, 0], poi_xy, [1.0, 1.0], [2.0, math.sqrt(2.0)], [[1], [1]])
    assert out.observed.tolist() == [True, True] and out.satisfied.tolist() == [True, True]
    assert out.best.tolist() == [0.5, 1 / math.sqrt(2.0)]


def test_poi_outcomes_bad_input_names_the_argument():
    with pytest.raises(InputError, match="poi_need"):
        poi_outcomes(np.zeros((2, 3, 2)), [0, 0, 0], np.zeros((2, 2)), [1.0, 1.0], [2.0, 2.0], [[1]])


def hand_world():
    """Team types (0, 0, 1), coupling 2: POI 0 satisfied, 1 never observed, 2 too few at once, 3 the wrong
    mix, 4 unsatisfiable (it needs two rovers of type 1; the team has one)."""
    poi_xy = np.array([[5.0, 5.0], [25.0, 25.0], [5.0, 15.0], [15.0, 5.0], [25.0, 5.0]])
    world = World(rover_types=np.array([0, 0, 1]), start=np.zeros((3, 2)), poi_xy=poi_xy,
                  poi_value=np.array([1.0, 2.0, 3.0, 4.0, 5.0]), poi_radius=np.full(5, 2.0),
                  poi_need=np.array([[1, 1], [1, 1], [1, 1], [1, 1], [0, 2]]))
    xy = np.array([[[3.5, 5.0], [5.0, 14.0], [6.5, 5.0]],  # rovers 0 and 2 at POI 0, rover 1 alone at POI 2
                   [[15.0, 5.0], [16.5, 5.0], [25.0, 5.5]]])  # rovers 0 and 1 (both type 0) at POI 3, 2 at POI 4
    return world, xy


def test_hand_made_world_has_one_poi_of_each_kind():
    world, xy = hand_world()
    out = poi_outcomes(xy, *world.reward_args())
    assert out.satisfied.tolist() == [True, False, False, False, False]
    assert out.observed.tolist() == [True, False, True, True, True]
    assert out.most_observers.tolist() == [2, 0, 1, 2, 1]
    figures = episode_sums(world, xy).shares()  # G_max = 1 + 2 + 3 + 4: POI 4 is outside it
    assert figures["satisfied"] == 0.1 and figures["never_observed"] == 0.2
    assert figures["too_few"] == 0.3 and figures["wrong_mix"] == 0.4
    assert figures["pay_rate"] == pytest.approx(2 / 3, rel=1e-15)  # V * 2 / (1.5 + 1.5)
    assert figures["g_norm"] == pytest.approx(2 / 30, rel=1e-15)
    assert figures["ends_near_poi"] == 2 / 3  # rovers 0 (on POI 3) and 2 (0.5 from POI 4); rover 1 is 1.5 away


def test_shares_add_to_one_and_g_is_satisfied_times_pay_rate_on_random_episodes():
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(200):
        xy, types, poi_xy, value, radius, need = random_world(rng)
        world = World(types, xy[0], poi_xy, value, radius, need)
        figures = episode_sums(world, xy).shares()
        if not math.isfinite(figures["pay_rate"]):
            continue
        assert sum(figures[c] for c in SHARES) == pytest.approx(1.0, abs=1e-12)
        assert figures["g_norm"] == pytest.approx(figures["satisfied"] * figures["pay_rate"], rel=1e-12)
        checked += 1
    assert checked > 50


# ---------------------------------------------------------------------------------------------- the command


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return train(SMALL, seeds=2, out=tmp_path_factory.mktemp("shortfall") / "run", progress=False).out


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    folder = tmp_path_factory.mktemp("shortfall_sweep") / "grid"
    for selector in ("uniform", "dmcs"):
        train(SMALL, seeds=2, overrides=[f"reward.selector={selector}"], out=folder / f"reward.selector-{selector}",
              progress=False)
    return folder


def shortfall_csv(capsys, *argv):
    assert main([*map(str, argv), "--csv"]) == 0
    return list(csv.DictReader(io.StringIO(capsys.readouterr().out)))


def test_each_seed_is_split_exactly_and_its_g_is_the_runs_own(run):
    for k in range(2):
        seed, worlds = champion_shortfall(run, k)
        f = seed.figures
        assert len(worlds) == SMALL["evaluation"]["test_worlds"]
        assert f["g_norm"] == read_progress(run / f"seed_{k}" / "progress.csv")["champion_g_norm"][-1]
        assert sum(f[c] for c in SHARES) == pytest.approx(1.0, abs=1e-12)
        assert f["g_norm"] == pytest.approx(f["satisfied"] * f["pay_rate"], rel=1e-12)


def test_the_table_is_the_mean_over_seeds_beside_the_planners(run, capsys):
    rows = shortfall_csv(capsys, run)
    assert [r["run"] for r in rows] == ["run", "planner"] and rows[0]["learner"] == "ga"
    per_seed = [champion_shortfall(run, k)[0].figures for k in range(2)]
    for c in COLUMNS:
        want = np.mean([f[c] for f in per_seed])
        assert float(rows[0][c]) == pytest.approx(want, rel=1e-12)
        assert float(rows[0][f"{c}_ci_low"]) <= float(rows[0][c]) <= float(rows[0][f"{c}_ci_high"])
    cfg = read_run_config(run)
    planner = [seed_planner(cfg, cfg["seed"] + k).g_norm for k in range(2)]
    assert float(rows[1]["g_norm"]) == pytest.approx(np.mean(planner), rel=1e-12)  # the planner reference's figure
    assert main([str(run)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("| run | learner | seeds | normalised G [95% CI] | satisfied [95% CI] | pay rate")
    assert out[2].startswith("| run | ga | 2 | ") and out[3].startswith("| planner |  | 2 | ")
    assert len(out) == 4


def test_no_planner_and_seeds_limit_the_rows(run, capsys):
    rows = shortfall_csv(capsys, run, "--seeds", "1", "--no-planner")
    assert [r["run"] for r in rows] == ["run"] and rows[0]["seeds"] == "1"
    assert float(rows[0]["g_norm"]) == champion_shortfall(run, 0)[0].figures["g_norm"]


def test_a_run_folders_unfinished_seed_is_left_out_with_one_line(run, tmp_path, capsys):
    copy = tmp_path / "partial"
    shutil.copytree(run, copy)
    progress = copy / "seed_1" / "progress.csv"
    progress.write_text("".join(progress.read_text().splitlines(keepends=True)[:3]))
    assert main([str(copy), "--no-planner"]) == 0
    out, err = capsys.readouterr()
    assert err == "partial: skipped 1 unfinished seed(s) of 2 (seed_1/progress.csv: 2 of 6 generations)\n"
    assert out.splitlines()[2].startswith("| partial | ga | 1 | ")


def test_sweep_groups_and_skips_unfinished_seeds(sweep, tmp_path, capsys):
    rows = shortfall_csv(capsys, sweep, "--by", "reward.selector")
    assert [r["reward.selector"] for r in rows] == ["dmcs", "uniform", "planner"]
    assert [r["seeds"] for r in rows] == ["2", "2", "2"] and [r["runs"] for r in rows] == ["1", "1", ""]
    dmcs = [champion_shortfall(sweep / "reward.selector-dmcs", k)[0].figures["g_norm"] for k in range(2)]
    assert float(rows[0]["g_norm"]) == pytest.approx(np.mean(dmcs), rel=1e-12)
    where = shortfall_csv(capsys, sweep, "--by", "reward.selector", "--where", "reward.selector=uniform")
    assert [r["reward.selector"] for r in where] == ["uniform", "planner"] and where[0] == rows[1]

    copy = tmp_path / "partial"
    shutil.copytree(sweep, copy)
    progress = copy / "reward.selector-dmcs" / "seed_1" / "progress.csv"
    progress.write_text("".join(progress.read_text().splitlines(keepends=True)[:3]))
    partial = shortfall_csv(capsys, copy, "--by", "reward.selector")
    assert partial[0]["seeds"] == "1" and partial[1] == rows[1]
    assert main([str(copy), "--by", "reward.selector", "--no-planner"]) == 0
    err = capsys.readouterr().err
    assert err == ("partial: skipped 1 unfinished seed(s) of 4 (reward.selector-dmcs/seed_1/progress.csv: 2 of 6 "
                   "generations)\n")


@pytest.mark.parametrize("argv", [
    ["{tmp}/nothing"],
    ["{tmp}/empty"],
    ["{sweep}", "--by", "domain.colour"],
    ["{sweep}", "--by", "reward.selector", "reward.selector"],
    ["{sweep}", "--where", "reward.selector=bogus"],
    ["{sweep}", "{run}"],
    ["{run}", "--by", "reward.selector"],
    ["{run}", "--where", "reward.selector=dmcs"],
    ["{run}", "--seeds", "0"],
    ["{nockpt}"],
])
def test_bad_input_is_one_line_and_status_2(run, sweep, tmp_path, argv, capsys):
    nockpt = tmp_path / "nockpt"
    shutil.copytree(run, nockpt)
    (nockpt / "seed_0" / "checkpoint.npz").unlink()
    (tmp_path / "empty").mkdir()
    args = [a.format(tmp=tmp_path, sweep=sweep, run=run, nockpt=nockpt) for a in argv]
    assert main(args) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("error: ") and err.count("\n") == 1, err


def test_console_command_is_the_module(run, capsys):
    from cceea.cli import main as cceea

    assert cceea(["shortfall", str(run), "--no-planner"]) == 0
    via_cceea = capsys.readouterr().out
    assert main([str(run), "--no-planner"]) == 0 and capsys.readouterr().out == via_cceea
