"""Plots of results folders: learning curves, DMCS posteriors, scalability, and a champion team's rollout.

Each plot is a function that reads one or more results folders (see :mod:`cceea.running.results`) and returns a
:class:`matplotlib.figure.Figure`; ``python -m cceea.plot`` wraps each in a subcommand that writes a PNG::

    python -m cceea.plot curves DIR [DIR ...] [--label NAME ...] [--metric M] [--title T] [--out FILE]
    python -m cceea.plot posterior DIR [--seed K] [--rovers 0,1,2] [--title T] [--out FILE]
    python -m cceea.plot scalability DIR [DIR ...] --by domain.types [--label NAME ...] [--out FILE]
    python -m cceea.plot rollout DIR [--seed K] [--world W] [--out FILE]
    python -m cceea.plot animate DIR [--seed K] [--world W] [--fps F] --out episode.gif

``curves`` and ``scalability`` also take one sweep folder (a folder of run folders, see
:mod:`cceea.sweep.folder`): ``curves SWEEP [--by KEY ...]`` draws one line per group of runs with equal
values of the ``--by`` grid keys (default: the sweep's primary keys), ``scalability SWEEP --by KEY`` puts
``KEY`` on the x axis and draws one line per value of the other grid keys.

``K`` is always a seed *folder* index (``seed_K/``; its seed value is the config's ``seed + K``).

The figures are built with :class:`~matplotlib.figure.Figure` directly, never through ``pyplot``, so the
functions need no GUI backend, leave pyplot's global figure list alone and can be called from a notebook
(a returned figure shows as a cell's value; ``fig.savefig(...)`` writes it). The command line selects the
headless Agg backend before anything could import pyplot.

Learning-curve bands are the seeded 95% bootstrap intervals of the mean over seeds, one per generation
(:func:`cceea.analysis.stats.bootstrap_mean_columns`: the statistic and resampling of the summary table's
intervals), clipped to the values the metric can take (G >= 0, normalised G and rates in [0, 1]), and drawn
only where a line has at least :data:`MIN_BAND_SEEDS` seeds: a note on the figure says so. The scalability
plot's intervals are the bootstrap intervals of the mean final value
(:func:`cceea.analysis.stats.bootstrap_mean_ci`), as :mod:`cceea.analysis.summary` reports them.

>>> fig = plot_curves(["results/quick", "results/quick_1"], metric="champion_g_norm")   # doctest: +SKIP
>>> fig.savefig("curves.png")                                                           # doctest: +SKIP
"""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
from collections.abc import Sequence
from dataclasses import astuple, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle

from cceea.analysis.labels import reward_label, run_label, treatment_label
from cceea.analysis.stats import (
    BOOTSTRAP_RESAMPLES,
    bootstrap_mean_ci,
    bootstrap_mean_columns,
    final_value,
    mean_ci,
    t_critical,
)
from cceea.cli_args import OneLineParser
from cceea.loop.metrics import CURVE_METRICS  # re-exported: the metrics a curve can draw, with their axis labels
from cceea.sweep.folder import (
    SweepFolder,
    SweepFolderError,
    finished_only,
    format_value,
    group_runs,
    is_sweep_folder,
    read_sweep_folder,
    select_runs,
)
from cceea.sweep.spec import short_key

__all__ = [
    "PlotError",
    "CURVE_METRICS",
    "METRIC_RANGE",
    "MIN_BAND_SEEDS",
    "band_note",
    "t_critical",
    "mean_ci",
    "CurveStats",
    "curve_stats",
    "seed_curve",
    "final_values",
    "config_value",
    "reward_label",
    "treatment_label",
    "run_label",
    "posterior_options",
    "plot_curves",
    "plot_posterior",
    "plot_scalability",
    "plot_rollout",
    "plot_sweep_curves",
    "plot_sweep_scalability",
    "champion_episode",
    "animate_episode",
    "main",
]

#: A learning curve's band is drawn only where at least this many seeds have a value: with two seeds a
#: resample's mean takes three values, and its interval says next to nothing.
MIN_BAND_SEEDS = 3
#: The values a progress column can take; bands are clipped to them (a metric not listed is unbounded).
METRIC_RANGE: dict[str, tuple[float, float]] = {
    "champion_g": (0.0, math.inf),
    "champion_g_norm": (0.0, 1.0),
    "g_mean": (0.0, math.inf),
    "stepping_stone_rate": (0.0, 1.0),
}


class PlotError(ValueError):
    """Bad input to a plot (a folder, a seed, a metric, a key): one line saying what and why."""


# ---------------------------------------------------------------------------------------------- reading


def _load(folder: str | Path):
    """``load_results(folder)``, with every way of not being a results folder turned into a PlotError."""
    from cceea.running.api import load_results
    from cceea.running.config import ConfigError
    from cceea.running.results import ResultFileError, check_results_folder

    p = Path(folder)
    if not p.is_dir():
        raise PlotError(f"{str(p)!r}: no such folder")
    if not (p / "config.yaml").is_file():
        raise PlotError(f"{str(p)!r}: not a results folder (no config.yaml)")
    try:
        check_results_folder(p)
        res = load_results(p)
    except ResultFileError:
        raise  # names its file and line already
    except ConfigError as exc:
        raise PlotError(f"{str(p)!r}: {exc}") from None
    if not res.seeds:
        raise PlotError(f"{str(p)!r}: no seed_*/progress.csv yet; has the run written a generation?")
    return res


def _seed_folder(folder: Path, seed: int, cfg: dict) -> Path:
    from cceea.running.results import seed_dir

    sd = seed_dir(folder, seed)
    if seed < 0 or not sd.is_dir():
        raise PlotError(f"{str(folder)!r}: no seed_{seed}/ (the config has seeds 0..{cfg['seeds'] - 1})")
    return sd


def _check_metric(metric: str) -> None:
    if metric not in CURVE_METRICS:
        raise PlotError(f"unknown metric {metric!r}; choose one of {', '.join(CURVE_METRICS)}")


def _seed_matrix(progresses: Sequence[dict[str, np.ndarray]], metric: str) -> tuple[np.ndarray, np.ndarray]:
    """Generations (G,) present in any seed, and the metric per seed and generation (S, G), NaN-padded."""
    gens = np.unique(np.concatenate([p["generation"] for p in progresses])).astype(int)
    index = {g: i for i, g in enumerate(gens)}
    out = np.full((len(progresses), len(gens)), np.nan)
    for j, p in enumerate(progresses):
        cols = [index[int(g)] for g in p["generation"]]
        out[j, cols] = p[metric]
    return gens, out


@dataclass
class CurveStats:
    """A learning curve over seeds: per generation, the mean, its confidence band (NaN where fewer than
    :data:`MIN_BAND_SEEDS` seeds have a value) and the number of seeds."""

    generation: np.ndarray  # (G,) int, only generations with at least one finite value
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    n: np.ndarray  # (G,) int, seeds that contributed
    episodes: np.ndarray | None = None  # (G,) cumulative episodes at each generation (None: not recorded)

    def x(self, axis: str) -> np.ndarray:
        """The x values of the curve: ``generation`` or ``episodes`` (PlotError when not recorded)."""
        if axis == "generation":
            return self.generation
        if self.episodes is None:
            raise PlotError("--x episodes: these runs' progress.csv has no episodes column (written before it "
                            "existed); use --x generation")
        return self.episodes


#: The x axes a learning curve may have (``--x``): generations, or episodes (team rollouts of training), the
#: budget at which learners with different populations are compared.
X_AXES = {"generation": "generation", "episodes": "episodes (team rollouts of training)"}


def curve_stats(folder: str | Path, metric: str = "champion_g", level: float = 0.95) -> CurveStats:
    """Mean over seeds of a ``progress.csv`` column against generation, with its bootstrap band (see the
    module docstring: the summary table's interval, clipped to the metric's range, none below 3 seeds).

    Each generation uses the seeds whose cell is filled; generations with no filled cell (the champion is
    scored every ``eval_every`` generations only) are left out.
    """
    _check_metric(metric)
    return seed_curve([s.progress for s in _load(folder).seeds], metric, level)


def seed_curve(progresses: Sequence[dict[str, np.ndarray]], metric: str = "champion_g",
               level: float = 0.95) -> CurveStats:
    """:func:`curve_stats` of the progress columns of any set of seeds (those of several runs pooled)."""
    _check_metric(metric)
    if not progresses:
        return CurveStats(*(np.array([], dtype=d) for d in (int, float, float, float, int)))
    gens, values = _seed_matrix(progresses, metric)
    with_episodes = all("episodes" in p for p in progresses)
    episodes = _seed_matrix(progresses, "episodes")[1] if with_episodes else np.full(values.shape, np.nan)
    mean, low, high, n = bootstrap_mean_columns(values, level)
    lowest, highest = METRIC_RANGE.get(metric, (-math.inf, math.inf))
    few = n < MIN_BAND_SEEDS
    low = np.where(few, np.nan, np.clip(low, lowest, highest))
    high = np.where(few, np.nan, np.clip(high, lowest, highest))
    keep = np.flatnonzero(n > 0)
    at = episodes[:, keep]
    recorded = None
    if at.size and np.all(np.isfinite(at)):
        if np.any(at.max(axis=0) != at.min(axis=0)):
            raise PlotError("the seeds of one line played different numbers of episodes per generation (runs "
                            "with different learners or populations pooled): plot them as separate lines")
        recorded = at[0].astype(float)
    return CurveStats(gens[keep].astype(int), mean[keep], low[keep], high[keep], n[keep].astype(int), recorded)


def final_values(folder: str | Path, metric: str = "champion_g_norm") -> np.ndarray:
    """Per finished seed, the metric's final value (:func:`cceea.analysis.stats.final_value`: the mean over the last 20%
    of scored generations; NaN for a seed with none). Unfinished and damaged seeds are left out, as summary
    leaves them out, with its one line on stderr (:func:`cceea.sweep.folder.finished_only`)."""
    _check_metric(metric)
    res = _load(folder)
    kept, skipped = finished_only(Path(folder).name, res.config,
                                  [(s.folder.name.removeprefix("seed_"), s.progress) for s in res.seeds])
    if skipped:
        print(skipped, file=sys.stderr)
    return np.array([final_value(res.seeds[i].progress, metric) for i in kept])


def config_value(cfg: dict, key: str) -> Any:
    """The value of a dotted key (``domain.types``) in a resolved config; PlotError when it is not a value."""
    node: Any = cfg
    parts = key.split(".")
    for i, part in enumerate(parts):
        if not isinstance(node, dict) or part not in node:
            raise PlotError(f"--by {key!r}: the config has no key {'.'.join(parts[: i + 1])!r}")
        node = node[part]
    if isinstance(node, dict):
        raise PlotError(f"--by {key!r}: is a section, not a value; pick one of its keys, e.g. {key}.{next(iter(node))}")
    return node


def _labels(folders: Sequence[Path], labels: Sequence[str] | None, default) -> list[str]:
    if labels:
        if len(labels) != len(folders):
            raise PlotError(f"--label: got {len(labels)} label(s) for {len(folders)} folder(s); give one per folder")
        return list(labels)
    out = [default(_load(f).config) for f in folders]
    for i, lab in enumerate(out):  # equal defaults (same name and reward) are told apart by folder
        if out.count(lab) > 1 and default is run_label:
            out[i] = f"{lab} [{Path(folders[i]).name}]"
    return out


def _colour(k: int, n: int) -> Any:
    import matplotlib

    if n <= 10:
        return f"C{k}"
    cmap = matplotlib.colormaps["tab20" if n <= 20 else "turbo"]
    return cmap(k if n <= 20 else k / max(n - 1, 1))


def _new_axes(ax: Axes | None, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.add_subplot()


# ---------------------------------------------------------------------------------------------- figures


def plot_curves(folders: Sequence[str | Path] | str | Path, labels: Sequence[str] | None = None,
                metric: str = "champion_g", title: str | None = None, ax: Axes | None = None,
                x: str = "generation") -> Figure:
    """Learning curves: one line per results folder, the mean over seeds of ``metric`` per generation.

    Parameters
    ----------
    folders
        one results folder or several.
    labels
        one legend entry per folder (default: the config's name, learner and reward, see :func:`run_label`;
        the legend adds the number of seeds).
    metric
        a column of ``progress.csv``, one of :data:`CURVE_METRICS`.
    title
        the axes title (default names the metric and the band).
    ax
        draw into this Axes instead of a new figure.
    x
        ``"generation"`` or ``"episodes"`` (cumulative team rollouts of training: learners compared at an
        equal budget).

    Returns
    -------
    Figure
        Each line is a :class:`~matplotlib.lines.Line2D` whose label is the folder's label and whose data are
        :func:`curve_stats`' generations and means; the shaded band around it is the 95% bootstrap interval
        of the mean over seeds, where at least :data:`MIN_BAND_SEEDS` seeds have a value (a note under the
        axes says so). Generations without a value (an unscored champion) are skipped.
    """
    _check_metric(metric)
    folders = [Path(folders)] if isinstance(folders, str | Path) else [Path(f) for f in folders]
    if not folders:
        raise PlotError("give at least one results folder")
    labels = _labels(folders, labels, run_label)
    return _draw_curves(labels, [curve_stats(f, metric) for f in folders], metric, title, ax, x=x)


def band_note(metric: str) -> str:
    """The note a learning-curve figure carries under its axes: what its bands are, and where none is drawn."""
    lowest, highest = METRIC_RANGE.get(metric, (-math.inf, math.inf))
    clipped = ("" if not (math.isfinite(lowest) or math.isfinite(highest)) else
               f", clipped to [{lowest:g}, {highest:g}]" if math.isfinite(highest) else f", clipped to >= {lowest:g}")
    return (f"band: 95% bootstrap interval of the mean over seeds ({BOOTSTRAP_RESAMPLES:,} resamples){clipped}; "
            f"none where fewer than {MIN_BAND_SEEDS} seeds")


def _draw_curves(labels: Sequence[str], stats: Sequence[CurveStats], metric: str, title: str | None,
                 ax: Axes | None, legend: Sequence[str] | None = None, x: str = "generation",
                 title_prefix: str = "") -> Figure:
    """One line and band per label; ``legend`` replaces the labels in the legend (the gids keep them). The
    default title (``title_prefix`` before it) names a band only when one is drawn."""
    if x not in X_AXES:
        raise PlotError(f"--x: {x!r} is not one of {', '.join(X_AXES)}")
    xs = [st.x(x) for st in stats]  # PlotError before a figure is made
    fig, ax = _new_axes(ax, (7.5, 4.8))
    banded = False
    for i, (lab, st) in enumerate(zip(labels, stats, strict=True)):
        colour = _colour(i, len(labels))
        n = f"n={st.n.max()}" if st.n.size else "no data"
        drawn = bool(np.any(np.isfinite(st.low)))
        if st.n.size and not drawn:
            n += ", no band"
        shown = legend[i] if legend is not None else lab
        ax.plot(xs[i], st.mean, color=colour, lw=1.8, label=f"{shown} ({n})", gid=lab)
        if drawn:
            ax.fill_between(xs[i], st.low, st.high, where=np.isfinite(st.low), color=colour, alpha=0.2, lw=0,
                            gid=lab)
            banded = True
    ax.set_xlabel(X_AXES[x])
    ax.set_ylabel(CURVE_METRICS[metric])
    band = ("95% bootstrap band" if banded else
            f"no band (fewer than {MIN_BAND_SEEDS} seeds)")
    ax.set_title(title if title is not None else f"{title_prefix}{CURVE_METRICS[metric]}: mean over seeds, {band}",
                 wrap=True)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    # under the x label, inside the axes' layout box (constrained layout makes room for it)
    ax.annotate(band_note(metric), (0, 0), xycoords="axes fraction", xytext=(0, -36), textcoords="offset points",
                fontsize="x-small", color="0.35", ha="left", va="top", gid="band note")
    return fig


def plot_posterior(folder: str | Path, seed: int = 0, rovers: Sequence[int] | None = None,
                   title: str | None = None) -> Figure:
    """DMCS posterior means per generation, one axes per rover and one line per type (the paper's Fig. 5).

    Reads ``seed_<seed>/posterior.csv``; the oracle's target (``target_posterior.csv``, the distribution a
    posterior should approach) is drawn as dashed horizontal lines in the colour of each type. ``rovers``
    defaults to the first rover of each type (rovers of one type share a target).
    """
    from cceea.running.results import read_posterior, read_target_posterior

    folder = Path(folder)
    cfg = _load(folder).config
    sd = _seed_folder(folder, seed, cfg)
    if not (sd / "posterior.csv").is_file():
        raise PlotError(f"{str(sd)!r}: no posterior.csv; only D++ with the dmcs selector keeps a posterior "
                        f"(this run: {reward_label(cfg)})")
    post = read_posterior(sd / "posterior.csv")  # (generations, rovers, types)
    target = read_target_posterior(sd / "target_posterior.csv")
    n_gen, n_rovers, n_types = post.shape
    if n_gen == 0:
        raise PlotError(f"{str(sd)!r}: posterior.csv is empty")
    from cceea.loop.coevolution import Coevolution

    rover_types = Coevolution(cfg, cfg["seed"] + seed).rover_types  # drawn as the run drew them
    if rovers is None:
        rovers = [int(np.flatnonzero(rover_types == k)[0]) for k in range(n_types) if np.any(rover_types == k)]
    rovers = [int(r) for r in rovers]
    bad = [r for r in rovers if not 0 <= r < n_rovers]
    if bad or not rovers:
        raise PlotError(f"--rovers: {bad or rovers} not among the run's rovers 0..{n_rovers - 1}")
    ncols = min(len(rovers), 3)
    nrows = math.ceil(len(rovers) / ncols)
    fig = Figure(figsize=(3.6 * ncols + 0.6, 2.9 * nrows + 0.6), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True)
    gens = np.arange(n_gen)
    for i, r in enumerate(rovers):
        ax = axes.flat[i]
        for k in range(n_types):
            c = _colour(k, n_types)
            ax.plot(gens, post[:, r, k], color=c, lw=1.6, label=f"type {k}")
            if target is not None and r < target.shape[0]:
                ax.axhline(target[r, k], color=c, ls="--", lw=1.2)
        ax.set_title(f"rover {r} (type {rover_types[r]})", fontsize="medium")
        ax.set_ylim(0.0, 1.0)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(rovers):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("generation")
    for ax in axes[:, 0]:
        ax.set_ylabel("posterior mean P(type)")
    handles = [Line2D([], [], color=_colour(k, n_types), lw=1.6, label=f"type {k}") for k in range(n_types)]
    if target is not None:
        handles.append(Line2D([], [], color="0.3", ls="--", lw=1.2, label="oracle target"))
    fig.legend(handles=handles, loc="outside right center", fontsize="small")
    fig.suptitle(title if title is not None else
                 f"{cfg['name']}: DMCS posterior means, seed {cfg['seed'] + seed} ({posterior_options(cfg)})")
    return fig


def posterior_options(cfg: dict) -> str:
    """The selector options a posterior figure names, from the chosen selector's section of the config
    (``reward.dmcs.alpha`` and ``reward.dmcs.evidence``): ``alpha=1.0, evidence=rate``."""
    r = cfg["reward"]
    options = r.get(r["selector"]) or {}
    alpha = options.get("alpha")
    if isinstance(alpha, list):  # one prior weight per type
        alpha = "[" + ", ".join(f"{a:g}" if isinstance(a, int | float) else str(a) for a in alpha) + "]"
    return f"alpha={alpha}, evidence={options.get('evidence')}"


def plot_scalability(folders: Sequence[str | Path], by: str = "domain.types", labels: Sequence[str] | None = None,
                     metric: str = "champion_g_norm", title: str | None = None, ax: Axes | None = None) -> Figure:
    """Final score against a config value, one line per label (the paper's Fig. 4).

    For each folder: the value of the dotted config key ``by`` (the x position) and, per seed, ``metric`` in
    the last generation that has it (:func:`final_values`). Folders are grouped into lines by label (default
    :func:`treatment_label`, i.e. learner and reward; or one ``labels`` entry per folder); seeds of
    folders in one group at one x are pooled. Each point is the mean over seeds; the shaded band joins the
    95% bootstrap intervals (a line of a single point shows its interval as an error bar). Numeric config values
    give a numeric x axis, others a categorical one. A seed's final value is :func:`cceea.analysis.stats.final_value`.
    """
    _check_metric(metric)
    folders = [Path(f) for f in folders]
    if not folders:
        raise PlotError("give at least one results folder")
    labels = _labels(folders, labels, treatment_label)
    groups: dict[str, dict[Any, list[float]]] = {}
    for f, lab in zip(folders, labels, strict=True):
        x = config_value(_load(f).config, by)
        x = tuple(x) if isinstance(x, list) else x
        groups.setdefault(lab, {}).setdefault(x, []).extend(final_values(f, metric).tolist())
    return _draw_scalability(groups, by, metric, title, ax)


def _draw_scalability(groups: dict[str, dict[Any, list[float]]], by: str, metric: str, title: str | None,
                      ax: Axes | None, legend: dict[str, str] | None = None) -> Figure:
    """One line per label through the mean final value at each x, with its bootstrap interval; ``legend``
    maps a label to its legend entry (the gids keep the labels)."""
    xs_all = [x for pts in groups.values() for x in pts]
    numeric = all(isinstance(x, int | float) and not isinstance(x, bool) for x in xs_all)
    if numeric:
        position = {x: x for x in xs_all}
    else:
        order = list(dict.fromkeys(xs_all))
        position = {x: i for i, x in enumerate(order)}
    fig, ax = _new_axes(ax, (6.5, 4.5))
    for i, (lab, pts) in enumerate(groups.items()):
        c = _colour(i, len(groups))
        xs = sorted(pts, key=lambda x: position[x])
        st = np.array([astuple(bootstrap_mean_ci(pts[x])) for x in xs], dtype=float).reshape(-1, 4)
        px = np.array([position[x] for x in xs], dtype=float)
        mean, low, high, n = st.T
        lo_n, hi_n = int(n.min()), int(n.max())
        shown = legend.get(lab, lab) if legend else lab
        label = f"{shown} (n={lo_n})" if lo_n == hi_n else f"{shown} (n={lo_n}-{hi_n})"
        ax.plot(px, mean, color=c, marker="o", lw=1.8, label=label, gid=lab)
        if len(px) > 1:
            ax.fill_between(px, low, high, color=c, alpha=0.2, lw=0, gid=lab)
        else:  # a band needs two points: show the interval as an error bar
            ax.errorbar(px, mean, yerr=np.vstack([mean - low, high - mean]), color=c, ls="", capsize=4)
    if numeric:
        ticks = sorted(set(xs_all))
        if len(ticks) <= 15:
            ax.set_xticks(ticks)
    else:
        ax.set_xticks(range(len(position)), [format_value(x) for x in position])
    ax.set_xlabel(by)
    ax.set_ylabel(f"final {CURVE_METRICS[metric]}")
    ax.set_title(title if title is not None else
                 f"final {metric} against {by}\n(mean over seeds, 95% bootstrap interval)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


# ---------------------------------------------------------------------------------------------- sweeps


def _sweep(folder: str | Path) -> SweepFolder:
    from cceea.running.results import check_sweep_runs

    check_sweep_runs(Path(folder))
    try:
        return read_sweep_folder(folder)
    except SweepFolderError as exc:
        raise PlotError(str(exc)) from None


def _group_label(keys: Sequence[str], values: Sequence[Any]) -> str:
    return ", ".join(f"{k}={format_value(v)}" for k, v in zip(keys, values, strict=True)) or "all runs"


def _legend_label(keys: Sequence[str], values: Sequence[Any], sweep: SweepFolder) -> str:
    """A group's legend entry: only the keys whose values differ among the plotted runs, each by its last
    dotted part (``selector=best``), so that a legend of many keys still fits beside its axes."""
    varying = [i for i, k in enumerate(keys) if len({format_value(r.values[k]) for r in sweep.runs}) > 1]
    return ", ".join(f"{short_key(keys[i])}={format_value(values[i])}" for i in varying) or "all runs"


def _grouped(sweep: SweepFolder, by: Sequence[str]) -> dict[tuple, list]:
    try:
        return group_runs(sweep, by)
    except SweepFolderError as exc:
        raise PlotError(str(exc)) from None


def _selected(sweep: SweepFolder, where: Sequence[str]) -> SweepFolder:
    try:
        return select_runs(sweep, where) if where else sweep
    except SweepFolderError as exc:
        raise PlotError(str(exc)) from None


def plot_sweep_curves(folder: str | Path, by: Sequence[str] | None = None, metric: str = "champion_g",
                      title: str | None = None, ax: Axes | None = None, where: Sequence[str] = (),
                      x: str = "generation") -> Figure:
    """Learning curves of a sweep folder: one line per group of runs with equal values of the grid keys ``by``
    (default: the sweep's primary keys), the mean over the group's finished seeds with its 95% bootstrap band
    (as :func:`plot_curves`). The default title names the learner and rewards the plotted runs share.
    ``where`` (``KEY=VALUE`` strings) keeps only the runs with those grid values."""
    _check_metric(metric)
    sweep = _selected(_sweep(folder), where)
    by = list(sweep.primary_keys if by is None else by)
    groups = _grouped(sweep, by)
    labels = [_group_label(by, values) for values in groups]
    legend = [_legend_label(by, values, sweep) for values in groups]
    stats = [seed_curve([s.progress for run in runs for s in run.seeds], metric) for runs in groups.values()]
    shared = _shared_treatment([run.config for run in sweep.runs])
    prefix = f"{sweep.folder.name}" + (f" ({shared})" if shared else "") + ": "
    return _draw_curves(labels, stats, metric, title, ax, legend, x=x, title_prefix=prefix)


def _shared_treatment(configs: Sequence[dict]) -> str:
    """What :func:`treatment_label` says of every config alike: the learner and the reward when they are
    shared (``pg, D++ uniform, best of 4``), either one alone, or "" (the legend names what differs)."""
    learners = {c["learner"]["name"] for c in configs}
    rewards = {reward_label(c) for c in configs}
    parts = [*(learners if len(learners) == 1 else ()), *(rewards if len(rewards) == 1 else ())]
    return ", ".join(parts)


def plot_sweep_scalability(folder: str | Path, by: str = "domain.types", metric: str = "champion_g_norm",
                           title: str | None = None, ax: Axes | None = None, where: Sequence[str] = ()) -> Figure:
    """Final score against the grid key ``by`` of a sweep folder, one line per value of the other primary
    grid keys, each point the mean final value over seeds with its 95% bootstrap interval. ``where``
    (``KEY=VALUE`` strings) keeps only the runs with those grid values."""
    _check_metric(metric)
    sweep = _selected(_sweep(folder), where)
    others = [k for k in sweep.primary_keys if k != by]
    lines: dict[str, dict[Any, list[float]]] = {}
    legend: dict[str, str] = {}
    for values, runs in _grouped(sweep, [*others, by]).items():
        finals = [final_value(s.progress, metric) for run in runs for s in run.seeds]
        label = _group_label(others, values[:-1])
        legend[label] = _legend_label(others, values[:-1], sweep)
        lines.setdefault(label, {}).setdefault(values[-1], []).extend(finals)
    if title is None:
        title = f"{sweep.folder.name}: final {metric} against {by}\n(mean over seeds, 95% bootstrap interval)"
    return _draw_scalability(lines, by, metric, title, ax, legend)


def _frame_world(ax: Axes, size: float) -> None:
    """Square axes showing the whole world of side ``size`` with a small margin."""
    pad = 0.04 * size
    ax.set_xlim(-pad, size + pad)
    ax.set_ylim(-pad, size + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")


#: Characters per line of the episode figure's title, which fits the figure's width at medium size.
ROLLOUT_TITLE_WIDTH = 70


def plot_rollout(folder: str | Path, seed: int = 0, world: int = 0, ax: Axes | None = None) -> Figure:
    """The champion team's trajectories on one of the run's test worlds.

    Rebuilds the seed's :class:`~cceea.loop.coevolution.Coevolution` from ``seed_<seed>/checkpoint.npz``, takes its
    champion (the first-ranked parent of every population at the checkpoint) and rolls it out on test world
    ``world``. POIs are triangles sized by value, with their observation radius and requirement vector
    (``need`` per type, e.g. ``1/0/2``), green when the team satisfied them in some state, grey when not;
    rover paths are coloured by type, from a hollow circle (start) to a filled square (end). The title gives
    G (:func:`domains.rover.global_reward`) and G / G_max.
    """
    from domains.rover import global_reward, max_global_reward, poi_value_table, satisfiable_pois

    cfg, run, w, xy = champion_episode(folder, seed, world)
    g = global_reward(xy, *w.reward_args())
    g_max = max_global_reward(w)
    met = poi_value_table(xy, *w.reward_args()).max(axis=1) > 0
    reachable = satisfiable_pois(w)
    n_types = w.n_types

    fig, ax = _new_axes(ax, (7.8, 6.4))
    size = w.world_size
    ax.add_patch(Rectangle((0, 0), size, size, fill=False, ec="0.2", lw=1.2))
    for i in range(w.poi_xy.shape[0]):
        px, py = w.poi_xy[i]
        colour = "tab:green" if met[i] else "0.55"
        if met[i]:
            ax.add_patch(Circle((px, py), w.poi_radius[i], fill=True, fc=colour, alpha=0.1, ec="none"))
        ax.add_patch(Circle((px, py), w.poi_radius[i], fill=False, ec=colour, ls=":", lw=1.0))
        need = "/".join(str(int(n)) for n in w.poi_need[i]) + ("" if reachable[i] else " (unmeetable)")
        # above the trajectories (zorder 4-5), on a light box: a path through a label leaves it readable
        ax.annotate(need, (px, py), xytext=(0, 9 + 1.6 * w.poi_value[i]), textcoords="offset points",
                    ha="center", fontsize="x-small", color="0.15" if met[i] else "0.45", zorder=6, gid="need",
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "0.8", "lw": 0.5, "alpha": 0.85})
    ax.scatter(w.poi_xy[:, 0], w.poi_xy[:, 1], s=30 + 25 * w.poi_value, marker="^",
               c=["tab:green" if m else "0.6" for m in met], edgecolors="k", linewidths=0.6, zorder=3)
    for r in range(xy.shape[1]):
        c = _colour(int(w.rover_types[r]), n_types)
        path = np.vstack([w.start[r], xy[:, r]])
        ax.plot(path[:, 0], path[:, 1], color=c, lw=1.3, alpha=0.9, zorder=4)
        ax.plot(*path[0], marker="o", mfc="white", mec=c, mew=1.5, ms=6, zorder=5)
        ax.plot(*path[-1], marker="s", color=c, mec="k", mew=0.5, ms=6, zorder=5)
    _frame_world(ax, size)
    handles = [Line2D([], [], color=_colour(k, n_types), lw=1.5, label=f"type {k} rover") for k in range(n_types)]
    handles += [
        Line2D([], [], ls="", marker="o", mfc="white", mec="0.3", label="start"),
        Line2D([], [], ls="", marker="s", color="0.3", label="end"),
        Line2D([], [], ls="", marker="^", color="tab:green", mec="k", label="POI observed"),
        Line2D([], [], ls="", marker="^", color="0.6", mec="k", label="POI not observed"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small",
              title="need: " + "/".join(f"t{k}" for k in range(n_types)), title_fontsize="small")
    norm = g / g_max if g_max > 0 else 0.0
    # wrapped: a sweep's run names are long, and a title wider than the figure is cut off at both ends
    head = textwrap.fill(f"{cfg['name']} ({treatment_label(cfg)}): champion after {run.generation} generations, "
                         f"seed {run.seed}, test world {world}", width=ROLLOUT_TITLE_WIDTH)
    ax.set_title(f"{head}\nG = {g:.3f}   G/G_max = {norm:.3f}   {int(met.sum())}/{met.size} POIs observed",
                 fontsize="medium")
    return fig


def champion_episode(folder: str | Path, seed: int = 0, world: int = 0) -> tuple[dict, Any, Any, np.ndarray]:
    """The champion of ``seed_<seed>/checkpoint.npz`` rolled out on test world ``world``.

    Returns the config, the rebuilt :class:`~cceea.loop.coevolution.Coevolution`, the world and the trajectory
    (steps, rovers, 2); PlotError for a missing seed, checkpoint or world.
    """
    from cceea.loop.coevolution import Coevolution
    from cceea.running.results import CheckpointError, checkpoint_path, load_checkpoint

    folder = Path(folder)
    cfg = _load(folder).config
    sd = _seed_folder(folder, seed, cfg)
    ckpt = checkpoint_path(sd)
    if ckpt is None:
        raise PlotError(f"{str(sd)!r}: no checkpoint to rebuild the champion from")
    try:
        run = Coevolution.from_state(cfg, load_checkpoint(ckpt))
    except CheckpointError as exc:
        raise PlotError(str(exc)) from None
    except (KeyError, ValueError, TypeError) as exc:
        raise PlotError(f"{str(ckpt)!r}: cannot rebuild the run from the checkpoint ({type(exc).__name__})") from None
    if not 0 <= world < len(run.test_worlds):
        raise PlotError(f"--world {world}: the run has test worlds 0..{len(run.test_worlds) - 1}")
    w = run.test_worlds[world]
    xy = run.domain.rollout(run.champion(), w, precision="exact")
    return cfg, run, w, xy


def animate_episode(folder: str | Path, out: str | Path, seed: int = 0, world: int = 0, fps: int = 6) -> Path:
    """Write a GIF of the champion team's episode on test world ``world`` (see :func:`plot_rollout`).

    One frame per state: each rover is a dot in its type's colour with its path so far; a POI turns green
    from the first state in which the team observes it (its value in that state is positive), and the
    title counts the POIs observed and G so far. Written with matplotlib's PillowWriter; no display needed.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from domains.rover import poi_value_table

    out = Path(out)
    if out.is_dir():
        raise PlotError(f"--out {str(out)!r}: is a folder; give a file name such as {str(out / 'episode.gif')!r}")
    if out.suffix.lower() != ".gif":
        raise PlotError(f"--out {str(out)!r}: an animation is written as a .gif file")
    if fps < 1:
        raise PlotError(f"--fps {fps}: expected an integer >= 1")
    cfg, run, w, xy = champion_episode(folder, seed, world)
    _make_out_folder(out)  # before the animation exists: a failure here leaves matplotlib nothing to warn about
    table = poi_value_table(xy, *w.reward_args())  # (P, S) value of every POI in every state
    observed_from = np.where(table.max(axis=1) > 0, np.argmax(table > 0, axis=1), xy.shape[0])
    best_so_far = np.maximum.accumulate(table, axis=1).sum(axis=0)  # G of the episode up to each state
    path = np.concatenate([w.start[None], xy], axis=0)  # (S + 1, N, 2), the start first

    fig = Figure(figsize=(6.4, 6.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    size = w.world_size
    ax.add_patch(Rectangle((0, 0), size, size, fill=False, ec="0.2", lw=1.2))
    for i in range(w.poi_xy.shape[0]):
        ax.add_patch(Circle(tuple(w.poi_xy[i]), w.poi_radius[i], fill=False, ec="0.6", ls=":", lw=1.0))
    pois = ax.scatter(w.poi_xy[:, 0], w.poi_xy[:, 1], s=30 + 25 * w.poi_value, marker="^", c=["0.6"] * len(w.poi_xy),
                      edgecolors="k", linewidths=0.6, zorder=3)
    colours = [_colour(int(k), w.n_types) for k in w.rover_types]
    trails = [ax.plot([], [], color=c, lw=1.2, alpha=0.8, zorder=4)[0] for c in colours]
    dots = ax.scatter(path[0, :, 0], path[0, :, 1], c=colours, s=40, edgecolors="k", linewidths=0.5, zorder=5)
    _frame_world(ax, size)

    def draw(frame: int) -> list:
        for r, trail in enumerate(trails):
            trail.set_data(path[: frame + 1, r, 0], path[: frame + 1, r, 1])
        dots.set_offsets(path[frame])
        seen = observed_from < frame  # frame k shows state k - 1 (frame 0 is the start)
        pois.set_facecolor(["tab:green" if s else "0.6" for s in seen])
        g = float(best_so_far[frame - 1]) if frame > 0 else 0.0
        ax.set_title(f"{cfg['name']} ({treatment_label(cfg)}), seed {run.seed}, test world {world}\n"
                     f"step {frame}/{xy.shape[0]}   {int(seen.sum())}/{seen.size} POIs observed   G = {g:.3f}",
                     fontsize="medium")
        return [*trails, dots, pois]

    anim = FuncAnimation(fig, draw, frames=path.shape[0], blit=False)
    anim.save(out, writer=PillowWriter(fps=fps))
    return out


def _make_out_folder(out: Path) -> None:
    """Create the folder of ``--out`` (the last one only, as the report does); PlotError naming the path when
    more is missing, a part of it is a file or it is not writable."""
    from cceea.running.results import FolderUnwritable, make_out_folder

    try:
        make_out_folder(out)
    except FolderUnwritable as exc:
        raise PlotError(str(exc)) from None


def _check_image_name(out: Path) -> None:
    """PlotError unless ``out`` ends in an image format matplotlib writes (it would raise a ValueError, or
    silently add ``.png`` to a name without one)."""
    from matplotlib.backend_bases import FigureCanvasBase

    if out.is_dir():
        raise PlotError(f"--out {str(out)!r}: is a folder; give a file name such as {str(out / 'plot.png')!r}")
    formats = sorted(FigureCanvasBase.get_supported_filetypes())
    if out.suffix[1:].lower() not in formats:
        what = f"{out.suffix!r} is not an image format matplotlib writes" if out.suffix else "it has no file ending"
        raise PlotError(f"--out {str(out)!r}: {what}; end it in one of {', '.join('.' + f for f in formats)}")


# ---------------------------------------------------------------------------------------------- command line


def _int_list(text: str) -> list[int]:
    try:
        return [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated rover indices like 0,1,2, got {text!r}") from None


def build_parser() -> argparse.ArgumentParser:
    """The ``python -m cceea.plot`` argument parser (one subcommand per plot)."""
    p = OneLineParser(prog="python -m cceea.plot", description="Plot results folders written by python -m cceea.run.")
    sub = p.add_subparsers(dest="command", required=True, metavar="{curves,posterior,scalability,rollout,animate}")

    c = sub.add_parser("curves", help="learning curves: mean over seeds with a 95%% band, one line per folder")
    c.add_argument("folders", nargs="+", metavar="DIR", help="results folders, or one sweep folder")
    c.add_argument("--label", dest="labels", nargs="+", action="extend", metavar="NAME",
                   help="legend entries, one per folder (default: config name and reward)")
    c.add_argument("--by", nargs="+", action="extend", metavar="KEY",
                   help="sweep folder only: grid keys whose values make a line (default: the varied keys)")
    c.add_argument("--where", nargs="+", action="extend", default=[], metavar="KEY=VALUE",
                   help="sweep folder only: keep the runs with these grid values")
    c.add_argument("--metric", default="champion_g", help=f"one of {', '.join(CURVE_METRICS)} (default champion_g)")
    c.add_argument("--x", default="generation", choices=list(X_AXES),
                   help="x axis: generation (default) or episodes (team rollouts of training: learners at an equal "
                        "budget)")
    c.add_argument("--title")
    c.add_argument("--out", metavar="FILE", help="PNG to write (default DIR/curves_<metric>.png, first DIR)")

    q = sub.add_parser("posterior", help="DMCS posterior means per generation against the oracle's target")
    q.add_argument("folder", metavar="DIR")
    q.add_argument("--seed", type=int, default=0, metavar="K", help="seed folder index (seed_K/, default 0)")
    q.add_argument("--rovers", type=_int_list, metavar="0,1,2", help="rovers to show (default one per type)")
    q.add_argument("--title")
    q.add_argument("--out", metavar="FILE", help="PNG to write (default DIR/posterior_seed<K>.png)")

    s = sub.add_parser("scalability", help="final score against a config value, one line per reward")
    s.add_argument("folders", nargs="+", metavar="DIR", help="results folders, or one sweep folder")
    s.add_argument("--by", required=True, metavar="KEY", help="dotted config key for the x axis, e.g. domain.types")
    s.add_argument("--label", dest="labels", nargs="+", action="extend", metavar="NAME",
                   help="one per folder; folders with equal labels form one line (default: reward and selector)")
    s.add_argument("--where", nargs="+", action="extend", default=[], metavar="KEY=VALUE",
                   help="sweep folder only: keep the runs with these grid values")
    s.add_argument("--metric", default="champion_g_norm", help="progress column (default champion_g_norm)")
    s.add_argument("--title")
    s.add_argument("--out", metavar="FILE", help="PNG to write (default DIR/scalability_<key>.png, first DIR)")

    r = sub.add_parser("rollout", help="the champion team's trajectories on one test world")
    r.add_argument("folder", metavar="DIR")
    r.add_argument("--seed", type=int, default=0, metavar="K", help="seed folder index (seed_K/, default 0)")
    r.add_argument("--world", type=int, default=0, metavar="W", help="test world index (default 0)")
    r.add_argument("--out", metavar="FILE", help="PNG to write (default DIR/rollout_seed<K>_world<W>.png)")

    a = sub.add_parser("animate", help="a GIF of the champion team's episode on one test world")
    a.add_argument("folder", metavar="DIR")
    a.add_argument("--seed", type=int, default=0, metavar="K", help="seed folder index (seed_K/, default 0)")
    a.add_argument("--world", type=int, default=0, metavar="W", help="test world index (default 0)")
    a.add_argument("--fps", type=int, default=6, help="frames (states) per second (default 6)")
    a.add_argument("--out", metavar="FILE", help="GIF to write (default DIR/episode_seed<K>_world<W>.gif)")
    return p


def _default_out(args: argparse.Namespace) -> Path:
    first = Path(args.folders[0] if hasattr(args, "folders") else args.folder)
    base = first if first.is_dir() else Path.cwd()
    name = {
        "curves": lambda: f"curves_{args.metric}.png",
        "posterior": lambda: f"posterior_seed{args.seed}.png",
        "scalability": lambda: f"scalability_{args.by.replace('.', '_')}.png",
        "rollout": lambda: f"rollout_seed{args.seed}_world{args.world}.png",
        "animate": lambda: f"episode_seed{args.seed}_world{args.world}.gif",
    }[args.command]()
    return base / name


def _sweep_argument(args: argparse.Namespace) -> Path | None:
    """The sweep folder of a ``curves`` or ``scalability`` command, None for results folders; PlotError when a
    sweep folder is mixed with others or given ``--label``, or ``curves --by`` is given without one."""
    folders = getattr(args, "folders", None)
    if not folders:
        return None
    sweeps = [f for f in folders if is_sweep_folder(f)]
    if not sweeps:
        if args.command == "curves" and args.by:
            raise PlotError(f"--by: only for a sweep folder (a folder of run folders); {folders[0]!r} is not one")
        if args.where:
            raise PlotError(f"--where: only for a sweep folder (a folder of run folders); {folders[0]!r} is not one")
        return None
    if len(folders) > 1:
        raise PlotError(f"{sweeps[0]!r} is a sweep folder: give it alone (got {len(folders)} folders)")
    if args.labels:
        raise PlotError("--label: a sweep's lines are named by their grid values; leave --label out")
    return Path(sweeps[0])


def main(argv: list[str] | None = None) -> int:
    """Run ``python -m cceea.plot``; returns the exit status (0, or 2 for bad input after one ``error:`` line)."""
    import matplotlib

    matplotlib.use("Agg")  # headless; the figures never go through pyplot anyway
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help (0) or a bad option (2, message already printed)
        return int(exc.code or 0)
    from cceea.running.config import ConfigError
    from domains.rover import InputError

    try:
        out = Path(args.out) if args.out else _default_out(args)
        if args.command == "animate":
            animate_episode(args.folder, out, args.seed, args.world, args.fps)
            print(f"wrote {out}")
            return 0
        _check_image_name(out)
        sweep = _sweep_argument(args)
        if args.command == "curves":
            fig = (plot_sweep_curves(sweep, args.by, args.metric, args.title, where=args.where, x=args.x) if sweep
                   else plot_curves(args.folders, args.labels, args.metric, args.title, x=args.x))
        elif args.command == "posterior":
            fig = plot_posterior(args.folder, args.seed, args.rovers, args.title)
        elif args.command == "scalability":
            fig = (plot_sweep_scalability(sweep, args.by, args.metric, args.title, where=args.where) if sweep else
                   plot_scalability(args.folders, args.by, args.labels, args.metric, args.title))
        else:
            fig = plot_rollout(args.folder, args.seed, args.world)
        _make_out_folder(out)
        try:
            fig.savefig(out, dpi=120)
        except OSError as exc:
            raise PlotError(f"--out {str(out)!r}: cannot write it: {exc.strerror or exc}") from None
    except (PlotError, ConfigError, InputError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
