"""Runs and logs: the compile notice, a closing line that says what its times count, the
progress label, the plain per-generation lines of a batch job, the ``logging:`` section, the MLflow logger
read back through MLflow's own client, and provenance's ``git_dirty`` counting tracked changes only."""

from __future__ import annotations

import copy
import io
import re
import subprocess
import sys

import numpy as np
import pytest

from cceea import ConfigError, resolve_config, train
from cceea.loop.coevolution import Coevolution
from cceea.run import main as run_main
from cceea.running import provenance
from cceea.running.loggers import COMPILING, compile_notice
from cceea.sweep.spec import run_identity
from tests.configs import TINY

LINE = re.compile(r"^seed 0  gen (\d+)/(\d+)  champion G (\S+)( \(\S+ of G_max\))?  mean G \S+  \S+ ms/gen$")


def tiny(**logging) -> dict:
    cfg = copy.deepcopy(TINY)
    cfg["logging"] = logging
    return cfg


def _fresh_kernel():
    """A numba function no cache holds: calling it compiles it."""
    from numba import njit

    @njit(cache=False)
    def add_one(x):
        return x + 1

    return add_one


def test_the_compile_notice_speaks_only_when_numba_compiles():
    out = io.StringIO()
    with compile_notice(out):
        _fresh_kernel()(1)
    lines = out.getvalue().splitlines()
    assert lines[0] == COMPILING and re.fullmatch(r"kernels compiled in \d+ s", lines[1])
    quiet = io.StringIO()
    kernel = _fresh_kernel()
    kernel(1)
    with compile_notice(quiet) as timing:
        kernel(2)  # compiled already: nothing to say
    assert quiet.getvalue() == "" and timing["seconds"] == 0.0


def test_a_first_run_says_it_compiles_and_its_closing_line_says_what_its_times_count(tmp_path, capsys,
                                                                                      monkeypatch):
    warm_up = Coevolution.warm_up

    def compiling_warm_up(self):  # as on a machine whose numba cache is empty
        _fresh_kernel()(1)
        warm_up(self)

    monkeypatch.setattr(Coevolution, "warm_up", compiling_warm_up)
    train(tiny(), out=tmp_path / "run")
    captured = capsys.readouterr()
    assert COMPILING in captured.err.splitlines()
    closing = captured.out.strip().splitlines()[-1]
    assert re.search(r"; \d+\.\d s in the generations \(training and test-world scoring\), \d+\.\d s in all, "
                     r"\d+\.\d s of it compiling kernels; ", closing), closing
    train(tiny(), out=tmp_path / "quiet", progress=False)
    assert COMPILING not in capsys.readouterr().err


def test_a_sweep_says_it_compiles_unless_quiet(tmp_path, capsys, monkeypatch):
    import yaml

    from cceea.sweep.__main__ import main as sweep_main

    warm_up = Coevolution.warm_up

    def compiling_warm_up(self):
        _fresh_kernel()(1)
        warm_up(self)

    monkeypatch.setattr(Coevolution, "warm_up", compiling_warm_up)
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(TINY))
    for quiet, out in ((False, "loud"), (True, "quiet")):
        argv = [str(config), "--grid", "reward.selector=uniform", "--jobs", "1", "--out", str(tmp_path / out)]
        assert sweep_main(argv + (["--quiet"] if quiet else [])) == 0
        assert (f"{COMPILING}\n" in capsys.readouterr().err) is not quiet


def test_without_a_terminal_each_generation_is_one_plain_line_and_the_label_is_the_seed(tmp_path, capsys):
    train(tiny(), out=tmp_path / "run")  # pytest's stderr is not a terminal: progress auto gives lines
    err = capsys.readouterr().err
    assert "\r" not in err and "seed 0 (0)" not in err
    lines = [m for m in map(LINE.match, err.splitlines()) if m]
    assert [int(m[1]) for m in lines] == [1, 2, 3, 4] and all(m[2] == "4" for m in lines)
    assert lines[0][3] != "-"  # generation 0 is scored (eval_every 2): its champion is shown


def test_lines_every_n_generations_keep_the_last_and_none_shows_nothing(tmp_path, capsys):
    cfg = tiny(progress="lines", every=3)
    cfg["generations"] = 7
    train(cfg, out=tmp_path / "every")
    gens = [int(m[1]) for m in map(LINE.match, capsys.readouterr().err.splitlines()) if m]
    assert gens == [3, 6, 7]
    train(tiny(progress="none"), out=tmp_path / "none")
    assert not [line for line in capsys.readouterr().err.splitlines() if line.startswith("seed ")]


def test_a_bar_is_labelled_by_seed_and_position_not_seed_0_0(tmp_path, capsys):
    cfg = tiny(progress="bar")
    cfg["seed"], cfg["seeds"] = 5, 2
    train(cfg, out=tmp_path / "run")
    err = capsys.readouterr().err
    assert "seed 5 (1/2)" in err and "seed 6 (2/2)" in err and "(5)" not in err


@pytest.mark.parametrize("override, named", [
    ("logging.progress=bars", "logging.progress: 'bars' is not one of auto, bar, lines, none (did you mean 'bar'?)"),
    ("logging.every=0", "logging.every: must be >= 1, got 0"),
    ("logging.mlflow=maybe", "logging.mlflow: expected true or false, got 'maybe'"),
    ("logging.mlflow_uri=3", "logging.mlflow_uri: expected a non-empty string or null"),
    ("logging.colour=red", "unknown key 'logging.colour'"),
])
def test_a_bad_logging_key_is_one_line_and_exit_2(tmp_path, capsys, override, named):
    with pytest.raises(ConfigError, match=re.escape(named)):
        resolve_config(TINY, [override])
    assert run_main(["runs/quick.yaml", "--set", override, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and named in err[0]
    assert not (tmp_path / "r").exists()


def test_logging_changes_no_run_identity_and_may_change_on_resume(tmp_path, capsys):
    assert run_identity(resolve_config(TINY)) == run_identity(resolve_config(TINY, ["logging.progress=none",
                                                                                     "logging.every=5"]))
    train(TINY, out=tmp_path / "run", progress=False)
    train(resume=tmp_path / "run", overrides=["generations=6", "logging.progress=lines"])
    assert [int(m[1]) for m in map(LINE.match, capsys.readouterr().err.splitlines()) if m] == [5, 6]


def test_unused_mlflow_settings_are_noted(tmp_path, capsys):
    train(tiny(mlflow_experiment="mine"), out=tmp_path / "run", progress=False, notes=True)
    assert "logging.mlflow_experiment (logging.mlflow is false)" in capsys.readouterr().err


def test_mlflow_logs_every_metric_of_every_generation_to_a_local_store_read_back_by_mlflow(tmp_path):
    pytest.importorskip("mlflow", reason="MLflow is not installed: pip install -e '.[mlflow]' (CI installs it)")
    from mlflow.tracking import MlflowClient

    cfg = tiny(mlflow=True, progress="none")
    cfg["seeds"] = 2
    res = train(cfg, out=tmp_path / "run", progress=False)
    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path / 'run' / 'mlflow.db'}")
    experiment = client.get_experiment_by_name("tiny")
    runs = {r.info.run_name: r for r in client.search_runs([experiment.experiment_id])}
    assert sorted(runs) == ["tiny/seed_0", "tiny/seed_1"]
    for seed in res.seeds:
        run = runs[f"tiny/seed_{seed.seed}"]
        assert run.info.status == "FINISHED" and run.data.params["domain.types"] == "2"
        for name in ("champion_g", "fitness_max", "episodes"):
            history = sorted((m.step, m.value) for m in client.get_metric_history(run.info.run_id, name))
            column = seed.progress[name]
            expected = [(g, float(v)) for g, v in enumerate(column) if np.isfinite(v)]
            assert history == expected, name
    # resumed and extended: the same MLflow run, each generation once
    train(resume=tmp_path / "run", overrides=["generations=6"], progress=False)
    runs = client.search_runs([experiment.experiment_id])
    assert len(runs) == 2
    steps = [m.step for m in client.get_metric_history(runs[0].info.run_id, "fitness_max")]
    assert sorted(steps) == list(range(6))


def test_mlflow_without_the_extra_is_one_line_naming_it(tmp_path, capsys, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_mlflow(name, *args, **kwargs):
        if name == "mlflow" or name.startswith("mlflow."):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_mlflow)
    assert run_main(["runs/quick.yaml", "--set", "logging.mlflow=true", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: logging.mlflow needs MLflow: pip install -e '.[mlflow]'"]


def _git(repo, *args):
    subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True)


def test_git_dirty_counts_tracked_changes_only(tmp_path, monkeypatch):
    _git(tmp_path, "init", "-q")
    (tmp_path / "code.py").write_text("x = 1\n")
    _git(tmp_path, "add", "code.py")
    _git(tmp_path, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "first")
    monkeypatch.setattr(provenance, "_ROOT", tmp_path)

    def dirty() -> bool:
        provenance._static.cache_clear()
        return provenance.collect("2026-01-01T00:00:00+00:00")["git_dirty"]

    try:
        (tmp_path / ".venv").mkdir()
        (tmp_path / ".venv" / "python").write_text("")
        (tmp_path / "curves.png").write_bytes(b"an output of the README's commands")
        assert dirty() is False  # untracked files change no code
        (tmp_path / "code.py").write_text("x = 2\n")
        assert dirty() is True
    finally:
        provenance._static.cache_clear()


def test_auto_progress_is_a_bar_on_a_terminal_or_in_a_notebook_and_lines_elsewhere():
    from cceea.running.callbacks import ProgressBar
    from cceea.running.loggers import ProgressLines, progress_callback

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    NotebookStream = type("OutStream", (io.StringIO,), {"__module__": "ipykernel.iostream"})
    assert isinstance(progress_callback("auto", "seed 0", stream=Terminal()), ProgressBar)
    assert isinstance(progress_callback("auto", "seed 0", stream=NotebookStream()), ProgressBar)
    assert isinstance(progress_callback("auto", "seed 0", stream=io.StringIO()), ProgressLines)
    assert progress_callback("none", "seed 0") is None


def test_the_jobs_of_a_sweep_log_to_their_runs_store_at_once(tmp_path):
    pytest.importorskip("mlflow", reason="MLflow is not installed: pip install -e '.[mlflow]' (CI installs it)")
    import yaml
    from mlflow.tracking import MlflowClient

    from cceea.sweep.__main__ import main as sweep_main

    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(tiny(mlflow=True)))
    out = tmp_path / "sweep"
    assert sweep_main([str(config), "--grid", "reward.selector=uniform", "--seeds", "2", "--jobs", "2", "--quiet",
                       "--out", str(out)]) == 0  # two processes create the run's store together
    client = MlflowClient(tracking_uri=f"sqlite:///{out / 'selector-uniform' / 'mlflow.db'}")
    runs = client.search_runs([client.get_experiment_by_name("selector-uniform").experiment_id])
    assert sorted(r.info.run_name for r in runs) == ["selector-uniform/seed_0", "selector-uniform/seed_1"]
    assert all(r.info.status == "FINISHED" for r in runs)


@pytest.mark.parametrize("argv0, typed", [
    (("run.py",), "python -m cceea.run"),
    (("sweep", "__main__.py"), "python -m cceea.sweep"),
    (("bench", "__main__.py"), "python -m cceea.bench"),
])
def test_provenance_writes_a_module_command_back_as_typed(monkeypatch, argv0, typed):
    # python -m leaves the module's file in argv[0]; the record names the module, as the user typed it
    monkeypatch.setattr(sys, "argv", [str(provenance._ROOT.joinpath(*argv0)), "runs/quick.yaml", "--jobs", "2"])
    assert provenance._command_line() == [*typed.split(), "runs/quick.yaml", "--jobs", "2"]


def test_provenance_keeps_any_other_command_as_it_is(monkeypatch):
    monkeypatch.setattr(sys, "argv", ["/usr/local/bin/cceea", "sweep", "runs/study/sensors.yaml"])
    assert provenance._command_line() == ["/usr/local/bin/cceea", "sweep", "runs/study/sensors.yaml"]


def test_progress_csv_is_rewritten_at_most_every_interval_and_at_checkpoints_and_the_end(tmp_path, monkeypatch):
    from cceea.running import callbacks

    class Run:  # what ProgressCSV reads of a run
        cfg = {"checkpoint_every": 5}
        history: list = []
        generation = 0
        done = False

    def writes_for(every_seconds: float) -> list[int]:
        written: list[int] = []
        monkeypatch.setattr(callbacks, "write_progress", lambda path, rows, lines: written.append(len(rows)))
        run = Run()
        run.history = []
        cb = callbacks.ProgressCSV(every_seconds)
        cb.on_seed_start(run, tmp_path)
        for g in range(12):
            run.history.append({"generation": g})
            run.generation, run.done = g + 1, g == 11
            cb.on_generation({}, run)
        cb.on_seed_end(run)
        return written

    assert writes_for(1e9) == [1, 5, 10, 12]  # the first row, each checkpoint generation, the end
    assert writes_for(0.0) == list(range(1, 13))  # every generation


def test_a_run_stopped_by_an_error_has_every_finished_row_on_file(tmp_path):
    def stop(row, run):
        if row["generation"] == 6:
            raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        train(TINY, overrides=["generations=40", "checkpoint_every=100"], out=tmp_path / "r", progress=False,
              callbacks=[stop])
    rows = (tmp_path / "r" / "seed_0" / "progress.csv").read_text().splitlines()[1:]
    assert [int(r.split(",")[0]) for r in rows] == list(range(7))
