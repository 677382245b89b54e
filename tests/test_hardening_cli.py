"""Config, command-line and plan hardening: sizes that cannot fit memory refused in one line before
anything is allocated (run, sweep, plan), plan's progress bar and mean row, a half-made results folder
reused, one number reader, old and new option names given together, did-you-mean, ``cceea --version``,
the name a command was invoked by, one-line bench errors, notes under ``--quiet``; and more bad input
of every kind, one case a test."""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

import pytest
import yaml

from cceea import ConfigError, resolve_config
from cceea.run import main as run_main
from cceea.running.memory import available_memory, check_memory, memory_parts
from tests.configs import TINY

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "runs" / "quick.yaml"


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


def tiny_file(tmp_path: Path, extra: dict | None = None) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump({**TINY, **(extra or {})}))
    return path


# ---------------------------------------------------------------------------------------------- memory


TOO_BIG = [
    (["learner.ga.pop_size=1e9"], "learner.ga.pop_size=1000000000"),
    (["learner.name=pg", "learner.pg.episodes_per_update=1e9"], "learner.pg.episodes_per_update=1000000000"),
    (["domain.rovers=100000", "domain.pois=100000"], "domain.pois=100000"),
    (["domain.steps=1000000000"], "domain.steps=1000000000"),
    (["evaluation.test_worlds=1e10"], "evaluation.test_worlds=10000000000"),
    (["ccea.teams_per_individual=1e9"], "ccea.teams_per_individual=1000000000"),
    (["reward.dmcs.inference=nuts", "reward.dmcs.draws=1e12"], "reward.dmcs.draws=1000000000000"),
]


@pytest.mark.parametrize("overrides, named", TOO_BIG)
def test_a_run_too_big_for_memory_is_one_line_naming_the_key_and_nothing_is_written(tmp_path, capsys, overrides,
                                                                                    named):
    out = tmp_path / "out"
    argv = [str(QUICK), "--out", str(out), "--quiet"] + [a for o in overrides for a in ("--set", o)]
    assert run_main(argv) == 2
    line = one_error_line(capsys)
    assert line.startswith("error: memory: this config needs about ") and named in line and "available" in line
    assert not out.exists()


def test_a_sweep_refuses_each_run_too_big_for_memory_before_any_job(tmp_path, capsys):
    from cceea.sweep.__main__ import main as sweep_main

    sweep = tmp_path / "s.yaml"
    sweep.write_text(yaml.safe_dump({"name": "s", "base": TINY, "grid": {"learner.ga.pop_size": [4, 1e9]}}))
    assert sweep_main([str(sweep), "--dry-run", "--out", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys)
    assert "run pop_size-1000000000.0" in line and "memory:" in line and "learner.ga.pop_size" in line


@pytest.mark.parametrize("argv, named", [
    (["--restarts", "1000000000"], "--restarts=1000000000"),
    (["--iterations", "100000000000"], "--iterations=100000000000"),
    (["--set", "evaluation.test_worlds=1e10"], "evaluation.test_worlds=10000000000"),
])
def test_plan_refuses_sizes_too_big_for_memory_in_one_line(tmp_path, capsys, argv, named):
    from cceea.analysis.planner_reference import main as plan_main

    assert plan_main([str(tiny_file(tmp_path)), *argv]) == 2
    line = one_error_line(capsys)
    assert line.startswith("error: memory: ") and named in line


def _configs_of_runs() -> list[dict]:
    """Every config in runs/ and the base config of every sweep file there (the paper's sizes included)."""
    out = []
    for path in sorted((ROOT / "runs").rglob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        if isinstance(data, dict) and "base" in data:  # a sweep file
            from cceea.sweep import load_sweep

            out += [run.config for run in load_sweep(path).runs]
        elif isinstance(data, dict):
            out.append(resolve_config(path))
    return out


def test_every_config_and_sweep_in_runs_passes_the_memory_check():
    configs = _configs_of_runs()
    assert len(configs) > 10
    for cfg in configs:
        check_memory(cfg)  # the machine's memory
        assert sum(p.nbytes for p in memory_parts(cfg)) < 2**30, cfg["name"]  # and well under a gigabyte


def test_available_memory_is_read_and_a_small_limit_refuses_with_the_largest_part():
    room = available_memory()
    assert isinstance(room, int) and room > 0
    cfg = resolve_config(TINY)
    check_memory(cfg, available=room)
    with pytest.raises(ConfigError, match=r"^memory: this config needs about .* \(genomes .*sized by "
                                          r"learner\.ga\.pop_size=4, domain\.rovers=4"):
        check_memory(cfg, available=1)


@pytest.mark.parametrize("overrides", [
    ["learner.ga.pop_size=1000"],
    ["learner.name=pg", "learner.pg.episodes_per_update=1000"],
    ["evaluation.test_worlds=3000"],
    ["learner.name=cma", "policy.hidden=25"],
    ["domain.steps=1000", "domain.pois=60", "domain.rovers=20"],
])
def test_the_estimate_is_within_a_factor_of_three_of_the_traced_allocations(overrides):
    from cceea.loop.coevolution import Coevolution
    from cceea.loop.workers import Evaluator

    base = ["parallel.backend=serial", "parallel.workers=1", "generations=2"]
    small = Coevolution(resolve_config(QUICK, base), 0)
    with Evaluator("serial") as ev:  # compile first: numba's own allocations are not the config's
        small.warm_up()
        small.step(ev)
    cfg = resolve_config(QUICK, base + overrides)
    estimate = sum(p.nbytes for p in memory_parts(cfg))
    tracemalloc.start()
    try:
        run = Coevolution(cfg, 0)
        with Evaluator("serial") as ev:
            run.step(ev)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak / 3 <= estimate <= 3 * peak, (estimate, peak)


# ---------------------------------------------------------------------------------------------- half-made folder


def _half_made(folder: Path, cfg: dict) -> None:
    """What a start that failed after writing its config leaves: config.yaml and provenance.json only."""
    from cceea.running.provenance import now, write_provenance
    from cceea.running.results import write_config

    folder.mkdir(parents=True)
    write_config(folder, cfg)
    write_provenance(folder, now())


def test_a_folder_a_failed_start_left_is_reused_by_the_same_command(tmp_path, capsys):
    path = tiny_file(tmp_path)
    out = tmp_path / "out"
    _half_made(out, resolve_config(TINY, ["learner.ga.pop_size=6"]))
    assert run_main([str(path), "--out", str(out), "--quiet"]) == 0, capsys.readouterr().err
    assert (out / "seed_0" / "progress.csv").is_file() and (out / "summary.json").is_file()
    assert yaml.safe_load((out / "config.yaml").read_text())["learner"]["ga"]["pop_size"] == 4
    # a folder with results is still kept from a second run
    assert run_main([str(path), "--out", str(out), "--quiet"]) == 2
    assert "already holds a run" in one_error_line(capsys)


def test_the_default_folder_a_failed_start_left_is_reused_not_skipped(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _half_made(tmp_path / "results" / "tiny", resolve_config(TINY))
    assert run_main([str(tiny_file(tmp_path)), "--quiet"]) == 0
    assert (tmp_path / "results" / "tiny" / "seed_0" / "progress.csv").is_file()
    assert not (tmp_path / "results" / "tiny_1").exists()


def test_resume_on_a_folder_a_too_big_start_left_is_one_line_and_a_sane_value_then_reuses_it(tmp_path, capsys):
    out = tmp_path / "out"
    _half_made(out, resolve_config(TINY, ["learner.ga.pop_size=1e9"]))  # what a start before the check left
    assert run_main(["--resume", str(out), "--quiet"]) == 2
    assert "memory:" in one_error_line(capsys)
    assert run_main([str(tiny_file(tmp_path)), "--out", str(out), "--quiet"]) == 0
    assert json.loads((out / "summary.json").read_text())["seeds"][0]["generations"] == TINY["generations"]
    fresh = tmp_path / "fresh"
    _half_made(fresh, resolve_config(TINY))
    assert run_main(["--resume", str(fresh), "--quiet"]) == 0  # nothing to resume: it starts afresh
    assert (fresh / "seed_0" / "progress.csv").is_file()


# ---------------------------------------------------------------------------------------------- plan


def test_plan_shows_a_progress_bar_of_the_worlds_unless_quiet(tmp_path, capsys):
    from cceea.analysis.planner_reference import main as plan_main

    path = tiny_file(tmp_path)
    assert plan_main([str(path), "--seeds", "2"]) == 0
    err = capsys.readouterr().err
    assert "planner" in err and "4/4" in err and "world" in err  # 2 seeds x 2 test worlds
    assert plan_main([str(path), "--seeds", "2", "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "| mean |" in captured.out


def test_plan_mean_row_says_when_normalised_g_is_over_fewer_seeds():
    from cceea.analysis.planner_reference import PlannerScore, _mean_row

    both = [PlannerScore(2.0, 0.5, "a"), PlannerScore(4.0, 0.7, "b")]
    assert _mean_row(both) == "| mean | 3.000 | 0.600 |"
    some = [PlannerScore(2.0, 0.5, "a"), PlannerScore(0.0, None, "b")]
    assert _mean_row(some) == ("| mean | 1.000 | 0.500 (over the 1 of 2 seeds with a G_max; planner G is over "
                               "all) |")


# ---------------------------------------------------------------------------------------------- one number reader


def test_where_reads_numbers_as_set_does(tmp_path):
    from cceea.sweep.folder import parse_assignment, read_sweep_folder, select_runs
    from tests.sweeps import make_sweep

    sweep = read_sweep_folder(make_sweep(tmp_path / "sw"), warn=lambda line: None)
    assert resolve_config(TINY, ["domain.types=2e0"])["domain"]["types"] == 2
    chosen = select_runs(sweep, ["domain.types=2e0"])
    assert {run.values["domain.types"] for run in chosen.runs} == {2}
    assert parse_assignment(sweep, "domain.types=1.0e+0") == ("domain.types", 1)
    with pytest.raises(ValueError, match="domain.types has values 1, 2"):  # true is a bool, not the number 1
        parse_assignment(sweep, "domain.types=true", "--where")


# ---------------------------------------------------------------------------------------------- old and new names


@pytest.mark.parametrize("overrides", [
    ["ccea.pop_size=6", "learner.ga.pop_size=8"],
    ["learner.ga.pop_size=8", "ccea.pop_size=6"],
    ["reward.alpha=2", "reward.dmcs.alpha=3"],
])
def test_an_old_and_a_new_name_of_one_option_on_the_command_line_are_refused(overrides):
    with pytest.raises(ConfigError, match=r"the older name of .* give it two values"):
        resolve_config(TINY, overrides)


def test_the_same_value_under_both_names_and_a_file_with_both_dmcs_spellings():
    assert resolve_config(TINY, ["ccea.pop_size=6", "learner.ga.pop_size=6"])["learner"]["ga"]["pop_size"] == 6
    with pytest.raises(ConfigError, match=r"reward\.alpha \(the older name of reward\.dmcs\.alpha\) is 2"):
        resolve_config({"reward": {"alpha": 2, "dmcs": {"alpha": 3}}})


# ---------------------------------------------------------------------------------------------- wording


#: (--set, what its one line says): did-you-mean for values of another case, and bad
#: dotted keys.
BAD_SETS = [
    ("learner.name=PG", "(did you mean 'pg'?)"),
    ("learner.pg.algorithm=PPO", "(did you mean 'ppo'?)"),
    ("domain.type_assignment=Balanced", "(did you mean 'balanced'?)"),
    ("reward.selector=DMCS", "(did you mean 'dmcs'?)"),
    ("domain..rovers=3", "the key 'domain..rovers' has an empty part"),
    (".generations=3", "has an empty part"),
    ("learner.ga.bogus=1", "allowed here: mutation_rate, mutation_sigma, n_elites, operators, pop_size"),
    ("domain.rovers.x=1", "unknown key 'domain.rovers.x': domain.rovers is a value, not a section"),
]


@pytest.mark.parametrize("override, message", BAD_SETS)
def test_a_bad_set_names_what_is_wrong_and_what_was_meant(override, message):
    with pytest.raises(ConfigError) as info:
        resolve_config(TINY, [override])
    assert message in str(info.value)


def test_the_cceea_command_suggests_a_command_and_has_a_version(capsys):
    from cceea.cli import main
    from cceea.running.results import project_version

    assert main(["runn"]) == 2
    assert "(did you mean 'run'?)" in one_error_line(capsys)
    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"cceea {project_version()}\n"


def test_a_command_called_through_cceea_names_itself_so(tmp_path, capsys):
    from cceea.cli import main
    from cceea.run import build_parser

    assert main(["run", "--bogus"]) == 2
    assert one_error_line(capsys).endswith("(see cceea run --help)")
    assert main(["run", "--help"]) == 0
    assert capsys.readouterr().out.startswith("usage: cceea run ")
    assert main(["sweep", "--jobs", "x", "s.yaml"]) == 2
    assert one_error_line(capsys).endswith("(see cceea sweep --help)")
    assert build_parser().prog == "python -m cceea.run"  # and python -m keeps its own name
    (tmp_path / "sweep.yaml").write_text("source: runs/s.yaml\n")  # a sweep folder given for its file
    assert main(["sweep", str(tmp_path)]) == 2
    assert one_error_line(capsys).endswith(f"rerun its sweep file: cceea sweep runs/s.yaml --out {tmp_path}")


@pytest.mark.parametrize("module, argv", [
    ("cceea.bench.pg", ["--reps", "0"]),
    ("cceea.bench.learners", ["--repeats", "0"]),
])
def test_bench_commands_answer_a_bad_count_with_one_error_line(capsys, module, argv):
    import importlib

    assert importlib.import_module(module).main(argv) == 2
    assert "expected a positive integer, got 0" in one_error_line(capsys)


def test_quiet_keeps_the_notes_about_the_config(tmp_path, capsys):
    out = tmp_path / "out"
    assert run_main([str(tiny_file(tmp_path)), "--out", str(out), "--quiet", "--set", "learner.pg.epochs=7"]) == 0
    err = capsys.readouterr().err
    assert "note: set but not used in this run: learner.pg (learner.name is ga)" in err


# -------------------------------------------------------------------------------------------- more bad input


def test_yaml_merge_keys_are_read_and_explicit_keys_override_them(tmp_path):
    from cceea.running.config import load_yaml

    path = tmp_path / "merge.yaml"
    path.write_text("small: &small {rovers: 4, pois: 4, coupling: 2}\n"
                    "domain:\n  <<: *small\n  pois: 5\n")
    assert load_yaml(path)["domain"] == {"rovers": 4, "pois": 5, "coupling": 2}
    path.write_text("domain:\n  rovers: 4\n  rovers: 5\n")
    with pytest.raises(ConfigError, match="appears twice"):
        load_yaml(path)


def test_counts_on_the_command_line_and_in_selector_options_read_whole_floats(tmp_path, capsys):
    assert resolve_config(TINY, ["reward.dmcs.draws=1e3"])["reward"]["dmcs"]["draws"] == 1000
    out = tmp_path / "out"
    assert run_main([str(tiny_file(tmp_path)), "--out", str(out), "--quiet", "--seeds", "2e0"]) == 0
    assert yaml.safe_load((out / "config.yaml").read_text())["seeds"] == 2
    assert run_main([str(tiny_file(tmp_path)), "--quiet", "--seeds", "1.5"]) == 2
    assert "argument --seeds: expected an integer, got '1.5'" in one_error_line(capsys)


def test_a_sweep_file_reads_whole_float_seeds_and_an_empty_one_is_named(tmp_path, capsys):
    from cceea.sweep.__main__ import main as sweep_main
    from cceea.sweep.spec import load_sweep

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({"name": "s", "base": TINY}).replace("name: s", "name: s\nseeds: 1e1"))
    assert load_sweep(path).seeds == 10
    path.write_text("")
    assert sweep_main([str(path), "--dry-run"]) == 2
    assert "is empty; a sweep needs at least name: and base:" in one_error_line(capsys)


def test_plan_bounds_its_seeds_as_a_run_does(tmp_path, capsys):
    from cceea.analysis.planner_reference import main as plan_main

    assert plan_main([str(tiny_file(tmp_path)), "--seeds", "100000000"]) == 2
    assert "seeds: 100000000 is more than one run trains (at most 100000)" in one_error_line(capsys)


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc, a folder that takes no file")
@pytest.mark.parametrize("json_arg, message", [
    ("", "--json: expected a file name for the figures, got ''"),
    ("/proc/figures.json", "folder '/proc' takes no new file"),
])
def test_bench_refuses_a_json_file_it_could_not_write_before_it_runs(capsys, json_arg, message):
    from cceea.bench.cli import main as bench_main

    assert bench_main(["--json", json_arg, "--sections", "kernels", "--quick"]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and captured.err.startswith("error: ") and message in captured.err
    assert captured.out == ""  # refused before the first benchmark ran, not after


def test_a_name_too_long_for_a_folder_is_refused_as_the_name():
    with pytest.raises(ConfigError, match=r"^name: at most 200 characters \(it names a folder\), got 300"):
        resolve_config(TINY, ["name=" + "a" * 300])


def test_a_seed_beyond_what_the_kernels_take_is_refused_in_one_line():
    last = 2**64 - 1
    assert resolve_config(TINY, [f"seed={last}"])["seed"] == last
    with pytest.raises(ConfigError, match=r"^seed: the last seed, seed \+ seeds - 1 = 18446744073709551616, must "):
        resolve_config(TINY, [f"seed={last}", "seeds=2"])
    with pytest.raises(ConfigError, match=r"^seed: the last seed"):
        resolve_config(TINY, ["seed=1e30"])


def test_an_empty_section_keeps_its_defaults_as_an_empty_value_does(tmp_path):
    from cceea.running.config import load_yaml

    path = tmp_path / "c.yaml"
    path.write_text("domain:\nlearner:\n  ga:\n  name: ga\ngenerations: 3\n")
    cfg = resolve_config(load_yaml(path))
    assert cfg["domain"] == resolve_config()["domain"] and cfg["learner"]["ga"]["pop_size"] == 20
