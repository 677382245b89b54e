"""docs/guide/performance.md's tables from one or more ``bench.json`` files: ``python -m cceea.bench.summary FILE...``.

Prints, in Markdown, a header (each run's command, date, commit, machine and ``/proc/loadavg`` at its start
and end), the "current figures" table, the throughput table (section ``throughput``), the scaling table
(section ``scaling``) and where a 2-worker generation's time goes (section ``parallel``). Each figure is the
median of the runs' figures (each already a median of its run), with the range over the runs when there are
several. A section a file lacks leaves its rows out.
"""

from __future__ import annotations

import json
import statistics
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from cceea.bench.table import fmt
from cceea.cli_args import OneLineParser

__all__ = ["across", "current_figures", "throughput_table", "scaling_table", "parallel_table", "header", "render",
           "main"]


def across(payloads: Sequence[dict], get: Callable[[dict], float | None], scale: float = 1.0,
           suffix: str = "") -> str:
    """The median of ``get(payload)`` over the payloads that have it, times ``scale``, then ``suffix``, with
    ``(min–max)`` when there are several; ``-`` when none has it."""
    values = []
    for p in payloads:
        try:
            v = get(p)
        except (KeyError, TypeError, IndexError):
            v = None
        if v is not None:
            values.append(float(v) * scale)
    if not values:
        return "-"
    med = fmt(statistics.median(values)) + suffix
    return med if len(values) == 1 else f"{med} ({fmt(min(values))}–{fmt(max(values))})"


def header(payloads: Sequence[dict]) -> str:
    """One line per run: command, date, commit, CPU and load averages."""
    lines = []
    for p in payloads:
        meta, m = p["meta"], p["meta"]["machine"]
        commit = (m.get("git_commit") or "unknown")[:7]
        lines.append(f"- `{meta['command']}` on {meta['date']}, commit {commit}, {m['cpu_model']} "
                     f"({m['cores_usable']} cores usable), Python {m['python']}, numpy {m['numpy']}, "
                     f"numba {m['numba']}; `/proc/loadavg` {_load(m.get('loadavg_start'))} at the start, "
                     f"{_load(m.get('loadavg_end'))} at the end")
    return "\n".join(lines)


def _load(v: Sequence[float] | None) -> str:
    return " ".join(f"{x:.2f}" for x in v) if v else "unknown"


def current_figures(payloads: Sequence[dict]) -> str:
    """The short table of the headline figures and their targets, exact and fast side by side."""
    rows = ["| figure | exact | fast | target |", "| --- | --- | --- | --- |"]

    def gen(key: str, *path: str) -> Callable[[dict], Any]:
        return _at("generation", key, *path)

    rows.append("| (a) anchor generation as a `cceea run` counts it, ms | "
                f"{across(payloads, gen('anchor', 'run_counted', 'ms_per_generation', 'median'))} | "
                f"{across(payloads, gen('anchor_fast', 'run_counted', 'ms_per_generation', 'median'))} | ≤ 2 |")
    rows.append("| (a) against the lab's Python peer per team, run-counted | "
                f"{across(payloads, gen('anchor', 'run_counted', 'speedup_vs_python_per_team'), suffix='×')} | "
                f"{across(payloads, gen('anchor_fast', 'run_counted', 'speedup_vs_python_per_team'), suffix='×')} | "
                f"fast ≥ 1000× ({_peer_source(payloads)}) |")
    rows.append("| (b) paper-size generation as a `cceea run` counts it, ms | "
                f"{across(payloads, gen('paper', 'run_counted', 'ms_per_generation', 'median'))} | "
                f"{across(payloads, gen('paper_fast', 'run_counted', 'ms_per_generation', 'median'))} | ≤ 10 |")
    rows.append("| (b) 2 workers against 1, median of 5 paired measurements | "
                f"{across(payloads, lambda p: p['parallel']['speedup'], suffix='×')} | "
                f"{across(payloads, lambda p: p['parallel']['fast']['speedup'], suffix='×')} | ≥ 1.8× |")
    rows.append("| (b) 2 workers: ceiling of a perfect team split at the serial cost per team | "
                f"{across(payloads, lambda p: p['parallel']['speedup_ceiling'], suffix='×')} | "
                f"{across(payloads, lambda p: p['parallel']['fast']['speedup_ceiling'], suffix='×')} | |")
    rows.append("| (b) the machine meanwhile: two independent serial runs at once, over one alone | "
                f"{across(payloads, lambda p: p['parallel']['two_runs_at_once']['throughput'], suffix='×')} | "
                f"{across(payloads, lambda p: p['parallel']['fast']['two_runs_at_once']['throughput'], suffix='×')} "
                "| 2× on two free cores |")
    rows.append("| pg REINFORCE at paper size as a `cceea run` counts it, episodes/s (section `pg`, uniform D++) | "
                f"{across(payloads, _at('pg', 'run_counted', 'episodes_per_s'))} | "
                f"{across(payloads, _at('pg', 'run_counted_fast', 'episodes_per_s'))} | ≥ 4500 |")
    rows.append("| pg PPO: the update's share of an iteration (paired), % | "
                f"{across(payloads, _at('pg', 'paired', 'ppo', 'update_share'), 100)} | "
                f"{across(payloads, _at('pg', 'paired', 'ppo_fast', 'update_share'), 100)} | ≤ 35 |")
    rows.append("| pg PPO: the share at the update's arithmetic floor, % | "
                f"{across(payloads, _at('pg', 'ppo_floor', 'share'), 100)} | "
                f"{across(payloads, _at('pg', 'ppo_fast_floor', 'share'), 100)} | |")
    for size, label in (("anchor", "(a)"), ("paper", "(b)")):
        rows.append(f"| {label} GA, thousand environment steps a second per core (agent steps: × rovers) | "
                    f"{across(payloads, _rate(size, 'ga', 'exact'), 1e-3)} | "
                    f"{across(payloads, _rate(size, 'ga', 'fast'), 1e-3)} | VMAS 15.5 (whole CPU), MPE 2.9 |")
    for axis, label in (("rovers", "rovers 9–81"), ("pois", "POIs 10–40"), ("steps", "steps 15–60")):
        rows.append(f"| scaling exponent b (time ~ size^b), {label} | "
                    f"{across(payloads, lambda p, a=axis: p['scaling']['exponents']['exact'][a])} | "
                    f"{across(payloads, lambda p, a=axis: p['scaling']['exponents']['fast'][a])} | |")
    return "\n".join(rows)


def _at(*path: str) -> Callable[[dict], Any]:
    """A getter of the figure at ``path`` in a payload (a ``KeyError`` where a run lacks it)."""
    def get(p: dict) -> Any:
        node = p
        for k in path:
            node = node[k]
        return node
    return get


def _peer_source(payloads: Sequence[dict]) -> str:
    kinds = {p.get("generation", {}).get("peer", {}).get("source") for p in payloads} - {None}
    return {frozenset({"measured"}): "peer measured in the run",
            frozenset({"stored"}): "peer's stored 1.0 s"}.get(frozenset(kinds), "peer measured or stored")


def _rate(size: str, label: str, precision: str, key: str = "env_steps_per_s") -> Callable[[dict], Any]:
    return lambda p: p["throughput"]["cases"][size][label][precision][key]["median"]


def throughput_table(payloads: Sequence[dict]) -> str:
    """Environment and agent steps a second per core, every learner and precision, both sizes, and the
    public anchors with their sources."""
    if not any("throughput" in p for p in payloads):
        return ""
    first = next(p for p in payloads if "throughput" in p)["throughput"]
    rows = ["| size | learner | thousand env steps/s, exact | fast | thousand agent steps/s, exact | fast "
            "| episodes a generation | ms a generation, exact / fast |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for size, learners in first["cases"].items():
        for label, precisions in learners.items():
            f = precisions["exact"]
            what = f"{size} ({f['rovers']} rovers, {f['steps']} steps)"
            ms = [across(payloads, _rate(size, label, pr, "ms_per_generation")) for pr in ("exact", "fast")]
            rows.append(f"| {what} | {label} | {across(payloads, _rate(size, label, 'exact'), 1e-3)} | "
                        f"{across(payloads, _rate(size, label, 'fast'), 1e-3)} | "
                        f"{across(payloads, _rate(size, label, 'exact', 'agent_steps_per_s'), 1e-3)} | "
                        f"{across(payloads, _rate(size, label, 'fast', 'agent_steps_per_s'), 1e-3)} | "
                        f"{f['episodes_per_generation']:g} | {ms[0]} / {ms[1]} |")
    anchors = ["", "| public anchor | environment steps/s | how | source |", "| --- | --- | --- | --- |"]
    for a in first["public_anchors"]:
        per = "per core" if a["per_core"] else "whole CPU"
        anchors.append(f"| {a['name']} | {a['env_steps_per_s']:,} ({per}) | {a['how']} | {a['source']} |")
    return "\n".join(rows + anchors)


def scaling_table(payloads: Sequence[dict]) -> str:
    """Milliseconds per serial generation against each axis, exact and fast, and the fitted exponents."""
    if not any("scaling" in p for p in payloads):
        return ""
    first = next(p for p in payloads if "scaling" in p)["scaling"]
    rows = ["| axis | rovers N | POIs P | types K | steps S | ms a generation, exact | fast | exact rollout, "
            "ns per pair-step |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for axis in ("rovers", "pois", "types", "steps"):
        for i, pnt in enumerate(first[axis]):
            def get(p: dict, fast: bool, a: str = axis, j: int = i) -> float:
                q = p["scaling"][a][j]
                return (q["fast"] if fast else q)["ms_per_generation"]["median"]
            ns = across(payloads, lambda p, a=axis, j=i: p["scaling"][a][j]["ns_per_pair_step"])
            rows.append(f"| {axis} | {pnt['rovers']} | {pnt['pois']} | {pnt['types']} | {pnt['steps']} | "
                        f"{across(payloads, lambda p, g=get: g(p, False))} | "
                        f"{across(payloads, lambda p, g=get: g(p, True))} | {ns} |")
        rows.append(f"| {axis}: exponent b | | | | | "
                    f"{across(payloads, lambda p, a=axis: p['scaling']['exponents']['exact'][a])} | "
                    f"{across(payloads, lambda p, a=axis: p['scaling']['exponents']['fast'][a])} | |")
    return "\n".join(rows)


#: The rows of :func:`parallel_table`: (label, the figure's path in a precision's ``parallel`` entry, scale).
PARALLEL_ROWS: tuple[tuple[str, tuple[str, ...], float], ...] = (
    ("serial generation, ms", ("serial_ms", "median"), 1.0),
    ("2 workers' generation, ms", ("pooled_ms", "median"), 1.0),
    ("speedup, median of 5 paired measurements", ("speedup",), 1.0),
    ("the machine meanwhile: two independent serial runs at once over one alone", ("two_runs_at_once", "throughput"),
     1.0),
    ("ceiling: the teams split perfectly at the serial cost per team", ("speedup_ceiling",), 1.0),
    ("serial: the rest outside the map (world, fitness, selector, tell), ms", ("serial_breakdown", "rest_ms"), 1.0),
    ("serial: breeding, ms", ("serial_breakdown", "breed_ms"), 1.0),
    ("serial: the teams, ms", ("serial_breakdown", "parent_chunk_ms"), 1.0),
    ("pooled: the parent's rest outside the map, ms", ("pooled_breakdown", "rest_ms"), 1.0),
    ("pooled: the parent's breeding, ms", ("pooled_breakdown", "breed_ms"), 1.0),
    ("pooled: the parent's share of the teams, %", ("pooled_breakdown", "parent_team_share"), 100.0),
    ("pooled: the parent's own teams, ms", ("pooled_breakdown", "parent_chunk_ms"), 1.0),
    ("pooled: the parent waiting for the worker (sending, its tail, receiving), ms",
     ("pooled_breakdown", "parent_wait_ms"), 1.0),
    ("pooled: the worker busy (regenerate and score), ms", ("pooled_breakdown", "worker_busy_ms"), 1.0),
    ("pooled: the worker idle, ms a generation", ("pooled_breakdown", "worker_idle_ms"), 1.0),
    ("µs a team: serial", ("serial_breakdown", "us_per_team_parent"), 1.0),
    ("µs a team: pooled parent", ("pooled_breakdown", "us_per_team_parent"), 1.0),
    ("µs a team: pooled worker (after its regeneration)", ("pooled_breakdown", "us_per_team_worker"), 1.0),
    ("CPU over busy time: serial run, %", ("cpu_shares", "serial_parent_cpu_share"), 100.0),
    ("CPU over busy time: pooled parent, %", ("cpu_shares", "pooled_parent_cpu_share"), 100.0),
    ("CPU over busy time: pooled worker, %", ("cpu_shares", "worker_cpu_over_busy"), 100.0),
    ("the VM's steal, % of the two cores", ("cpu_shares", "steal_share"), 100.0),
    ("sent to the worker a generation, kB", ("bytes_sent_per_generation",), 1e-3),
)


def parallel_table(payloads: Sequence[dict]) -> str:
    """Where a 2-worker generation's time goes (section ``parallel``), exact and fast."""
    if not any("parallel" in p for p in payloads):
        return ""

    rows = ["| 2 workers on (b) | exact | fast |", "| --- | --- | --- |"]
    for label, path, scale in PARALLEL_ROWS:
        rows.append(f"| {label} | {across(payloads, _at('parallel', *path), scale)} | "
                    f"{across(payloads, _at('parallel', 'fast', *path), scale)} |")
    return "\n".join(rows)


def render(payloads: Sequence[dict]) -> str:
    """Every table of :mod:`cceea.bench.summary` for ``payloads``, in Markdown."""
    parts = [header(payloads), "", current_figures(payloads)]
    for table in (throughput_table(payloads), scaling_table(payloads), parallel_table(payloads)):
        if table:
            parts += ["", table]
    return "\n".join(parts) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Print the tables for the given bench.json files; exit status 2 for a file that is not one."""
    p = OneLineParser(prog="python -m cceea.bench.summary", description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="+", metavar="FILE", help="bench.json files written by python -m cceea.bench")
    try:
        args = p.parse_args(sys.argv[1:] if argv is None else argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    payloads = []
    for name in args.files:
        try:
            data = json.loads(Path(name).read_text())
        except (OSError, ValueError) as exc:
            print(f"error: {name}: not a readable JSON file ({getattr(exc, 'strerror', None) or exc})",
                  file=sys.stderr)
            return 2
        if not isinstance(data, dict) or "meta" not in data:
            print(f"error: {name}: not a bench.json (no 'meta'); write one with python -m cceea.bench",
                  file=sys.stderr)
            return 2
        payloads.append(data)
    print(render(payloads), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
