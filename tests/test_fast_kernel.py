"""``kernel.precision: fast``: the vectorisable exp, the fast rollout, the counter-based partner draws, and
the guarantees a run keeps under it (same numbers on 1 or 2 workers and after a resume; exact unchanged)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cceea import ConfigError, resolve_config, train
from domains.fastexp import EXP_MAX, EXP_MIN, exp_fast, sigmoid_into, tanh_fast, tanh_into
from domains.rover import InputError, RoverDomain, get_sensor, global_reward, policy_layout, rollout
from domains.rover.policy import forward_into, forward_team_fast_into
from domains.rover.rollout import make_rollout_scratch, no_exploration, rollout_into
from domains.rover.shapers import RewardOptions, draw_partner_sets, reward_rule
from domains.rover.teams import new_outcomes
from domains.rover.world import WorldSpec, assign_types, resolve_type_distribution, sample_world
from tests.reference import genome_length

ROOT = Path(__file__).resolve().parents[1]

SMALL_FAST = {
    "name": "small_fast",
    "generations": 6,
    "checkpoint_every": 2,
    "domain": {"rovers": 6, "pois": 6, "types": 2, "coupling": 3, "world_size": 15, "steps": 12},
    "learner": {"ga": {"pop_size": 6}},
    "evaluation": {"eval_every": 2, "test_worlds": 3},
    "reward": {"shaping": "dpp", "selector": "dmcs"},
    "kernel": {"precision": "fast"},
}


def _ulps(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    return np.abs(got - want) / np.spacing(np.abs(want))


def _exp_all(x: np.ndarray) -> np.ndarray:
    """exp_fast of every entry, through its jitted dispatcher."""
    return np.array([exp_fast(v) for v in x])


# ------------------------------------------------------------------------------------------ the exp


def test_exp_fast_is_within_two_ulp_of_numpy_over_its_whole_range():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(EXP_MIN, EXP_MAX, 20_000), rng.uniform(-41.0, 41.0, 20_000),
                        rng.uniform(-1e-3, 1e-3, 2000), [0.0, -0.0, EXP_MIN, EXP_MAX, 1.0, -1.0, 0.5 * math.log(2)]])
    got = _exp_all(x)
    assert _ulps(got, np.exp(x)).max() <= 2.0
    assert exp_fast(0.0) == 1.0


def test_exp_fast_clamps_outside_its_range():
    assert exp_fast(-1e4) == exp_fast(EXP_MIN) and exp_fast(-1e4) > 0.0
    assert exp_fast(1e4) == exp_fast(EXP_MAX) and math.isfinite(exp_fast(1e4))


def test_exp_fast_pure_python_is_bit_identical_to_jitted():
    x = np.random.default_rng(1).uniform(-50.0, 50.0, 500)
    assert [exp_fast.py_func(v) for v in x] == [exp_fast(v) for v in x]
    assert [tanh_fast.py_func(v) for v in x] == [tanh_fast(v) for v in x]


def test_tanh_and_sigmoid_are_within_1e_12_of_the_exact_functions():
    rng = np.random.default_rng(2)
    x = np.concatenate([rng.uniform(-30.0, 30.0, 50_000), rng.normal(0.0, 1e-3, 1000), [0.0, 20.0, -20.0, 700, -700]])
    t = x.copy()
    tanh_into(t, 0, t.shape[0])
    s = x.copy()
    sigmoid_into(s, 0, s.shape[0])
    assert np.abs(t - np.tanh(x)).max() <= 1e-12
    assert np.abs(s - 1.0 / (1.0 + np.exp(-x))).max() <= 1e-12
    assert t.min() >= -1.0 and t.max() <= 1.0 and s.min() >= 0.0 and s.max() <= 1.0


def test_the_in_place_loops_touch_only_their_range():
    x = np.linspace(-2.0, 2.0, 9)
    y = x.copy()
    tanh_into(y, 2, 5)
    assert np.array_equal(y[:2], x[:2]) and np.array_equal(y[5:], x[5:])
    tanh_into.py_func(x, 2, 5)
    assert np.array_equal(x, y)


# ------------------------------------------------------------------------------------------ the fast rollout


def _world(n_rovers=6, n_types=2, seed=0, steps=15):
    spec = WorldSpec(world_size=15.0, n_rovers=n_rovers, n_pois=5, n_types=n_types, coupling=2, steps=steps)
    rng = np.random.default_rng(seed)
    types = assign_types(spec, rng)
    return sample_world(spec, types, resolve_type_distribution(spec, rng), rng)


def test_fast_forward_matches_the_exact_forward_within_1e_12():
    rng = np.random.default_rng(3)
    n_in, hidden = 4 + 4 * 2, 7
    genomes = rng.normal(0.0, 1.0, (6, genome_length(2, hidden)))
    state = rng.uniform(0.0, 2.0, (6, n_in))
    state[rng.random(state.shape) < 0.3] = 0.0  # empty quadrants
    layout = policy_layout(n_in, hidden)
    out = np.empty(12)
    forward_team_fast_into(genomes, state, layout, np.empty(6 * hidden), out)
    want = np.empty(2)
    for r in range(6):
        forward_into(genomes[r], state[r], layout, np.empty(hidden), np.empty(0), want)
        assert np.abs(out[2 * r:2 * r + 2] - want).max() <= 1e-12
    py = np.empty(12)
    forward_team_fast_into.py_func(genomes, state, layout, np.empty(6 * hidden), py)
    assert np.array_equal(py, out)


def test_fast_rollout_stays_close_to_the_exact_one_and_its_python_form_is_identical():
    w = _world(steps=6)
    genomes = np.random.default_rng(4).normal(0.0, 1.0, (6, genome_length(2, 10)))
    exact, fast = rollout(genomes, 10, w), rollout(genomes, 10, w, precision="fast")
    assert fast.shape == exact.shape and not np.shares_memory(fast, exact)
    assert np.abs(fast - exact).max() <= 1e-9  # a few 1e-16 per output, grown over 6 steps
    kw = w.kernel_world()
    xy = np.empty_like(fast)
    layout = policy_layout(4 + 4 * 2, 10)
    rollout_into.py_func(genomes, layout, get_sensor("density").kernel, kw, True, no_exploration(), xy,
                         make_rollout_scratch(6, layout, True, kw.poi_need, False))
    assert np.array_equal(xy, fast)


def test_rollout_names_a_bad_precision():
    w = _world()
    genomes = np.zeros((6, genome_length(2, 4)))
    with pytest.raises(InputError, match=r"precision: 'approx' is not one of exact, fast"):
        rollout(genomes, 4, w, precision="approx")


def test_play_teams_exact_is_the_default_and_fast_only_moves_the_trajectories():
    w = _world()
    spec = WorldSpec(world_size=15.0, n_rovers=6, n_pois=5, n_types=2, coupling=2, steps=15)
    genomes = np.random.default_rng(5).normal(0.0, 1.0, (5, 6, genome_length(2, 10)))
    options = RewardOptions("difference")
    rule = reward_rule(options, None)
    partners = draw_partner_sets(options, None, 2, 6, 5, lambda j: None)
    default, exact, fast = (new_outcomes(5, 6, 1, 0) for _ in range(3))
    RoverDomain(spec, 10).play(w, genomes, rule, partners, default)
    RoverDomain(spec, 10, precision="exact").play(w, genomes, rule, partners, exact)
    RoverDomain(spec, 10, precision="fast").play(w, genomes, rule, partners, fast)
    assert np.array_equal(default.rewards, exact.rewards) and np.array_equal(default.g, exact.g)
    for t in range(5):
        xy = rollout(genomes[t], 10, w, precision="fast")
        assert fast.g[t] == global_reward(xy, *w.reward_args())


# ------------------------------------------------------------------------------------------ runs


def _progress(folder: Path) -> list[str]:
    lines = (folder / "seed_0" / "progress.csv").read_text().splitlines()
    return [line.rsplit(",", 1)[0] for line in lines]


def test_fast_runs_give_the_same_numbers_on_one_and_two_workers_and_after_a_resume(tmp_path):
    serial = train(SMALL_FAST, out=tmp_path / "serial", progress=False)
    pooled = train(SMALL_FAST, out=tmp_path / "pool", workers=2, progress=False)
    assert pooled.config["kernel"]["precision"] == "fast"
    assert _progress(serial.out) == _progress(pooled.out)
    part = train(SMALL_FAST, overrides=["generations=3"], out=tmp_path / "part", progress=False)
    resumed = train(resume=part.out, overrides=["generations=6"], progress=False)
    assert _progress(resumed.out) == _progress(serial.out)
    exact = train({**SMALL_FAST, "kernel": {"precision": "exact"}}, out=tmp_path / "exact", progress=False)
    assert _progress(exact.out) != _progress(serial.out)  # fast is a different kernel, not a relabelled one


def test_resume_refuses_to_switch_the_precision(tmp_path):
    part = train(SMALL_FAST, overrides=["generations=2"], out=tmp_path / "part", progress=False)
    with pytest.raises(ConfigError, match="kernel.precision"):
        train(resume=part.out, overrides=["generations=4", "kernel.precision=exact"], progress=False)


def test_kernel_precision_is_validated_in_one_line():
    assert resolve_config({})["kernel"] == {"precision": "exact"}
    assert resolve_config({"kernel": {"precision": "fast"}})["kernel"]["precision"] == "fast"
    with pytest.raises(ConfigError, match=r"^kernel.precision: 'fats' is not one of exact, fast"):
        resolve_config({"kernel": {"precision": "fats"}})
    with pytest.raises(ConfigError, match="unknown key 'kernel.precison'"):
        resolve_config({"kernel": {"precison": "fast"}})


def test_a_bad_precision_on_the_command_line_exits_2_with_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cceea.run", str(ROOT / "runs/quick.yaml"), "--set",
                           "kernel.precision=quick", "--out", str(tmp_path / "x"), "--quiet"],
                          capture_output=True, text=True, cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": ""})
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ["error: kernel.precision: 'quick' is not one of exact, fast"]


# ------------------------------------------------------------------------------------------ the 2-worker path


def test_mutation_drawn_ahead_is_the_mutation():
    from cceea.loop.operators import apply_mutation, mutate, mutation_draws

    genomes = np.random.default_rng(8).normal(size=(3, 5, 7))
    for rate in (0.0, 0.2, 1.0):
        a, b = np.random.default_rng(9), np.random.default_rng(9)
        draws = mutation_draws(genomes.size, a, 0.3, rate)
        assert np.array_equal(apply_mutation(genomes, draws), mutate(genomes, b, 0.3, rate))
        assert a.random() == b.random()  # both generators left in the same state


def test_a_share_regenerated_from_draws_ahead_is_bit_identical():
    from cceea.learners.ga import GAShare

    held = np.random.default_rng(10).normal(size=(4, 8, 6))
    survivors = np.array([[0, 3, 5, 7]] * 4)
    share = GAShare(0.3, 0.2, survivors=survivors, requires=0)
    rng_a, rng_b = np.random.default_rng(11), np.random.default_rng(11)
    ahead = share.draw_ahead(rng_a, held)
    assert np.array_equal(share.regenerate(rng_a, held, ahead=ahead), share.regenerate(rng_b, held))
    assert rng_a.random() == rng_b.random()
    with pytest.raises(RuntimeError, match="mutation drawn ahead"):
        GAShare(0.5, 0.2, survivors=survivors, requires=0).regenerate(rng_a, held, ahead=ahead)


@pytest.mark.parametrize("precision", ["exact", "fast"])
def test_any_split_of_the_teams_between_parent_and_worker_gives_the_same_numbers(precision):
    from cceea.loop.coevolution import Coevolution
    from cceea.loop.workers import Evaluator

    cfg = resolve_config({**SMALL_FAST, "kernel": {"precision": precision}})
    serial, pooled = Coevolution(cfg, 0), Coevolution(cfg, 0)
    serial.warm_up()
    pooled.warm_up()
    fractions = []
    with Evaluator("serial") as one, Evaluator("multiprocess", workers=2) as two:
        for forced in (0.1, 0.9, None, 0.5, 0.25, None):  # None: keep the fraction the timings chose
            if forced is not None:
                two.first_fraction = forced
            a, b = serial.step(one), pooled.step(two)
            fractions.append(two.first_fraction)
            assert {k: v for k, v in a.items() if k != "seconds"} == {k: v for k, v in b.items() if k != "seconds"}
    assert all(f is not None and 0.0 <= f <= 1.0 for f in fractions)  # rebalanced from timings every generation
    assert np.array_equal(serial.champion(), pooled.champion())


def test_an_idle_worker_draws_the_next_generations_mutation_ahead_and_uses_it():
    from cceea.loop import evaluation
    from cceea.loop.coevolution import Coevolution

    run = Coevolution(resolve_config(SMALL_FAST), 0)
    run.warm_up()

    def task(generation):
        run.generation = generation
        world = run.world_of(generation)
        run.selector.begin_generation(world.poi_need)
        return run.chunk_tasks(run.context(world, generation), None, 1)[0]

    first = task(0)
    worker = evaluation.WorkerState()
    a = worker.evaluate(first)
    worker.work_ahead()
    assert worker.ahead is not None and (worker.key, worker.generation) == (first.key, 0)
    candidates = worker.candidates
    fitness = run.aggregate(a.rewards, run.teams.form(candidates, evaluation.generation_rng(0, 0)))
    run.learner.tell(candidates, fitness, np.random.default_rng(0))
    second = task(1)
    with_ahead = worker.evaluate(second)
    assert worker.ahead is None  # used up
    without_worker = evaluation.WorkerState()
    without_worker.evaluate(first)  # holds generation 0's candidates, and nothing drawn ahead
    without = without_worker.evaluate(second)
    assert np.array_equal(with_ahead.rewards, without.rewards) and np.array_equal(with_ahead.g, without.g)
    assert with_ahead.seconds > 0.0
