"""A results folder is used by one run at a time (real processes, started together), while
the jobs of a sweep (``train(only_seeds=[k])``) share a run folder seed by seed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from cceea import train
from cceea.running.results import FolderBusy, lock_folder
from tests.configs import TINY

ROOT = Path(__file__).resolve().parents[1]



def test_two_runs_started_together_on_one_folder_one_is_refused(tmp_path):
    out = tmp_path / "same"
    cmd = [sys.executable, "-m", "cceea.run", str(ROOT / "runs" / "quick.yaml"), "--out", str(out), "--quiet",
           "--set", "generations=30"]
    # Two configs differing in a value, so mixed files would show: config.yaml from one, progress from the other.
    procs = [subprocess.Popen([*cmd, "--set", f"learner.ga.mutation_rate={rate}"], cwd=ROOT, stderr=subprocess.PIPE,
                              text=True) for rate in (0.2, 0.3)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    codes = sorted(code for code, _ in results)
    assert codes == [0, 2], results
    refused = next(err for code, err in results if code == 2).strip().splitlines()
    assert len(refused) == 1 and refused[0].startswith("error: ") and str(out) in refused[0]
    assert "in use by another process" in refused[0] or "already holds a run" in refused[0]
    winner = 0.2 if results[0][0] == 0 else 0.3
    assert f"mutation_rate: {winner}" in (out / "config.yaml").read_text()
    resumed = train(resume=out, progress=False)  # the folder is whole: it resumes (already done) cleanly
    assert len(resumed.seeds[0].progress["generation"]) == 30


def test_two_resumes_of_one_folder_started_together_one_is_refused(tmp_path):
    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "cceea.run", str(ROOT / "runs" / "quick.yaml"), "--out", str(out), "--quiet",
           "--set", "generations=2", "--set", "checkpoint_every=1000"]
    assert subprocess.run(cmd, cwd=ROOT).returncode == 0
    resume = [sys.executable, "-m", "cceea.run", "--resume", str(out), "--quiet", "--set", "generations=150"]
    procs = [subprocess.Popen(resume, cwd=ROOT, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    assert sorted(code for code, _ in results) == [0, 2], results
    refused = next(err for code, err in results if code == 2).strip().splitlines()
    assert refused == [f"error: results folder {str(out)!r} is in use by another process (a run or sweep job "
                       "writing there); wait for it to finish or choose another folder"]
    rows = (out / "seed_0" / "progress.csv").read_text().splitlines()
    assert [int(r.split(",")[0]) for r in rows[1:]] == list(range(150))  # one run's rows, once each


def test_a_held_folder_refuses_a_run_in_one_line(tmp_path):
    first = train(TINY, overrides=["seeds=2", "generations=2"], out=tmp_path / "r", progress=False)
    with lock_folder(first.out):  # a whole run holds it
        with pytest.raises(FolderBusy, match=f"results folder {str(first.out)!r} is in use by another process"):
            train(resume=first.out, progress=False)
        with pytest.raises(FolderBusy):
            train(resume=first.out, only_seeds=[1], progress=False)


def test_sweep_jobs_share_a_run_folder_but_not_a_seed(tmp_path):
    first = train(TINY, overrides=["seeds=2", "generations=2"], out=tmp_path / "r", progress=False)
    with lock_folder(first.out, only_seeds=[0]):  # a job of seed 0 is running
        done = train(resume=first.out, only_seeds=[1], overrides=["generations=4"], progress=False)
        assert [len(s.progress["generation"]) for s in done.seeds] == [4]
        with pytest.raises(FolderBusy, match="seed folder .*seed_0.* is in use by another process"):
            train(resume=first.out, only_seeds=[0], overrides=["generations=4"], progress=False)
        with pytest.raises(FolderBusy, match="results folder"):
            train(resume=first.out, overrides=["generations=4"], progress=False)
    # released with the block (and by the kernel when a process dies): the whole run continues
    train(resume=first.out, overrides=["generations=4"], progress=False)


def test_a_killed_holder_releases_the_folder(tmp_path):
    first = train(TINY, overrides=["generations=2"], out=tmp_path / "r", progress=False)
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time; from cceea.running.results import lock_folder\n"
                               f"with lock_folder({str(first.out)!r}):\n    print('held', flush=True); "
                               "time.sleep(60)"], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(FolderBusy):
            train(resume=first.out, progress=False)
    finally:
        holder.kill()
        holder.wait()
    train(resume=first.out, overrides=["generations=4"], progress=False)
