"""Sweep folders keep their integrity: one sweep a folder, a run's identity is its resolved config, reruns
never shrink, drop or pool runs, bad input and unwritable folders get one line and exit 2."""

from __future__ import annotations

import copy
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from cceea import load_results, train
from cceea.analysis.stats import final_value
from cceea.running.results import read_checkpoint, read_progress, save_checkpoint
from cceea.sweep import runner
from cceea.sweep.__main__ import main
from cceea.sweep.folder import SweepFolderError, read_sweep_folder
from tests.configs import TINY

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)}
BASE = {k: v for k, v in TINY.items() if k != "name"}


def write_sweep(folder: Path, name: str = "sweep.yaml", **fields) -> Path:
    data = {"name": "t", "base": copy.deepcopy(BASE), "seeds": 2, "grid": {"reward.selector": ["uniform", "dmcs"]}}
    data.update(fields)
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``python -m cceea.sweep ARGS`` in its own process, on this checkout."""
    return subprocess.run([sys.executable, "-m", "cceea.sweep", *args, "--quiet"], cwd=ROOT, env=ENV,
                          capture_output=True, text=True, timeout=timeout)


def one_error(proc: subprocess.CompletedProcess, needle: str) -> None:
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], (
        proc.returncode, proc.stderr)


def main_error(capsys, args: list[str], needle: str) -> None:
    assert main([*args, "--quiet"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], lines


def read_index(out: Path) -> list[dict[str, str]]:
    with open(out / "index.csv", newline="") as f:
        return list(csv.DictReader(f))


# ---------------------------------------------------------------------------------------------- keys


@pytest.mark.parametrize("fields,extra,needle", [
    ({"grid": {"domain.rovers.x": [1, 2]}}, [], "grid domain.rovers.x: unknown key: domain.rovers is a value (4)"),
    ({"set": {"domain.rovers.x": 1}}, [], "set domain.rovers.x: unknown key: domain.rovers is a value"),
    ({}, ["--set", "domain.rovers.x=1"], "domain.rovers.x: unknown key: domain.rovers is a value"),
    ({"grid": {"seed.x": [1]}}, [], "grid seed.x: unknown key: seed is a value"),
    ({"grid": {"domain": [{"types": 2}]}}, [], "grid domain: is a section; set one of its keys"),
    ({"set": {"reward.dmcs": {"alpha": 2}}}, [], "set reward.dmcs: is a section"),
])
def test_keys_below_a_value_or_naming_a_section_are_refused(tmp_path, capsys, fields, extra, needle):
    out = tmp_path / "out"
    main_error(capsys, [str(write_sweep(tmp_path, **fields)), "--out", str(out), *extra], needle)
    assert not out.exists()


@pytest.mark.parametrize("fields,extra,needle", [
    ({"grid": {"generations": ["1e2", 100]}}, [], "runs generations-100.0 and generations-100 are the same run"),
    ({"grid": {"domain.world_size": [15, 15.0]}}, [], "runs world_size-15 and world_size-15.0 are the same run"),
    ({"grid": {}, "zip": {"domain.world_size": [12, 12.0], "evaluation.eval_every": [2, 2]}}, [],
     "runs world_size-12_eval_every-2 and world_size-12.0_eval_every-2 are the same run"),
    ({"grid": {"name": ["a", "b"]}}, [], "sweep grid: 'name' cannot be set or varied"),
    ({"set": {"name": "a"}}, [], "sweep set: 'name' cannot be set or varied"),
    ({"grid": {"seeds": [1, 2]}}, [], "sweep grid: 'seeds' is the sweep's own field"),
    ({"set": {"seeds": 3}}, [], "sweep set: 'seeds' is the sweep's own field"),
    ({}, ["--set", "seeds=3"], "--set seeds: 'seeds' is the sweep's own field"),
    ({}, ["--set", "name=x"], "--set name: 'name' cannot be set or varied"),
    ({"grid": {"generations": [2, 4]}}, [], "runs generations-2 and generations-4 differ only in generations"),
    ({"grid": {"parallel.workers": [1, 2]}}, [], "differ only in parallel.workers, which change no number"),
    ({"grid": {"domain.": [2]}}, [], "grid: keys must be dotted config keys such as domain.types, got 'domain.'"),
    ({}, ["--set", "domain={types: 3}"], "--set domain: is a section"),
    ({}, ["--out", " "], "--out: expected a folder path, got an empty one"),
])
def test_duplicate_runs_and_the_sweeps_own_fields_are_refused(tmp_path, capsys, fields, extra, needle):
    if fields.get("grid", {}).get("generations") == ["1e2", 100]:  # 1e2 is a number only to the config loader
        path = tmp_path / "sweep.yaml"
        path.write_text(yaml.safe_dump({"name": "t", "base": BASE, "seeds": 1}) + "grid:\n  generations: [1e2, 100]\n")
    else:
        path = write_sweep(tmp_path, **fields)
    main_error(capsys, [str(path), "--out", str(tmp_path / "out"), *extra], needle)


def test_run_identity_ignores_name_resumable_keys_and_number_spelling():
    from cceea.running.config import resolve_config
    from cceea.sweep.spec import run_identity

    a = resolve_config({**TINY, "domain": {**TINY["domain"], "world_size": 12.0}})
    b = resolve_config({**TINY, "name": "other", "generations": 9, "seeds": 3, "checkpoint_every": 1,
                        "parallel": {"workers": 2, "backend": "multiprocess"}})
    assert run_identity(a) == run_identity(b)
    assert run_identity(a) != run_identity(resolve_config({**TINY, "seed": 1}))


# ---------------------------------------------------------------------------------------------- satisfiable


UNSATISFIABLE = {"seed": 3, "domain": {"rovers": 3, "types": 3, "coupling": 3, "type_assignment": "uniform",
                                       "type_distribution": [0.5, 0.5, 0.0]}}  # seed 3 can score, seed 4 cannot


def test_every_seed_is_checked_before_any_job_starts(tmp_path):
    base = copy.deepcopy(BASE)
    base["seed"] = UNSATISFIABLE["seed"]
    base["domain"].update(UNSATISFIABLE["domain"])
    path = write_sweep(tmp_path, base=base, grid={"learner.ga.pop_size": [4, 5]})
    out = tmp_path / "out"
    for extra in (["--dry-run"], []):
        proc = cli(str(path), "--out", str(out), *extra)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 2, proc.stderr
        assert lines[0].startswith("error: run pop_size-4: seed 4 (seed index 1): domain.coupling")
    assert not out.exists()


def test_a_grid_over_seed_has_one_seed_column(tmp_path, capsys):
    out = tmp_path / "out"
    assert main([str(write_sweep(tmp_path, seeds=1, set={"generations": 2}, grid={"seed": [0, 5]})), "--out",
                 str(out), "--quiet"]) == 0
    with open(out / "index.csv", newline="") as f:
        header = next(csv.reader(f))
    assert header.count("seed") == 1
    assert [(r["run"], r["seed"]) for r in read_index(out)] == [("seed-0", "0"), ("seed-5", "5")]


# ---------------------------------------------------------------------------------------------- reruns


def test_a_rerun_may_not_shrink_generations_or_seeds(tmp_path):
    out = tmp_path / "out"
    path = write_sweep(tmp_path, set={"generations": 6})
    assert cli(str(path), "--out", str(out)).returncode == 0
    before = {p: p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file() and not p.name.startswith(".")}
    for extra, needle in ((["--set", "generations=4"], "generations 4 is below the 6 of"),
                          (["--seeds", "1"], "seeds 1 is below the 2 of")):
        proc = cli(str(path), "--out", str(out), *extra)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 2 and all(needle in ln for ln in lines), proc.stderr
    after = {p: p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file() and not p.name.startswith(".")}
    assert after == before  # config.yaml still says 6 generations and 2 seeds
    train(resume=out / "selector-dmcs", progress=False)  # and the run folders still resume


def test_two_sweeps_on_one_folder_refused(tmp_path):
    out = tmp_path / "out"
    path = write_sweep(tmp_path, seeds=1, set={"generations": 1500, "checkpoint_every": 50})
    first = subprocess.Popen([sys.executable, "-m", "cceea.sweep", str(path), "--out", str(out), "--quiet",
                              "--jobs", "1"], cwd=ROOT, env=ENV, stderr=subprocess.PIPE, text=True)
    try:
        progress = out / "selector-uniform" / "seed_0" / "progress.csv"
        deadline = time.time() + 120
        while time.time() < deadline and first.poll() is None and not progress.exists():
            time.sleep(0.02)
        assert first.poll() is None, "the first sweep ended before the second could start; make it longer"
        one_error(cli(str(path), "--out", str(out)), "another sweep is running in this folder")
        assert first.wait(timeout=300) == 0, first.stderr.read()
    finally:
        first.kill()
        first.wait()
    assert [r["status"] for r in read_index(out)] == ["done", "done"]


def test_a_folder_holds_one_sweep_and_runs_keep_their_folders(tmp_path):
    out = tmp_path / "out"
    a = write_sweep(tmp_path, "a.yaml", set={"generations": 2})
    assert cli(str(a), "--out", str(out)).returncode == 0
    index, spec = (out / "index.csv").read_bytes(), (out / "sweep.yaml").read_bytes()
    stamp = (out / "selector-dmcs/seed_1/progress.csv").stat().st_mtime_ns
    # A different sweep into the same folder: refused, nothing rewritten.
    other = write_sweep(tmp_path, "b.yaml", set={"generations": 2}, grid={"domain.types": [1, 2]})
    proc = cli(str(other), "--out", str(out))
    assert proc.returncode == 2 and "holds a run this sweep does not have" in proc.stderr, proc.stderr
    assert (out / "index.csv").read_bytes() == index and (out / "sweep.yaml").read_bytes() == spec
    # The same sweep with a new grid key: the runs it had keep their folders and seeds; only new ones train.
    grown = write_sweep(tmp_path, "c.yaml", set={"generations": 2},
                        grid={"reward.selector": ["uniform", "dmcs"], "domain.types": [2, 3]})
    assert cli(str(grown), "--out", str(out)).returncode == 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == [
        "selector-dmcs", "selector-dmcs_types-3", "selector-uniform", "selector-uniform_types-3"]
    assert (out / "selector-dmcs/seed_1/progress.csv").stat().st_mtime_ns == stamp
    folder = read_sweep_folder(out)
    assert sum(len(r.seeds) for r in folder.runs) == 8 and folder.grid_keys == ["reward.selector", "domain.types"]
    assert cli(str(grown), "--out", str(out), "--dry-run").returncode == 0  # and it reruns as it stands


def test_folders_saved_before_a_selector_section_existed_resume(tmp_path):
    out = tmp_path / "out"
    path = write_sweep(tmp_path, seeds=1, set={"generations": 2})
    assert cli(str(path), "--out", str(out)).returncode == 0
    for run in ("selector-uniform", "selector-dmcs"):  # as an older version wrote them
        cfg_path = out / run / "config.yaml"
        cfg = yaml.safe_load(cfg_path.read_text())
        del cfg["reward"]["dmcs_joint"]
        cfg_path.write_text(yaml.safe_dump(cfg, sort_keys=False))
        ckpt = out / run / "seed_0" / "checkpoint.npz"
        state, meta = read_checkpoint(ckpt)
        del meta["config"]["reward"]["dmcs_joint"]
        save_checkpoint(ckpt, state, meta)
    proc = cli(str(path), "--out", str(out), "--set", "generations=4")
    assert proc.returncode == 0, proc.stderr
    assert all(len(read_progress(out / r / "seed_0/progress.csv")["generation"]) == 4
               for r in ("selector-uniform", "selector-dmcs"))


def test_leftovers_of_a_killed_sweep_are_tidied_and_progress_restored(tmp_path, capsys):
    out = tmp_path / "out"
    path = write_sweep(tmp_path, set={"generations": 4})
    assert cli(str(path), "--out", str(out)).returncode == 0
    sd = out / "selector-dmcs" / "seed_0"
    good = (sd / "progress.csv").read_bytes()
    leftovers = [sd / ".progress.csv.x1y2.tmp", out / "selector-dmcs" / ".summary.json.abc.tmp"]
    for p in leftovers:
        p.write_text("half")
    lines = good.decode().splitlines(keepends=True)
    (sd / "progress.csv").write_text(lines[0])  # cut to its header
    repeated = out / "selector-uniform" / "seed_1" / "progress.csv"
    rows = repeated.read_text().splitlines(keepends=True)
    repeated.write_text(rows[0] + "".join(rows[1:3] * 2))  # generations 0, 1, 0, 1
    # summary is told the file is damaged, with its line, before the rerun repairs it
    with pytest.raises(SweepFolderError, match=r"progress.csv' line 4: generation is '0', expected 2 .*a rerun of the "
                                               r"sweep rewrites it"):
        read_sweep_folder(out)
    proc = cli(str(path), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert not any(p.exists() for p in leftovers)
    assert (sd / "progress.csv").read_bytes() == good
    assert len(read_progress(repeated)["generation"]) == 4
    assert sum(len(r.seeds) for r in read_sweep_folder(out).runs) == 4


# ---------------------------------------------------------------------------------------------- folders


@pytest.mark.parametrize("layout,needle", [
    ("out-is-file", "is a file, not a folder"),
    ("below-a-file", "cannot be created: a part of its path is a file"),
    ("index-is-dir", "index.csv is not a file; move it away"),
    ("sweep-yaml-is-dir", "sweep.yaml is not a file; move it away"),
    ("config-is-dir", "config.yaml is not a file; move it away"),
    ("run-is-file", "is a file where the run's folder goes"),
    ("config-is-garbage", "is unreadable"),
    ("out-is-a-run", "is a run's results folder (it holds config.yaml)"),
    ("seed-is-file", "seed_0 is a file where a seed's folder goes"),
    ("name-too-long", "File name too long"),
    ("symlink-loop", "loop"),
])
def test_folders_of_the_wrong_kind_get_one_line(tmp_path, capsys, layout, needle):
    out = tmp_path / "out"
    if layout == "out-is-file":
        out.write_text("x")
    elif layout == "below-a-file":
        (tmp_path / "f").write_text("x")
        out = tmp_path / "f" / "out"
    elif layout == "index-is-dir":
        (out / "index.csv").mkdir(parents=True)
    elif layout == "sweep-yaml-is-dir":
        (out / "sweep.yaml").mkdir(parents=True)
    elif layout == "config-is-dir":
        (out / "selector-dmcs" / "config.yaml").mkdir(parents=True)
    elif layout == "run-is-file":
        out.mkdir()
        (out / "selector-dmcs").write_text("x")
    elif layout == "config-is-garbage":
        (out / "selector-dmcs").mkdir(parents=True)
        (out / "selector-dmcs" / "config.yaml").write_text("generations: [\n")
    elif layout == "out-is-a-run":
        train(TINY, out=out, progress=False)
    elif layout == "seed-is-file":
        (out / "selector-dmcs").mkdir(parents=True)
        (out / "selector-dmcs" / "seed_0").write_text("x")
    elif layout == "name-too-long":
        out = tmp_path / ("x" * 300)
    elif layout == "symlink-loop":
        out.symlink_to(out)
    path = write_sweep(tmp_path, seeds=1, set={"generations": 2})
    main_error(capsys, [str(path), "--out", str(out)], needle)
    if layout not in ("out-is-file", "below-a-file"):  # a dry run refuses what the sweep would refuse
        main_error(capsys, [str(path), "--out", str(out), "--dry-run"], needle)


def _mount(target: Path, options: str) -> bool:
    target.mkdir(parents=True, exist_ok=True)
    return subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(target)],
                          capture_output=True).returncode == 0


needs_mount = pytest.mark.skipif(os.geteuid() != 0 or sys.platform != "linux",
                                 reason="mounts a small or read-only tmpfs (root on Linux)")


@needs_mount
def test_read_only_and_full_folders_get_one_line_and_keep_the_data(tmp_path):
    path = write_sweep(tmp_path, seeds=1, set={"generations": 2})
    disk = tmp_path / "disk"
    if not _mount(disk, "size=1m"):
        pytest.skip("cannot mount a tmpfs here")
    try:
        out = disk / "out"
        assert cli(str(path), "--out", str(out)).returncode == 0
        before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
        subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True)
        grown = write_sweep(tmp_path, "g.yaml", seeds=2, set={"generations": 2})
        one_error(cli(str(grown), "--out", str(out)), "Read-only file system")
        one_error(cli(str(path), "--out", str(disk / "new")), "cannot be created: Read-only file system")
        assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
        subprocess.run(["mount", "-o", "remount,rw", str(disk)], check=True)
        (disk / "filler").write_bytes(b"\0" * (disk.stat().st_size or 1))  # fill what is left
        with open(disk / "filler", "ab") as f:
            try:
                while True:
                    f.write(b"\0" * 65536)
                    f.flush()
            except OSError:
                pass
        proc = cli(str(grown), "--out", str(out))
        assert proc.returncode in (1, 2) and "Traceback" not in proc.stderr, proc.stderr
        assert "No space left on device" in proc.stderr
        (disk / "filler").unlink()
        proc = cli(str(grown), "--out", str(out))  # with space again, the rerun completes
        assert proc.returncode == 0, proc.stderr
        assert all(r["status"] == "done" for r in read_index(out))
    finally:
        subprocess.run(["umount", "-l", str(disk)], capture_output=True)


# ---------------------------------------------------------------------------------------------- input


def test_broken_base_bench_counts_huge_seeds_and_folder_arguments(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("domain: [unclosed\n")
    main_error(capsys, [str(write_sweep(tmp_path, base=str(bad)))], "sweep base: config file")
    t0 = time.perf_counter()
    main_error(capsys, [str(write_sweep(tmp_path)), "--seeds", "99999999999", "--dry-run"],
               "is 199999999998 jobs; at most 1000000 are allowed")
    assert time.perf_counter() - t0 < 10
    from cceea.sweep.bench import main as bench

    for flag in ("--repeats", "--runs", "--generations"):
        assert bench([flag, "0"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"error: {flag} must be at least 1, got 0"], err
    # A results folder given where the sweep file goes: how to continue it, and no --resume, which it lacks.
    out = tmp_path / "out"
    path = write_sweep(tmp_path, seeds=1, set={"generations": 2})
    assert main([str(path), "--out", str(out), "--quiet"]) == 0
    main_error(capsys, [str(out)], f"rerun its sweep file: python -m cceea.sweep {path} --out {out}")
    main_error(capsys, [str(tmp_path / "out" / "selector-dmcs")], "is a folder; give a sweep YAML file")
    assert main([str(out)]) == 2 and "--resume" not in capsys.readouterr().err


def test_slurm_problems_get_one_line(tmp_path, capsys, monkeypatch):
    pytest.importorskip("submitit", reason="the slurm extra (submitit) is not installed")
    path = write_sweep(tmp_path, seeds=1, slurm={"cluster": "nonsense"})
    main_error(capsys, [str(path), "--backend", "slurm", "--out", str(tmp_path / "a")],
               "sweep slurm: cluster 'nonsense' is not one of slurm, local, debug")
    monkeypatch.setenv("PATH", str(tmp_path / "nowhere"))
    for extra in ([], ["--dry-run"]):  # a dry run refuses it too
        main_error(capsys, [str(write_sweep(tmp_path, seeds=1)), "--backend", "slurm", "--out", str(tmp_path / "b"),
                            *extra], "sbatch is not on this machine's PATH")
    from submitit.core.utils import FailedJobError, UncompletedJobError

    # the words submitit (core.py) gives a task killed by its time limit, and one that raised
    killed = UncompletedJobError("Job 17_0 (task: 0) with path /x/17_0_result.pkl\nhas not produced any output "
                                 "(state: TIMEOUT)\nError stream produced:\n" + "-" * 40 + "\n"
                                 "slurmstepd: error: *** JOB 17 CANCELLED DUE TO TIME LIMIT ***\n" + "-" * 40 + "\n")
    assert runner._slurm_error(killed) == ("Job 17_0 (task: 0) with path /x/17_0_result.pkl has not produced any "
                                           "output (state: TIMEOUT)")
    raised = FailedJobError("Job (task=0) failed during processing with trace:\n----------------------\n"
                            "Traceback (most recent call last):\n  File \"x.py\", line 1\nValueError: bad\n"
                            "----------------------\nYou can check full logs with 'job.stderr(0)' and "
                            "'job.stdout(0)'or at paths:\n  - /x/17_0_log.err\n  - /x/17_0_log.out")
    assert runner._slurm_error(raised) == "ValueError: bad"


def test_dry_run_is_linear_in_the_runs(tmp_path, capsys, monkeypatch):
    from cceea.sweep.__main__ import _dry_run
    from cceea.sweep.spec import Run, Sweep

    cfg = {"seed": 0, "seeds": 2, "generations": 4}
    runs = [Run(f"r{i}", {"k": i}, cfg) for i in range(40_000)]  # 80 000 jobs
    sweep = Sweep("big", None, {}, 2, {}, {"k": list(range(40_000))}, [], runs=runs)
    t0 = time.perf_counter()
    _dry_run(sweep, tmp_path / "out")
    assert time.perf_counter() - t0 < 20  # quadratic, it took minutes
    assert capsys.readouterr().out.splitlines()[-1].startswith("40000 run(s), 80000 job(s), 0 done, 80000 to run")


# ---------------------------------------------------------------------------------------------- final G


def test_final_champion_g_is_the_mean_of_the_last_fifth_everywhere(tmp_path, capsys):
    cfg = {**TINY, "generations": 12, "evaluation": {"eval_every": 1, "test_worlds": 2}}
    res = train(cfg, seeds=2, out=tmp_path / "run", progress=True)
    printed = capsys.readouterr().out
    out = tmp_path / "sweep"
    path = write_sweep(tmp_path, base={k: v for k, v in cfg.items() if k != "name"}, grid={})
    assert main([str(path), "--out", str(out), "--quiet"]) == 0
    swept = json.loads((out / "base" / "summary.json").read_text())["seeds"]
    index = read_index(out)
    for k, entry in enumerate(res.summary["seeds"]):
        p = read_progress(res.out / f"seed_{k}" / "progress.csv")
        scored = np.flatnonzero(np.isfinite(p["champion_g"]))
        assert entry["final_champion_g"] == final_value(p, "champion_g") != p["champion_g"][scored[-1]]
        assert entry["final_champion_g_norm"] == final_value(p, "champion_g_norm")
        assert entry["last_champion_g"] == p["champion_g"][scored[-1]]
        assert entry["last_champion_g_norm"] == p["champion_g_norm"][scored[-1]]
        assert {k2: v for k2, v in swept[k].items() if k2 != "seconds"} == {
            k2: v for k2, v in entry.items() if k2 != "seconds"}  # the sweep's summary.json says the same
        assert float(index[k]["final_champion_g"]) == entry["final_champion_g"]
    mean = np.mean([s["final_champion_g"] for s in res.summary["seeds"]])
    assert f"final champion G {mean:.3f}" in printed
    # A summary.json of an older version (final meant the last scored generation) reads with the current meaning.
    old = json.loads((res.out / "summary.json").read_text())
    for entry in old["seeds"]:
        entry["final_champion_g"], entry["final_champion_g_norm"] = entry.pop("last_champion_g"), entry.pop(
            "last_champion_g_norm")
    (res.out / "summary.json").write_text(json.dumps(old))
    assert load_results(res.out).summary["seeds"] == res.summary["seeds"]


def test_a_garbled_summary_json_is_derived_again(tmp_path):
    out = tmp_path / "out"
    path = write_sweep(tmp_path, seeds=1, set={"generations": 2})
    assert cli(str(path), "--out", str(out)).returncode == 0
    good = json.loads((out / "selector-dmcs" / "summary.json").read_text())
    (out / "selector-dmcs" / "summary.json").write_text('{"seeds": [')
    assert load_results(out / "selector-dmcs").summary["seeds"] == good["seeds"]
    proc = cli(str(path), "--out", str(out), "--seeds", "2")  # the new seed's job reads the folder back
    assert proc.returncode == 0, proc.stderr
    assert [s["seed"] for s in json.loads((out / "selector-dmcs" / "summary.json").read_text())["seeds"]] == [0, 1]


def test_sigterm_stops_the_jobs_and_says_what_is_left(tmp_path):
    import signal

    out = tmp_path / "out"
    path = write_sweep(tmp_path, seeds=1, set={"generations": 300, "checkpoint_every": 7})
    proc = subprocess.Popen([sys.executable, "-m", "cceea.sweep", str(path), "--out", str(out), "--quiet", "--jobs",
                             "2"], cwd=ROOT, env=ENV, stderr=subprocess.PIPE, text=True, start_new_session=True)
    progress = out / "selector-uniform" / "seed_0" / "progress.csv"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None and not (
            progress.exists() and len(progress.read_text().splitlines()) > 20):
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep ended before it could be stopped; make it longer"
    os.kill(proc.pid, signal.SIGTERM)
    assert proc.wait(timeout=60) == 143
    assert proc.stderr.read().strip().endswith("rerun the same command to continue")
    left = subprocess.run(["ps", "-o", "pid=,stat=", "-g", str(proc.pid)], capture_output=True, text=True).stdout
    assert not [ln for ln in left.splitlines() if "Z" not in ln.split()[-1]], left  # no job outlives it
    assert {r["status"] for r in read_index(out)} <= {"pending", "done"}
    assert cli(str(path), "--out", str(out)).returncode == 0
    assert {r["status"] for r in read_index(out)} == {"done"}
