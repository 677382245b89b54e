"""Sweeps: the same numbers as standalone runs on every backend, resume after SIGKILL, failures, grid
changes, dry runs, bad sweep files, run names and provenance."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from cceea import train
from cceea.sweep import load_sweep, run_names
from cceea.sweep import runner as sweep_runner
from cceea.sweep.__main__ import main

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "runs" / "quick.yaml"
SEED_FILES = ("progress.csv", "posterior.csv", "target_posterior.csv")


def write_sweep(folder: Path, **fields) -> Path:
    data = {"name": "t", "base": str(QUICK), "seeds": 2, "set": {"generations": 4},
            "grid": {"reward.selector": ["uniform", "dmcs"]}}
    data.update(fields)
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def without_seconds(path: Path) -> list[str]:
    """A CSV's lines minus its ``seconds`` column (the only one that depends on the machine)."""
    rows = list(csv.reader(path.read_text().splitlines()))
    drop = rows[0].index("seconds")
    return [",".join(c for i, c in enumerate(r) if i != drop) for r in rows]


def read_index(out: Path) -> list[dict[str, str]]:
    with open(out / "index.csv", newline="") as f:
        return list(csv.DictReader(f))


def assert_matches_standalone(out: Path, tmp_path: Path, selectors=("uniform", "dmcs"), seeds: int = 2) -> None:
    """Each (run, seed) of the sweep holds exactly the files `cceea.run` of that run writes."""
    for sel in selectors:
        alone = train(QUICK, overrides=["generations=4", f"reward.selector={sel}"], seeds=seeds,
                      out=tmp_path / f"alone_{sel}", progress=False).out
        for k in range(seeds):
            names = sorted(p.name for p in (alone / f"seed_{k}").iterdir())
            swept = sorted(p.name for p in (out / f"selector-{sel}" / f"seed_{k}").iterdir())
            assert swept == sorted([*names, "provenance.json"]), (sel, k)  # the job's own machine and times
            for name in set(names) & set(SEED_FILES):
                a, b = alone / f"seed_{k}" / name, out / f"selector-{sel}" / f"seed_{k}" / name
                if name == "progress.csv":
                    assert without_seconds(b) == without_seconds(a), (sel, k)
                else:
                    assert b.read_bytes() == a.read_bytes(), (sel, k, name)


def test_local_sweep_with_two_jobs_equals_standalone_runs(tmp_path, capsys):
    out = tmp_path / "out"
    assert main([str(write_sweep(tmp_path)), "--out", str(out), "--jobs", "2"]) == 0
    assert_matches_standalone(out, tmp_path)
    rows = read_index(out)
    assert [(r["run"], r["seed"], r["reward.selector"], r["status"]) for r in rows] == [
        ("selector-uniform", "0", "uniform", "done"), ("selector-uniform", "1", "uniform", "done"),
        ("selector-dmcs", "0", "dmcs", "done"), ("selector-dmcs", "1", "dmcs", "done")]
    # quick.yaml scores every 5th generation and the last: generations 0 and 3; the last 20% is generation 3.
    progress = list(csv.DictReader((out / "selector-dmcs/seed_1/progress.csv").read_text().splitlines()))
    assert float(rows[3]["final_champion_g"]) == float(progress[3]["champion_g"])
    assert float(rows[3]["seconds"]) == pytest.approx(sum(float(p["seconds"]) for p in progress))
    assert rows[3]["folder"] == "selector-dmcs/seed_1"
    # Each run folder is an ordinary results folder: its config says seeds: 2 and serial, one worker.
    cfg = yaml.safe_load((out / "selector-dmcs/config.yaml").read_text())
    assert cfg["seeds"] == 2 and cfg["parallel"] == {"backend": "serial", "workers": 1, "address": None}
    summary = json.loads((out / "selector-dmcs/summary.json").read_text())
    assert [s["seed"] for s in summary["seeds"]] == [0, 1]
    expanded = yaml.safe_load((out / "sweep.yaml").read_text())
    assert [r["run"] for r in expanded["runs"]] == ["selector-uniform", "selector-dmcs"]
    printed = capsys.readouterr().out
    assert "selector-dmcs: 2 seed(s) done" in printed and "4 job(s) done" in printed


def test_provenance_in_every_results_folder(tmp_path):
    res = train(QUICK, overrides=["generations=2"], out=tmp_path / "alone", progress=False)
    prov = json.loads((res.out / "provenance.json").read_text())
    assert prov["version"] == "0.1.0" and prov["python"] == sys.version.split()[0]
    assert prov["started"] <= prov["ended"] and prov["packages"]["numpy"]
    assert prov["machine"]["cores"] == os.cpu_count() and prov["machine"]["cpu"]
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    assert prov["git_commit"] == commit.stdout.strip() and isinstance(prov["git_dirty"], bool)
    out = tmp_path / "sweep"
    sweep = load_sweep(write_sweep(tmp_path, seeds=1, grid={}))
    sweep_runner.run_sweep(sweep, out, jobs=1, progress=False)
    for folder in (out, out / "base", out / "base" / "seed_0"):
        prov = json.loads((folder / "provenance.json").read_text())
        assert prov["ended"] is not None and prov["git_commit"], folder


def test_failing_runs_do_not_stop_the_others(tmp_path, monkeypatch, capsys):
    real = sweep_runner.run_job

    def flaky(folder: str, k: int) -> int:  # runs in the forked job process
        if folder.endswith("types-3") and k == 0:
            raise ValueError("synthetic failure\nwith a second line")
        if folder.endswith("types-4") and k == 1:
            os.kill(os.getpid(), signal.SIGKILL)
        return real(folder, k)

    monkeypatch.setattr(sweep_runner, "run_job", flaky)
    path = write_sweep(tmp_path, grid={"domain.types": [2, 3, 4]})
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out), "--jobs", "2", "--quiet"]) == 1
    assert "2 of 6 job(s) failed" in capsys.readouterr().err
    rows = {(r["run"], r["seed"]): r for r in read_index(out)}
    assert rows[("types-3", "0")]["status"] == "failed"
    assert rows[("types-3", "0")]["error"] == "ValueError: synthetic failure with a second line"
    assert rows[("types-4", "1")]["error"] == "job process died with exit code -9"
    assert sum(r["status"] == "done" for r in rows.values()) == 4
    # Rerun without the fault: only the two failed jobs run, and the sweep completes.
    monkeypatch.setattr(sweep_runner, "run_job", real)
    before = (out / "types-2/seed_0/progress.csv").stat().st_mtime_ns
    assert main([str(path), "--out", str(out), "--quiet"]) == 0
    assert all(r["status"] == "done" for r in read_index(out))
    assert (out / "types-2/seed_0/progress.csv").stat().st_mtime_ns == before


def test_grid_change_adds_runs_and_keeps_finished_ones(tmp_path, capsys):
    out = tmp_path / "out"
    assert main([str(write_sweep(tmp_path, seeds=1)), "--out", str(out), "--quiet"]) == 0
    stamp = (out / "selector-dmcs/seed_0/progress.csv").stat().st_mtime_ns
    path = write_sweep(tmp_path, seeds=1, grid={"reward.selector": ["uniform", "dmcs", "standard"]})
    assert main([str(path), "--out", str(out), "--dry-run"]) == 0
    assert main([str(path), "--out", str(out), "--quiet"]) == 0
    assert [r["run"] for r in read_index(out)] == ["selector-uniform", "selector-dmcs", "selector-standard"]
    assert (out / "selector-dmcs/seed_0/progress.csv").stat().st_mtime_ns == stamp
    # A changed experiment in an existing run folder is refused, not mixed in.
    capsys.readouterr()
    path = write_sweep(tmp_path, seeds=1, set={"generations": 4, "learner.ga.pop_size": 12})
    assert main([str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and "holds a run with learner.ga.pop_size=10, the sweep now gives 12" in err[0]
    assert any("selector-standard holds a run this sweep does not have" in e for e in err)  # one sweep a folder


def test_dry_run_lists_runs_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    path = write_sweep(tmp_path, grid={"reward.selector": ["uniform", "dmcs"], "domain.types": [2, 3]})
    assert main([str(path), "--out", str(out), "--dry-run"]) == 0
    text = capsys.readouterr().out
    for name in ("selector-uniform_types-2", "selector-uniform_types-3", "selector-dmcs_types-2",
                 "selector-dmcs_types-3"):
        assert f"{out / name}/" in text
    assert "4 run(s), 8 job(s), 0 done, 8 to run" in text
    assert not out.exists()


def test_set_and_seeds_on_the_command_line(tmp_path, capsys):
    path = write_sweep(tmp_path)
    assert main([str(path), "--dry-run", "--seeds", "3", "--set", "domain.types=3", "--out", str(tmp_path / "o")]) == 0
    text = capsys.readouterr().out
    assert "seeds 0..2 (0 done)" in text and "2 run(s), 6 job(s)" in text
    sweep = load_sweep(path, ["domain.types=3"], seeds=3)
    assert all(r.config["domain"]["types"] == 3 and r.config["seeds"] == 3 for r in sweep.runs)


@pytest.mark.parametrize("name,n_runs", [("paper/fig2_homogeneous", 4), ("paper/fig2_sparse", 3),
                                         ("paper/fig3_heterogeneous", 10), ("paper/fig4_scalability", 15),
                                         ("selectors", 4)])
def test_shipped_sweep_files_validate(name, n_runs):
    # fig5_prior.yaml uses reward.dmcs.alpha, the key name of the options registry, so not here.
    sweep = load_sweep(ROOT / "runs" / f"{name}.yaml")
    assert len(sweep.runs) == n_runs and len({r.name for r in sweep.runs}) == n_runs
    assert all(r.config["parallel"]["backend"] == "serial" for r in sweep.runs)


def test_zip_groups_vary_together(tmp_path):
    path = write_sweep(tmp_path, grid={"domain.types": [2, 3]},
                       zip={"reward.shaping": ["dpp", "global"], "evaluation.eval_every": [1, 2]})
    sweep = load_sweep(path)
    got = [(r.name, r.config["reward"]["shaping"], r.config["evaluation"]["eval_every"]) for r in sweep.runs]
    assert got == [("types-2_shaping-dpp_eval_every-1", "dpp", 1), ("types-2_shaping-global_eval_every-2", "global", 2),
                   ("types-3_shaping-dpp_eval_every-1", "dpp", 1), ("types-3_shaping-global_eval_every-2", "global", 2)]


def test_run_names_are_short_safe_stable_and_distinct():
    keys = ["reward.selector", "domain.types"]
    assert run_names(keys, [{"reward.selector": "dmcs", "domain.types": 3}]) == ["selector-dmcs_types-3"]
    # The same values give the same name whatever else the grid holds.
    grid = [{"reward.selector": s, "domain.types": t} for s in ("dmcs", "uniform") for t in (3, 5)]
    assert run_names(keys, grid)[0] == "selector-dmcs_types-3"
    # Keys that share a last part are told apart by more of their path.
    assert run_names(["a.x", "b.x"], [{"a.x": 1, "b.x": 2}]) == ["a-x-1_b-x-2"]
    names = run_names(["domain.type_distribution"], [{"domain.type_distribution": [0.6, 0.3, 0.1]},
                                                     {"domain.type_distribution": "uniform"}])
    assert names == ["type_distribution-0.6-0.3-0.1", "type_distribution-uniform"]
    # Unfaithful renderings get a hash: the string "3" is not the number 3, "a/b" loses its slash.
    odd = run_names(["k"], [{"k": 3}, {"k": "3"}, {"k": "a/b"}, {"k": "ab"}, {"k": {"dirichlet": 2}}])
    assert len(set(odd)) == 5 and odd[0] == "k-3" and odd[3] == "k-ab"
    assert all(n.replace("-", "").replace("_", "").replace(".", "").isalnum() for n in odd)
    long = run_names(["reward.alpha"], [{"reward.alpha": [100.5] * 20}, {"reward.alpha": [100.25] * 20}])
    assert all(len(n) <= 64 for n in long) and long[0] != long[1]


@pytest.mark.parametrize("fields,needle", [
    ({"grid": {"reward.selector": ["dmcs", "bogus"], "domain.types": [2, 3]}},
     ["error: run selector-bogus_types-2: reward.selector: 'bogus' is not one of",
      "error: run selector-bogus_types-3: reward.selector"]),
    ({"grid": {"domain.typos": [2]}}, ["error: run typos-2: unknown key 'domain.typos' (did you mean 'types'?)"]),
    ({"grid": {"domain.types": 3}}, ["error: grid.domain.types: expected a non-empty list of values, got 3"]),
    ({"zip": {"domain.types": [2, 3], "domain.pois": [5]}}, ["error: sweep zip: the lists of a group vary together"]),
    ({"base": "no/such.yaml"}, ["error: sweep base: config file 'no/such.yaml' not found"]),
    ({"seeds": 0}, ["error: sweep seeds: expected an integer >= 1, got 0"]),
    ({"grids": {}}, ["error: sweep: unknown key 'grids'; allowed: name, base, seeds"]),
    ({"set": {"domain.types": 2}, "grid": {"domain.types": [2]}}, ["error: sweep: key 'domain.types' is in both"]),
])
def test_bad_sweep_files_get_one_line_each_and_status_2(tmp_path, capsys, fields, needle):
    assert main([str(write_sweep(tmp_path, **fields)), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == len(needle)
    for line, want in zip(err, needle, strict=True):
        assert line.startswith(want), line
    assert not (tmp_path / "out").exists()  # nothing starts before every run validates


@pytest.mark.parametrize("args,needle", [
    (["--jobs", "0"], "error: --jobs must be at least 1, got 0"),
    (["--address", "auto"], "error: --address only applies with --backend ray"),
    (["--backend", "mpi"], "error: argument --backend: invalid choice: 'mpi'"),
    (["--seeds", "0"], "error: --seeds must be at least 1, got 0"),
    (["--set", "reward.selector=dmcs"], "error: --set reward.selector: the sweep's grid varies this key"),
    (["--set", "generations"], "error: --set 'generations': expected key=value"),
])
def test_bad_options_get_one_line(tmp_path, capsys, args, needle):
    assert main([str(write_sweep(tmp_path)), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(needle), err


def test_broken_or_missing_sweep_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ngrid: [unclosed\n")
    assert main([str(bad)]) == 2
    assert main([str(tmp_path / "missing.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("error: sweep file") and "not valid YAML at line" in err[0]
    assert err[1] == f"error: sweep file {str(tmp_path / 'missing.yaml')!r} does not exist"


def test_sigkilled_sweep_rerun_equals_uninterrupted(tmp_path):
    fields = {"seeds": 1, "set": {"generations": 500, "checkpoint_every": 7},
              "grid": {"reward.selector": ["uniform", "dmcs", "standard"]}}
    path = write_sweep(tmp_path, **fields)
    full = tmp_path / "full"
    assert main([str(path), "--out", str(full), "--jobs", "2", "--quiet"]) == 0
    killed = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "cceea.sweep", str(path), "--out", str(killed), "--jobs", "2",
                             "--quiet"], cwd=ROOT, start_new_session=True)
    progress = killed / "selector-uniform" / "seed_0" / "progress.csv"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if progress.exists() and len(progress.read_text().splitlines()) > 30 and progress.with_name(
                "checkpoint.npz").exists():
            break
        time.sleep(0.01)
    assert proc.poll() is None, "the sweep finished before it could be killed; make it longer"
    os.kill(proc.pid, signal.SIGKILL)  # the sweep process only: its jobs must die with it
    proc.wait()
    mid = read_index(killed)
    assert "running" in {r["status"] for r in mid} and 1 < len(progress.read_text().splitlines()) <= 501
    assert main([str(path), "--out", str(killed), "--quiet"]) == 0
    assert without_seconds(killed / "index.csv") == without_seconds(full / "index.csv")
    for sel in fields["grid"]["reward.selector"]:
        a, b = full / f"selector-{sel}/seed_0", killed / f"selector-{sel}/seed_0"
        assert without_seconds(b / "progress.csv") == without_seconds(a / "progress.csv"), sel


@pytest.mark.slow
def test_ray_sweep_equals_standalone_runs(tmp_path):
    ray = pytest.importorskip("ray")
    out = tmp_path / "out"
    assert main([str(write_sweep(tmp_path)), "--out", str(out), "--backend", "ray", "--jobs", "2", "--quiet"]) == 0
    assert not ray.is_initialized()
    assert all(r["status"] == "done" for r in read_index(out))
    assert_matches_standalone(out, tmp_path)


@pytest.mark.slow
def test_slurm_backend_through_submitits_local_executor(tmp_path, monkeypatch):
    pytest.importorskip("submitit", reason="the slurm extra (submitit) is not installed")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    out = tmp_path / "out"
    path = write_sweep(tmp_path, slurm={"cluster": "local", "timeout_min": 5})
    assert main([str(path), "--out", str(out), "--backend", "slurm", "--jobs", "2", "--quiet"]) == 0
    assert all(r["status"] == "done" for r in read_index(out))
    assert_matches_standalone(out, tmp_path)
