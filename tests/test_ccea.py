"""The CCEA engine, the CLI and the results folder: determinism, resume, bad input, and learning."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cceea import ConfigError, load_results, resolve_config, train
from cceea.loop.coevolution import Coevolution
from cceea.loop.operators import mutate, select_survivors, select_survivors_deap
from cceea.loop.workers import Evaluator, WorkerCrashed
from cceea.run import main
from domains.rover import difference_reward, rollout

ROOT = Path(__file__).resolve().parents[1]

SMALL = {
    "name": "small",
    "generations": 6,
    "checkpoint_every": 2,
    "domain": {"rovers": 6, "pois": 6, "types": 2, "coupling": 2, "world_size": 15, "steps": 12},
    "learner": {"ga": {"pop_size": 6}},
    "evaluation": {"eval_every": 2, "test_worlds": 3},
    "reward": {"shaping": "dpp", "selector": "dmcs"},
}


def progress_without_seconds(folder: Path, k: int = 0) -> list[str]:
    lines = (folder / f"seed_{k}" / "progress.csv").read_text().splitlines()
    return [line.rsplit(",", 1)[0] for line in lines]


def test_one_and_two_workers_give_identical_results(tmp_path):
    serial = train(SMALL, out=tmp_path / "serial", progress=False)
    pooled = train(SMALL, out=tmp_path / "pool", workers=2, progress=False)
    assert pooled.config["parallel"]["backend"] == "multiprocess"
    a, b = progress_without_seconds(serial.out), progress_without_seconds(pooled.out)
    assert a == b and len(a) == SMALL["generations"] + 1
    assert (serial.out / "seed_0/posterior.csv").read_text() == (pooled.out / "seed_0/posterior.csv").read_text()
    # Learning signal exists: some rover evaluations received stepping stones.
    assert np.nanmax(serial.seeds[0].progress["stepping_stone_rate"]) > 0


@pytest.mark.parametrize("shaping,selector,operators", [
    ("global", None, None), ("difference", None, None), ("dpp", "uniform", None), ("dpp", "standard", None),
    ("dpp", "oracle", None), ("dpp", "dmcs", "deap"),  # D++ with DMCS, selection through DEAP's own operators
])
def test_every_shaper_runs_and_is_deterministic(tmp_path, shaping, selector, operators):
    over = [f"reward.shaping={shaping}", "generations=3"] + ([f"reward.selector={selector}"] if selector else [])
    over += [f"learner.ga.operators={operators}"] if operators else []
    r1 = train(SMALL, overrides=over, out=tmp_path / "a", progress=False)
    r2 = train(SMALL, overrides=over, out=tmp_path / "b", workers=2, progress=False)
    assert progress_without_seconds(r1.out) == progress_without_seconds(r2.out)
    p = r1.seeds[0].progress
    assert np.all(np.isfinite(p["fitness_mean"]))
    if shaping == "global":
        # Every rover gets G, so the mean fitness is the mean team G.
        np.testing.assert_allclose(p["fitness_mean"], p["g_mean"])


class RecordingEvaluator(Evaluator):
    """An Evaluator that keeps what the last generation it mapped evaluated (its results and its bred teams)."""

    def map_generation(self, tasks, full_share, breed):
        self.results, self.bred = super().map_generation(tasks, full_share, breed)
        return self.results, self.bred


def _one_generation(cfg):
    """Generation 0 of seed 0, run by ``step``: (run, candidates, members, world, rewards, fitness, row)."""
    run = Coevolution(cfg, 0)
    with RecordingEvaluator() as evaluator:
        row = run.step(evaluator)
    bred = evaluator.bred
    rewards = np.concatenate([r.rewards for r in evaluator.results])
    return run, bred.candidates, bred.members, run.world_of(0), rewards, run.aggregate(rewards, bred), row


@pytest.mark.parametrize("rounds", [1, 3])
def test_difference_fitness_is_each_individuals_mean_d(rounds):
    cfg = resolve_config(SMALL, ["reward.shaping=difference", f"ccea.teams_per_individual={rounds}"])
    run, combined, members, world, rewards, fitness, row = _one_generation(cfg)
    n_rovers, size = members.shape[1], combined.shape[1]
    assert members.shape == (rounds * size, n_rovers)
    expect = np.zeros((n_rovers, size))
    for t, team in enumerate(members):
        xy = rollout(combined[np.arange(n_rovers), team], run.hidden, world)
        for r in range(n_rovers):
            d = difference_reward(xy, *world.reward_args(), r)
            assert rewards[t, r] == pytest.approx(d, abs=1e-12)
            expect[r, team[r]] += d / rounds
    np.testing.assert_allclose(fitness, expect, atol=1e-12)
    assert np.any(fitness != 0)  # the test world gives D a signal to check
    # The progress row reports the same generation.
    assert row["fitness_mean"] == pytest.approx(fitness.mean()) and row["fitness_max"] == pytest.approx(fitness.max())


def test_max_aggregation_keeps_each_individuals_best_team():
    cfg = resolve_config(SMALL, ["reward.shaping=difference", "ccea.teams_per_individual=3",
                                 "ccea.fitness_aggregation=max"])
    _, combined, members, _, rewards, fitness, _ = _one_generation(cfg)
    for r in range(members.shape[1]):
        for i in range(combined.shape[1]):
            assert fitness[r, i] == rewards[members[:, r] == i, r].max()


def test_oracle_receives_the_runs_type_distribution():
    cfg = resolve_config(SMALL, ["reward.selector=oracle", "domain.type_distribution=[0.8, 0.2]"])
    run = Coevolution(cfg, 0)
    np.testing.assert_allclose(run.selector.q, [0.8, 0.2])
    np.testing.assert_allclose(run.q, [0.8, 0.2])


def test_champion_is_the_best_individual_without_elites(tmp_path):
    cfg = resolve_config(SMALL, ["learner.ga.n_elites=0", "evaluation.eval_every=1"])
    run = Coevolution(cfg, 0)
    with Evaluator() as evaluator:
        for _ in range(3):
            row = run.step(evaluator)
            # The champion scored in the row is the team champion() returns, whatever selection kept.
            assert run.domain.score(run.champion(), run.test_worlds)[0] == row["champion_g"]


def test_callbacks_see_every_row_in_order(tmp_path):
    from cceea.running.callbacks import Callback

    seen, events = [], []

    class Recorder(Callback):
        def on_seed_start(self, run, folder):
            events.append(("start", run.seed, folder.name))

        def on_seed_end(self, run):
            events.append(("end", run.seed, run.generation))

    res = train(SMALL, seeds=2, out=tmp_path / "cb", progress=False,
                callbacks=[lambda row, run: seen.append((run.seed, row["generation"], row["g_mean"])), Recorder()])
    assert [(s, g) for s, g, _ in seen] == [(k, g) for k in (0, 1) for g in range(SMALL["generations"])]
    assert [v for s, _, v in seen if s == 0] == list(res.seeds[0].progress["g_mean"])
    assert events == [("start", 0, "seed_0"), ("end", 0, 6), ("start", 1, "seed_1"), ("end", 1, 6)]
    with pytest.raises(TypeError, match="callbacks"):
        train(SMALL, out=tmp_path / "bad", progress=False, callbacks=[3])


def test_tensorboard_writer_logs_every_metric(tmp_path):
    pytest.importorskip("tensorboardX")
    import struct

    from tensorboardX.proto.event_pb2 import Event

    from cceea.running.callbacks import TensorBoardWriter

    res = train(SMALL, out=tmp_path / "tb", progress=False, callbacks=[TensorBoardWriter(tmp_path / "logs")])
    (events_file,) = (tmp_path / "logs" / "seed_0").glob("events.out.tfevents.*")
    raw, scalars = events_file.read_bytes(), {}
    while raw:  # TFRecord framing: length (8 bytes), its CRC (4), the record, its CRC (4)
        (n,) = struct.unpack("<Q", raw[:8])
        event = Event.FromString(raw[12:12 + n])
        raw = raw[16 + n:]
        for v in event.summary.value:
            scalars.setdefault(v.tag, []).append((event.step, v.simple_value))
    assert {"champion_g", "g_mean", "fitness_max", "stepping_stone_rate"} <= set(scalars)
    assert [step for step, _ in scalars["g_mean"]] == list(range(SMALL["generations"]))
    np.testing.assert_allclose([v for _, v in scalars["g_mean"]], res.seeds[0].progress["g_mean"], rtol=1e-6)


def test_seeds_differ_and_results_folder_is_complete(tmp_path):
    res = train(SMALL, seeds=2, out=tmp_path / "r", progress=False)
    assert [s.seed for s in res.seeds] == [0, 1]
    assert progress_without_seconds(res.out, 0) != progress_without_seconds(res.out, 1)
    for name in ("config.yaml", "summary.json", "seed_0/checkpoint.npz", "seed_0/posterior.csv",
                 "seed_0/target_posterior.csv", "seed_1/progress.csv"):
        assert (res.out / name).exists(), name
    assert res.seeds[0].posterior.shape == (SMALL["generations"], 6, 2)
    np.testing.assert_allclose(res.seeds[0].posterior.sum(axis=2), 1.0)
    assert len(res.summary["seeds"]) == 2
    # A second run into the same folder is refused rather than overwriting it.
    with pytest.raises(ConfigError, match="already holds a run"):
        train(SMALL, out=tmp_path / "r", progress=False)


def test_resume_in_process_matches_uninterrupted(tmp_path):
    full = train(SMALL, out=tmp_path / "full", progress=False)
    part = train(SMALL, overrides=["generations=3"], out=tmp_path / "part", progress=False)
    # checkpoint_every=2: the checkpoint holds generation 3 because the last generation is always saved.
    resumed = train(resume=part.out, overrides=["generations=6"], progress=False)
    assert progress_without_seconds(resumed.out) == progress_without_seconds(full.out)


def test_kill_and_resume_gives_the_uninterrupted_progress(tmp_path):
    cfg_over = ["generations=150", "checkpoint_every=3", "domain.steps=20", "learner.ga.pop_size=10"]
    base = ["--set", "name=kill"] + [x for o in cfg_over for x in ("--set", o)]
    config = ROOT / "runs" / "quick.yaml"
    full = tmp_path / "full"
    assert main([str(config), *base, "--out", str(full), "--quiet", "--workers", "1"]) == 0
    killed = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "cceea.run", str(config), *base, "--out", str(killed),
                             "--quiet", "--workers", "2"], cwd=ROOT, start_new_session=True)
    ckpt = killed / "seed_0" / "checkpoint.npz"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if ckpt.exists() and len((killed / "seed_0/progress.csv").read_text().splitlines()) > 8:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the run finished before it could be killed; make it longer"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    rows = len((killed / "seed_0/progress.csv").read_text().splitlines()) - 1
    assert 0 < rows < 150
    assert main(["--resume", str(killed), "--quiet"]) == 0
    assert progress_without_seconds(killed) == progress_without_seconds(full)


def test_worker_crash_ends_the_run_quickly():
    def crash(x):
        if x == 2:  # the parent evaluates the first chunk; a pool worker gets this one
            os._exit(3)
        return x

    with Evaluator("multiprocess", 2) as ev:
        assert ev.map(crash, [1, 1]) == [1, 1]
        t0 = time.time()
        with pytest.raises(WorkerCrashed, match="worker died"):
            ev.map(crash, [1, 2])
        assert time.time() - t0 < 10


def test_worker_exception_propagates():
    def fail(x):
        if x == 2:
            raise ValueError("boom in worker")
        return x

    with Evaluator("multiprocess", 3) as ev:
        assert ev.map(fail, [1, 1, 1]) == [1, 1, 1]
        with pytest.raises(ValueError, match="boom in worker"):
            ev.map(fail, [1, 1, 2])


# ------------------------------------------------------------------------------------------ operators


def test_mutation_rate_and_scale():
    rng = np.random.default_rng(0)
    g = np.zeros((4, 50, 200))
    m = mutate(g, rng, sigma=0.5, rate=0.2)
    changed = m != 0
    assert abs(changed.mean() - 0.2) < 0.01
    assert abs(m[changed].std() - 0.5) < 0.02
    assert np.array_equal(mutate(g, np.random.default_rng(1), 0.5, 0.0), g)
    assert np.all(mutate(g, np.random.default_rng(1), 0.5, 1.0) != 0)
    assert g.sum() == 0  # the input is left alone


@pytest.mark.parametrize("select", [select_survivors, select_survivors_deap])
def test_survivors_keep_elites_and_prefer_fitter(select):
    fitness = np.array([np.arange(20, dtype=float), np.arange(20, dtype=float)[::-1]])
    fitness[0, 3] = 19.0  # a tie with index 19: the lower index ranks first, as in DEAP's selBest
    picked = select(fitness, 10, 2, 3, np.random.default_rng(0))
    assert picked.shape == (2, 10)
    assert picked[0, :2].tolist() == [3, 19] and picked[1, :2].tolist() == [0, 1]
    assert fitness[0, picked[0]].mean() > fitness[0].mean()


def test_numpy_tournament_matches_deap_in_distribution():
    fitness = np.tile(np.array([0.0, 3.0, 1.0, 1.5, 2.0, 5.0, 4.0, 0.5]), (2000, 1))
    counts = {}
    for name, select in (("numpy", select_survivors), ("deap", select_survivors_deap)):
        picks = select(fitness, 8, 0, 3, np.random.default_rng(1))
        counts[name] = np.bincount(picks.ravel(), minlength=8) / picks.size
    # With tournaments of 3 over 8 individuals, rank r (0 = best) wins w.p. ((8-r)^3 - (7-r)^3) / 8^3.
    ranks = np.argsort(np.argsort(-fitness[0], kind="stable"), kind="stable")
    expected = ((8 - ranks) ** 3 - (7 - ranks) ** 3) / 8**3
    np.testing.assert_allclose(counts["numpy"], expected, atol=0.012)
    np.testing.assert_allclose(counts["deap"], expected, atol=0.012)


def test_coevolution_state_round_trip():
    cfg = resolve_config(SMALL)
    run = Coevolution(cfg, 0)
    with Evaluator() as ev:
        run.step(ev)
        clone = Coevolution.from_state(cfg, run.state_dict())
        a, b = run.step(ev), clone.step(ev)
    a.pop("seconds"), b.pop("seconds")
    assert a == b


# ------------------------------------------------------------------------------------------ bad input


def run_cli(args, capsys):
    code = main(args)
    err = capsys.readouterr().err.strip()
    return code, err


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--set", "domain.typez=3"], "did you mean 'types'"),
        (["--set", "domain.types=three"], "domain.types: expected an integer"),
        (["--set", "domain.types=0"], "domain.types: expected an integer >= 1, got 0"),
        (["--set", "domain.world_size=-3"], "domain.world_size: expected a positive number"),
        (["--set", "domain.poi_radius=[5, 2]"], "domain.poi_radius: expected [low, high] with 0 <= low <= high"),
        (["--set", "domain.type_assignment=random"], "domain.type_assignment"),
        (["--set", "domain.coupling=7"], "domain.coupling"),
        (["--set", "learner.ga.pop_size=1"], "learner.ga.pop_size: must be an integer >= 2, got 1"),
        (["--set", "learner.name=sness"], "learner.name: 'sness' is not one of ga, snes"),
        (["--set", "learner.snes.popsize=1"], "learner.snes.popsize: must be 'auto' or an integer >= 2"),
        (["--set", "learner.pgpe.optimizer=sgd"], "learner.pgpe.optimizer"),
        (["--set", "learner.cma.sigma_init=-1"], "learner.cma.sigma_init: must be a positive finite number"),
        (["--set", "ccea.pop_size=1"], "learner.ga.pop_size: must be an integer >= 2, got 1"),
        (["--set", "domain.type_distribution=[0.5, 0.6]"], "type_distribution"),
        (["--set", "reward.selector=uniform", "--set", "reward.dmcs.draws=0"], "reward.dmcs.draws"),
        (["--set", "reward.dmcs.drawz=100"], "did you mean 'draws'"),
        (["--set", "reward.selector=dmc"], "did you mean 'dmcs'"),
        (["--set", "reward.shaping=global", "--set", "reward.selector=bogus"], "reward.selector: 'bogus'"),
        (["--set", "reward.shaping=global", "--set", "reward.dmcs.alpha=-5"], "reward.dmcs.alpha"),
        (["--set", "reward.shaping=global", "--set", "reward.dmcs.evidence=rat"], "reward.dmcs.evidence"),
        (["--set", "reward.dmcs.alpha=[1, 2, 3]"], "reward.dmcs.alpha"),
        (["--set", "reward.alpha=-1"], "reward.dmcs.alpha"),
        (["--set", "reward.dmcs.inference=hmc"], "reward.dmcs.inference"),
        (["--set", "reward.dmcs=3"], "reward.dmcs: is a section"),
        (["--set", "parallel.backend=threads"], "parallel.backend"),
        (["--set", "nonsense"], "expected key=value"),
        (["--workers", "0"], "--workers must be at least 1"),
        (["--bogus"], "unrecognized arguments"),
    ],
)
def test_bad_input_gets_one_line_and_status_2(capsys, tmp_path, args, needle):
    code, err = run_cli([str(ROOT / "runs/quick.yaml"), "--out", str(tmp_path / "x"), *args], capsys)
    assert code == 2
    assert needle in err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_bad_files(capsys, tmp_path):
    code, err = run_cli([str(tmp_path / "missing.yaml")], capsys)
    assert code == 2 and "does not exist" in err
    bad = tmp_path / "bad.yaml"
    bad.write_text("domain: {types: [1,\n")
    code, err = run_cli([str(bad)], capsys)
    assert code == 2 and "not valid YAML" in err and len(err.splitlines()) == 1
    listy = tmp_path / "list.yaml"
    listy.write_text("- 1\n- 2\n")
    code, err = run_cli([str(listy)], capsys)
    assert code == 2 and "mapping" in err
    code, err = run_cli(["--resume", str(tmp_path)], capsys)
    assert code == 2 and "no config.yaml" in err
    code, err = run_cli([], capsys)
    assert code == 2 and "CONFIG.yaml" in err


def test_resume_refuses_to_change_the_experiment(tmp_path, capsys):
    res = train(SMALL, overrides=["generations=2"], out=tmp_path / "r", progress=False)
    code, err = run_cli(["--resume", str(res.out), "--set", "domain.types=3"], capsys)
    assert code == 2 and "domain.types cannot change" in err


def test_cli_prints_where_results_are(tmp_path, capsys):
    code = main([str(ROOT / "runs/quick.yaml"), "--set", "generations=2", "--out", str(tmp_path / "q")])
    out = capsys.readouterr().out
    assert code == 0 and f"results in {tmp_path / 'q'}/" in out
    assert load_results(tmp_path / "q").seeds[0].progress["generation"].tolist() == [0, 1]


# ------------------------------------------------------------------------------------------ learning


@pytest.mark.slow
def test_dpp_beats_g_on_the_homogeneous_domain(tmp_path):
    """D++'s classic result: with coupling 3, G alone barely learns; D++ does (a short version of runs/)."""
    over = ["generations=120", "domain.rovers=12", "domain.pois=8", "evaluation.eval_every=20",
            "evaluation.test_worlds=8"]
    dpp = train(ROOT / "runs/homogeneous.yaml", overrides=over, seeds=2, out=tmp_path / "dpp", progress=False,
                workers=2)
    g = train(ROOT / "runs/homogeneous.yaml", overrides=over + ["reward.shaping=global"], seeds=2,
              out=tmp_path / "g", progress=False, workers=2)

    def final(res):
        return np.mean([s.progress["champion_g"][-1] for s in res.seeds])

    assert final(dpp) > 1.5 * final(g)


@pytest.mark.slow
def test_nuts_inference_runs_in_the_main_process_with_a_pool(tmp_path):
    over = ["generations=3", "reward.dmcs.inference=nuts", "reward.dmcs.draws=100", "reward.dmcs.tune=100",
            "reward.dmcs.chains=1", "reward.dmcs.refresh_every=2"]
    serial = train(SMALL, overrides=over, out=tmp_path / "s", progress=False)
    pooled = train(SMALL, overrides=over, out=tmp_path / "p", workers=2, progress=False)
    assert progress_without_seconds(serial.out) == progress_without_seconds(pooled.out)
    post = serial.seeds[0].posterior
    assert post.shape == (3, 6, 2) and np.allclose(post.sum(axis=2), 1.0)
    assert serial.config["reward"]["dmcs"]["draws"] == 100


def test_incremental_csv_writes_equal_full_writes(tmp_path):
    from cceea.loop.coevolution import PROGRESS_FIELDS
    from cceea.running.results import read_posterior, write_posterior, write_progress

    rng = np.random.default_rng(0)
    rows = [{f: (i if f == "generation" else (None if f == "champion_g" and i % 2 else float(rng.random())))
             for f in PROGRESS_FIELDS} for i in range(7)]
    posts = [rng.dirichlet([1, 1, 1], size=4) for _ in range(7)]
    lines, plines = [], []
    for n in (3, 5, 7):
        write_progress(tmp_path / "inc.csv", rows[:n], lines)
        write_posterior(tmp_path / "inc_post.csv", posts[:n], plines)
    write_progress(tmp_path / "full.csv", rows)
    write_posterior(tmp_path / "full_post.csv", posts)
    assert (tmp_path / "inc.csv").read_text() == (tmp_path / "full.csv").read_text()
    assert (tmp_path / "inc_post.csv").read_text() == (tmp_path / "full_post.csv").read_text()
    assert np.array_equal(read_posterior(tmp_path / "inc_post.csv"), np.array(posts))


def test_null_restores_the_default_of_any_key():
    cfg = resolve_config({**SMALL, "domain": {**SMALL["domain"], "rovers": 8}},
                         ["domain.rovers=null", "reward.dmcs.alpha=3", "reward.dmcs.alpha=null",
                          "parallel.address=null"])
    assert cfg["domain"]["rovers"] == 10 and cfg["reward"]["dmcs"]["alpha"] == 1.0
    assert resolve_config({"domain": {"rovers": None}})["domain"]["rovers"] == 10
