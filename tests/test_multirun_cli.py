"""Multirun from the command line: ``cceea sweep CONFIG --grid KEY=A,B --seeds N`` is the
sweep a file would give, a run config without ``--grid`` gets one line saying how, ``runs/recommended.yaml``'s
header recipes work as written, and the PettingZoo env is a versioned module with ``parallel_env(**kwargs)``."""

from __future__ import annotations

import re
import shlex
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from cceea.run import build_parser as run_parser
from cceea.running.api import check_seeds_satisfiable
from cceea.running.config import resolve_config
from cceea.running.memory import check_memory
from cceea.sweep.__main__ import main as sweep_main
from cceea.sweep.spec import SweepError, grid_sweep, load_sweep, parse_grid
from tests.configs import TINY

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "runs" / "quick.yaml"


def one_error_line(capsys) -> str:
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


def test_grid_on_the_command_line_is_the_sweep_of_the_equivalent_file(tmp_path):
    cli = grid_sweep(QUICK, ["reward.selector=uniform,dmcs", "domain.types=2,3"], ["generations=4"], 2)
    from_file = load_sweep({"name": "quick_by_selector-types", "base": str(QUICK), "seeds": 2,
                            "set": {"generations": 4},
                            "grid": {"reward.selector": ["uniform", "dmcs"], "domain.types": [2, 3]}})
    assert cli.name == from_file.name == "quick_by_selector-types"
    assert [(r.name, r.identity, r.config) for r in cli.runs] == [(r.name, r.identity, r.config)
                                                                   for r in from_file.runs]
    assert [r.name for r in cli.runs] == ["selector-uniform_types-2", "selector-uniform_types-3",
                                          "selector-dmcs_types-2", "selector-dmcs_types-3"]


def test_grid_values_are_read_as_one_yaml_list():
    assert parse_grid(["domain.types=3,9", "reward.dmcs.alpha=[1,1,1],[100,1,1]", "domain.dmax=1e0,2.5"]) == {
        "domain.types": [3, 9], "reward.dmcs.alpha": [[1, 1, 1], [100, 1, 1]], "domain.dmax": [1.0, 2.5]}


def test_a_command_line_sweep_runs_and_its_file_twin_finds_every_job_done(tmp_path, capsys):
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(TINY))
    out = tmp_path / "out"
    assert sweep_main([str(config), "--grid", "reward.selector=uniform,dmcs", "--seeds", "1", "--jobs", "1",
                       "--quiet", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.glob("*/seed_0/progress.csv")) == ["progress.csv"] * 2
    assert sorted(p.parent.parent.name for p in out.glob("*/seed_0/progress.csv")) == ["selector-dmcs",
                                                                                       "selector-uniform"]
    twin = tmp_path / "sweep.yaml"
    twin.write_text(yaml.safe_dump({"name": "tiny_by_selector", "base": str(config), "seeds": 1,
                                    "grid": {"reward.selector": ["uniform", "dmcs"]}}))
    capsys.readouterr()
    assert sweep_main([str(twin), "--dry-run", "--out", str(out)]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == f"2 run(s), 2 job(s), 2 done, 0 to run; results in {out}/"


def test_the_default_folder_is_named_after_the_config_and_the_keys(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs").symlink_to(ROOT / "runs")
    assert sweep_main(["runs/quick.yaml", "--grid", "reward.selector=uniform,dmcs", "--dry-run"]) == 0
    assert capsys.readouterr().out.splitlines()[-1].endswith("results in results/quick_by_selector/")


def test_a_run_config_without_grid_says_how_to_sweep_it(capsys):
    assert sweep_main([str(ROOT / "runs" / "recommended.yaml")]) == 2
    line = one_error_line(capsys)
    assert "is a run config, not a sweep file" in line and "--grid KEY=A,B" in line and "unknown key" not in line


@pytest.mark.parametrize("argv, named", [
    (["--grid", "reward.selector"], "expected KEY=A,B"),
    (["--grid", "reward.selector="], "give one or more comma-separated values"),
    (["--grid", "reward.selector=[uniform"], "the values are not a comma-separated list"),
    (["--grid", "domain.types=2,3", "--grid", "domain.types=4"], "--grid domain.types: given twice"),
    (["--grid", "reward.selector=uniform,uniform"], "the grid gives the same values twice"),
    (["--grid", "domain.typs=2,3"], "unknown key 'domain.typs'"),
    (["--grid", "seeds=1,2"], "'seeds' is the sweep's own field"),
    (["--grid", "domain.types=2,3", "--set", "domain.types=4"], "the sweep's grid varies this key"),
])
def test_bad_grid_input_is_one_line_and_exit_2(capsys, argv, named):
    assert sweep_main([str(QUICK), *argv, "--dry-run"]) == 2
    assert named in one_error_line(capsys)


def test_grid_refuses_a_sweep_file(capsys):
    assert sweep_main([str(ROOT / "runs" / "selectors.yaml"), "--grid", "domain.types=2,3"]) == 2
    assert "is a sweep file" in one_error_line(capsys)
    with pytest.raises(SweepError, match="is a sweep file"):
        grid_sweep(ROOT / "runs" / "selectors.yaml", ["domain.types=2,3"])


def _header_commands(path: Path) -> list[list[str]]:
    """The ``python -m cceea.run ...`` commands of a config's header comment, continuation lines joined."""
    header = "\n".join(line[1:] for line in path.read_text().splitlines() if line.startswith("#"))
    header = header.replace("\\\n", " ")
    return [shlex.split(line.strip()) for line in header.splitlines() if line.strip().startswith("python -m cceea.run")]


def test_the_recommended_configs_header_recipes_work_as_written():
    commands = _header_commands(ROOT / "runs" / "recommended.yaml")
    assert len(commands) >= 2
    for argv in commands:
        args = run_parser().parse_args(argv[3:])  # a recipe argparse refuses exits 2 here
        cfg = resolve_config(ROOT / args.config, args.overrides)
        check_memory(cfg)
        check_seeds_satisfiable(cfg, list(range(cfg["seeds"])))
    nine = resolve_config(ROOT / "runs" / "recommended.yaml", run_parser().parse_args(commands[-1][3:]).overrides)
    assert (nine["domain"]["types"], nine["domain"]["rovers"], nine["domain"]["pois"]) == (9, 27, 16)
    assert nine["domain"]["type_distribution"] == "uniform"


# ---------------------------------------------------------------------------------------------- the env


def _v0():
    """The versioned env module (its tests skip without the pettingzoo extra)."""
    pytest.importorskip("pettingzoo", reason="the env needs the pettingzoo extra: pip install -e '.[pettingzoo]'")
    from domains.rover import heterogeneous_rovers_v0

    return heterogeneous_rovers_v0


def test_the_env_is_a_versioned_module_named_as_its_metadata():
    heterogeneous_rovers_v0 = _v0()
    env = heterogeneous_rovers_v0.parallel_env()
    assert env.metadata["name"] == heterogeneous_rovers_v0.__name__.rsplit(".", 1)[1]


def test_parallel_env_keywords_give_the_env_of_the_world_they_name():
    heterogeneous_rovers_v0 = _v0()
    from domains.rover.pettingzoo import RoverParallelEnv
    from domains.rover.world import WorldSpec

    kwargs = {"n_rovers": 6, "n_pois": 8, "n_types": 2, "coupling": 2, "steps": 12}
    env = heterogeneous_rovers_v0.parallel_env(**kwargs, reward="dpp", type_seed=3)
    twin = RoverParallelEnv(WorldSpec(**kwargs), reward="dpp", type_seed=3)
    assert env.spec == twin.spec and env.reward == "dpp" and list(env.rover_types) == list(twin.rover_types)
    a, _ = env.reset(seed=5)
    b, _ = twin.reset(seed=5)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    actions = {agent: np.full(2, 0.7) for agent in env.agents}
    assert env.step(actions)[1] == twin.step(actions)[1]


def test_parallel_env_and_env_pass_pettingzoos_api_tests():
    heterogeneous_rovers_v0 = _v0()
    from pettingzoo.test import api_test, parallel_api_test

    parallel_api_test(heterogeneous_rovers_v0.parallel_env(n_rovers=4, n_pois=4, n_types=2, coupling=2, steps=6),
                      num_cycles=10)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # api_test warns about optional features (no render in None mode)
        api_test(heterogeneous_rovers_v0.env(n_rovers=4, n_pois=4, n_types=2, coupling=2, steps=6), num_cycles=10)


@pytest.mark.parametrize("kwargs, named", [
    ({"rovers": 6}, "unknown keyword 'rovers'; allowed: the world's world_size, n_rovers"),
    ({"n_rovers": 6, "spec": "x"}, "give spec= or the world's keywords (n_rovers), not both"),
])
def test_parallel_env_refuses_bad_keywords_in_one_line(kwargs, named):
    heterogeneous_rovers_v0 = _v0()
    with pytest.raises(ValueError, match=re.escape(named)):
        heterogeneous_rovers_v0.parallel_env(**kwargs)


def test_the_guide_runs_pettingzoos_parallel_loop_on_the_versioned_module():
    _v0()
    page = ROOT / "docs" / "guide" / "pettingzoo.md"
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)
    loop = [b for b in blocks if "heterogeneous_rovers_v0.parallel_env(" in b]
    assert len(loop) == 1 and "while env.agents:" in loop[0]
    namespace: dict = {}
    exec(compile(loop[0], "docs/guide/pettingzoo.md", "exec"), namespace)  # test_readme.py runs it too, in a module
    assert namespace["env"].agents == [] and namespace["frame"].shape == (400, 400, 3)
