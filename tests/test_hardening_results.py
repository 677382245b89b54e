"""Results surfaces under hostile input: the Python API's callbacks and resume, the summary and plot commands
over damaged result files, run on full or read-only disks, and the flags of run, plot and bench.

Every refusal is one ``error:`` line naming what is wrong and what is allowed, exit status 2, no traceback.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cceea import ConfigError, train
from cceea.running.callbacks import Callback
from tests.configs import TINY
from tests.test_ccea import progress_without_seconds

ROOT = Path(__file__).resolve().parents[1]


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    lines = [line for line in err if line.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in "\n".join(err), err
    return lines[0]


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished two-seed TINY run (copied by tests that damage it)."""
    return train(TINY, overrides=["seeds=2"], out=tmp_path_factory.mktemp("done") / "run", progress=False).out


# ---------------------------------------------------------------------------------------------- the Python API


def test_a_single_callable_is_accepted_as_callbacks(tmp_path):
    seen = []
    train(TINY, out=tmp_path / "r", progress=False, callbacks=lambda row, run: seen.append(row["generation"]))
    assert seen == [0, 1, 2, 3]


def test_a_single_callback_object_is_accepted(tmp_path):
    class Count(Callback):
        n = 0

        def on_generation(self, row, run):
            Count.n += 1

    train(TINY, out=tmp_path / "r", progress=False, callbacks=Count())
    assert Count.n == 4


@pytest.mark.parametrize("bad", [3, "print", {"a": 1}])
def test_callbacks_of_the_wrong_kind_say_what_is_allowed(tmp_path, bad):
    with pytest.raises(TypeError, match="expected a cceea.running.callbacks.Callback, a function .row, run. or a list"):
        train(TINY, out=tmp_path / "r", progress=False, callbacks=bad)
    assert not (tmp_path / "r").exists()  # refused before anything was written


def test_a_callback_that_edits_its_row_changes_no_result(tmp_path):
    def vandal(row, run):
        row["champion_g"] = -1.0
        row["generation"] = 999

    runs = {}
    for name, cbs in (("clean", []), ("edited", [vandal])):
        # two generations, then resumed to four: the resumed progress.csv is rebuilt from the checkpoint
        train(TINY, overrides=["generations=2"], out=tmp_path / name, progress=False, callbacks=cbs)
        runs[name] = train(resume=tmp_path / name, overrides=["generations=4"], progress=False, callbacks=cbs)
    assert progress_without_seconds(runs["edited"].out) == progress_without_seconds(runs["clean"].out)
    summary = json.loads((runs["edited"].out / "summary.json").read_text())
    assert summary["seeds"][0]["final_champion_g"] != -1.0
    assert summary["seeds"][0]["generations"] == 4


def test_train_refuses_a_config_together_with_resume(tmp_path):
    run = train(TINY, overrides=["generations=2"], out=tmp_path / "r", progress=False)
    before = (run.out / "seed_0" / "progress.csv").read_text()
    with pytest.raises(ConfigError, match="give either config or resume, not both"):
        train(TINY, resume=run.out, progress=False)
    assert (run.out / "seed_0" / "progress.csv").read_text() == before


def test_an_old_flat_selector_key_prints_one_note_line_on_the_command_line(tmp_path):
    config = tmp_path / "old.yaml"
    config.write_text("generations: 2\nreward: {shaping: dpp, selector: dmcs, alpha: 2.0, discount: 0.5}\n"
                      "domain: {rovers: 4, pois: 4, types: 2, coupling: 2, world_size: 12, steps: 8}\n"
                      "ccea: {pop_size: 4}\nevaluation: {test_worlds: 2}\n")
    done = subprocess.run([sys.executable, "-m", "cceea.run", str(config), "--out", str(tmp_path / "r"), "--quiet"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    notes = [line for line in done.stderr.splitlines() if line.startswith("note:")]
    assert len(notes) == 1, done.stderr
    assert "reward.alpha is now reward.dmcs.alpha" in notes[0]
    assert "reward.discount is now reward.dmcs.discount" in notes[0]
    assert "alpha: 2.0" in (tmp_path / "r" / "config.yaml").read_text()


# ---------------------------------------------------------------------------------------------- damaged result files


def _edit_line(path: Path, n: int, new: str | None) -> None:
    """Replace line ``n`` (from 1) of a text file, or cut the file after line ``n - 1`` when ``new`` is None."""
    lines = path.read_text().splitlines(keepends=True)
    lines = lines[:n - 1] if new is None else [*lines[:n - 1], new + "\n", *lines[n:]]
    path.write_text("".join(lines))


DAMAGE = {
    "progress text": (lambda d: _edit_line(d / "seed_0/progress.csv", 3, "1,8,80,abc,,0.5,0.5,0.5,,0.01"),
                      "seed_0/progress.csv' line 3: champion_g is 'abc', expected a number or empty"),
    "progress not utf8": (lambda d: (d / "seed_0/progress.csv").write_bytes(
                              (d / "seed_0/progress.csv").read_bytes() + b"4,\xff\n"),
                          "seed_0/progress.csv' line 6: byte 0xff is not UTF-8 text"),
    "progress ragged": (lambda d: _edit_line(d / "seed_1/progress.csv", 4, "2,0.5"),
                        "seed_1/progress.csv' line 4: 2 values, the header has 10"),
    "progress repeated row": (lambda d: _edit_line(d / "seed_0/progress.csv", 3,
                                                   (d / "seed_0/progress.csv").read_text().splitlines()[1]),
                              "seed_0/progress.csv' line 3: generation is '0', expected 1"),
    "progress infinity": (lambda d: _edit_line(d / "seed_0/progress.csv", 2, "0,4,40,inf,,0.5,0.5,0.5,,0.01"),
                          "line 2: champion_g is 'inf', expected a number or empty"),
    "progress header": (lambda d: _edit_line(d / "seed_0/progress.csv", 1, "generation,g"),
                        "seed_0/progress.csv' line 1: the header has no column 'champion_g'"),
    "progress empty": (lambda d: (d / "seed_0/progress.csv").write_text(""),
                       "seed_0/progress.csv': it is empty, expected the header "
                       "generation,episodes,env_steps,champion_g"),
    "summary truncated": (lambda d: (d / "summary.json").write_text((d / "summary.json").read_text()[:25]),
                          "summary.json' line 3: not valid JSON"),
    "summary a list": (lambda d: (d / "summary.json").write_text("[1, 2]\n"),
                       "summary.json': it holds a JSON list, expected an object"),
    "posterior garbled": (lambda d: _edit_line(d / "seed_0/posterior.csv", 5, "1,zz,0,0.5"),
                          "seed_0/posterior.csv' line 5: rover is 'zz', expected a number"),
    "posterior huge index": (lambda d: _edit_line(d / "seed_0/posterior.csv", 5, "99999999999,0,0,0.5"),
                             "seed_0/posterior.csv' line 5: generation is '99999999999', expected a whole number"),
    "target ragged": (lambda d: _edit_line(d / "seed_0/target_posterior.csv", 3, "1,0"),
                      "seed_0/target_posterior.csv' line 3: 2 values, the header has 3"),
    "config generations": (lambda d: (d / "config.yaml").write_text(
                               (d / "config.yaml").read_text().replace("generations: 4", "generations: abc")),
                           "config.yaml' line {line}: generations: expected an integer, got 'abc'"),
}


@pytest.mark.parametrize("damage", DAMAGE)
@pytest.mark.parametrize("command", ["summary", "plot curves", "plot posterior"])
def test_a_damaged_result_file_is_one_line_naming_the_file_and_line(finished, tmp_path, capsys, damage, command):
    import shutil

    from cceea.analysis.plot import main as plot_main
    from cceea.analysis.summary import main as summary_main

    folder = tmp_path / "run"
    shutil.copytree(finished, folder)
    edit, message = DAMAGE[damage]
    edit(folder)
    if command == "plot curves" and "target" in damage:
        pytest.skip("curves do not read target_posterior.csv")
    argv = {"summary": [str(folder)], "plot curves": ["curves", str(folder), "--out", str(tmp_path / "c.png")],
            "plot posterior": ["posterior", str(folder), "--out", str(tmp_path / "p.png")]}[command]
    code = (summary_main if command == "summary" else plot_main)(argv)
    assert code == 2
    if "{line}" in message:  # the saved config's line, below its comments
        message = message.format(line=(folder / "config.yaml").read_text().splitlines().index("generations: abc") + 1)
    line = one_error_line(capsys)
    assert str(folder) in line and message in line, line


# ---------------------------------------------------------------------------------------------- summary of a sweep


def fake_sweep(folder: Path, finals: dict[str, list[float] | None]) -> Path:
    """A sweep folder over ``reward.selector``, one TINY run of two seeds per selector whose champion G is the
    given value at every generation (None: the run has no finished seed)."""
    from cceea import resolve_config
    from cceea.running.results import write_config, write_progress

    for selector, values in finals.items():
        cfg = resolve_config(TINY, ["seeds=2", f"reward.selector={selector}"])
        run = folder / f"reward.selector-{selector}"
        write_config(run, cfg)
        for k, g in enumerate(values or []):
            rows = [{"generation": i, "champion_g": g, "champion_g_norm": g / 10, "g_mean": g, "fitness_mean": g,
                     "fitness_max": g, "stepping_stone_rate": 0.5, "seconds": 0.01} for i in range(4)]
            write_progress(run / f"seed_{k}" / "progress.csv", rows)
    return folder


def sweep_table(capsys, folder: Path, *argv: str) -> dict[str, list[str]]:
    """The markdown rows of ``summary`` by selector: {selector: cells} (cell 8 is the ratio, after the
    fraction of planner); stderr must hold no warning."""
    from cceea.analysis.summary import main as summary_main

    assert summary_main([str(folder), *argv]) == 0
    captured = capsys.readouterr()
    assert "Warning" not in captured.err, captured.err
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in captured.out.splitlines()[2:]]
    return {r[0]: r for r in rows}


def test_a_group_with_no_finished_seed_is_not_called_no_baseline(tmp_path, capsys):
    table = sweep_table(capsys, fake_sweep(tmp_path / "s", {"uniform": [1.0, 2.0], "standard": None}),
                        "--baseline", "reward.selector=uniform")
    assert table["standard"][3:5] == ["no finished seed", ""] and table["standard"][8] == "no finished seed"
    table = sweep_table(capsys, fake_sweep(tmp_path / "t", {"uniform": None, "standard": [1.0, 2.0]}),
                        "--baseline", "reward.selector=uniform")
    assert table["standard"][8] == "the baseline has no finished seed"


def test_a_baseline_of_mean_zero_says_so(tmp_path, capsys):
    table = sweep_table(capsys, fake_sweep(tmp_path / "s", {"uniform": [0.0, 0.0], "standard": [1.0, 2.0]}),
                        "--baseline", "reward.selector=uniform")
    assert table["standard"][8] == "the baseline's mean G is 0"


def test_two_seeds_never_print_an_empty_interval_or_a_warning(tmp_path, capsys):
    # a resample of the baseline's two seeds (0 and 1) can have mean 0: the ratio has no interval, and says why
    table = sweep_table(capsys, fake_sweep(tmp_path / "s", {"uniform": [0.0, 1.0], "standard": [1.0, 1.0 + 2e-16]}),
                        "--baseline", "reward.selector=uniform")
    ratio = table["standard"][8]
    assert "[, ]" not in ratio and ratio == "2.000 [no interval: a resample of the baseline has mean G 0]"


def test_summary_refuses_a_by_key_named_twice(tmp_path, capsys):
    from cceea.analysis.summary import main as summary_main

    folder = fake_sweep(tmp_path / "s", {"uniform": [0.0, 1.0], "standard": [1.0, 2.0]})
    assert summary_main([str(folder), "--by", "reward.selector", "reward.selector"]) == 2
    assert one_error_line(capsys) == ("error: --by reward.selector reward.selector: reward.selector is named twice; "
                                      "name each grid key once")


# ---------------------------------------------------------------------------------------------- flags


def run_cli(*argv: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """``python -m ARGV`` in a fresh process from this checkout."""
    return subprocess.run([sys.executable, "-m", *argv], cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def only_error_line(done: subprocess.CompletedProcess) -> str:
    """The whole stderr of a refused command, which must be one ``error:`` line with exit status 2."""
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    return lines[0]


@pytest.mark.parametrize("name, message", [
    ("x.xyz", "'.xyz' is not an image format matplotlib writes; end it in one of .avif, .eps"),
    ("noext", "it has no file ending; end it in one of"),
    ("file/x.png", "its folder cannot be created, a part of its path is a file"),
])
def test_plot_out_names_a_bad_file_name(finished, tmp_path, capsys, name, message):
    from cceea.analysis.plot import main as plot_main

    (tmp_path / "file").write_text("")
    out = tmp_path / name
    assert plot_main(["curves", str(finished), "--out", str(out)]) == 2
    assert one_error_line(capsys).startswith(f"error: --out {str(out)!r}: {message}")
    assert not out.exists() and not out.with_suffix(".png").exists()


def test_animate_into_a_path_below_a_file_is_one_line_and_no_warning(finished, tmp_path):
    (tmp_path / "file").write_text("")
    out = tmp_path / "file" / "x.gif"
    line = only_error_line(run_cli("cceea.analysis.plot", "animate", str(finished), "--out", str(out)))
    assert line == f"error: --out {str(out)!r}: its folder cannot be created, a part of its path is a file"


def test_best_cost_refuses_a_repeat_count_below_one(capsys):
    from cceea.bench.best_cost import main as best_cost_main

    assert best_cost_main(["--repeats", "-1"]) == 2
    assert one_error_line(capsys) == ("error: argument --repeats: expected a positive integer, got -1 "
                                      "(see python -m cceea.bench.best_cost --help)")
    assert capsys.readouterr().out == ""


def test_run_refuses_an_absurd_seed_count_at_once(tmp_path):
    config = tmp_path / "c.yaml"
    config.write_text(json.dumps(TINY))
    done = run_cli("cceea.run", str(config), "--seeds", "99999999999", "--out", str(tmp_path / "r"), timeout=60)
    assert only_error_line(done) == ("error: seeds: 99999999999 is more than one run trains (at most 100000); split "
                                     "the study into runs with different seed values")
    assert not (tmp_path / "r").exists()


# ---------------------------------------------------------------------------------------------- full, read-only disks


def _in_private_mounts(script: str, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run a shell ``script`` in a private mount namespace: its tmpfs mounts vanish with it, whatever happens."""
    return subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c", script], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


@pytest.fixture(scope="module")
def mounts(tmp_path_factory) -> None:
    """Skip unless this machine lets the tests mount a small tmpfs (root, and unshare allowed)."""
    import shutil

    if shutil.which("unshare") is None:
        pytest.skip("needs unshare(1) to mount a tmpfs in a private mount namespace")
    probe = tmp_path_factory.mktemp("probe")
    done = _in_private_mounts(f"mount -t tmpfs -o size=64k tmpfs {probe} && mount -o remount,ro {probe}", 30)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root and unshare): {done.stderr.strip()[:200]}")


def test_a_full_disk_mid_run_is_one_line_and_the_resume_is_identical(mounts, tmp_path):
    config = tmp_path / "c.yaml"
    config.write_text(json.dumps({**TINY, "generations": 60, "checkpoint_every": 7}))
    disk, copy = tmp_path / "disk", tmp_path / "copy"
    disk.mkdir()
    # 64 KiB holds the config and a few checkpoints of this run, not all sixty generations of them
    done = _in_private_mounts(f"mount -t tmpfs -o size=64k tmpfs {disk} && "
                              f"{sys.executable} -m cceea.run {config} --out {disk}/run --quiet; "
                              f"echo rc=$? >&2; cp -a {disk}/run {copy}")
    err = done.stderr.strip().splitlines()
    assert err[-1] == "rc=2" and len(err) == 2, done.stderr
    assert err[0].startswith(f"error: cannot write '{disk}/run/seed_0/") and "(No space left on device)" in err[0]
    assert err[0].endswith(f"checkpoints kept (seed_0): free space and continue with --resume {disk}/run")
    assert not list(copy.rglob(".*.tmp"))  # no torn temporary left behind
    rows = (copy / "seed_0" / "progress.csv").read_text().splitlines()
    assert 7 < len(rows) - 1 < 60  # it stopped mid-run ...
    assert run_cli("cceea.run", "--resume", str(copy), "--quiet").returncode == 0  # ... and resumes to the end
    whole = run_cli("cceea.run", str(config), "--out", str(tmp_path / "whole"), "--quiet")
    assert whole.returncode == 0, whole.stderr
    assert progress_without_seconds(copy) == progress_without_seconds(tmp_path / "whole")
    assert len(progress_without_seconds(copy)) == 61


def on_read_only_disk(tmp_path: Path, command: str, fill: str = "") -> tuple[Path, subprocess.CompletedProcess]:
    """Run the shell ``command`` (``{disk}`` names the mount) after ``fill`` on a tmpfs remounted read-only."""
    disk = tmp_path / "disk"
    disk.mkdir()
    fill = f"{fill.format(disk=disk)} && " if fill else ""
    return disk, _in_private_mounts(f"mount -t tmpfs tmpfs {disk} && {fill}mount -o remount,ro {disk} && "
                                    f"{sys.executable} -m {command.format(disk=disk)}")


def test_resume_on_a_read_only_file_system_is_one_line(mounts, finished, tmp_path):
    disk, done = on_read_only_disk(tmp_path, "cceea.run --resume {disk}/run --set generations=6 --quiet",
                                   fill=f"cp -a {finished} {{disk}}/run")
    assert only_error_line(done) == (f"error: results folder '{disk}/run' cannot be written (Read-only file system); "
                                     "a run writes its progress and checkpoints there: copy the folder somewhere "
                                     "writable and use the copy")


def test_tensorboard_on_a_read_only_path_is_one_line_before_training(mounts, tmp_path):
    pytest.importorskip("tensorboardX")
    config = tmp_path / "c.yaml"
    config.write_text(json.dumps(TINY))
    disk, done = on_read_only_disk(tmp_path, f"cceea.run {config} --out {tmp_path}/r --quiet "
                                             "--tensorboard {disk}/logs")
    assert only_error_line(done) == (f"error: TensorBoard log folder '{disk}/logs' cannot be written: "
                                     "Read-only file system")
    assert not (tmp_path / "r").exists()  # refused before the results folder was made


def test_a_checkpoint_whose_selector_generation_is_not_a_number_is_one_line(tmp_path, capsys):
    from cceea.run import main as run_main
    from cceea.running.results import CHECKPOINT, read_checkpoint, save_checkpoint

    run = train(TINY, overrides=["generations=2"], out=tmp_path / "r", progress=False)
    path = run.out / "seed_0" / CHECKPOINT
    state, meta = read_checkpoint(path)
    state["selector"]["generation"] = "abc"
    save_checkpoint(path, state, meta)
    assert run_main(["--resume", str(run.out), "--set", "generations=4", "--quiet"]) == 2
    assert one_error_line(capsys) == (f"error: checkpoint {str(path)!r} cannot be used: its selector's generation is "
                                      "'abc', expected a whole number; move the file away to restart that seed from "
                                      "generation 0")


# ------------------------------------------------------------------------------------------------ more bad input


def copy_of(finished: Path, tmp_path: Path) -> Path:
    import shutil

    return Path(shutil.copytree(finished, tmp_path / "run", symlinks=True))


def test_an_empty_config_yaml_is_not_read_as_the_defaults(finished, tmp_path, capsys):
    from cceea.analysis.summary import main as summary_main

    folder = copy_of(finished, tmp_path)
    (folder / "config.yaml").write_text("")
    assert summary_main([str(folder)]) == 2
    assert "config.yaml': it is empty; a results folder's config.yaml holds the run's whole config" in \
        one_error_line(capsys)


def test_a_progress_file_that_is_a_device_is_refused_not_read_forever(finished, tmp_path, capsys):
    from cceea.analysis.summary import main as summary_main

    folder = copy_of(finished, tmp_path)
    (folder / "seed_0" / "progress.csv").unlink()
    (folder / "seed_0" / "progress.csv").symlink_to("/dev/zero")
    assert summary_main([str(folder)]) == 2
    assert "progress.csv': is not a regular file" in one_error_line(capsys)


def test_plot_out_that_is_a_folder_is_one_line(finished, tmp_path, capsys):
    from cceea.analysis.plot import main as plot_main

    (tmp_path / "x.png").mkdir()
    assert plot_main(["curves", str(finished), "--out", str(tmp_path / "x.png")]) == 2
    assert one_error_line(capsys).startswith(f"error: --out {str(tmp_path / 'x.png')!r}: is a folder; give a file name")


def test_resume_removes_the_temporary_files_a_killed_writer_left(finished, tmp_path):
    folder = copy_of(finished, tmp_path)
    stale = folder / "seed_1" / ".checkpoint.npz.k1ll3d.tmp"
    stale.write_bytes(b"half a checkpoint")
    train(resume=folder, overrides=["generations=6"], progress=False)
    assert not stale.exists() and not list(folder.rglob(".*.tmp"))


def test_a_seed_folder_that_is_a_file_is_one_line(finished, tmp_path, capsys):
    import shutil

    from cceea.run import main as run_main

    folder = copy_of(finished, tmp_path)
    shutil.rmtree(folder / "seed_1")
    (folder / "seed_1").write_text("")
    assert run_main(["--resume", str(folder), "--set", "generations=6", "--quiet"]) == 2
    assert one_error_line(capsys) == (f"error: seed folder {str(folder / 'seed_1')!r} is not a folder; move it away "
                                      "to restart that seed")


def test_more_local_workers_than_the_machine_holds_are_refused_before_any_fork(tmp_path):
    from cceea.running.api import WORKERS_PER_CORE

    too_many = WORKERS_PER_CORE * len(os.sched_getaffinity(0)) + 1  # a regression forks only this many
    with pytest.raises(ConfigError, match=f"parallel.workers: {too_many} local workers for"):
        train(TINY, workers=too_many, out=tmp_path / "r", progress=False)
    assert not (tmp_path / "r").exists()


def test_a_huge_value_in_progress_csv_prints_no_numpy_warning(finished, tmp_path, capsys):
    from cceea.analysis.summary import main as summary_main

    folder = copy_of(finished, tmp_path)
    for k in (0, 1):
        path = folder / f"seed_{k}" / "progress.csv"
        lines = path.read_text().splitlines()
        cells = lines[-1].split(",")
        cells[1] = "1.7e308"
        path.write_text("\n".join([*lines[:-1], ",".join(cells)]) + "\n")
    assert summary_main([str(folder)]) == 0
    assert capsys.readouterr().err == ""


def test_a_progress_file_saved_with_a_byte_order_mark_still_reads(finished, tmp_path):
    from cceea.running.results import read_progress

    folder = copy_of(finished, tmp_path)
    path = folder / "seed_0" / "progress.csv"
    before = read_progress(path)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())  # as a spreadsheet saves "CSV UTF-8"
    after = read_progress(path)
    assert all(np.array_equal(before[k], after[k], equal_nan=True) for k in before)


@pytest.mark.parametrize("command", ["summary", "plot"])
def test_a_damaged_run_config_in_a_sweep_folder_is_one_line(tmp_path, capsys, command):
    from cceea.analysis.plot import main as plot_main
    from cceea.analysis.summary import main as summary_main

    folder = fake_sweep(tmp_path / "s", {"uniform": [1.0, 2.0], "standard": [1.0, 2.0]})
    config = folder / "reward.selector-standard" / "config.yaml"
    config.write_text(config.read_text().replace("generations: 4", "generations: abc"))
    argv = [str(folder)] if command == "summary" else ["curves", str(folder), "--out", str(tmp_path / "c.png")]
    assert (summary_main if command == "summary" else plot_main)(argv) == 2
    assert one_error_line(capsys) == (f"error: {str(config)!r} line 4: generations: expected an integer, "
                                      "got 'abc'")


def test_resume_names_the_line_of_a_damaged_config_yaml(finished, tmp_path, capsys):
    from cceea.run import main as run_main

    folder = copy_of(finished, tmp_path)
    (folder / "config.yaml").write_text((folder / "config.yaml").read_text().replace("generations: 4",
                                                                                     "generations: abc"))
    assert run_main(["--resume", str(folder), "--quiet"]) == 2
    line = (folder / "config.yaml").read_text().splitlines().index("generations: abc") + 1  # below the comments
    assert one_error_line(capsys) == (f"error: {str(folder / 'config.yaml')!r} line {line}: generations: expected an "
                                      "integer, got 'abc'")


def test_summary_piped_into_a_reader_that_stops_early_ends_quietly(finished, tmp_path):
    from cceea.analysis.summary import summarize

    summarize(finished)  # its planner.json, copied with it
    folders = []
    for i in range(600):  # more table rows than a pipe buffer holds (a folder given twice is listed once)
        folders.append(str(shutil.copytree(finished, tmp_path / f"run{i}", ignore=shutil.ignore_patterns("*.npz"))))
    summary = subprocess.Popen([sys.executable, "-m", "cceea.summary", *folders], cwd=ROOT, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, env={**os.environ, "PYTHONPATH": str(ROOT)})
    summary.stdout.readline()
    summary.stdout.close()  # as `| head -1` does
    err = summary.stderr.read().decode()
    assert summary.wait(timeout=300) == 0 and err == "", err
