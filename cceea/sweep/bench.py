"""``python -m cceea.sweep.bench``: the sweep's throughput on each backend and its overhead per run.

A sweep of ``--runs`` runs (one seed each, seeds 0..runs-1 of the paper-size heterogeneous config, serial
inside each run) is run with ``--jobs 1`` and ``--jobs 2`` on the local backend and with a local Ray of 2
CPUs, ``--repeats`` times each into fresh folders; it prints the median wall time and throughput of each
and the speedups over ``--jobs 1``. The overhead per run is measured on the same sweep with one generation
per run at ``--jobs 1``: (wall time - the runs' own training time) / runs. Timings depend on the machine's
load, which is printed (``os.getloadavg``) before and after.
"""

from __future__ import annotations

import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from cceea.cli_args import OneLineParser
from cceea.sweep.runner import job_states, run_sweep
from cceea.sweep.spec import load_sweep

__all__ = ["main", "time_sweep"]

ROOT = Path(__file__).resolve().parents[2]


def _sweep(runs: int, generations: int):
    return load_sweep({"name": "bench", "base": str(ROOT / "runs" / "heterogeneous.yaml"), "seeds": 1,
                       "set": {"generations": generations, "checkpoint_every": 50},
                       "grid": {"seed": list(range(runs))}})


def time_sweep(runs: int, generations: int, backend: str, jobs: int, scratch: Path) -> tuple[float, float]:
    """Wall seconds of one fresh sweep, and the summed training seconds of its runs."""
    sweep = _sweep(runs, generations)
    out = Path(tempfile.mkdtemp(dir=scratch))
    try:
        t0 = time.perf_counter()
        result = run_sweep(sweep, out, jobs=jobs, backend=backend, progress=False)
        wall = time.perf_counter() - t0
        if result.failed:
            raise RuntimeError(f"{len(result.failed)} bench job(s) failed: {result.failed[0].error}")
        from cceea.sweep.runner import final_metrics

        trained = sum(final_metrics(out / j.run.name / f"seed_{j.k}" / "progress.csv")["seconds"]
                      for j in job_states(sweep, out))
        return wall, trained
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m cceea.sweep.bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=8)
    p.add_argument("--generations", type=int, default=1000, help="generations per run (about 20 ms each)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--skip-ray", action="store_true")
    args = p.parse_args(argv)
    for flag in ("runs", "generations", "repeats"):
        if getattr(args, flag) < 1:
            print(f"error: --{flag} must be at least 1, got {getattr(args, flag)}", file=sys.stderr)
            return 2
    scratch = Path(tempfile.mkdtemp(prefix="cceea-sweep-bench-"))
    print(f"load average before: {os.getloadavg()}; {os.cpu_count()} CPUs", flush=True)
    try:
        setups = [("local", 1), ("local", 2)] + ([] if args.skip_ray else [("ray", 2)])
        walls: dict[tuple[str, int], list[float]] = {s: [] for s in setups}
        for rep in range(args.repeats):
            for backend, jobs in setups:
                wall, trained = time_sweep(args.runs, args.generations, backend, jobs, scratch)
                walls[(backend, jobs)].append(wall)
                print(f"repeat {rep}: {backend} --jobs {jobs}: {wall:.1f} s wall, {trained:.1f} s of training",
                      flush=True)
        base = statistics.median(walls[("local", 1)])
        for (backend, jobs), ws in walls.items():
            med = statistics.median(ws)
            print(f"{backend} --jobs {jobs}: median {med:.1f} s for {args.runs} runs x {args.generations} "
                  f"generations, {args.runs / med * 60:.2f} runs/min, speedup {base / med:.2f}x over --jobs 1")
        overheads = []
        for _ in range(args.repeats):
            wall, trained = time_sweep(args.runs, 1, "local", 1, scratch)
            overheads.append((wall - trained) / args.runs)
        print(f"overhead per run (local --jobs 1, 1 generation each, {args.runs} runs): median "
              f"{statistics.median(overheads) * 1000:.0f} ms (all: {', '.join(f'{o * 1000:.0f}' for o in overheads)})")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    print(f"load average after: {os.getloadavg()}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
