"""cceea.analysis.plot: every subcommand writes a PNG, the plotted numbers are the results' numbers, bad input
exits 2."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cceea import train
from cceea.analysis.plot import (
    PlotError,
    curve_stats,
    main,
    mean_ci,
    plot_curves,
    plot_posterior,
    plot_rollout,
    plot_scalability,
    t_critical,
)
from cceea.loop.coevolution import Coevolution
from cceea.running.results import load_checkpoint, read_progress
from tests.test_ccea import SMALL as SMALL_RUN

SMALL = dict(SMALL_RUN, checkpoint_every=3)
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Three tiny 2-seed runs: D++ dmcs with 2 types, G with 2 types, D++ dmcs with 1 type."""
    base = tmp_path_factory.mktemp("plot")
    return {
        "dmcs": train(SMALL, seeds=2, out=base / "dmcs", progress=False).out,
        "global": train(SMALL, seeds=2, overrides=["reward.shaping=global"], out=base / "global",
                        progress=False).out,
        "dmcs1": train(SMALL, seeds=2, overrides=["domain.types=1"], out=base / "dmcs1", progress=False).out,
    }


def seed_column(folder, metric):
    """The generation column and the metric of both seeds (2, generations), straight from progress.csv."""
    progress = [read_progress(folder / f"seed_{k}" / "progress.csv") for k in range(2)]
    return progress[0]["generation"].astype(int), np.vstack([p[metric] for p in progress])


# ---------------------------------------------------------------------------------------------- statistics


@pytest.mark.parametrize("df,expected", [(1, 12.706), (2, 4.303), (3, 3.182), (4, 2.776), (5, 2.571),
                                         (9, 2.262), (10, 2.228), (19, 2.093), (30, 2.042), (100, 1.984),
                                         (1000, 1.962)])
def test_t_critical_matches_the_table(df, expected):
    assert t_critical(df) == pytest.approx(expected, abs=5e-4)


def test_mean_ci_is_a_t_interval():
    v = [1.0, 2.0, 4.0, np.nan]
    m, lo, hi, n = mean_ci(v)
    half = 4.303 * np.std([1, 2, 4], ddof=1) / math.sqrt(3)
    assert n == 3 and m == pytest.approx(7 / 3)
    assert (lo, hi) == pytest.approx((m - half, m + half), abs=1e-3)
    assert mean_ci([3.0]) == (3.0, 3.0, 3.0, 1)
    assert mean_ci([np.nan])[3] == 0


# ---------------------------------------------------------------------------------------------- figures


@pytest.mark.parametrize("metric", ["champion_g", "g_mean"])
def test_curve_line_is_the_mean_over_seeds_and_the_band_contains_it(runs, metric):
    fig = plot_curves([runs["dmcs"], runs["global"]], labels=["dmcs", "G"], metric=metric)
    ax = fig.axes[0]
    gens, values = seed_column(runs["dmcs"], metric)
    scored = np.all(np.isfinite(values), axis=0)
    if metric == "champion_g":  # scored every 2 generations and at the last one; the rest are skipped
        assert gens[scored].tolist() == [0, 2, 4, 5]
    line = next(li for li in ax.lines if li.get_gid() == "dmcs")
    np.testing.assert_array_equal(line.get_xdata(), gens[scored])
    np.testing.assert_allclose(line.get_ydata(), values[:, scored].mean(axis=0), rtol=1e-12)
    assert line.get_label() == "dmcs (n=2, no band)"
    # Two seeds: no band (tests/test_report_reading.py checks the bands of three seeds and more).
    assert not [c for c in ax.collections if c.get_gid() == "dmcs"]
    st = curve_stats(runs["dmcs"], metric)
    assert np.all(np.isnan(st.low)) and np.all(np.isnan(st.high)) and st.n.tolist() == [2] * len(st.n)


def test_curve_default_labels_name_the_config_learner_and_reward(runs):
    labels = [li.get_label() for li in plot_curves([runs["dmcs"], runs["global"]]).axes[0].lines]
    assert labels == ["small: ga, D++ dmcs (n=2, no band)", "small: ga, G (n=2, no band)"]


def test_posterior_panels_and_targets(runs):
    fig = plot_posterior(runs["dmcs"], seed=1, rovers=[0, 1, 3])
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 3
    post = np.loadtxt(runs["dmcs"] / "seed_1" / "posterior.csv", delimiter=",", skiprows=1)
    target = np.loadtxt(runs["dmcs"] / "seed_1" / "target_posterior.csv", delimiter=",", skiprows=1)
    for ax, rover in zip(axes, [0, 1, 3], strict=True):
        solid = [li for li in ax.lines if li.get_linestyle() == "-"]
        dashed = [li for li in ax.lines if li.get_linestyle() == "--"]
        assert len(solid) == len(dashed) == 2
        for k in range(2):
            rows = post[(post[:, 1] == rover) & (post[:, 2] == k)]
            np.testing.assert_array_equal(solid[k].get_ydata(), rows[:, 3])
            want = target[(target[:, 0] == rover) & (target[:, 1] == k), 2][0]
            assert dashed[k].get_ydata()[0] == pytest.approx(want)
            assert dashed[k].get_color() == solid[k].get_color()
    # Default: the first rover of each type.
    assert [ax.get_title() for ax in plot_posterior(runs["dmcs"]).axes] == ["rover 0 (type 0)", "rover 1 (type 1)"]


def test_scalability_places_points_at_the_config_values(runs):
    fig = plot_scalability([runs["dmcs1"], runs["global"], runs["dmcs"]], by="domain.types")
    ax = fig.axes[0]
    dmcs = next(li for li in ax.lines if li.get_gid() == "ga, D++ dmcs")
    g = next(li for li in ax.lines if li.get_gid() == "ga, G")
    assert dmcs.get_xdata().tolist() == [1, 2] and g.get_xdata().tolist() == [2]
    finals = [seed_column(runs[name], "champion_g_norm")[1][:, -1].mean() for name in ("dmcs1", "dmcs")]
    np.testing.assert_allclose(dmcs.get_ydata(), finals)


def test_rollout_scores_the_champion(runs):
    fig = plot_rollout(runs["dmcs"], seed=0, world=1)
    from cceea.running.api import load_results

    cfg = load_results(runs["dmcs"]).config
    run = Coevolution.from_state(cfg, load_checkpoint(runs["dmcs"] / "seed_0" / "checkpoint.npz"))
    g, _ = run.domain.score(run.champion(), run.test_worlds[1:2])
    assert f"G = {g:.3f}" in fig.axes[0].get_title()
    paths = [li for li in fig.axes[0].lines if len(li.get_xdata()) == SMALL["domain"]["steps"] + 1]
    assert len(paths) == SMALL["domain"]["rovers"]


def test_rollout_title_of_a_long_run_name_stays_inside_the_figure(tmp_path):
    # a sweep's run names are about 60 characters: the title wraps instead of running off both edges
    name = "sensor-density_types-3_rovers-18_pois-10_type_distribut_c819b0f2"
    out = train(SMALL, overrides=[f"name={name}"], out=tmp_path / "long", progress=False).out
    fig = plot_rollout(out, seed=0, world=0)
    title = fig.axes[0].title
    assert name in title.get_text().replace("\n", "")
    fig.canvas.draw()
    box, frame = title.get_window_extent(), fig.bbox
    assert box.x0 >= frame.x0 and box.x1 <= frame.x1, (box, frame)


# ---------------------------------------------------------------------------------------------- command line


def test_each_subcommand_writes_a_png(runs, tmp_path, capsys):
    d, g, d1 = (str(runs[k]) for k in ("dmcs", "global", "dmcs1"))
    commands = {
        "curves": ["curves", d, g, "--label", "DMCS", "G", "--metric", "champion_g_norm", "--title", "t"],
        "posterior": ["posterior", d, "--seed", "1", "--rovers", "0,1,2"],
        "scalability": ["scalability", d1, d, g, "--by", "domain.types"],
        "rollout": ["rollout", d, "--seed", "1", "--world", "2"],
    }
    for name, argv in commands.items():
        out = tmp_path / "figs" / f"{name}.png"
        assert main([*argv, "--out", str(out)]) == 0, name
        assert out.read_bytes()[:8] == PNG and out.stat().st_size > 5000, name
    assert capsys.readouterr().err == ""


def test_default_output_goes_into_the_first_folder(runs):
    assert main(["curves", str(runs["dmcs"]), "--metric", "g_mean"]) == 0
    assert (runs["dmcs"] / "curves_g_mean.png").read_bytes()[:8] == PNG


@pytest.fixture
def bad_folders(tmp_path, runs):
    empty = tmp_path / "empty"
    empty.mkdir()
    no_progress = tmp_path / "no_progress"
    no_progress.mkdir()
    (no_progress / "config.yaml").write_text((runs["dmcs"] / "config.yaml").read_text())
    return {"missing": str(tmp_path / "nope"), "empty": str(empty), "no_progress": str(no_progress)}


@pytest.mark.parametrize("case", [
    ["curves", "{missing}"],
    ["curves", "{empty}"],
    ["curves", "{no_progress}"],
    ["curves", "{dmcs}", "--metric", "fitness"],
    ["curves", "{dmcs}", "{global}", "--label", "one"],
    ["scalability", "{dmcs}", "--by", "domain.colour"],
    ["scalability", "{dmcs}", "--by", "domain"],
    ["scalability", "{dmcs}"],
    ["posterior", "{global}"],
    ["posterior", "{dmcs}", "--seed", "5"],
    ["posterior", "{dmcs}", "--rovers", "0,9"],
    ["posterior", "{dmcs}", "--rovers", "a,b"],
    ["rollout", "{dmcs}", "--world", "7"],
    ["rollout", "{no_progress}"],
    ["bogus"],
    [],
])
def test_bad_input_exits_2_with_one_line(case, runs, bad_folders, capsys):
    names = {**bad_folders, **{k: str(v) for k, v in runs.items()}}
    assert main([a.format(**names) for a in case]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("error: ") and err.count("\n") == 1, err


def test_function_errors_are_plot_errors(runs):
    with pytest.raises(PlotError, match="unknown metric"):
        plot_curves(runs["dmcs"], metric="nope")
    with pytest.raises(PlotError, match="no key 'domain.colour'"):
        plot_scalability([runs["dmcs"]], by="domain.colour")


# ---------------------------------------------------------------------------------------------- sweep folders


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    from tests.sweeps import make_sweep

    return make_sweep(tmp_path_factory.mktemp("plot_sweep") / "grid")


def sweep_seeds(sweep, selector, types):
    run = sweep / f"reward.selector-{selector}_domain.types-{types}"
    return [read_progress(run / f"seed_{k}" / "progress.csv") for k in range(3)]


def test_sweep_curves_pool_the_seeds_of_each_group(sweep):
    from cceea.analysis.plot import plot_sweep_curves

    ax = plot_sweep_curves(sweep, by=["reward.selector"], metric="g_mean").axes[0]
    lines = {li.get_gid(): li for li in ax.lines}
    assert set(lines) == {"reward.selector=dmcs", "reward.selector=uniform"}
    pooled = np.vstack([p["g_mean"] for t in (1, 2) for p in sweep_seeds(sweep, "uniform", t)])
    np.testing.assert_allclose(lines["reward.selector=uniform"].get_ydata(), pooled.mean(axis=0), rtol=1e-12)
    assert lines["reward.selector=uniform"].get_label() == "selector=uniform (n=6)"  # the legend: short keys
    # default: one line per combination of the varied keys
    gids = [li.get_gid() for li in plot_sweep_curves(sweep).axes[0].lines]
    assert gids[0] == "domain.types=1, reward.selector=dmcs" and len(gids) == 4


def test_where_keeps_only_the_runs_with_those_grid_values(sweep, tmp_path, capsys):
    from cceea.analysis.plot import plot_sweep_curves, plot_sweep_scalability

    ax = plot_sweep_curves(sweep, by=["reward.selector"], metric="g_mean", where=["domain.types=2"]).axes[0]
    line = next(li for li in ax.lines if li.get_gid() == "reward.selector=uniform")
    only2 = np.vstack([p["g_mean"] for p in sweep_seeds(sweep, "uniform", 2)])
    np.testing.assert_allclose(line.get_ydata(), only2.mean(axis=0), rtol=1e-12)
    assert line.get_label() == "selector=uniform (n=3)"
    # a key that --where fixes stays in the line's gid but leaves its legend entry
    ax = plot_sweep_curves(sweep, by=["domain.types", "reward.selector"], where=["domain.types=2"]).axes[0]
    assert sorted(li.get_label() for li in ax.lines) == ["selector=dmcs (n=3)", "selector=uniform (n=3)"]
    assert sorted(li.get_gid() for li in ax.lines) == ["domain.types=2, reward.selector=dmcs",
                                                        "domain.types=2, reward.selector=uniform"]
    ax = plot_sweep_scalability(sweep, by="domain.types", where=["reward.selector=dmcs"]).axes[0]
    assert [li.get_gid() for li in ax.lines] == ["reward.selector=dmcs"]
    assert main(["curves", str(sweep), "--where", "domain.types=7", "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err == "error: --where 'domain.types=7': domain.types has values 1, 2\n", err


def test_sweep_scalability_is_the_mean_final_value_against_the_key(sweep):
    from cceea.analysis.plot import plot_sweep_scalability
    from cceea.analysis.stats import bootstrap_mean_ci, final_value

    ax = plot_sweep_scalability(sweep, by="domain.types", metric="champion_g").axes[0]
    line = next(li for li in ax.lines if li.get_gid() == "reward.selector=dmcs")
    assert line.get_xdata().tolist() == [1, 2]
    expected = [bootstrap_mean_ci([final_value(p) for p in sweep_seeds(sweep, "dmcs", t)]) for t in (1, 2)]
    np.testing.assert_allclose(line.get_ydata(), [e.estimate for e in expected])
    band = next(c for c in ax.collections if c.get_gid() == "reward.selector=dmcs")
    ys = band.get_paths()[0].vertices[:, 1]
    assert ys.min() == pytest.approx(min(e.low for e in expected))
    assert ys.max() == pytest.approx(max(e.high for e in expected))


def test_animate_writes_one_gif_frame_per_state_of_the_rollout(runs, tmp_path, capsys):
    from PIL import Image

    from domains.rover import global_reward

    out = tmp_path / "episode.gif"
    assert main(["animate", str(runs["dmcs"]), "--world", "1", "--out", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}\n"
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == SMALL["domain"]["steps"] + 1
    from cceea.analysis.plot import champion_episode

    _, _, w, xy = champion_episode(runs["dmcs"], 0, 1)
    g = global_reward(xy, *w.reward_args())
    rollout_title = plot_rollout(runs["dmcs"], seed=0, world=1).axes[0].get_title()
    assert f"G = {g:.3f}" in rollout_title


@pytest.mark.parametrize("case", [
    ["curves", "{sweep}", "--by", "domain.colour"],
    ["curves", "{sweep}", "{dmcs}"],
    ["curves", "{sweep}", "--label", "a"],
    ["curves", "{dmcs}", "--by", "domain.types"],
    ["scalability", "{sweep}", "--by", "domain.colour"],
    ["animate", "{dmcs}", "--out", "{tmp}/episode.png"],
    ["animate", "{dmcs}", "--world", "9", "--out", "{tmp}/e.gif"],
    ["animate", "{dmcs}", "--fps", "0", "--out", "{tmp}/e.gif"],
])
def test_sweep_and_animate_bad_input_is_one_line(case, sweep, runs, tmp_path, capsys):
    names = {"sweep": str(sweep), "tmp": str(tmp_path), **{k: str(v) for k, v in runs.items()}}
    assert main([a.format(**names) for a in case]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("error: ") and err.count("\n") == 1, err
