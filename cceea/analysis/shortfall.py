"""``python -m cceea.shortfall``: where a team's normalised G is lost, POI by POI.

Each seed's champion is rebuilt from its checkpoint and played on each of the seed's test worlds (exact
precision, :func:`cceea.analysis.plot.champion_episode`); every satisfiable POI of every episode then falls in
one class (:func:`domains.rover.poi_outcomes` says what became of it):

- **satisfied**: in some state its observers met every type's need (it paid);
- **never observed**: no rover came within its radius in any state;
- **too few at once**: observed, but never by as many rovers (of any types) as its coupling m in one state;
- **wrong mix**: observed by m or more rovers in one state, but never with the needed count of every type.

A class's share is the POIs' summed value V_i over ``G_max`` (the summed value of the satisfiable POIs,
:func:`domains.rover.max_global_reward`), the seed's test worlds pooled as the run's own normalised G pools
them (summed values over the worlds' summed ``G_max``): the four shares add up to 1. The **pay rate** is what
the satisfied POIs paid over their summed V_i (below 1 when observers stand farther than distance 1), so a
seed's normalised G is its satisfied share times its pay rate. Unsatisfiable POIs (the team's type counts
cannot meet them) are outside ``G_max`` and every share. **Ends near a POI** is the share of rovers whose last
position is within distance 1 of some POI.

The same split of the planner reference's plans (:func:`domains.rover.plan`, default options) on the same test
worlds is the table's "planner" row: the room a learned team leaves, class by class.

``python -m cceea.shortfall DIR [DIR ...]`` makes one row per results folder; ``python -m cceea.shortfall SWEEP
[--by KEY ...] [--where KEY=VALUE ...]`` one per group of a sweep's runs, as ``python -m cceea.summary`` groups
them. Each cell is the mean over seeds with its 95% bootstrap interval
(:func:`cceea.analysis.stats.bootstrap_mean_columns`); a mean of products is not the product of means, so the
table's normalised G is close to, not equal to, its satisfied share times its pay rate. Only finished seeds
count (unfinished ones are left out with one line on stderr, as the summary does); ``--seeds N`` reads seed
folders ``seed_0`` to ``seed_<N-1>`` only. Nothing is written into the folders read. ``--csv`` writes CSV
instead of markdown, each column's mean with its ``_ci_low`` and ``_ci_high``.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from cceea.analysis.plot import PlotError, champion_episode
from cceea.analysis.stats import bootstrap_mean_columns
from cceea.analysis.summary import markdown_table, run_name, unique_folders
from cceea.cli_args import OneLineParser, int_at_least
from cceea.running.config import ConfigError
from cceea.sweep.folder import (
    SweepFolder,
    SweepFolderError,
    finished_only,
    format_value,
    group_runs,
    read_sweep_folder,
    select_runs,
    sweep_folders,
)

__all__ = ["COLUMNS", "ValueSums", "episode_sums", "worlds_shortfall", "SeedShortfall", "champion_shortfall",
           "planner_shortfall", "ShortfallRow", "folder_shortfall", "sweep_shortfall", "planner_rows",
           "shortfall_table", "shortfall_csv", "build_parser", "main"]

#: A seed's figures, in the table's order: normalised G, the four classes' shares of G_max (they add up to
#: 1), the satisfied POIs' pay rate and the share of rovers that end the episode within distance 1 of a POI.
COLUMNS: tuple[str, ...] = ("g_norm", "satisfied", "pay_rate", "never_observed", "too_few", "wrong_mix",
                            "ends_near_poi")
_HEADINGS = {"g_norm": "normalised G", "satisfied": "satisfied", "pay_rate": "pay rate",
             "never_observed": "never observed", "too_few": "too few at once", "wrong_mix": "wrong mix",
             "ends_near_poi": "ends near a POI"}
#: Distance within which a rover's last position counts as at a POI (the clamp of the reward kernels).
NEAR = 1.0


@dataclass
class ValueSums:
    """Summed POI values of one or more episodes, by class (see the module docstring)."""

    g_max: float = 0.0  # summed V_i of the satisfiable POIs
    satisfied: float = 0.0  # summed V_i of the satisfied ones
    paid: float = 0.0  # what those paid: G
    never_observed: float = 0.0
    too_few: float = 0.0
    wrong_mix: float = 0.0
    rovers: int = 0  # rovers at the episodes' ends
    near: int = 0  # of which within NEAR of a POI

    def __add__(self, other: ValueSums) -> ValueSums:
        return ValueSums(*(getattr(self, f.name) + getattr(other, f.name) for f in fields(self)))

    def shares(self) -> dict[str, float]:
        """The figures of :data:`COLUMNS`; NaN where the denominator is 0 (no satisfiable POI, none satisfied)."""
        def part(x: float, whole: float) -> float:
            return x / whole if whole > 0 else math.nan

        return {"g_norm": part(self.paid, self.g_max), "satisfied": part(self.satisfied, self.g_max),
                "pay_rate": part(self.paid, self.satisfied), "never_observed": part(self.never_observed, self.g_max),
                "too_few": part(self.too_few, self.g_max), "wrong_mix": part(self.wrong_mix, self.g_max),
                "ends_near_poi": part(self.near, self.rovers)}


def episode_sums(world: Any, xy: np.ndarray) -> ValueSums:
    """The :class:`ValueSums` of the episode ``xy`` (S, N, 2) on ``world`` (a :class:`domains.rover.World`)."""
    from domains.rover import poi_outcomes, satisfiable_pois

    out = poi_outcomes(xy, *world.reward_args())
    ok = satisfiable_pois(world)
    value = world.poi_value
    coupling = world.poi_need.sum(axis=1)
    missed = ok & ~out.satisfied
    crowd = out.most_observers >= coupling
    gaps = world.poi_xy[None, :, :] - xy[-1][:, None, :]  # (N, P, 2) last positions to POIs
    near = int(np.count_nonzero(((gaps ** 2).sum(axis=2) <= NEAR * NEAR * (1.0 + 1e-9)).any(axis=1)))
    return ValueSums(g_max=float(value[ok].sum()), satisfied=float(value[ok & out.satisfied].sum()),
                     paid=float(out.best[ok].sum()), never_observed=float(value[missed & ~out.observed].sum()),
                     too_few=float(value[missed & out.observed & ~crowd].sum()),
                     wrong_mix=float(value[missed & out.observed & crowd].sum()), rovers=xy.shape[1], near=near)


def worlds_shortfall(worlds: Sequence[Any], trajectories: Sequence[np.ndarray]) -> dict[str, float]:
    """The figures of :data:`COLUMNS` of one team's episodes on ``worlds``, the worlds pooled."""
    total = ValueSums()
    for w, xy in zip(worlds, trajectories, strict=True):
        total = total + episode_sums(w, xy)
    return total.shares()


@dataclass
class SeedShortfall:
    """One seed's figures (:data:`COLUMNS`) and the fingerprint of its test worlds."""

    seed: int  # the seed value (the config's seed + the seed folder's index)
    worlds_key: str
    figures: dict[str, float]


def champion_shortfall(folder: str | Path, k: int) -> tuple[SeedShortfall, list]:
    """The figures of the champion of seed folder ``seed_<k>`` of the run in ``folder`` on its test worlds, and
    the worlds; PlotError for a missing seed or checkpoint."""
    from cceea.running.results import worlds_fingerprint

    _, run, _, xy = champion_episode(folder, k, 0)  # rebuilt once: each further world is one rollout of it
    team = run.champion()
    trajectories = [xy] + [run.domain.rollout(team, w, precision="exact") for w in run.test_worlds[1:]]
    return (SeedShortfall(run.seed, worlds_fingerprint(run.test_worlds),
                          worlds_shortfall(run.test_worlds, trajectories)), run.test_worlds)


_PLANNED: dict[str, dict[str, float]] = {}  # worlds fingerprint -> the planner's figures on them


def planner_shortfall(worlds: Sequence[Any], worlds_key: str) -> dict[str, float]:
    """The figures of the planner reference's plans of ``worlds`` (computed once per ``worlds_key``)."""
    from domains.rover import plan

    if worlds_key not in _PLANNED:
        _PLANNED[worlds_key] = worlds_shortfall(worlds, [plan(w).xy for w in worlds])
    return _PLANNED[worlds_key]


@dataclass
class ShortfallRow:
    """One row of the table: a results folder, a sweep's group or the planner's; per seed its figures."""

    label: dict[str, str]  # the row's leading cells: the run's name and learner, or the group's grid values
    runs: int
    seeds: list[SeedShortfall]
    empty: str = ""  # why the row has no seed

    def stats(self) -> dict[str, tuple[float, float, float]]:
        """Each column's mean over the seeds with a value (a pay rate needs a satisfied POI) with its 95%
        bootstrap interval; NaNs without one."""
        values = np.array([[s.figures[c] for c in COLUMNS] for s in self.seeds], dtype=float).reshape(-1, len(COLUMNS))
        mean, low, high, _ = bootstrap_mean_columns(values)
        return {c: (float(mean[j]), float(low[j]), float(high[j])) for j, c in enumerate(COLUMNS)}


def _seed_figures(folder: Path, ks: Sequence[int], worlds: dict[str, list]) -> list[SeedShortfall]:
    out = []
    for k in ks:
        seed, test_worlds = champion_shortfall(folder, k)
        worlds.setdefault(seed.worlds_key, test_worlds)
        out.append(seed)
    return out


def folder_shortfall(folder: str | Path, seeds: int | None = None, worlds: dict[str, list] | None = None,
                     warn=None) -> ShortfallRow:
    """The row of the results folder ``folder``: its finished seeds (of ``seed_0`` .. ``seed_<seeds-1>`` when
    ``seeds`` is given); ``warn`` (default stderr) gets the one line about seeds left out, and ``worlds``
    gains each seed's test worlds by fingerprint (for :func:`planner_rows`). ConfigError when no seed is left."""
    from cceea.running.api import load_results
    from cceea.running.results import check_results_folder

    folder = Path(folder)
    if not folder.is_dir():
        raise PlotError(f"{str(folder)!r}: no such folder")
    if not (folder / "config.yaml").is_file():
        raise PlotError(f"{str(folder)!r}: not a results folder (no config.yaml) nor a sweep folder")
    check_results_folder(folder)
    res = load_results(folder)
    name = run_name(folder)
    present = [(int(s.folder.name.removeprefix("seed_")), s.progress) for s in res.seeds]
    kept, skipped = finished_only(name, res.config, present)
    if skipped:
        (warn or _stderr)(skipped)
    ks = [present[i][0] for i in kept if seeds is None or present[i][0] < seeds]
    if not ks:
        raise ConfigError(f"{folder}: no finished seed to decompose" + (f" among seed_0..seed_{seeds - 1}"
                                                                       if seeds is not None else ""))
    return ShortfallRow({"run": name, "learner": str(res.config["learner"]["name"])}, 1,
                        _seed_figures(folder, ks, {} if worlds is None else worlds))


def sweep_shortfall(sweep: SweepFolder, by: Sequence[str] | None = None, seeds: int | None = None,
                    worlds: dict[str, list] | None = None) -> list[ShortfallRow]:
    """One row per group of ``sweep``'s runs with equal values of the grid keys ``by`` (default: the primary
    keys), its finished seeds pooled (those of ``seed_0`` .. ``seed_<seeds-1>`` when ``seeds`` is given);
    ``worlds`` as in :func:`folder_shortfall`. SweepFolderError for an unknown key or one named twice."""
    by = list(sweep.primary_keys if by is None else by)
    repeated = [k for i, k in enumerate(by) if k in by[:i]]
    if repeated:
        raise SweepFolderError(f"--by {' '.join(by)}: {repeated[0]} is named twice; name each grid key once")
    worlds = {} if worlds is None else worlds
    rows = []
    for values, runs in group_runs(sweep, by).items():
        figures = [s for run in runs
                   for s in _seed_figures(run.folder, [p.k for p in run.seeds if seeds is None or p.k < seeds],
                                          worlds)]
        rows.append(ShortfallRow({k: format_value(v) for k, v in zip(by, values, strict=True)}, len(runs), figures,
                                 "" if figures else "no finished seed"))
    return rows


def planner_rows(rows: Sequence[ShortfallRow], worlds: dict[str, list]) -> list[ShortfallRow]:
    """The planner's rows for ``rows``: one per distinct set of test worlds the rows' seeds were scored on,
    labelled "planner" when there is one, "planner (<the first such row>)" otherwise."""
    sets: dict[tuple[str, ...], ShortfallRow] = {}
    for row in rows:
        keys = tuple(sorted({s.worlds_key for s in row.seeds}))
        if keys and keys not in sets:
            seeds = {s.worlds_key: s.seed for s in row.seeds}
            sets[keys] = ShortfallRow(dict(row.label), 0, [SeedShortfall(seeds[key], key,
                                                                         planner_shortfall(worlds[key], key))
                                                           for key in keys])
    out = list(sets.values())
    for p in out:
        which = " ".join(f"{k}={v}" for k, v in p.label.items()) if len(out) > 1 else ""
        first = next(iter(p.label))
        p.label = {k: "" for k in p.label}
        p.label[first] = f"planner ({which})" if which else "planner"
    return out


# ---------------------------------------------------------------------------------------------- tables


def _cell(mean: float, low: float, high: float) -> str:
    if not math.isfinite(mean):
        return ""
    if math.isfinite(low) and math.isfinite(high) and low < high:
        return f"{mean:.3f} [{low:.3f}, {high:.3f}]"
    return f"{mean:.3f}"


def _lead(rows: Sequence[ShortfallRow]) -> tuple[list[str], list[str]]:
    """The leading columns of a table of ``rows``, and the count columns (runs only for a sweep's groups)."""
    lead = list(rows[0].label) if rows else ["run", "learner"]
    return lead, (["seeds"] if lead == ["run", "learner"] else ["runs", "seeds"])


def _counts(r: ShortfallRow, counts: list[str]) -> list[Any]:
    return ([str(r.runs) if r.runs else ""] if "runs" in counts else []) + [str(len(r.seeds))]


def shortfall_table(rows: Sequence[ShortfallRow]) -> tuple[list[str], list[list[str]]]:
    """The header and cells of the markdown table of ``rows`` (planner rows included)."""
    lead, counts = _lead(rows)
    head = [*lead, *counts, *(f"{_HEADINGS[c]} [95% CI]" for c in COLUMNS)]
    cells = []
    for r in rows:
        line = [r.label[k] for k in lead] + _counts(r, counts)
        if not r.seeds:
            line += [r.empty or "no finished seed"] + [""] * (len(COLUMNS) - 1)
        else:
            stats = r.stats()
            line += [_cell(*stats[c]) for c in COLUMNS]
        cells.append(line)
    return head, cells


def shortfall_csv(rows: Sequence[ShortfallRow]) -> str:
    """The CSV of ``rows``: the leading cells, runs, seeds, and each column's mean, ci_low and ci_high."""
    lead, counts = _lead(rows)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*lead, *counts, *(f"{c}{end}" for c in COLUMNS for end in ("", "_ci_low", "_ci_high"))])
    for r in rows:
        stats = r.stats()
        w.writerow([r.label[k] for k in lead] + _counts(r, counts)
                   + ["" if not math.isfinite(v) else repr(v) for c in COLUMNS for v in stats[c]])
    return buf.getvalue()


# ---------------------------------------------------------------------------------------------- command line


def build_parser() -> argparse.ArgumentParser:
    """The ``python -m cceea.shortfall`` argument parser."""
    p = OneLineParser(prog="python -m cceea.shortfall", description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", metavar="DIR", help="results folders, or sweep folders (read as one sweep)")
    p.add_argument("--by", nargs="+", action="extend", metavar="KEY",
                   help="sweep only: grid keys that define a group (default: every grid key)")
    p.add_argument("--where", nargs="+", action="extend", metavar="KEY=VALUE",
                   help="sweep only: keep the runs with these grid values (as in python -m cceea.summary)")
    p.add_argument("--seeds", type=int_at_least(1, "positive"), metavar="N",
                   help="read seed folders seed_0 .. seed_<N-1> only (default: every finished seed)")
    p.add_argument("--no-planner", action="store_true", help="leave out the planner reference's row")
    p.add_argument("--csv", action="store_true", help="CSV instead of markdown")
    return p


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


def _rows(args: argparse.Namespace, worlds: dict[str, list]) -> list[ShortfallRow]:
    sweeps = sweep_folders(args.folders)
    if sweeps:
        sweep = read_sweep_folder(sweeps)
        if args.where:
            sweep = select_runs(sweep, args.where)
        rows = sweep_shortfall(sweep, args.by, args.seeds, worlds)
        if not any(r.seeds for r in rows):
            raise SweepFolderError(f"{sweep.folder.name}: no group has a finished seed to decompose")
        return rows
    for opt in ("by", "where"):
        if getattr(args, opt):
            raise SweepFolderError(f"--{opt}: only for a sweep folder (a folder of run folders); "
                                   f"{args.folders[0]!r} is not one")
    return [folder_shortfall(f, args.seeds, worlds) for f in unique_folders(args.folders)]


def main(argv: list[str] | None = None) -> int:
    """Run ``python -m cceea.shortfall``; returns the exit status (0, or 2 after one ``error:`` line)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help (0) or a bad option (2, its one line printed)
        return int(exc.code or 0)
    from domains.rover import InputError

    worlds: dict[str, list] = {}
    try:
        rows = _rows(args, worlds)
        if not args.no_planner:
            rows += planner_rows(rows, worlds)
    except (PlotError, ConfigError, SweepFolderError, InputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.csv:
        sys.stdout.write(shortfall_csv(rows))
    else:
        print(markdown_table(*shortfall_table(rows)), end="")
    return 0
