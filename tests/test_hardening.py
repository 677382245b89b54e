"""Checkpoints that know their run, results folders that stay whole, and bad input (config files, --set, the
Python API, selectors, the env, the world spec) refused in one line that names it.

The fault tests that start real processes (two runs on one folder, killed runs) are in tests/test_faults.py.
"""

from __future__ import annotations

import os
import pickle
import stat
from pathlib import Path

import numpy as np
import pytest

from cceea import ConfigError, resolve_config, train
from cceea.loop.coevolution import Coevolution
from cceea.run import main
from cceea.running.results import (
    CHECKPOINT,
    CheckpointError,
    checkpoint_meta,
    read_checkpoint,
    save_checkpoint,
    write_atomic,
)
from cfselectors import make_selector
from domains.rover import InputError, global_reward
from domains.rover.world import World, WorldSpec
from tests.configs import TINY

ROOT = Path(__file__).resolve().parents[1]



def write_yaml(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    lines = [line for line in err if line.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in "\n".join(err), err
    return lines[0]


def progress_lines(folder: Path, k: int = 0) -> list[str]:
    return [line.rsplit(",", 1)[0] for line in (folder / f"seed_{k}/progress.csv").read_text().splitlines()]


# ------------------------------------------------------------------ checkpoints: format, and refusing another run's


def test_checkpoint_is_npz_with_json_and_round_trips_every_value(tmp_path):
    run = train(TINY, out=tmp_path / "r", progress=False)
    path = run.out / "seed_0" / CHECKPOINT
    with np.load(path, allow_pickle=False) as z:  # no pickle anywhere inside
        assert "__meta__" in z.files
    state, meta = read_checkpoint(path)
    rebuilt = Coevolution.from_state(run.config, state)
    assert meta["config"] == run.config and meta["seed"] == 0
    assert meta["derived"] == checkpoint_meta(rebuilt)["derived"]
    assert meta["derived"]["rover_types"] == [0, 1, 0, 1] and len(meta["derived"]["test_worlds"]) == 64
    # a save/load cycle of the rebuilt run gives the same state, value for value and dtype for dtype
    again = tmp_path / "again.npz"
    save_checkpoint(again, rebuilt.state_dict(), meta)
    state2, _ = read_checkpoint(again)
    for key in ("seed", "generation", "history"):
        assert state2[key] == state[key]
    for a, b in [(state["learner"]["populations"], state2["learner"]["populations"]), (state["best"], state2["best"]),
                 (state["selector"]["evidence"], state2["selector"]["evidence"])]:
        assert a.dtype == b.dtype and np.array_equal(a, b)
    assert all(np.array_equal(a, b) for a, b in zip(state["posteriors"], state2["posteriors"], strict=True))


def test_resume_refuses_a_checkpoint_of_another_run_naming_the_key(tmp_path, capsys):
    a = train(TINY, overrides=["generations=2"], out=tmp_path / "a", progress=False)
    b = train(TINY, overrides=["generations=2", "learner.ga.mutation_rate=0.3"], out=tmp_path / "b", progress=False)
    (a.out / "seed_0" / CHECKPOINT).write_bytes((b.out / "seed_0" / CHECKPOINT).read_bytes())
    before = progress_lines(a.out)
    assert main(["--resume", str(a.out), "--set", "generations=4", "--quiet"]) == 2
    line = one_error_line(capsys)
    assert "belongs to another run" in line and "learner.ga.mutation_rate is 0.3 there, 0.2 in this run" in line
    assert progress_lines(a.out) == before  # nothing trained

    six = train(TINY, overrides=["generations=2", "domain.rovers=6"], out=tmp_path / "six", progress=False)
    (a.out / "seed_0" / CHECKPOINT).write_bytes((six.out / "seed_0" / CHECKPOINT).read_bytes())
    assert main(["--resume", str(a.out), "--quiet"]) == 2
    assert "domain.rovers is 6 there, 4 in this run" in one_error_line(capsys)


def test_resume_refuses_an_edited_config_yaml(tmp_path, capsys):
    a = train(TINY, overrides=["generations=2"], out=tmp_path / "a", progress=False)
    cfg = a.out / "config.yaml"
    cfg.write_text(cfg.read_text().replace("mutation_rate: 0.2", "mutation_rate: 0.25"))
    assert main(["--resume", str(a.out), "--quiet"]) == 2
    assert "learner.ga.mutation_rate is 0.2 there, 0.25 in this run" in one_error_line(capsys)


def test_resume_refuses_a_checkpoint_of_another_version(tmp_path, monkeypatch):
    a = train(TINY, overrides=["generations=2"], out=tmp_path / "a", progress=False)
    monkeypatch.setattr("cceea.running.api.project_version", lambda: "9.9.9")
    with pytest.raises(CheckpointError, match="version is .* there, '9.9.9' here"):
        train(resume=a.out, overrides=["generations=4"], progress=False)


def test_resume_refuses_different_derived_facts(tmp_path):
    a = train(TINY, overrides=["generations=2"], out=tmp_path / "a", progress=False)
    path = a.out / "seed_0" / CHECKPOINT
    state, meta = read_checkpoint(path)
    meta["derived"]["test_worlds"] = "0" * 64  # what a change of the world sampler would give
    save_checkpoint(path, state, meta)
    with pytest.raises(CheckpointError, match="test_worlds is '0000"):
        train(resume=a.out, overrides=["generations=4"], progress=False)


def _real_checkpoint(tmp_path: Path) -> bytes:
    run = train(TINY, overrides=["generations=2"], out=tmp_path / "src", progress=False)
    return (run.out / "seed_0" / CHECKPOINT).read_bytes()


@pytest.mark.parametrize("damage", ["garbage", "truncated", "empty", "foreign_npz", "json_not_state", "npy"])
def test_a_corrupt_checkpoint_is_one_line_and_nothing_resumes(tmp_path, capsys, damage):
    good = _real_checkpoint(tmp_path)
    run = train(TINY, overrides=["generations=2", "seeds=2"], out=tmp_path / "r", progress=False)
    bad = run.out / "seed_1" / CHECKPOINT
    if damage == "garbage":
        bad.write_bytes(os.urandom(3000))
    elif damage == "truncated":
        bad.write_bytes(good[: len(good) // 2])
    elif damage == "empty":
        bad.write_bytes(b"")
    elif damage == "foreign_npz":
        np.savez(bad, x=np.arange(3))  # the name ends in .npz already, so numpy writes exactly there
    elif damage == "json_not_state":
        doc = b'{"format": "cceea-checkpoint", "format_version": 1, "state": [1, 2]}'
        np.savez(bad, __meta__=np.frombuffer(doc, dtype=np.uint8))
    else:
        with open(bad, "wb") as f:
            np.save(f, np.arange(4))
    before = progress_lines(run.out, 0)
    assert main(["--resume", str(run.out), "--set", "generations=4", "--quiet"]) == 2
    line = one_error_line(capsys)
    assert f"checkpoint {str(bad)!r} cannot be used" in line
    assert progress_lines(run.out, 0) == before  # seed 0 did not resume either: never a half-resumed run


def test_a_legacy_pickle_checkpoint_still_resumes_bit_identically_with_a_warning(tmp_path, capsys):
    full = train(TINY, out=tmp_path / "full", progress=False)
    # 3 generations: the last one is scored anyway, as it is in the 4-generation run (eval_every 2)
    part = train(TINY, overrides=["generations=3"], out=tmp_path / "part", progress=False)
    npz = part.out / "seed_0" / CHECKPOINT
    state, _ = read_checkpoint(npz)
    (part.out / "seed_0" / "checkpoint.pkl").write_bytes(pickle.dumps(state))
    npz.unlink()
    train(resume=part.out, overrides=["generations=4"], progress=False)
    assert "older pickle checkpoint" in capsys.readouterr().err
    assert progress_lines(part.out) == progress_lines(full.out)
    assert (part.out / "seed_0" / CHECKPOINT).is_file()  # later checkpoints are npz


def test_a_foreign_pickle_is_refused_in_one_line(tmp_path, capsys):
    run = train(TINY, overrides=["generations=2"], out=tmp_path / "r", progress=False)
    (run.out / "seed_0" / CHECKPOINT).unlink()
    (run.out / "seed_0" / "checkpoint.pkl").write_bytes(pickle.dumps(["not", "a", "checkpoint"]))
    assert main(["--resume", str(run.out), "--quiet"]) == 2
    assert "holds a list, not a cceea checkpoint" in one_error_line(capsys)


def test_a_paper_size_checkpoint_round_trips_intact(tmp_path):
    # The format at the paper's size (18 rovers, 80 individuals, 154 weights); its speed is the benchmark's.
    rng = np.random.default_rng(0)
    state = {"seed": 0, "generation": 3, "populations": rng.normal(size=(18, 80, 154)),
             "best": rng.normal(size=(18, 154)), "history": [{"generation": g, "champion_g": 0.1 * g}
                                                              for g in range(3)],
             "posteriors": [rng.random((18, 3)) for _ in range(3)], "selector": None}
    save_checkpoint(tmp_path / "c.npz", state, None)
    back, meta = read_checkpoint(tmp_path / "c.npz")
    assert meta is None and np.array_equal(back["populations"], state["populations"])
    assert back["history"] == state["history"]


# ------------------------------------------------------------------------- resuming: no shrinking, file permissions


def test_resume_refuses_to_shrink_generations_or_seeds(tmp_path, capsys):
    run = train(TINY, overrides=["seeds=2"], out=tmp_path / "r", progress=False)
    assert main(["--resume", str(run.out), "--set", "generations=2", "--quiet"]) == 2
    assert "generations 2 is below the run's 4" in one_error_line(capsys)
    assert main(["--resume", str(run.out), "--seeds", "1", "--quiet"]) == 2
    assert "seeds 1 is below the run's 2" in one_error_line(capsys)
    assert "generations: 4" in (run.out / "config.yaml").read_text()


def test_result_files_honour_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        run = train(TINY, overrides=["generations=2"], out=tmp_path / "r", progress=False)
        write_atomic(tmp_path / "x.txt", "x")
    finally:
        os.umask(old)
    for p in [run.out / "config.yaml", run.out / "summary.json", run.out / "seed_0/progress.csv",
              run.out / "seed_0" / CHECKPOINT, tmp_path / "x.txt"]:
        assert stat.S_IMODE(p.stat().st_mode) == 0o644, p


# ------------------------------------------------------------------------------------- config files and --out paths


def test_a_config_that_is_not_utf8_is_one_line(tmp_path, capsys):
    p = tmp_path / "latin1.yaml"
    p.write_bytes("name: caf\xe9\n".encode("latin-1"))
    assert main([str(p), "--quiet"]) == 2
    assert "is not UTF-8 text" in one_error_line(capsys)


@pytest.mark.parametrize("text,key", [("generations: 3\ngenerations: 4\n", "generations"),
                                      ("domain:\n  rovers: 4\ndomain:\n  pois: 3\n", "domain"),
                                      ("domain:\n  rovers: 4\n  rovers: 5\n", "rovers")])
def test_a_repeated_yaml_key_is_refused(tmp_path, capsys, text, key):
    assert main([str(write_yaml(tmp_path, text)), "--quiet"]) == 2
    line = one_error_line(capsys)
    assert f"key {key!r} appears twice" in line and "at line" in line


def test_out_that_is_a_file_or_below_one_or_uncreatable_is_one_line(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    cfg = write_yaml(tmp_path, "generations: 1\n")
    for out, what in [(f, "is a file, not a folder"), (f / "sub", "a part of its path is a file"),
                      (Path("/proc/cceea_cannot_exist"), "cannot be created")]:
        assert main([str(cfg), "--out", str(out), "--quiet"]) == 2
        assert what in one_error_line(capsys)


@pytest.mark.parametrize("value", ["{dirichlet: abc}", "{dirichlet: [1, abc]}", "{dirichlet: {a: 1}}",
                                   "[0.5, abc]", "true", "[true, false]"])
def test_bad_type_distribution_values_are_one_line(tmp_path, capsys, value):
    cfg = write_yaml(tmp_path, "generations: 1\n")
    assert main([str(cfg), "--set", f"domain.type_distribution={value}", "--quiet", "--out",
                 str(tmp_path / "o")]) == 2
    assert "domain.type_distribution" in one_error_line(capsys)


@pytest.mark.parametrize("name", ["..", ".", "a/b", "a b", "", "x\\y", "../up", "é"])
def test_a_run_name_is_one_safe_path_component(tmp_path, name):
    with pytest.raises(ConfigError, match="name: expected one folder name"):
        resolve_config({"name": name})
    assert resolve_config({"name": "paper.fig-4_a"})["name"] == "paper.fig-4_a"


def test_set_null_restores_the_default_on_the_command_line(tmp_path):
    cfg = write_yaml(tmp_path, "generations: 1\ndomain:\n  rovers: 6\nreward:\n  dmcs:\n    alpha: 2.0\n")
    assert main([str(cfg), "--set", "domain.rovers=null", "--set", "reward.dmcs.alpha=null", "--quiet",
                 "--out", str(tmp_path / "o")]) == 0
    saved = resolve_config(tmp_path / "o" / "config.yaml")
    assert saved["domain"]["rovers"] == 10 and saved["reward"]["dmcs"]["alpha"] == 1.0


def test_exponent_numbers_read_as_numbers(tmp_path):
    cfg = resolve_config(write_yaml(tmp_path, "generations: 1e2\nlearner:\n  ga:\n    mutation_sigma: 1.0e-1\n"
                                              "domain:\n  world_size: 3E1\n"), ["checkpoint_every=5e0"])
    assert cfg["generations"] == 100 and cfg["learner"]["ga"]["mutation_sigma"] == 0.1
    assert cfg["domain"]["world_size"] == 30.0 and cfg["checkpoint_every"] == 5


# -------------------------------------------------------------------------- satisfiability and meaningless settings


def test_every_seed_is_checked_for_satisfiability_before_the_first_trains(tmp_path):
    # seed 3 of this config can meet its POIs, seed 4 cannot (3 uniformly typed rovers, q without type 2)
    over = {"seed": 3, "seeds": 2, "generations": 1,
            "domain": {"rovers": 3, "types": 3, "coupling": 3, "type_assignment": "uniform",
                       "type_distribution": [0.5, 0.5, 0.0]}}
    with pytest.raises(ConfigError, match=r"seed 4 \(seed index 1\): domain.coupling: POIs need 3 rovers"):
        train(over, out=tmp_path / "r", progress=False)
    assert not (tmp_path / "r" / "seed_0" / "progress.csv").exists()


def test_the_cheap_satisfiability_draw_is_the_runs_own():
    from cceea.running.api import check_seeds_satisfiable

    cfg = resolve_config({**TINY, "domain": {**TINY["domain"], "type_assignment": "uniform",
                                             "type_distribution": {"dirichlet": 0.5}}})
    for seed in range(5):
        run = Coevolution(cfg, seed)
        check_seeds_satisfiable(cfg, [seed])  # the same draw: if it differed, the checks would disagree
        from cceea.loop.streams import Stream, generator
        from domains.rover.world import assign_types, resolve_type_distribution

        rng = generator(seed, Stream.TYPES)
        assert np.array_equal(assign_types(run.spec, rng), run.rover_types)
        assert np.array_equal(resolve_type_distribution(run.spec, rng), run.q)


@pytest.mark.parametrize("over,match", [
    ({"domain": {"types": 5, "rovers": 3, "coupling": 2}}, "domain.types: 5 types but 3 rovers"),
    ({"learner": {"ga": {"tournament_size": 41, "pop_size": 20}}}, "learner.ga.tournament_size: 41 exceeds the 40"),
    ({"domain": {"poi_radius": [0, 0]}}, "domain.poi_radius: .*unobservable"),
    ({"domain": {"poi_radius": [0.2, 0.9]}}, "domain.poi_radius: .*unobservable"),
    ({"domain": {"poi_value": [0, 0]}}, "domain.poi_value: .*worth 0"),
])
def test_meaningless_settings_are_refused(over, match):
    with pytest.raises(ConfigError, match=match):
        resolve_config(over)


def test_champion_g_norm_is_empty_when_g_max_is_zero():
    world = World(rover_types=np.array([0, 0]), start=np.full((2, 2), 5.0), poi_xy=np.array([[5.0, 5.0]]),
                  poi_value=np.array([3.0]), poi_radius=np.array([4.0]), poi_need=np.array([[0, 2]]),
                  world_size=10.0, steps=3, dmax=1.0)  # needs two type-1 rovers; the team has none
    from domains.rover import RoverDomain, WorldSpec
    from tests.reference import genome_length

    domain = RoverDomain(WorldSpec(world_size=10.0, n_rovers=2, n_types=2, coupling=2, steps=3,
                                   type_assignment="uniform"), hidden=3)
    g, norm = domain.score(np.zeros((2, genome_length(2, 3))), [world])
    assert g == 0.0 and norm is None


# ----------------------------------------------- arguments of the Python API, selectors, the env and the world spec


@pytest.mark.parametrize("kwargs,match", [
    ({"seeds": 2.7}, "seeds: expected an integer >= 1, got 2.7"),
    ({"seeds": True}, "seeds: expected an integer >= 1"),
    ({"workers": 1.9}, "workers: expected an integer >= 1, got 1.9"),
    ({"workers": 0}, "workers: expected an integer >= 1"),
    ({"only_seeds": [0.5]}, "only_seeds"),
    ({"only_seeds": [0, 0]}, "only_seeds .* repeated"),
    ({"only_seeds": 0}, "only_seeds: expected a list"),
    ({"overrides": "generations=3"}, "overrides: expected a list"),
    ({"out": 3}, "out: expected a folder path"),
    ({"resume": 3}, "resume: expected a folder path"),
])
def test_train_names_a_bad_argument(tmp_path, kwargs, match):
    with pytest.raises(ConfigError, match=match):
        if "resume" in kwargs:  # a resumed run keeps its saved config: no config with it
            train(**kwargs, progress=False)
        else:
            train(TINY, **{"out": tmp_path / "o"} | kwargs, progress=False)


@pytest.mark.parametrize("config", [5, ["a"], b"x: 1"])
def test_train_names_a_config_that_is_not_a_mapping_or_path(config):
    with pytest.raises(ConfigError, match="config: expected a mapping, a YAML file path or None"):
        train(config, progress=False)


@pytest.mark.parametrize("name", ["dmcs", "uniform", "oracle"])
def test_selector_draws_name_a_missing_generator(name):
    sel = make_selector(name, [0, 1, 0], 2)
    sel.begin_generation(np.ones((2, 2), dtype=np.int64))
    with pytest.raises(TypeError, match="rng must be a numpy.random.Generator"):
        sel.sample(0, 2, None)
    with pytest.raises(TypeError, match="rng must be a numpy.random.Generator"):
        sel.snapshot().sample_team(2, None)
    with pytest.raises(TypeError, match="rover must be an integer, got 0.5"):
        sel.sample(0.5, 2, np.random.default_rng(0))
    with pytest.raises(TypeError, match="n must be an integer, got 2.0"):
        sel.sample(0, 2.0, np.random.default_rng(0))


def test_selector_state_and_feedback_name_their_argument(tmp_path):
    sel = make_selector("dmcs", [0, 1, 0], 2)
    with pytest.raises(TypeError, match="load_state_dict: expected the mapping state_dict"):
        sel.load_state_dict(None)
    with pytest.raises(ValueError, match="update: successes must be a numeric array"):
        sel.update("a", "b")
    with pytest.raises(ValueError, match="update: trials must be a numeric array"):
        sel.update(np.zeros((3, 2)), [[1, "x"]] * 3)
    with pytest.raises(IsADirectoryError, match="save_posterior: path .* is a directory"):
        sel.save_posterior(tmp_path)
    assert not (tmp_path.parent / f"{tmp_path.name}.npy").exists()
    with pytest.raises(FileNotFoundError, match="save_posterior: the folder"):
        sel.save_posterior(tmp_path / "missing" / "p.npy")
    with pytest.raises(ValueError, match="begin_generation: poi_need must be a"):
        sel.begin_generation("x")


@pytest.mark.parametrize("kwargs,match", [({"seed": -1}, "reset: seed must be None or a non-negative integer"),
                                          ({"seed": 1.5}, "reset: seed must be"), ({"seed": "a"}, "reset: seed"),
                                          ({"seed": True}, "reset: seed"),
                                          ({"options": "x"}, "reset: options must be None or a mapping")])
def test_env_reset_names_its_argument(kwargs, match):
    from domains.rover.pettingzoo import RoverParallelEnv

    env = RoverParallelEnv(WorldSpec(n_rovers=3, n_pois=3, n_types=1, coupling=1, steps=4))
    with pytest.raises(InputError, match=match):
        env.reset(**kwargs)
    env.reset(seed=np.int64(3), options={"unused": 1})  # numpy ints are seeds; unknown options are ignored


@pytest.mark.parametrize("kwargs,match", [({"world_size": "30"}, "world_size: expected a positive number"),
                                          ({"dmax": None}, "dmax: expected a positive number"),
                                          ({"poi_value": "ab"}, "poi_value: expected"),
                                          ({"poi_radius": (1, "5")}, "poi_radius: expected"),
                                          ({"n_rovers": 2.0}, "n_rovers: expected an integer")])
def test_world_spec_names_a_bad_field(kwargs, match):
    with pytest.raises(InputError, match=match):
        WorldSpec(**kwargs)


def test_complex_or_boolean_arrays_are_refused_not_truncated():
    xy = np.zeros((2, 2, 2)) + 1j
    args = (np.array([0, 0]), np.array([[1.0, 1.0]]), np.array([1.0]), np.array([3.0]), np.array([[2]]))
    with pytest.raises(InputError, match="xy: expected real numbers, got an array of dtype complex128"):
        global_reward(xy, *args)
    with pytest.raises(InputError, match="types: expected integers, got dtype bool"):
        global_reward(np.zeros((2, 2, 2)), np.array([True, False]), *args[1:])


# ---------------------------------------------------------------------------------------------------- hostile paths


def test_hostile_paths_are_one_line(tmp_path, capsys):
    cfg = write_yaml(tmp_path, "generations: 1\n")
    assert main([str(tmp_path), "--quiet"]) == 2
    assert "is a folder; give a YAML file" in one_error_line(capsys)
    assert main([str(cfg), "--tensorboard", "", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "--tensorboard '': expected a folder" in one_error_line(capsys)
    assert main([str(cfg), "--set", "=5", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "the key before '=' is empty" in one_error_line(capsys)
    run = train(TINY, overrides=["generations=2"], out=tmp_path / "r", progress=False)
    (run.out / "seed_0" / CHECKPOINT).unlink()
    (run.out / "seed_0" / CHECKPOINT).mkdir()
    assert main(["--resume", str(run.out), "--quiet"]) == 2
    assert "it is not a file" in one_error_line(capsys)
