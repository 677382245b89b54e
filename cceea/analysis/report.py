"""``python -m cceea.report RESULTS [RESULTS ...] --out report.html``: one self-contained HTML page of runs.

RESULTS is one results folder, several, or one sweep folder. The page holds what ran (the resolved config with
its inactive options marked, each folder's provenance, the seeds and their status, a sweep's failed jobs with
their one-line errors), the summary table exactly as ``python -m cceea.summary`` computes and formats it
(``--by``, ``--baseline``, ``--against``, ``--horizon``, ``--horizon-episodes`` and ``--last`` mean what they
mean there), and the figures of :mod:`cceea.analysis.plot`: learning curves by group (against episodes where the
learners differ), DMCS posteriors against the oracle's target, normalised G against ``domain.types`` where it
varies, and a still of the champion team's episode. Figures are embedded as PNG data; the page needs no
network and no JavaScript, and long tables fold into ``<details>``.

>>> html = build_report(["results/selectors"], baseline="reward.selector=uniform")   # doctest: +SKIP
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import csv
import html
import io
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cceea.analysis.summary import (
    HorizonError,
    check_some_seed,
    check_window,
    episodes_note,
    folder_table,
    seed_finals,
    summarize,
    summarize_sweep,
    sweep_table,
    unique_folders,
)
from cceea.cli_args import OneLineParser
from cceea.running.config import ConfigError, flatten, inactive_keys
from cceea.running.provenance import now
from cceea.running.results import ResultFileError, check_sweep_runs, make_out_folder, read_run_config, read_text
from cceea.sweep.folder import (
    SweepFolder,
    SweepFolderError,
    format_value,
    is_sweep_folder,
    parse_assignment,
    read_sweep_folder,
    seed_problem,
)

__all__ = ["ReportError", "build_report", "write_report", "main"]

#: Tables longer than this fold into a <details> element (the summary table stays open).
FOLD_ROWS = 12
#: At most this many DMCS posterior figures (one per dmcs run, its first seed): a 200-run sweep stays readable.
MAX_POSTERIORS = 4
#: At most this many lines in the learning curves: more groups are pooled by some of their keys.
MAX_LINES = 12
_DPI = 100

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; font-size: 15px; line-height: 1.45;
       color: #1d1d1f; max-width: 1200px; margin: 1.5em auto; padding: 0 1.2em; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { font-size: 1.25em; border-bottom: 1px solid #ccc;
     padding-bottom: 0.2em; margin-top: 1.8em; } h3 { font-size: 1.05em; margin-bottom: 0.3em; }
.meta { color: #555; margin-top: 0; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #c8c8c8; padding: 0.25em 0.55em; text-align: left; vertical-align: top; }
th { background: #eef1f5; }
tr:nth-child(even) td { background: #fafafa; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.summary { font-size: 0.85em; } table.summary th { overflow-wrap: break-word; }
table.summary td { padding: 0.25em 0.4em; }
.scroll { overflow-x: auto; max-width: 100%; }
.inactive td { color: #888; } .inactive td.why { font-style: italic; }
.varies { font-weight: 600; } .failed td { background: #fdecea !important; }
code, td.mono { font-family: ui-monospace, Menlo, Consolas, monospace; font-size: 0.92em; }
figure { margin: 1em 0; break-inside: avoid; } figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { color: #555; font-size: 0.9em; }
details { margin: 0.4em 0 1em; } summary { cursor: pointer; color: #0b5394; }
.note { color: #8a5a00; }
@media print {
  body { max-width: none; margin: 0; font-size: 10.5pt; }
  h2, h3 { break-after: avoid; } table { break-inside: auto; } tr { break-inside: avoid; }
  .scroll { overflow: visible; } summary { color: #000; }
  details::details-content { content-visibility: visible; display: contents; }
}
"""


class ReportError(ValueError):
    """Bad input to the report (its folders or options): one line saying what and why."""


# ---------------------------------------------------------------------------------------------- html pieces


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _is_number(cell: str) -> bool:
    head = cell.split(" ", 1)[0].replace("±", "")
    try:
        float(head)
    except ValueError:
        return False
    return True


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]], cls: str = "", row_classes: Sequence[str] = (),
           fold: str | None = None) -> str:
    """An HTML table; folded into ``<details>`` with summary ``fold`` when it is longer than FOLD_ROWS."""
    out = [f'<div class="scroll"><table class="{cls}">']
    if any(head):
        # break opportunities in long headers (domain.<wbr>types, P(<wbr>improvement)): a wide table fits
        out += ["<thead><tr>", *(f"<th>{_e(h).replace('.', '.<wbr>').replace('(', '(<wbr>')}</th>" for h in head),
                "</tr></thead>"]
    out.append("<tbody>")
    for i, row in enumerate(rows):
        rc = row_classes[i] if i < len(row_classes) else ""
        out.append(f'<tr class="{rc}">' if rc else "<tr>")
        for cell in row:
            text = str(cell)
            out.append(f'<td class="num">{_e(text)}</td>' if _is_number(text) else f"<td>{_e(text)}</td>")
        out.append("</tr>")
    out.append("</tbody></table></div>")
    body = "".join(out)
    if fold is not None and len(rows) > FOLD_ROWS:
        return f"<details><summary>{_e(fold)} ({len(rows)} rows)</summary>{body}</details>"
    return body


def _figure(fig, caption: str) -> str:
    """A matplotlib figure as an embedded PNG with a caption."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI)
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    return (f'<figure><img alt="{_e(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{_e(caption)}</figcaption></figure>")


def _try_figure(make, caption: str) -> str:
    """A figure, or one line saying why it is missing (a run without checkpoint, say): the rest of the page
    is still worth having."""
    from cceea.analysis.plot import PlotError

    said = io.StringIO()
    try:
        # plot's sweep reader says on stderr which seeds it skipped, once per figure; the page lists the
        # seeds, so the line is said once
        with contextlib.redirect_stderr(said):
            fig = make()
        return _figure(fig, caption)
    except (PlotError, ConfigError, OSError) as exc:
        return f'<p class="note">{_e(caption)}: not drawn ({_e(exc)})</p>'
    finally:
        for line in said.getvalue().splitlines():
            if line not in _SAID:
                _SAID.add(line)
                print(line, file=sys.stderr)


_SAID: set[str] = set()


# ---------------------------------------------------------------------------------------------- input


@dataclass
class _Input:
    """What the report covers: one sweep folder, or results folders."""

    folders: list[Path]  # the run folders
    sweep: SweepFolder | None = None
    configs: list[dict] = field(default_factory=list)


def _read_input(paths: Sequence[str | Path]) -> _Input:
    if not paths:
        raise ReportError("give at least one results folder or one sweep folder")
    sweeps = [p for p in paths if is_sweep_folder(p)]
    if sweeps:
        if len(paths) > 1:
            raise SweepFolderError(f"{str(sweeps[0])!r} is a sweep folder: give it alone (got {len(paths)} folders)")
        check_sweep_runs(Path(sweeps[0]))
        sweep = read_sweep_folder(sweeps[0], warn=lambda line: None)  # the page lists the seeds itself
        return _Input([r.folder for r in sweep.runs], sweep, [r.config for r in sweep.runs])
    folders = []
    for p in unique_folders(paths):
        if not Path(p).is_dir():
            raise ReportError(f"{str(p)!r}: no such folder")
        if not (Path(p) / "config.yaml").exists():
            raise ConfigError(f"{p}: not a results folder (no config.yaml) nor a sweep folder")
        folders.append(Path(p) if Path(p).name not in ("", "..") else Path(p).resolve())  # "." names no run
    return _Input(folders, None, [read_run_config(f) for f in folders])


# ---------------------------------------------------------------------------------------------- sections


def _summary_section(inp: _Input, by, baseline, against, last, horizon) -> tuple[str, list[dict]]:
    """The summary table, from :mod:`cceea.analysis.summary`'s functions, and its rows."""
    if inp.sweep is not None:
        sweep = inp.sweep
        by = list(by) if by else sweep.primary_keys
        if baseline and against:
            raise SweepFolderError("--baseline and --against: give one of them (--baseline compares with the group "
                                   "of the same other values, --against with one chosen group)")
        base = parse_assignment(sweep, baseline) if baseline else None
        versus = [parse_assignment(sweep, a, "--against") for a in against] if against else None
        rows = summarize_sweep(sweep, by, base, last, horizon, versus)
        check_some_seed(sweep, rows)
        head, cells = sweep_table(rows, by, base, versus, horizon)
        note = ("Each group pools the finished seeds of its runs; intervals are seeded bootstrap intervals and the "
                "comparison columns are computed by <code>cceea.analysis.summary</code>.")
    else:
        for opt, v in (("by", by), ("baseline", baseline), ("against", against)):
            if v:
                raise SweepFolderError(f"--{opt}: only for a sweep folder (a folder of run folders); "
                                       f"{str(inp.folders[0])!r} is not one")
        rows = [summarize(f, last, horizon) for f in inp.folders]
        head, cells = folder_table(rows, last, horizon)
        note = "Mean ± standard deviation over the finished seeds, as <code>python -m cceea.summary</code> prints them."
        said = [r["skipped"] for r in rows if r["skipped"]] + [episodes_note(rows, horizon).removeprefix("note: ")]
        note += "".join(f'</p><p class="note">{_e(line)}' for line in said if line)
    return (f'<h2 id="summary">Summary</h2><p>{note}</p>' + _table(head, cells, cls="summary")), rows


def _config_section(inp: _Input) -> str:
    """The resolved config as dotted keys: grid keys (values that differ between runs) in bold, options that
    change nothing in a run marked with the reason (:func:`cceea.running.config.inactive_keys`)."""
    flats = [flatten(c) for c in inp.configs]
    keys = list(dict.fromkeys(k for f in flats for k in f))
    inactive: dict[str, list[str]] = {}
    for cfg in inp.configs:
        for item in inactive_keys(cfg):
            key, _, why = item.partition(" (")
            inactive.setdefault(key, []).append(why.rstrip(")"))
    rows, classes = [], []
    active_rows = inactive_rows = 0
    for k in keys:
        values = list(dict.fromkeys(format_value(_tuple(f.get(k))) for f in flats))
        hits = [why for key, whys in inactive.items() if k == key or k.startswith(key + ".") for why in whys]
        n = len(inp.configs)
        value = values[0] if len(values) == 1 else "varies: " + ", ".join(values[:8]) + (" ..." if len(values) > 8
                                                                                       else "")
        if hits:
            why = hits[0] if len(hits) >= n else f"in {len(hits)} of {n} runs: {hits[0]}"
            classes.append("inactive")
            rows.append([k, value, "inactive: " + why])
            inactive_rows += 1
        else:
            classes.append("varies" if len(values) > 1 else "")
            rows.append([k, value, ""])
            active_rows += 1
    # active options first: they are what a reader wants; the inactive ones follow, greyed
    order = sorted(range(len(rows)), key=lambda i: classes[i] == "inactive")
    rows = [rows[i] for i in order]
    classes = [classes[i] for i in order]
    what = "one run" if len(inp.configs) == 1 else f"{len(inp.configs)} runs; keys that differ between them in bold"
    body = _table(["key", "value", "note"], rows, cls="config", row_classes=classes)
    return (f'<h3>Resolved config</h3><p>{what}; {active_rows} options in force, {inactive_rows} inactive (greyed, '
            f"with the reason).</p><details><summary>show the config ({len(rows)} keys)</summary>{body}</details>")


def _tuple(v: Any) -> Any:
    return tuple(_tuple(x) for x in v) if isinstance(v, list) else v


def _provenance(path: Path) -> dict | str | None:
    """A folder's provenance.json, None when there is none, or why it cannot be read."""
    file = path / "provenance.json"
    if not file.exists():
        return None
    try:
        rec = json.loads(read_text(file))
    except ResultFileError as exc:
        return str(exc)
    except ValueError as exc:
        return f"{str(file)!r}: not valid JSON ({exc})"
    return rec if isinstance(rec, dict) else f"{str(file)!r}: not a JSON object"


def _provenance_section(inp: _Input) -> str:
    """Each folder's provenance.json: commit, dirty flag, times and command; versions and machines once each."""
    places = ([inp.sweep.folder] if inp.sweep is not None else []) + inp.folders
    rows, records = [], []
    for p in places:
        rec = _provenance(p)
        name = "(sweep)" if inp.sweep is not None and p == inp.sweep.folder else p.name
        if not isinstance(rec, dict):
            rows.append([name, "no provenance.json" if rec is None else f"unreadable: {rec}", "", "", "", ""])
            continue
        records.append(rec)
        commit = (rec.get("git_commit") or "unknown")[:10]
        dirty = {True: "yes", False: "no"}.get(rec.get("git_dirty"), "unknown")
        rows.append([name, commit, dirty, _time(rec.get("started")), _time(rec.get("ended")) or "not ended",
                     rec.get("command") or ""])
    out = ["<h3>Provenance</h3>",
           _table(["folder", "commit", "uncommitted changes", "started (UTC)", "ended (UTC)", "command"], rows,
                  cls="provenance", fold="provenance of every folder")]
    commits = {r.get("git_commit") for r in records}
    if len(commits) > 1:
        out.append(f'<p class="note">The folders were made by {len(commits)} different commits.</p>')
    if any(r.get("git_dirty") for r in records):
        out.append('<p class="note">Some folders were made from a tree with uncommitted changes.</p>')
    envs = list(dict.fromkeys(_environment(r) for r in records))
    for i, env in enumerate(envs[:3]):
        title = "Environment" if len(envs) == 1 else f"Environment {i + 1} of {len(envs)}"
        out.append(f"<h3>{title}</h3>" + _table(["", ""], [list(kv) for kv in env], cls="env"))
    return "".join(out)


def _time(stamp: str | None) -> str:
    """An ISO 8601 UTC time as ``YYYY-MM-DD HH:MM:SS`` (the column says UTC)."""
    return (stamp or "").replace("T", " ").removesuffix("+00:00")


def _environment(rec: dict) -> tuple[tuple[str, str], ...]:
    m = rec.get("machine") or {}
    pk = rec.get("packages") or {}
    items = [("cceea", rec.get("version")), ("python", rec.get("python")),
             ("machine", f"{m.get('cpu')}, {m.get('cores')} cores, host {m.get('host')}"),
             ("platform", m.get("platform")),
             ("packages", ", ".join(f"{k} {v}" for k, v in pk.items() if v))]
    return tuple((k, str(v)) for k, v in items)


def _seeds_section(inp: _Input, last: int | None) -> str:
    """Seeds and their status: a sweep's index.csv (failed jobs open, with their errors), or each folder's seeds."""
    out = ['<h2 id="seeds">Seeds and their status</h2>']
    if inp.sweep is not None:
        index = inp.sweep.folder / "index.csv"
        if not index.exists():
            return "".join([*out, '<p class="note">No index.csv (the sweep has not written one).</p>'])
        try:  # index.csv only lists the jobs: a damaged one costs this table, not the page (summary never reads it)
            table = list(csv.reader(io.StringIO(read_text(index))))
        except (ResultFileError, csv.Error) as exc:
            print(f"warning: {exc}; the report leaves out its table of jobs", file=sys.stderr)
            return "".join([*out, f'<p class="note">index.csv cannot be read ({_e(exc)}); a rerun of the sweep '
                            "rewrites it.</p>"])
        if not table:
            return "".join([*out, '<p class="note">index.csv is empty (a rerun of the sweep rewrites it).</p>'])
        head, rows = table[0], table[1:]
        st = head.index("status") if "status" in head else None
        counts: dict[str, int] = {}
        for r in rows:
            counts[r[st] if st is not None and st < len(r) else "?"] = counts.get(
                r[st] if st is not None and st < len(r) else "?", 0) + 1
        out.append("<p>" + ", ".join(f"{n} {s}" for s, n in counts.items()) + f" of {len(rows)} jobs "
                   "(from index.csv).</p>")
        failed = [r for r in rows if st is not None and st < len(r) and r[st] == "failed"]
        if failed:
            err = head.index("error") if "error" in head else None
            out.append("<h3>Failed jobs</h3>" + _table(
                ["run", "seed", "error"], [[r[0], r[1], r[err] if err is not None else ""] for r in failed],
                row_classes=["failed"] * len(failed)))
        shown = [c for c in head if c not in ("folder", "error")]
        idx = [head.index(c) for c in shown]
        cells = [[_short(r[i]) if i < len(r) else "" for i in idx] for r in rows]
        classes = ["failed" if st is not None and st < len(r) and r[st] == "failed" else "" for r in rows]
        out.append(_table(shown, cells, cls="index", row_classes=classes, fold="every job of index.csv"))
        return "".join(out)
    from cceea.running.api import load_results

    rows = []
    for f, cfg in zip(inp.folders, inp.configs, strict=True):
        res = load_results(f)
        done = {s.folder.name: s for s in res.seeds}
        for k in range(int(cfg["seeds"])):
            s = done.get(f"seed_{k}")
            if s is None:
                rows.append([f.name, str(k), str(cfg["seed"] + k), "missing", "", ""])
                continue
            n = len(s.progress["generation"])
            problem = seed_problem(s.progress, cfg)
            status = "finished" if problem is None else f"{problem[0]} ({problem[1]})"
            g = seed_finals(s.progress, last)["champion_g"]
            rows.append([f.name, str(k), str(s.seed), status, str(n), "" if math.isnan(g) else f"{g:.3f}"])
    out.append(_table(["run", "seed folder", "seed value", "status", "generations", "final champion G"], rows,
                      cls="index", fold="every seed"))
    return "".join(out)


def _short(cell: str) -> str:
    """A float cell of index.csv with 4 significant digits (it holds repr())."""
    try:
        return f"{float(cell):.4g}" if "." in cell or "e" in cell else cell
    except ValueError:
        return cell


def _differ(inp: _Input, key: str) -> bool:
    return len({format_value(_tuple(flatten(c).get(key))) for c in inp.configs}) > 1


def _figures_section(inp: _Input, by, last: int | None) -> str:
    """Curves by group, posteriors of dmcs runs, G against types when it varies, and the champion's episode."""
    from cceea.analysis.plot import (
        plot_curves,
        plot_posterior,
        plot_rollout,
        plot_scalability,
        plot_sweep_curves,
        plot_sweep_scalability,
    )

    out = ['<h2 id="figures">Figures</h2>']
    # learners with different populations play different numbers of episodes per generation: compare at equal
    # budgets
    x = "episodes" if _differ(inp, "learner.name") else "generation"
    axis = "episodes (team rollouts of training)" if x == "episodes" else "generations"
    if inp.sweep is not None:
        sweep_dir = inp.sweep.folder
        by_keys, pooled = _curve_keys(inp.sweep, by)
        caption = f"Learning curves by group against {axis}: mean champion G over seeds, 95% t-band."
        if pooled:
            caption += (f" Each line pools the runs of every value of {', '.join(pooled)} (one line per group would "
                        f"be too many lines); python -m cceea.plot curves SWEEP --by KEY --where KEY=VALUE draws any "
                        "selection.")
        out.append(_try_figure(lambda: plot_sweep_curves(sweep_dir, by_keys, x=x), caption))
        if _differ(inp, "domain.types") and "domain.types" in inp.sweep.primary_keys:
            out.append(_try_figure(lambda: plot_sweep_scalability(sweep_dir, "domain.types"),
                                   "Final normalised G against the number of rover types, 95% bootstrap intervals."))
    else:
        folders = inp.folders
        out.append(_try_figure(lambda: plot_curves(folders, x=x),
                               f"Learning curves against {axis}: mean champion G over seeds, 95% t-band."))
        if _differ(inp, "domain.types"):
            out.append(_try_figure(lambda: plot_scalability(folders, "domain.types"),
                                   "Final normalised G against the number of rover types, 95% bootstrap intervals."))
    dmcs = [(f, c) for f, c in zip(inp.folders, inp.configs, strict=True)
            if c["reward"]["shaping"] == "dpp" and c["reward"]["selector"] == "dmcs"
            and c["domain"]["types"] > 1]  # with one type the posterior is 1 from the start: nothing to show
    if dmcs:
        out.append("<h3>DMCS posteriors against the oracle's target</h3>")
        for f, _ in dmcs[:MAX_POSTERIORS]:
            # a short title: plot's default names the config and its options, wider than a one-rover figure
            out.append(_try_figure(lambda f=f: plot_posterior(f, 0, title=f"seed folder 0 of {f.name}"),
                                   f"{f.name}, seed folder 0: posterior mean per type (solid) and the oracle's "
                                   "target (dashed)."))
        if len(dmcs) > MAX_POSTERIORS:
            out.append(f"<p>{len(dmcs) - MAX_POSTERIORS} more dmcs runs not drawn "
                       f"(<code>python -m cceea.plot posterior RUN</code> draws any of them).</p>")
    best = _best_seed(inp, last)
    if best is not None:
        f, k, g = best
        out.append("<h3>The champion's episode</h3>")
        out.append(_try_figure(lambda: _wrapped_title(plot_rollout(f, k, 0)),
                               f"{f.name}, seed folder {k}: the seed with the best final champion G ({g:.3f}, averaged "
                               "over the test worlds and its last scored generations), its champion team on test "
                               "world 0. python -m cceea.plot animate draws the episode as a GIF."))
    return "".join(out)


def _curve_keys(sweep: SweepFolder, by: Sequence[str] | None) -> tuple[list[str], list[str]]:
    """The grid keys of the learning curves' lines, and the primary keys pooled within a line: ``by`` (or the
    primary keys) when that makes at most MAX_LINES lines, else the keys with the fewest values whose groups
    still fit (a 200-run sweep's curves stay readable)."""
    keys = list(by) if by else list(sweep.primary_keys)
    count = {k: len({format_value(r.values[k]) for r in sweep.runs}) for k in keys}
    if math.prod(count.values()) <= MAX_LINES:
        return keys, []
    kept: list[str] = []
    for k in sorted(keys, key=lambda k: count[k]):  # fewest values first: the most keys in the legend
        if math.prod(count[j] for j in [*kept, k]) <= MAX_LINES:
            kept.append(k)
    kept = [k for k in keys if k in kept]  # in the sweep's order
    return kept, [k for k in keys if k not in kept]


def _wrapped_title(fig):
    """``fig`` with its axes titles wrapped to the figure's width (a long run name would be cut off)."""
    for ax in fig.axes:
        ax.title.set_wrap(True)
    return fig


def _best_seed(inp: _Input, last: int | None) -> tuple[Path, int, float] | None:
    """The run folder and seed folder with the highest final champion G (:func:`cceea.analysis.summary.seed_finals`)."""
    from cceea.running.api import load_results

    best = None
    if inp.sweep is not None:
        seeds = [(r.folder, s.k, s.progress) for r in inp.sweep.runs for s in r.seeds]
    else:
        seeds = [(f, int(s.folder.name.removeprefix("seed_")), s.progress) for f, cfg in zip(inp.folders, inp.configs,
                                                                                            strict=True)
                 for s in load_results(f).seeds if seed_problem(s.progress, cfg) is None]
    for folder, k, progress in seeds:
        g = seed_finals(progress, last)["champion_g"]
        if math.isfinite(g) and (best is None or g > best[2]):
            best = (folder, k, g)
    return best


# ---------------------------------------------------------------------------------------------- the page


def build_report(paths: Sequence[str | Path], by: Sequence[str] | None = None, baseline: str | None = None,
                 against: Sequence[str] | None = None, horizon: int | None = None, last: int | None = None,
                 command: str | None = None) -> str:
    """The HTML page of ``paths`` (one sweep folder, or results folders), as a string.

    ``by``, ``baseline`` (``KEY=VALUE``), ``against`` (``KEY=VALUE`` strings), ``horizon`` (generations, or a
    :class:`cceea.analysis.summary.Episodes`) and ``last`` are those of ``python -m cceea.summary``. Raises the errors
    summary and plot raise (ConfigError, SweepFolderError, HorizonError) and ReportError.
    """
    import matplotlib

    matplotlib.use("Agg")  # headless: figures are made with Figure directly, never shown
    inp = _read_input(paths)
    summary, _ = _summary_section(inp, by, baseline, against, last, horizon)
    what = (f"sweep {inp.sweep.folder.name}: {len(inp.folders)} runs" if inp.sweep is not None
            else ", ".join(f.name for f in inp.folders))
    seeds = sum(int(c["seeds"]) for c in inp.configs)
    title = f"cceea report: {what}"
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_e(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{_e(title)}</h1>",
        f'<p class="meta">{len(inp.folders)} run(s), {seeds} seed(s); made {_e(_time(now()))} UTC'
        + (f" by <code>{_e(command)}</code>" if command else "") + "</p>",
        '<p class="meta"><a href="#summary">Summary</a> · <a href="#figures">Figures</a> · '
        '<a href="#seeds">Seeds</a> · <a href="#what-ran">What ran</a></p>',
        summary,
        _figures_section(inp, by, last),
        _seeds_section(inp, last),
        '<h2 id="what-ran">What ran</h2>',
        _config_section(inp),
        _provenance_section(inp),
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


def write_report(paths: Sequence[str | Path], out: str | Path, **options: Any) -> Path:
    """Write :func:`build_report` of ``paths`` to ``out`` (options as there); ReportError when it cannot be
    written."""
    if not str(out).strip():
        raise ReportError("--out: expected a file name such as report.html, got an empty one")
    out = Path(out)
    if out.is_dir():
        raise ReportError(f"--out {str(out)!r}: is a folder; give a file name such as {str(out / 'report.html')!r}")
    make_out_folder(out)
    page = build_report(paths, **options)
    try:
        out.write_text(page, encoding="utf-8")
    except OSError as exc:
        raise ReportError(f"--out {str(out)!r}: cannot write it: {exc.strerror or exc}") from None
    return out


# ---------------------------------------------------------------------------------------------- command line


def build_parser() -> argparse.ArgumentParser:
    """The ``python -m cceea.report`` argument parser (the summary's options, and ``--out``)."""
    p = OneLineParser(prog="python -m cceea.report", description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", metavar="RESULTS", help="results folders, or one sweep folder")
    p.add_argument("--out", default="report.html", metavar="FILE", help="HTML file to write (default report.html)")
    p.add_argument("--last", type=int, metavar="N", help="as in cceea.analysis.summary: the last N scored generations")
    p.add_argument("--by", nargs="+", action="extend", metavar="KEY", help="sweep only: grid keys of a group")
    p.add_argument("--horizon", type=int, metavar="GEN",
                   help="as in cceea.analysis.summary: each seed's first GEN generations")
    p.add_argument("--horizon-episodes", type=int, metavar="N",
                   help="as in cceea.analysis.summary: the generations of at most N cumulative episodes")
    p.add_argument("--baseline", metavar="KEY=VALUE", help="sweep only: compare with the group of this value")
    p.add_argument("--against", nargs="+", metavar="KEY=VALUE", help="sweep only: compare with this one group")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run ``python -m cceea.report``; returns the exit status (0, or 2 after one ``error:`` line)."""
    from cceea.analysis.plot import PlotError

    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    start = time.perf_counter()
    try:
        check_window(args)
        out = write_report(args.folders, args.out, by=args.by, baseline=args.baseline, against=args.against,
                           horizon=args.horizon, last=args.last,
                           command=" ".join(["python -m cceea.report", *(argv if argv is not None else sys.argv[1:])]))
    except (ConfigError, ResultFileError, SweepFolderError, HorizonError, PlotError, ReportError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB in {time.perf_counter() - start:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
