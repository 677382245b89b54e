"""``python -m cceea.summary``: tables of finished runs, one folder at a time or a whole sweep.

Results folders, ``python -m cceea.summary DIR [DIR ...] [--last N]``: one markdown row per folder with the
seeds, the final champion G and normalised G (mean and standard deviation over seeds), the fraction of the
planner reference's normalised G (:mod:`cceea.analysis.planner_reference`) that is, the final stepping-stone rate
and (dmcs) the L1
distance between each rover's final posterior mean and the oracle's target, averaged over rovers and seeds.
REPRODUCTION.md's tables are made with it.

A sweep folder, ``python -m cceea.summary SWEEP [--by KEY ...] [--baseline KEY=VALUE | --against KEY=VALUE ...]
[--csv]``: one row per
group of runs with equal values of the ``--by`` grid keys (default: every grid key not implied by the others),
its seeds pooled: the number of seeds, the mean final champion G with a 95% bootstrap interval, the
interquartile mean, the normalised G, its fraction of the planner's and the stepping-stone rate. With
``--baseline``, each group is compared with the group that has the baseline value and the same values of the
other ``--by`` keys: the ratio of mean final G with a bootstrap interval, the probability of improvement,
and two-sided permutation and Welch p-values (docs/design.md#measuring). With ``--against KEY=VALUE [KEY=VALUE
...]`` instead, every group is compared with the one group those values select (the study's
one-factor-at-a-time tables), with the same columns.
Markdown by default, CSV with ``--csv``. Several sweep folders read as one sweep, their runs pooled
(:func:`cceea.sweep.folder.read_sweep_folder`): a later sweep that adds cells to an earlier one on the same
seeds is compared with it in one table (a key the earlier runs' configs lack reads as its default there).

"Fraction of planner" is the mean final normalised G of the seeds over the mean normalised G the planner
reference reaches on the same seeds' test worlds (:func:`cceea.analysis.planner_reference.run_planner`; the
planner's figures are
computed once, about a second a seed, and kept in each run folder's ``planner.json``).

A seed's "final" value is :func:`cceea.analysis.stats.final_value`: the mean over its last 20% of scored generations
(or its last ``--last N`` scored generations). ``--horizon GEN`` (folders and sweeps alike) computes it from
the seed's first GEN generations only, as if the run had stopped there: progress.csv numbers generations from
0, so these are the rows with generation 0 to GEN - 1, and ``--horizon 500`` over a 1000-generation run reads
the rows a 500-generation run would have written. A seed with fewer than GEN generations is an error.

``--horizons-episodes N1 N2 ...`` (folders and sweeps alike) asks whether learning still pays at larger budgets:
one row per group and horizon, each seed's final value at each horizon as ``--horizon-episodes`` computes it,
and each horizon compared with the one before on the same seeds, paired: the ratio of mean final G with a
bootstrap interval that resamples seeds, how many seeds rose, and the exact sign-flip p-value
(:func:`cceea.analysis.stats.paired_ratio_of_means_ci`, :func:`~cceea.analysis.stats.sign_flip_p_value`). A
ratio whose interval holds 1 says the curve has flattened between the two horizons, as far as these seeds
tell.

Only finished seeds count, in run and sweep folders alike (:func:`cceea.sweep.folder.seed_problem`): failed,
missing, unfinished and damaged seeds are left out with one line on stderr; no seed left is exit status 2.
The run-folder table names each run's learner, notes on stderr when its runs play different numbers of
episodes per generation (compared at generations; ``--horizon-episodes`` compares them at equal budgets),
and lists a folder given twice once.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import math
import sys
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cceea.analysis.labels import reward_label
from cceea.analysis.stats import (
    bootstrap_mean_ci,
    final_value,
    iqm,
    paired_ratio_of_means_ci,
    permutation_p_value,
    probability_of_improvement,
    ratio_of_means_ci,
    sign_flip_p_value,
    welch_t_test,
)
from cceea.cli_args import OneLineParser
from cceea.running.api import load_results
from cceea.running.config import ConfigError
from cceea.running.results import check_results_folder, check_sweep_runs, read_target_posterior
from cceea.sweep.folder import (
    SweepFolder,
    SweepFolderError,
    finished_only,
    format_value,
    group_runs,
    parse_assignment,
    read_sweep_folder,
    select_runs,
    sweep_folders,
)

__all__ = ["HorizonError", "Episodes", "summarize", "seed_finals", "up_to_horizon", "summarize_sweep", "SWEEP_COLUMNS",
           "folder_table", "sweep_table", "markdown_table", "check_window", "planner_norms", "planner_fraction",
           "unique_folders", "episodes_note", "check_some_seed", "HORIZON_COLUMNS", "summarize_horizons",
           "horizon_table", "main"]


def seed_finals(progress: dict[str, np.ndarray], last: int | None = None) -> dict[str, float]:
    """A seed's final champion G, normalised G and stepping-stone rate (:func:`cceea.analysis.stats.final_value`)."""
    return {m: final_value(progress, m, last) for m in ("champion_g", "champion_g_norm", "stepping_stone_rate")}


class HorizonError(ValueError):
    """``--horizon`` beyond a seed's last generation: one line naming the run, the seed and how far it got."""


class Episodes(int):
    """A horizon counted in episodes (team rollouts of training, ``progress.csv``'s ``episodes``), not in
    generations: ``--horizon-episodes N``, so that learners with different populations are compared at an
    equal budget."""

    def __str__(self) -> str:
        return f"{int(self)} episodes"


def horizon_text(horizon: int | None) -> str:
    """How a table names a horizon: "first 500 generations" or "first 40000 episodes"."""
    return "" if horizon is None else f"first {horizon}" if isinstance(horizon, Episodes) else \
        f"first {horizon} generations"


def up_to_horizon(progress: dict[str, np.ndarray], horizon: int | None, run: str,
                  seed: int | str) -> dict[str, np.ndarray]:
    """``progress`` cut to its first ``horizon`` generations (``generation`` 0 to ``horizon - 1``), or, for an
    :class:`Episodes` horizon, to the generations whose cumulative ``episodes`` are at most ``horizon``.

    ``None`` returns ``progress`` itself. HorizonError, naming ``run`` and ``seed``, when the seed stopped
    before it reached the horizon.
    """
    if horizon is None:
        return progress
    if isinstance(horizon, Episodes):
        episodes = progress.get("episodes")
        if episodes is None or not np.all(np.isfinite(episodes)):
            raise HorizonError(f"--horizon-episodes: run {run} seed {seed} has no episodes column (written before "
                               "progress.csv counted episodes); use --horizon")
        if episodes.size == 0 or episodes.max() < horizon:
            got = f"stops at {int(episodes.max())} episodes" if episodes.size else "has no generation"
            raise HorizonError(f"--horizon-episodes {int(horizon)}: run {run} seed {seed} {got}")
        keep = episodes <= horizon
        return {k: v[keep] for k, v in progress.items()}
    generation = progress["generation"]
    if generation.size == 0 or generation.max() < horizon - 1:
        got = f"stops at generation {int(generation.max())}" if generation.size else "has no generation"
        raise HorizonError(f"--horizon {horizon}: run {run} seed {seed} {got}; generations are numbered from 0, "
                           f"so --horizon {horizon} needs generations 0 to {horizon - 1}")
    keep = generation < horizon
    return {k: v[keep] for k, v in progress.items()}


# ---------------------------------------------------------------------------------------------- results folders


def summarize(folder: str | Path, last: int | None = None, horizon: int | None = None) -> dict:
    """Figures of one results folder (see the module docstring); ``last`` overrides the 20% final window and
    ``horizon`` keeps each seed's first ``horizon`` generations only (HorizonError when a seed has fewer).

    Only finished seeds count, as in a sweep folder (:func:`cceea.sweep.folder.seed_problem`): missing,
    unfinished (a progress.csv cut short) and damaged ones (no champion G at a scored generation) are left
    out, and the row's ``skipped`` holds the one line saying so ("" when none was). ConfigError when no seed
    is left, HorizonError when ``--horizon-episodes`` is shorter than the run's first generation.
    """
    check_results_folder(folder)
    with np.errstate(all="ignore"):  # a mean that overflows is printed as inf, not as numpy's warnings
        return _summarize(folder, last, horizon)


def _summarize(folder: str | Path, last: int | None, horizon: int | None) -> dict:
    res = load_results(folder)
    name = run_name(folder)
    per_seed, seeds, episodes = [], [], []
    kept, skipped = finished_only(name, res.config, [(s.folder.name.removeprefix("seed_"), s.progress)
                                                     for s in res.seeds])
    for s in (res.seeds[i] for i in kept):
        k = s.folder.name.removeprefix("seed_")
        progress = up_to_horizon(s.progress, horizon, name, k)
        _check_first_generation(s.progress, progress, horizon, name, k)
        f = seed_finals(progress, last)
        if math.isnan(f["champion_g"]):
            continue
        per_seed.append((f["champion_g"], f["champion_g_norm"], f["stepping_stone_rate"],
                         len(progress["generation"]), _posterior_distance(s, horizon)))
        seeds.append(s.seed)
        episodes.append(float(s.progress["episodes"][0]) if len(s.progress["episodes"]) else math.nan)
    if not per_seed:
        raise ConfigError(f"{folder}: no finished seed to summarise" + (f"; {skipped.split(': ', 1)[1]}"
                                                                        if skipped else ""))
    a = np.array(per_seed)
    stones = a[:, 2][np.isfinite(a[:, 2])]
    dist = a[:, 4][np.isfinite(a[:, 4])]
    planner = planner_norms(folder, res.config, seeds)
    per_generation = [e for e in episodes if math.isfinite(e)]
    return {"folder": name, "label": reward_label(res.config), "learner": str(res.config["learner"]["name"]),
            "seeds": len(a), "generations": int(a[:, 3].min()), "g": float(a[:, 0].mean()), "g_sd": _sd(a[:, 0]),
            "g_norm": float(a[:, 1].mean()), "g_norm_sd": _sd(a[:, 1]),
            "planner_g_norm": _nanmean(planner), "planner_fraction": planner_fraction(a[:, 1], planner),
            "stones": float(stones.mean()) if stones.size else float("nan"),
            "posterior_l1": float(dist.mean()) if dist.size else float("nan"),
            "episodes_per_generation": per_generation[0] if per_generation else math.nan, "skipped": skipped}


def run_name(folder: str | Path) -> str:
    """The name a table gives a run folder: its last path component, that of the resolved path for ``.`` or
    ``..`` (which name no run)."""
    name = Path(folder).name
    if name in ("", ".."):
        with contextlib.suppress(OSError, RuntimeError):
            name = Path(folder).resolve().name
    return name or str(folder)


def _check_first_generation(progress: dict[str, np.ndarray], kept: dict[str, np.ndarray], horizon: int | None,
                            run: str, seed: int | str) -> None:
    """HorizonError when an episodes horizon keeps no generation of a seed: it is shorter than the first."""
    if isinstance(horizon, Episodes) and len(kept["generation"]) == 0 and len(progress["generation"]):
        raise HorizonError(_shorter_than_first(horizon, progress) + f" of run {run} seed {seed}; give at least "
                           f"{int(progress['episodes'][0])}")


def _shorter_than_first(horizon: int, progress: dict[str, np.ndarray]) -> str:
    return (f"--horizon-episodes {int(horizon)} is shorter than the first generation "
            f"({int(progress['episodes'][0])} episodes)")


def unique_folders(folders: Sequence[str | Path], warn=None) -> list[Path]:
    """``folders`` with each folder once (compared by its resolved path), in order; ``warn`` (default stderr)
    gets one line for each folder given again."""
    seen: dict[Path, str] = {}
    out = []
    for f in folders:
        try:
            key = Path(f).resolve()
        except (OSError, RuntimeError):  # a loop of links: kept, the reader names the problem
            key = Path(f).absolute()
        if key in seen:
            (warn or _stderr)(f"note: {f} is {seen[key]} again; it is listed once")
            continue
        seen[key] = str(f)
        out.append(Path(f))
    return out


def episodes_note(rows: list[dict], horizon: int | None) -> str:
    """One line when the rows are compared at generations although their runs play different numbers of
    episodes per generation (different learners or populations), "" otherwise."""
    if isinstance(horizon, Episodes):
        return ""
    known = [(r["folder"], r["episodes_per_generation"]) for r in rows
             if math.isfinite(r.get("episodes_per_generation", math.nan))]
    if len({v for _, v in known}) < 2:
        return ""
    sizes = ", ".join(f"{k} {int(v)}" for k, v in known)
    return (f"note: the runs are compared at generations, but play different numbers of episodes per generation "
            f"({sizes}); --horizon-episodes N compares them at an equal budget of episodes")


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


def planner_norms(folder: str | Path, cfg: dict, seeds: list[int]) -> list[float]:
    """The planner reference's normalised G on the test worlds of each of ``seeds`` of the run in ``folder``
    (:func:`cceea.analysis.planner_reference.run_planner`); NaN for a seed whose worlds cannot be planned (no POI
    satisfiable, or a
    config the planner cannot read)."""
    from cceea.analysis.planner_reference import run_planner
    from domains.rover import InputError

    try:
        scores = run_planner(folder, cfg, seeds)
    except (InputError, ConfigError):
        return [math.nan] * len(seeds)
    return [math.nan if scores[s].g_norm is None else scores[s].g_norm for s in seeds]


def planner_fraction(g_norm: Sequence[float], planner: Sequence[float]) -> float:
    """Mean normalised G over mean planner normalised G, over the seeds where both are finite (NaN when none
    is, or the planner's mean is 0)."""
    pairs = [(g, p) for g, p in zip(g_norm, planner, strict=True) if math.isfinite(g) and math.isfinite(p)]
    if not pairs:
        return math.nan
    g, p = np.array(pairs).T
    return float(g.mean() / p.mean()) if p.mean() > 0 else math.nan


def _posterior_distance(seed, horizon: int | None = None) -> float:
    """Mean over rovers of the L1 distance between the final posterior mean (at generation ``horizon - 1``
    with a horizon) and the oracle's target."""
    target = read_target_posterior(seed.folder / "target_posterior.csv")
    if seed.posterior is None or target is None or seed.posterior.shape[0] == 0:
        return float("nan")
    if isinstance(horizon, Episodes):  # the horizon's last generation
        horizon = int(np.count_nonzero(seed.progress["episodes"] <= horizon))
    if horizon is None:
        final = seed.posterior[-1]
    elif seed.posterior.shape[0] >= horizon:  # posterior.csv rows are indexed by generation
        final = seed.posterior[horizon - 1]
    else:
        return float("nan")
    return float(np.abs(final - target).sum(axis=1).mean())


def _mean_sd(mean: float, sd: float, seeds: int, digits: int) -> str:
    """``mean ± sd``, or ``mean (1 seed)``: one seed's spread is not 0, it is unknown."""
    return f"{mean:.{digits}f} (1 seed)" if seeds == 1 else f"{mean:.{digits}f} ± {sd:.{digits}f}"


def _sd(x: np.ndarray) -> float:
    return float(x.std(ddof=1)) if len(x) > 1 else 0.0


def folder_table(rows: list[dict], last: int | None, horizon: int | None = None) -> tuple[list[str], list[list[str]]]:
    """The header and cells of the results-folder table, as printed (and as ``cceea.analysis.report`` shows it)."""
    window = f"last {last} scored" if last else "last 20% of scored generations"
    if horizon is not None:
        window += f" of the {horizon_text(horizon)}"
    head = ["run", "learner", "reward", "seeds x generations", f"champion G ({window})", "normalised G",
            "fraction of planner", "stepping-stone rate", "posterior L1 to target"]
    cells = []
    for r in rows:
        stones = "" if np.isnan(r["stones"]) else f"{r['stones']:.3f}"
        dist = "" if np.isnan(r["posterior_l1"]) else f"{r['posterior_l1']:.3f}"
        cells.append([r["folder"], r.get("learner", ""), r["label"], f"{r['seeds']} x {r['generations']}",
                      _mean_sd(r["g"], r["g_sd"], r["seeds"], 2), _mean_sd(r["g_norm"], r["g_norm_sd"], r["seeds"], 3),
                      _num(r["planner_fraction"], 3), stones, dist])
    return head, cells


def _markdown_cell(text: str) -> str:
    """A table cell as markdown reads it back: a ``|`` in a folder name or a grid value would start a new
    column, and a line break a new row."""
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("\r", " ").replace("\n", " ")


def markdown_table(head: list[str], cells: list[list[str]]) -> str:
    """The markdown table ``python -m cceea.summary`` prints, one line per row (each ending in a newline), of
    the ``head`` and ``cells`` of :func:`folder_table` or :func:`sweep_table`."""
    lines = ["| " + " | ".join(map(_markdown_cell, head)) + " |", "|" + " --- |" * len(head)]
    lines += ["| " + " | ".join(map(_markdown_cell, row)) + " |" for row in cells]
    return "\n".join(lines) + "\n"


def _print_markdown(head: list[str], cells: list[list[str]]) -> None:
    print(markdown_table(head, cells), end="")


def _print_folders(rows: list[dict], last: int | None, horizon: int | None = None) -> None:
    _print_markdown(*folder_table(rows, last, horizon))


# ---------------------------------------------------------------------------------------------- sweeps

_ONE_COMPARISON = ("--baseline and --against: give one of them (--baseline compares with the group of the same "
                   "other values, --against with one chosen group)")

#: The statistics of a group, in the order of the CSV columns (after the ``--by`` keys).
SWEEP_COLUMNS: tuple[str, ...] = (
    "runs", "seeds", "g_mean", "g_ci_low", "g_ci_high", "g_iqm", "g_norm_mean", "stepping_stone_rate",
    "ratio", "ratio_ci_low", "ratio_ci_high", "p_improvement", "p_permutation", "p_welch",
    "planner_g_norm", "planner_fraction",
)


def summarize_sweep(sweep: SweepFolder, by: Sequence[str] | None = None, baseline: tuple[str, Any] | None = None,
                    last: int | None = None, horizon: int | None = None,
                    against: Sequence[tuple[str, Any]] | None = None) -> list[dict[str, Any]]:
    """One row per group of ``sweep``'s runs with equal values of the grid keys ``by`` (default all of them).

    Each row holds the ``by`` values and :data:`SWEEP_COLUMNS`. The comparison columns compare the group with
    its ``baseline`` ``(key, value)`` (``key`` one of ``by``): the group with that value and the same other
    values; or, with ``against`` ``[(key, value), ...]`` (keys among ``by``), with the one group those values
    select. They are NaN with neither, and otherwise ``note`` says why: "baseline" (the group itself), "no
    baseline group", "no finished seed" (or, with ``--horizon-episodes`` shorter than the first generation, that),
    "the baseline has no finished seed", "the baseline's mean G is 0"; ``empty`` says why a group has no seed.
    Seeds with no scored generation are left out; ``last`` and ``horizon`` as in :func:`summarize`.
    SweepFolderError for bad ``baseline``/``against``, HorizonError for a seed shorter than ``horizon``.
    """
    by = list(sweep.primary_keys if by is None else by)
    repeated = [k for i, k in enumerate(by) if k in by[:i]]
    if repeated:
        raise SweepFolderError(f"--by {' '.join(by)}: {repeated[0]} is named twice; name each grid key once")
    if baseline is not None and against is not None:
        raise SweepFolderError(_ONE_COMPARISON)
    groups = group_runs(sweep, by)
    kept: dict[tuple, list] = {}
    empty: dict[tuple, str] = {}
    for values, runs in groups.items():
        kept[values], empty[values] = [], "no finished seed"
        for run in runs:
            for s in run.seeds:
                progress = up_to_horizon(s.progress, horizon, run.folder.name, s.k)
                if isinstance(horizon, Episodes) and not len(progress["generation"]) and len(s.progress["episodes"]):
                    empty[values] = _shorter_than_first(horizon, s.progress)
                f = seed_finals(progress, last)
                if math.isfinite(f["champion_g"]):
                    kept[values].append((run, s, f))
    finals = {values: [f for _, _, f in seeds] for values, seeds in kept.items()}
    if baseline is not None and baseline[0] not in by:
        raise SweepFolderError(f"--baseline {baseline[0]}: is not one of the --by keys ({', '.join(by)})")
    against_values = _against_group(groups, by, against) if against is not None else None
    planners = {values: [p for run, s, _ in seeds
                         for p in planner_norms(run.folder, run.config, [run.config["seed"] + s.k])]
                for values, seeds in kept.items()}
    rows = []
    with warnings.catch_warnings():  # scipy's degenerate-data and numpy's precision warnings: the table says why
        warnings.simplefilter("ignore")
        for values, runs in groups.items():
            base_values = against_values
            if baseline is not None:
                i = by.index(baseline[0])
                base_values = (*values[:i], baseline[1], *values[i + 1:])
            row = _sweep_row(by, values, runs, finals, base_values, empty)
            norms = [f["champion_g_norm"] for f in finals[values]]
            row.update(planner_g_norm=_nanmean(planners[values]),
                       planner_fraction=planner_fraction(norms, planners[values]))
            rows.append(row)
    return rows


def check_some_seed(sweep: SweepFolder, rows: list[dict[str, Any]]) -> None:
    """SweepFolderError, one line saying why, when no row of :func:`summarize_sweep` has a seed: a table of
    empty rows summarises nothing."""
    if not any(r["seeds"] for r in rows):
        why = "; ".join(dict.fromkeys(r["empty"] for r in rows))
        raise SweepFolderError(f"{sweep.folder.name}: no group has a seed to summarise ({why})")


def _sweep_row(by: Sequence[str], values: tuple, runs: list, finals: dict[tuple, list[dict[str, float]]],
               base_values: tuple | None, empty: dict[tuple, str]) -> dict[str, Any]:
    """One group's row of :func:`summarize_sweep`; ``note`` says why its comparison columns are empty and
    ``empty`` (of each group's values) why a group has no seed."""
    g = np.array([f["champion_g"] for f in finals[values]])
    ci = bootstrap_mean_ci(g)
    row: dict[str, Any] = dict(zip(by, values, strict=True))
    row.update(runs=len(runs), seeds=len(g), g_mean=ci.estimate, g_ci_low=ci.low, g_ci_high=ci.high,
               g_iqm=iqm(g), g_norm_mean=_nanmean([f["champion_g_norm"] for f in finals[values]]),
               stepping_stone_rate=_nanmean([f["stepping_stone_rate"] for f in finals[values]]))
    row.update(ratio=math.nan, ratio_ci_low=math.nan, ratio_ci_high=math.nan, p_improvement=math.nan,
               p_permutation=math.nan, p_welch=math.nan, note="", empty="" if g.size else empty[values])
    if base_values is None:
        return row
    y = np.array([f["champion_g"] for f in finals.get(base_values, [])])
    if base_values == values:
        row["note"] = "baseline"
    elif base_values not in finals:
        row["note"] = "no baseline group"
    elif not g.size:
        row["note"] = empty[values]
    elif not y.size:
        why = empty[base_values]
        row["note"] = "the baseline has no finished seed" if why == "no finished seed" else f"the baseline: {why}"
    elif y.mean() == 0:
        row["note"] = "the baseline's mean G is 0"
    else:
        ratio = ratio_of_means_ci(g, y)
        row.update(ratio=ratio.estimate, ratio_ci_low=ratio.low, ratio_ci_high=ratio.high,
                   p_improvement=probability_of_improvement(g, y), p_permutation=permutation_p_value(g, y),
                   p_welch=welch_t_test(g, y)[1])
    return row


def _assignments(pairs: Sequence[tuple[str, Any]]) -> str:
    return " ".join(f"{k}={format_value(v)}" for k, v in pairs)


def _against_group(groups: dict[tuple, list], by: Sequence[str], against: Sequence[tuple[str, Any]]) -> tuple:
    """The values of the one group whose ``by`` values include every ``(key, value)`` of ``against``."""
    text = _assignments(against)
    if not against:
        raise SweepFolderError("--against: expected KEY=VALUE [KEY=VALUE ...], e.g. --against reward.selector=uniform")
    keys = [k for k, _ in against]
    for key in keys:
        if key not in by:
            raise SweepFolderError(f"--against {key}: is not one of the --by keys ({', '.join(by)})")
    if len(set(keys)) < len(keys):
        raise SweepFolderError(f"--against {text}: a key is named twice")
    index = [by.index(k) for k in keys]
    matches = [values for values in groups if all(values[i] == v for i, (_, v) in zip(index, against, strict=True))]
    if len(matches) == 1:
        return matches[0]
    if not matches:
        have = dict.fromkeys(_assignments([(k, values[i]) for k, i in zip(keys, index, strict=True)])
                             for values in groups)
        raise SweepFolderError(f"--against {text}: 0 groups match; the groups have {'; '.join(have)}")
    differ = [(k, list(dict.fromkeys(values[i] for values in matches))) for i, k in enumerate(by) if k not in keys]
    allowed = "; ".join(f"{k}={'|'.join(format_value(v) for v in vs)}" for k, vs in differ if len(vs) > 1)
    raise SweepFolderError(f"--against {text}: {len(matches)} groups match, name exactly one; add one of {allowed}")


def _nanmean(values: list[float]) -> float:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else math.nan


def _num(v: float, digits: int) -> str:
    return "" if not math.isfinite(v) else f"{v:.{digits}f}"


def _p(v: float) -> str:
    if not math.isfinite(v):
        return ""
    return f"{v:.2g}" if v < 0.001 else f"{v:.3f}"


def sweep_table(rows: list[dict[str, Any]], by: Sequence[str], baseline: tuple[str, Any] | None,
                against: Sequence[tuple[str, Any]] | None = None,
                horizon: int | None = None) -> tuple[list[str], list[list[str]]]:
    """The header and cells of the sweep table of :func:`summarize_sweep`'s ``rows``, as printed (and as
    ``cceea.analysis.report`` shows it)."""
    final = "final champion G" if horizon is None else f"final champion G, {horizon_text(horizon)}"
    head = [*by, "runs", "seeds", f"{final} [95% CI]", "IQM", "normalised G", "fraction of planner",
            "stepping-stone rate"]
    compared = [baseline] if baseline is not None else against
    if compared is not None:
        head += [f"ratio to {_assignments(compared)} [95% CI]", "P(improvement)", "permutation p", "Welch p"]
    table = []
    for r in rows:
        cells = [format_value(r[k]) for k in by]
        cells += [str(r["runs"]), str(r["seeds"]),
                  _with_interval(r["g_mean"], r["g_ci_low"], r["g_ci_high"], "the seeds are too alike to resample")
                  if r["seeds"] else r.get("empty") or "no finished seed",
                  _num(r["g_iqm"], 3), _num(r["g_norm_mean"], 3), _num(r.get("planner_fraction", math.nan), 3),
                  _num(r["stepping_stone_rate"], 3)]
        if compared is not None:
            if r["note"] or not math.isfinite(r["ratio"]):
                cells += [r["note"], "", "", ""]
            else:
                why = "a resample of the baseline has mean G 0"
                cells += [_with_interval(r["ratio"], r["ratio_ci_low"], r["ratio_ci_high"], why),
                          _num(r["p_improvement"], 3), _p(r["p_permutation"]), _p(r["p_welch"])]
        table.append(cells)
    return head, table


def _print_sweep_markdown(rows: list[dict[str, Any]], by: Sequence[str], baseline: tuple[str, Any] | None,
                          against: Sequence[tuple[str, Any]] | None = None, horizon: int | None = None) -> None:
    _print_markdown(*sweep_table(rows, by, baseline, against, horizon))


def _with_interval(estimate: float, low: float, high: float, why: str) -> str:
    """``estimate [low, high]``, or the estimate and why there is no interval when a bound is undefined."""
    if math.isfinite(low) and math.isfinite(high):
        return f"{estimate:.3f} [{low:.3f}, {high:.3f}]"
    return f"{estimate:.3f} [no interval: {why}]"


def _sweep_csv(rows: list[dict[str, Any]], by: Sequence[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*by, *SWEEP_COLUMNS])
    for r in rows:
        cells = [format_value(r[k]) for k in by]
        for c in SWEEP_COLUMNS:
            v = r[c]
            cells.append("" if isinstance(v, float) and not math.isfinite(v) else repr(v) if isinstance(v, float)
                         else str(v))
        w.writerow(cells)
    return buf.getvalue()


# ---------------------------------------------------------------------------------------------- horizons

#: The statistics of a group at one horizon, in the order of the CSV columns (after the ``--by`` keys and
#: ``horizon_episodes``).
HORIZON_COLUMNS: tuple[str, ...] = (
    "seeds", "g_mean", "g_ci_low", "g_ci_high", "g_norm_mean", "planner_fraction", "ratio_to_previous",
    "ratio_ci_low", "ratio_ci_high", "seeds_rose", "p_sign_flip",
)


def summarize_horizons(groups: dict[tuple, list[tuple[str, int | str, dict[str, np.ndarray], float]]],
                       horizons: Sequence[int], by: Sequence[str], last: int | None = None) -> list[dict[str, Any]]:
    """One row per group and horizon (in episodes): each group's seeds at each of ``horizons``, compared with
    the horizon before on the same seeds (module docstring).

    ``groups`` maps each group's ``by`` values to its seeds, ``(run name, seed, progress columns, planner
    normalised G)`` each. ``horizons`` must increase. HorizonError, naming the run and seed, when a seed stops
    before a horizon or a horizon is shorter than its first generation.
    """
    rows = []
    for values, seeds in groups.items():
        previous: np.ndarray | None = None
        for h in horizons:
            horizon = Episodes(h)
            g, norm = [], []
            for run, k, progress, _ in seeds:
                cut = up_to_horizon(progress, horizon, run, k)
                _check_first_generation(progress, cut, horizon, run, k)
                f = seed_finals(cut, last)
                g.append(f["champion_g"])
                norm.append(f["champion_g_norm"])
            g_arr = np.array(g)
            ci = bootstrap_mean_ci(g_arr)
            row: dict[str, Any] = dict(zip(by, values, strict=True))
            row.update(horizon_episodes=int(h), seeds=int(np.isfinite(g_arr).sum()), g_mean=ci.estimate,
                       g_ci_low=ci.low, g_ci_high=ci.high, g_norm_mean=_nanmean(norm),
                       planner_fraction=planner_fraction(norm, [p for *_, p in seeds]), ratio_to_previous=math.nan,
                       ratio_ci_low=math.nan, ratio_ci_high=math.nan, seeds_rose="", p_sign_flip=math.nan)
            if previous is not None:
                ratio = paired_ratio_of_means_ci(g_arr, previous)
                both = np.isfinite(g_arr) & np.isfinite(previous)
                row.update(ratio_to_previous=ratio.estimate, ratio_ci_low=ratio.low, ratio_ci_high=ratio.high,
                           seeds_rose=f"{int((g_arr[both] > previous[both]).sum())} of {int(both.sum())}",
                           p_sign_flip=sign_flip_p_value(g_arr, previous))
            previous = g_arr
            rows.append(row)
    return rows


def horizon_table(rows: list[dict[str, Any]], by: Sequence[str]) -> tuple[list[str], list[list[str]]]:
    """The header and cells of the table of :func:`summarize_horizons`'s ``rows``, as printed."""
    head = [*by, "horizon (episodes)", "seeds", "final champion G [95% CI]", "normalised G", "fraction of planner",
            "ratio to the previous horizon, paired [95% CI]", "seeds that rose", "sign-flip p"]
    table = []
    for r in rows:
        cells = [format_value(r[k]) for k in by]
        cells += [str(r["horizon_episodes"]), str(r["seeds"]),
                  _with_interval(r["g_mean"], r["g_ci_low"], r["g_ci_high"], "the seeds are too alike to resample"),
                  _num(r["g_norm_mean"], 3), _num(r["planner_fraction"], 3)]
        if math.isfinite(r["ratio_to_previous"]):
            cells += [_with_interval(r["ratio_to_previous"], r["ratio_ci_low"], r["ratio_ci_high"],
                                     "a resample of the earlier horizon has mean G 0"),
                      r["seeds_rose"], _p(r["p_sign_flip"])]
        else:
            cells += ["first horizon" if not r["seeds_rose"] else "the earlier horizon's mean G is 0",
                      r["seeds_rose"], ""]
        table.append(cells)
    return head, table


def _horizon_csv(rows: list[dict[str, Any]], by: Sequence[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*by, "horizon_episodes", *HORIZON_COLUMNS])
    for r in rows:
        cells = [format_value(r[k]) for k in by] + [str(r["horizon_episodes"])]
        for c in HORIZON_COLUMNS:
            v = r[c]
            cells.append("" if isinstance(v, float) and not math.isfinite(v) else repr(v) if isinstance(v, float)
                         else str(v))
        w.writerow(cells)
    return buf.getvalue()


def _sweep_horizon_groups(sweep: SweepFolder, by: Sequence[str]) -> dict[tuple, list]:
    """:func:`summarize_horizons`'s groups of a sweep: its finished seeds grouped by their ``by`` values."""
    return {values: [(run.folder.name, s.k, s.progress,
                      planner_norms(run.folder, run.config, [run.config["seed"] + s.k])[0])
                     for run in runs for s in run.seeds]
            for values, runs in group_runs(sweep, by).items()}


def _folder_horizon_groups(folders: Sequence[str | Path]) -> tuple[dict[tuple, list], list[str]]:
    """:func:`summarize_horizons`'s groups of results folders, one group per folder (keyed by its name), and
    the lines about seeds left out."""
    groups: dict[tuple, list] = {}
    skipped_lines = []
    for f in _results_folders(folders):
        check_results_folder(f)
        res = load_results(f)
        name = run_name(f)
        kept, skipped = finished_only(name, res.config, [(s.folder.name.removeprefix("seed_"), s.progress)
                                                         for s in res.seeds])
        if skipped:
            skipped_lines.append(skipped)
        seeds = [res.seeds[i] for i in kept]
        if not seeds:
            raise ConfigError(f"{f}: no finished seed to summarise")
        planner = planner_norms(f, res.config, [s.seed for s in seeds])
        groups[(name,)] = [(name, s.folder.name.removeprefix("seed_"), s.progress, p)
                           for s, p in zip(seeds, planner, strict=True)]
    return groups, skipped_lines


# ---------------------------------------------------------------------------------------------- command line


def build_parser() -> argparse.ArgumentParser:
    """The ``python -m cceea.summary`` argument parser."""
    p = OneLineParser(prog="python -m cceea.summary", description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", metavar="DIR", help="results folders, or sweep folders (read as one sweep)")
    p.add_argument("--last", type=int, metavar="N",
                   help="average the last N scored generations per seed (default: the last 20%%)")
    p.add_argument("--by", nargs="+", action="extend", metavar="KEY",
                   help="sweep only: grid keys that define a group (default: every grid key)")
    p.add_argument("--horizon", type=int, metavar="GEN",
                   help="final values from each seed's first GEN generations only (progress.csv numbers them from "
                        "0, so rows 0 to GEN-1); a seed with fewer is an error")
    p.add_argument("--horizon-episodes", type=int, metavar="N",
                   help="final values from the generations whose cumulative episodes (team rollouts of training) "
                        "are at most N: learners compared at an equal budget (not with --horizon)")
    p.add_argument("--horizons-episodes", type=int, nargs="+", metavar="N",
                   help="one row per horizon (increasing numbers of episodes, at least two), each compared with the "
                        "one before on the same seeds: does learning still pay at larger budgets")
    p.add_argument("--baseline", metavar="KEY=VALUE",
                   help="sweep only: compare every group with the group of this value and the same other values")
    p.add_argument("--against", nargs="+", metavar="KEY=VALUE",
                   help="sweep only: compare every group with the one group these values select "
                        "(keys among --by; not with --baseline)")
    p.add_argument("--where", nargs="+", action="extend", metavar="KEY=VALUE",
                   help="sweep only: keep the runs with these grid values (as in python -m cceea.plot), e.g. the "
                        "runs long enough for --horizon-episodes")
    p.add_argument("--csv", action="store_true", help="sweep only: CSV instead of markdown")
    return p


def check_window(args: argparse.Namespace) -> None:
    """Check ``--last``, ``--horizon`` and ``--horizon-episodes`` of parsed arguments and set ``args.horizon``
    (an :class:`Episodes` for the latter); HorizonError, one line, for a bad value or both horizons."""
    if args.last is not None and args.last < 1:
        raise HorizonError("--last must be at least 1")
    if args.horizon is not None and args.horizon < 1:
        raise HorizonError(f"--horizon must be at least 1 (a number of generations), got {args.horizon}")
    if args.horizon_episodes is not None:
        if args.horizon is not None:
            raise HorizonError("--horizon and --horizon-episodes: give one horizon, in generations or in episodes")
        if args.horizon_episodes < 1:
            raise HorizonError(f"--horizon-episodes must be at least 1 (a number of episodes), "
                               f"got {args.horizon_episodes}")
        args.horizon = Episodes(args.horizon_episodes)
    if getattr(args, "horizons_episodes", None) is not None:  # the report's parser has no --horizons-episodes
        h = args.horizons_episodes
        if args.horizon is not None:
            raise HorizonError("--horizons-episodes: not with --horizon or --horizon-episodes (it names its own "
                               "horizons)")
        if len(h) < 2:
            raise HorizonError(f"--horizons-episodes: give at least two horizons to compare, got {len(h)}")
        if min(h) < 1 or any(b <= a for a, b in zip(h[:-1], h[1:], strict=True)):
            raise HorizonError(f"--horizons-episodes {' '.join(map(str, h))}: horizons must be positive numbers of "
                               "episodes, each larger than the one before")


def _read_sweeps(sweeps: Sequence[str | Path], where: Sequence[str] | None) -> SweepFolder:
    """Sweep folders read as one sweep (each checked first), keeping the runs ``--where`` selects."""
    for f in sweeps:
        check_sweep_runs(Path(f))
    sweep = read_sweep_folder(sweeps)
    return select_runs(sweep, where) if where else sweep


def _only_for_sweeps(args: argparse.Namespace, options: Sequence[str]) -> None:
    """SweepFolderError for the first of ``options`` set when the folders are results folders."""
    for opt in options:
        if getattr(args, opt):
            raise SweepFolderError(f"--{opt}: only for a sweep folder (a folder of run folders); "
                                   f"{args.folders[0]!r} is not one")


def _results_folders(folders: Sequence[str | Path]) -> Iterator[Path]:
    """The results folders given, each once (:func:`unique_folders`), in order; ConfigError on reaching one
    without config.yaml."""
    for f in unique_folders(folders):
        if not (Path(f) / "config.yaml").exists():
            raise ConfigError(f"{f}: not a results folder (no config.yaml) nor a sweep folder")
        yield f


def main(argv: list[str] | None = None) -> int:
    """Run ``python -m cceea.summary``; returns the exit status (0, or 2 after one ``error:`` line)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        check_window(args)
    except HorizonError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.horizons_episodes is not None:
        return _main_horizons(args)
    try:
        sweeps = sweep_folders(args.folders)
        if sweeps:
            sweep = _read_sweeps(sweeps, args.where)
            by = args.by if args.by else sweep.primary_keys
            if args.baseline and args.against:
                raise SweepFolderError(_ONE_COMPARISON)
            baseline = parse_assignment(sweep, args.baseline) if args.baseline else None
            against = [parse_assignment(sweep, a, "--against") for a in args.against] if args.against else None
            rows = summarize_sweep(sweep, by, baseline, args.last, args.horizon, against)
            check_some_seed(sweep, rows)
            if args.csv:
                sys.stdout.write(_sweep_csv(rows, by))
            else:
                _print_sweep_markdown(rows, by, baseline, against, args.horizon)
            return 0
        _only_for_sweeps(args, ("by", "baseline", "against", "where", "csv"))
        rows = [summarize(f, args.last, args.horizon) for f in _results_folders(args.folders)]
    except (ConfigError, SweepFolderError, HorizonError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for line in [r["skipped"] for r in rows if r["skipped"]] + [episodes_note(rows, args.horizon)]:
        if line:
            print(line, file=sys.stderr)
    _print_folders(rows, args.last, args.horizon)
    return 0


def _main_horizons(args: argparse.Namespace) -> int:
    """``--horizons-episodes``: the horizon table of a sweep (grouped by ``--by``) or of results folders."""
    try:
        for opt in ("baseline", "against"):
            if getattr(args, opt):
                raise SweepFolderError(f"--{opt}: not with --horizons-episodes, which compares each horizon with "
                                       "the one before")
        sweeps = sweep_folders(args.folders)
        if sweeps:
            sweep = _read_sweeps(sweeps, args.where)
            by = list(args.by if args.by else sweep.primary_keys)
            groups = _sweep_horizon_groups(sweep, by)
            if not any(groups.values()):
                raise SweepFolderError(f"{sweep.folder.name}: no group has a finished seed to summarise")
        else:
            _only_for_sweeps(args, ("by", "where"))
            by = ["run"]
            groups, skipped = _folder_horizon_groups(args.folders)
            for line in skipped:
                print(line, file=sys.stderr)
        rows = summarize_horizons({k: v for k, v in groups.items() if v}, args.horizons_episodes, by, args.last)
    except (ConfigError, SweepFolderError, HorizonError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.csv:
        sys.stdout.write(_horizon_csv(rows, by))
    else:
        _print_markdown(*horizon_table(rows, by))
    return 0


def main_piped() -> int:
    """:func:`main` for ``python -m``: a reader that stops early (``| head``) ends the table quietly."""
    import os

    try:
        code = main()
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        return 0


if __name__ == "__main__":
    sys.exit(main_piped())
