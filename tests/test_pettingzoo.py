"""Tests of the PettingZoo wrapper of the rover domain (domains/pettingzoo.py)."""

from __future__ import annotations

import importlib.util
import warnings
from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

from domains.rover import difference_reward, global_reward, policy_forward, rollout, sense, stepping_stone_reward
from domains.rover.partners import PartnerProposer
from domains.rover.pettingzoo import RoverParallelEnv, env
from domains.rover.world import World, WorldSpec, assign_types, resolve_type_distribution, sample_world
from tests.reference import genome_length

# Small and dense enough that random walks from the centre meet POIs, so rewards are not all zero.
SPEC = WorldSpec(world_size=12.0, n_rovers=6, n_pois=6, n_types=2, coupling=2, steps=12, rover_start="center",
                 start_radius=3.0, poi_radius=(3.0, 5.0))


class CyclicPartners:
    """Deterministic proposer: rover i's j-th partner has type (i + j) % K; records its team draws."""

    uses_rng = False

    def __init__(self, n_types: int, n_rovers: int = SPEC.n_rovers) -> None:
        self.n_types, self.n_rovers = n_types, n_rovers
        self.calls: list[int] = []

    def sample(self, rover: int, n: int, rng: np.random.Generator | None) -> np.ndarray:
        return (rover + np.arange(n, dtype=np.int64)) % self.n_types

    def sample_team(self, n: int, rng: np.random.Generator | None) -> np.ndarray:
        self.calls.append(n)
        return np.stack([self.sample(i, n, rng) for i in range(self.n_rovers)])


class RandomPartners:
    """Uniform random partner types drawn from the env's generator."""

    uses_rng = True
    n_rovers, n_types = SPEC.n_rovers, SPEC.n_types

    def sample(self, rover, n, rng):
        return rng.integers(0, self.n_types, size=n)

    def sample_team(self, n, rng):
        return rng.integers(0, self.n_types, size=(self.n_rovers, n))


def play(e: RoverParallelEnv, seed: int, action_seed: int = 0):
    """One episode with random actions from ``action_seed``; returns (actions (T, N, 2), rewards (T, N), infos)."""
    rng = np.random.default_rng(action_seed)
    e.reset(seed=seed)
    acts, rews, last_infos = [], [], None
    while e.agents:
        a = rng.uniform(-0.2, 1.2, size=(len(e.agents), 2))  # outside [0, 1] on purpose: the env clips
        actions = {name: a[e.agent_index[name]] for name in e.agents}
        _, r, _, _, last_infos = e.step(actions)
        acts.append(a)
        rews.append([r[name] for name in e.possible_agents])
    return np.array(acts), np.array(rews), last_infos


# ------------------------------------------------------------------------------------------ PettingZoo API


@pytest.mark.parametrize("reward", ["global", "difference", "dpp"])
@pytest.mark.parametrize("timing", ["episode", "step"])
def test_parallel_api(reward, timing):
    e = RoverParallelEnv(SPEC, reward=reward, reward_timing=timing, render_mode="rgb_array")
    parallel_api_test(e, num_cycles=SPEC.steps + 5)


@pytest.mark.parametrize("reward,timing", [("global", "episode"), ("dpp", "episode"), ("dpp", "step")])
def test_parallel_seed(reward, timing):
    parallel_seed_test(lambda: RoverParallelEnv(SPEC, reward=reward, reward_timing=timing))


def test_seed_with_a_random_proposer_is_reproducible():
    parallel_seed_test(lambda: RoverParallelEnv(SPEC, reward="dpp", partner_selector=RandomPartners()))


def test_aec_api():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # api_test warns about optional features (e.g. no render in None mode)
        api_test(env(spec=SPEC, reward="dpp"), num_cycles=SPEC.steps + 5)


def test_metadata_and_spaces():
    e = RoverParallelEnv(SPEC)
    assert e.metadata == {"render_modes": ["rgb_array"], "name": "heterogeneous_rovers_v0", "is_parallelizable": True}
    obs, _ = e.reset(seed=3)
    for agent in e.possible_agents:
        assert e.observation_space(agent) is e.observation_space(agent)
        assert e.action_space(agent) is e.action_space(agent)
        assert e.observation_space(agent).shape == (4 + 4 * SPEC.n_types,)
        assert e.action_space(agent).shape == (2,)
        assert obs[agent].dtype == e.observation_space(agent).dtype
        assert e.observation_space(agent).contains(obs[agent])
    assert e.state_space.contains(e.state())
    np.testing.assert_array_equal(e.state(), e.world.start.ravel())


# ------------------------------------------------------------------------------------------ world and agents


def test_agents_named_by_type_and_index():
    spec = WorldSpec(n_rovers=7, n_types=3, coupling=2, type_assignment="uniform")
    e = RoverParallelEnv(spec, type_seed=5)
    types = assign_types(spec, np.random.default_rng(5))
    assert e.possible_agents == [f"rover_t{k}_{i}" for i, k in enumerate(types)]
    np.testing.assert_array_equal(e.rover_types, types)
    _, infos = e.reset(seed=0)
    assert e.agents == e.possible_agents
    assert all(infos[f"rover_t{k}_{i}"]["type"] == k for i, k in enumerate(types))
    assert all(infos[a]["G"] == 0.0 for a in e.agents)


def test_dirichlet_q_comes_from_the_type_seed():
    spec = WorldSpec(n_rovers=6, n_types=3, coupling=2, type_assignment="uniform",
                     type_distribution={"dirichlet": 1.0})
    rng = np.random.default_rng(11)
    types = assign_types(spec, rng)
    q = resolve_type_distribution(spec, rng)
    e = RoverParallelEnv(spec, type_seed=11)
    np.testing.assert_array_equal(e.rover_types, types)
    np.testing.assert_array_equal(e.type_distribution, q)


def test_reset_draws_the_world_from_the_seed_and_observes_the_start():
    e = RoverParallelEnv(SPEC)
    obs, _ = e.reset(seed=7)
    rng = np.random.default_rng(7)
    w = sample_world(SPEC, e.rover_types, e.type_distribution, rng)
    for name in ("start", "poi_xy", "poi_value", "poi_radius", "poi_need"):
        np.testing.assert_array_equal(getattr(e.world, name), getattr(w, name))
    expected = sense(w.start, w.rover_types, w.poi_xy, w.poi_value, SPEC.n_types)
    for agent in e.agents:
        np.testing.assert_array_equal(obs[agent], expected[e.agent_index[agent]])
    assert e.t == 0 and e.trajectory.shape == (0, SPEC.n_rovers, 2)
    # reset() without a seed continues the same generator
    e.reset()
    w2 = sample_world(SPEC, e.rover_types, e.type_distribution, rng)
    np.testing.assert_array_equal(e.world.poi_xy, w2.poi_xy)


def test_reset_with_a_given_world():
    e = RoverParallelEnv(SPEC)
    w = sample_world(SPEC, e.rover_types, e.type_distribution, np.random.default_rng(99))
    e.reset(seed=1, options={"world": w})
    assert e.world is w
    bad = World(rover_types=w.rover_types[::-1].copy(), start=w.start, poi_xy=w.poi_xy, poi_value=w.poi_value,
                poi_radius=w.poi_radius, poi_need=w.poi_need, world_size=w.world_size)
    with pytest.raises(ValueError, match=r"^options\['world'\]"):
        e.reset(options={"world": bad})
    with pytest.raises(ValueError, match=r"^options\['world'\]"):
        e.reset(options={"world": "not a world"})


# ------------------------------------------------------------------------------------------ dynamics


def test_truncation_after_spec_steps():
    e = RoverParallelEnv(SPEC)
    e.reset(seed=0)
    for t in range(SPEC.steps):
        obs, rew, term, trunc, infos = e.step({a: np.full(2, 0.5) for a in e.agents})
        assert set(obs) == set(rew) == set(term) == set(trunc) == set(infos) == set(e.possible_agents)
        assert not any(term.values())
        assert all(v == (t == SPEC.steps - 1) for v in trunc.values())
        assert e.agents == ([] if t == SPEC.steps - 1 else e.possible_agents)
    assert e.trajectory.shape == (SPEC.steps, SPEC.n_rovers, 2)
    with pytest.raises(RuntimeError, match="reset"):
        e.step({})


def test_moves_clip_actions_and_clamp_to_the_world():
    e = RoverParallelEnv(SPEC)
    e.reset(seed=2)
    start = e.positions
    acts = np.random.default_rng(0).uniform(-1.0, 2.0, size=(SPEC.n_rovers, 2))
    obs, *_ = e.step({a: acts[e.agent_index[a]] for a in e.agents})
    expected = np.clip(start + SPEC.dmax * (2.0 * np.clip(acts, 0, 1) - 1.0), 0.0, SPEC.world_size)
    np.testing.assert_array_equal(e.positions, expected)
    np.testing.assert_array_equal(e.trajectory[0], expected)
    sensed = sense(expected, e.rover_types, e.world.poi_xy, e.world.poi_value, SPEC.n_types)
    for a in e.agents:
        np.testing.assert_array_equal(obs[a], sensed[e.agent_index[a]])
    # a rover pushed into a corner stays inside
    for _ in range(SPEC.steps - 1):
        e.step({a: np.zeros(2) for a in e.agents})
    assert np.all(e.trajectory >= 0.0) and np.all(e.trajectory <= SPEC.world_size)
    np.testing.assert_array_equal(e.positions, 0.0)  # 11 steps of -1 from within radius 3 of the centre 6


def test_policies_through_the_env_reproduce_rollout():
    hidden = 5
    e = RoverParallelEnv(SPEC)
    obs, _ = e.reset(seed=4)
    genomes = np.random.default_rng(1).normal(size=(SPEC.n_rovers, genome_length(SPEC.n_types, hidden)))
    while e.agents:
        obs, *_ = e.step({a: policy_forward(genomes[e.agent_index[a]], obs[a], hidden) for a in e.agents})
    w = e.world
    xy = rollout(genomes, hidden, w)
    np.testing.assert_array_equal(e.trajectory, xy)


def test_bad_actions():
    e = RoverParallelEnv(SPEC)
    e.reset(seed=0)
    good = {a: np.full(2, 0.5) for a in e.agents}
    with pytest.raises(ValueError, match="^actions: .*missing"):
        e.step({a: v for a, v in good.items() if a != e.agents[0]})
    with pytest.raises(ValueError, match="^actions: .*unknown"):
        e.step({**good, "rover_t9_99": np.zeros(2)})
    with pytest.raises(ValueError, match=r"^actions\["):
        e.step({**good, e.agents[0]: np.zeros(3)})
    with pytest.raises(ValueError, match=r"^actions\["):
        e.step({**good, e.agents[0]: np.array([np.nan, 0.5])})
    assert e.t == 0  # nothing moved


# ------------------------------------------------------------------------------------------ rewards


def kernel_args(e: RoverParallelEnv):
    return e.world.reward_args()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_episode_rewards_equal_the_kernels(seed):
    g_env = RoverParallelEnv(SPEC, reward="global")
    d_env = RoverParallelEnv(SPEC, reward="difference")
    proposer = CyclicPartners(SPEC.n_types)
    p_env = RoverParallelEnv(SPEC, reward="dpp", partner_selector=proposer)
    _, g_rew, g_info = play(g_env, seed)
    _, d_rew, _ = play(d_env, seed)
    _, p_rew, p_info = play(p_env, seed)
    xy = g_env.trajectory
    np.testing.assert_array_equal(d_env.trajectory, xy)
    np.testing.assert_array_equal(p_env.trajectory, xy)
    args = kernel_args(g_env)
    g = global_reward(xy, *args)
    # zero until the last step
    for rew in (g_rew, d_rew, p_rew):
        assert np.all(rew[:-1] == 0.0)
    np.testing.assert_allclose(g_rew[-1], g, rtol=0, atol=1e-12)
    assert all(info["G"] == pytest.approx(g) for info in g_info.values())
    for i, name in enumerate(g_env.possible_agents):
        assert d_rew[-1, i] == pytest.approx(difference_reward(xy, *args, i), abs=1e-12)
        partners = (i + np.arange(SPEC.coupling - 1)) % SPEC.n_types
        r, n = stepping_stone_reward(xy, *args, i, partners)
        assert p_rew[-1, i] == pytest.approx(r, abs=1e-12)
        np.testing.assert_array_equal(p_info[name]["partners"], partners)
        assert p_info[name]["stepping_stone"] == n
    # drawn once for the team, at the end of the episode
    assert proposer.calls == [SPEC.coupling - 1]


def test_rewards_are_not_all_zero_in_the_test_spec():
    totals = [play(RoverParallelEnv(SPEC, reward="dpp"), s)[1].sum() for s in range(3)]
    assert max(totals) > 0.0


def test_standard_dpp_is_own_type_copies():
    e = RoverParallelEnv(SPEC, reward="dpp")
    assert e.partner_selector is None  # standard D++ needs no proposer
    _, rew, infos = play(e, 5)
    xy, args = e.trajectory, kernel_args(e)
    for i, name in enumerate(e.possible_agents):
        own = np.full(SPEC.coupling - 1, e.rover_types[i])
        np.testing.assert_array_equal(infos[name]["partners"], own)
        assert rew[-1, i] == pytest.approx(stepping_stone_reward(xy, *args, i, own)[0], abs=1e-12)


def test_stepping_stone_for_a_lone_rover_on_a_poi():
    """One rover sits on a POI needing two of its type: D = 0, but D++ with one partner pays."""
    spec = WorldSpec(world_size=10.0, n_rovers=2, n_pois=1, n_types=1, coupling=2, steps=3)
    e = RoverParallelEnv(spec, reward="dpp")
    world = World(rover_types=np.zeros(2, dtype=np.int64), start=np.array([[5.0, 5.0], [0.0, 0.0]]),
                  poi_xy=np.array([[5.0, 5.0]]), poi_value=np.array([4.0]), poi_radius=np.array([3.0]),
                  poi_need=np.array([[2]], dtype=np.int64), world_size=10.0)
    e.reset(seed=0, options={"world": world})
    stay = {e.agents[0]: np.full(2, 0.5), e.agents[1]: np.zeros(2)}
    for _ in range(spec.steps):
        _, rew, _, _, infos = e.step(stay)
    assert rew[e.possible_agents[0]] == pytest.approx(4.0)  # (G with partner = 4 / 1) - 0, over 1 partner
    assert infos[e.possible_agents[0]]["stepping_stone"] == 1
    assert rew[e.possible_agents[1]] == 0.0
    assert infos[e.possible_agents[0]]["G"] == 0.0


def test_coupling_one_dpp_is_difference_without_a_draw():
    spec = WorldSpec(world_size=12.0, n_rovers=4, n_pois=5, n_types=2, coupling=1, steps=8)
    proposer = CyclicPartners(2, n_rovers=4)
    _, p_rew, _ = play(RoverParallelEnv(spec, reward="dpp", partner_selector=proposer), 3)
    _, d_rew, _ = play(RoverParallelEnv(spec, reward="difference"), 3)
    np.testing.assert_array_equal(p_rew, d_rew)
    assert proposer.calls == []


@pytest.mark.parametrize("reward", ["global", "difference", "dpp"])
@pytest.mark.parametrize("seed", [0, 3])
def test_step_rewards_sum_to_the_episode_reward(reward, seed):
    kw = {"partner_selector": CyclicPartners(SPEC.n_types)} if reward == "dpp" else {}
    _, ep, _ = play(RoverParallelEnv(SPEC, reward=reward, **kw), seed)
    kw = {"partner_selector": CyclicPartners(SPEC.n_types)} if reward == "dpp" else {}
    e = RoverParallelEnv(SPEC, reward=reward, reward_timing="step", **kw)
    _, st, _ = play(e, seed)
    np.testing.assert_allclose(st.sum(axis=0), ep[-1], rtol=0, atol=1e-9)
    # and each step pays the increment of the reward over the trajectory so far
    xy, args = e.trajectory, kernel_args(e)
    for t in (1, SPEC.steps // 2, SPEC.steps):
        for i in range(SPEC.n_rovers):
            if reward == "global":
                f = global_reward
                extra = ()
            elif reward == "difference":
                f = difference_reward
                extra = (i,)
            else:
                def f(*a):
                    return stepping_stone_reward(*a)[0]
                extra = (i, (i + np.arange(SPEC.coupling - 1)) % SPEC.n_types)
            before = f(xy[: t - 1], *args, *extra) if t > 1 else 0.0
            assert st[t - 1, i] == pytest.approx(f(xy[:t], *args, *extra) - before, abs=1e-9)
    if reward == "global":
        assert np.all(st >= 0.0)


def test_step_timing_draws_partners_once_at_reset():
    proposer = CyclicPartners(SPEC.n_types)
    e = RoverParallelEnv(SPEC, reward="dpp", reward_timing="step", partner_selector=proposer)
    _, infos = e.reset(seed=0)
    assert proposer.calls == [SPEC.coupling - 1]
    assert all("partners" in info for info in infos.values())
    while e.agents:
        e.step({a: np.full(2, 0.5) for a in e.agents})
    assert proposer.calls == [SPEC.coupling - 1]


def test_bad_proposer_output():
    class Short(CyclicPartners):
        def sample_team(self, n, rng):
            return np.zeros((self.n_rovers, n + 1), dtype=np.int64)

    class OutOfRange(CyclicPartners):
        def sample_team(self, n, rng):
            return np.full((self.n_rovers, n), 7)

    class Floats(CyclicPartners):
        def sample_team(self, n, rng):
            return np.full((self.n_rovers, n), 0.5)

    for proposer, shown in ((Short(2), "shape (6, 1)"), (OutOfRange(2), "outside 0..1"), (Floats(2), "float64")):
        e = RoverParallelEnv(SPEC, reward="dpp", reward_timing="step", partner_selector=proposer)
        with pytest.raises(ValueError, match="^partner_selector: sample_team") as info:
            e.reset(seed=0)
        assert shown in str(info.value) and "\n" not in str(info.value)


def test_partner_selector_must_fit_the_team():
    with pytest.raises(ValueError, match=r"^partner_selector: proposes for 5 rovers x 2 types, but the team has "
                                         r"6 rovers x 2 types$"):
        RoverParallelEnv(SPEC, reward="dpp", partner_selector=CyclicPartners(2, n_rovers=5))
    e = RoverParallelEnv(SPEC, reward="dpp")
    with pytest.raises(ValueError, match=r"^partner_selector: proposes for 6 rovers x 3 types"):
        e.partner_selector = CyclicPartners(3)  # set after construction: checked the same way
    with pytest.raises(ValueError, match=r"^partner_selector: expected a selector object, got the string 'dmcs'"):
        e.partner_selector = "dmcs"
    assert e.partner_selector is None
    assert isinstance(CyclicPartners(2), PartnerProposer)


def test_default_standard_dpp_equals_the_standard_selector():
    cfselectors = pytest.importorskip("cfselectors")
    e0 = RoverParallelEnv(SPEC, reward="dpp")
    standard = cfselectors.make_selector("standard", e0.rover_types, SPEC.n_types)
    _, rew_default, info_default = play(e0, 4)
    _, rew_standard, info_standard = play(RoverParallelEnv(SPEC, reward="dpp", partner_selector=standard), 4)
    np.testing.assert_array_equal(rew_default, rew_standard)
    for name in e0.possible_agents:
        np.testing.assert_array_equal(info_default[name]["partners"], info_standard[name]["partners"])


def test_env_draw_is_the_evaluation_maps_draw():
    """The env draws a team's partners as draw_partner_samples does, so a generator gives the same partners."""
    cfselectors = pytest.importorskip("cfselectors")
    from domains.rover.partners import draw_partner_samples

    e = RoverParallelEnv(SPEC, reward="dpp", reward_timing="step")
    e.partner_selector = cfselectors.make_selector("uniform", e.rover_types, SPEC.n_types)
    _, infos = e.reset(seed=11)
    rng = np.random.default_rng(11)
    sample_world(SPEC, e.rover_types, e.type_distribution, rng)  # reset draws the world first
    expected = draw_partner_samples(e.partner_selector.snapshot(), SPEC.coupling - 1, 1, 1, lambda _j: rng)[0, :, 0]
    got = np.stack([infos[name]["partners"] for name in e.possible_agents])
    np.testing.assert_array_equal(got, expected)


def test_with_a_cfselectors_selector():
    cfselectors = pytest.importorskip("cfselectors")
    e0 = RoverParallelEnv(SPEC)
    selector = cfselectors.make_selector("uniform", e0.rover_types, SPEC.n_types)
    e = RoverParallelEnv(SPEC, reward="dpp", partner_selector=selector)
    parallel_api_test(e, num_cycles=SPEC.steps + 5)
    parallel_seed_test(lambda: RoverParallelEnv(SPEC, reward="dpp", partner_selector=selector))
    _, rew, infos = play(e, 8)
    xy, args = e.trajectory, kernel_args(e)
    for i, name in enumerate(e.possible_agents):
        partners = infos[name]["partners"]
        assert partners.shape == (SPEC.coupling - 1,)
        r, n = stepping_stone_reward(xy, *args, i, partners)
        assert rew[-1, i] == pytest.approx(r, abs=1e-12) and infos[name]["stepping_stone"] == n
    # partners drawn at reset ("step") and at the end ("episode") use the same generator state,
    # so even a random selector gives the same episode reward both ways
    _, st, _ = play(RoverParallelEnv(SPEC, reward="dpp", reward_timing="step", partner_selector=selector), 8)
    np.testing.assert_allclose(st.sum(axis=0), rew[-1], rtol=0, atol=1e-9)


# ------------------------------------------------------------------------------------------ render


def test_render_rgb_array():
    e = RoverParallelEnv(SPEC, reward="global", render_mode="rgb_array")
    e.reset(seed=0)
    first = e.render()
    assert isinstance(first, np.ndarray) and first.dtype == np.uint8 and first.shape == (400, 400, 3)
    play(e, 0)
    img = e.render()
    assert img.shape == (400, 400, 3) and img.dtype == np.uint8
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 1
    assert not np.array_equal(img, first)  # rovers moved and left trails


def test_render_without_a_mode_warns_and_returns_none():
    e = RoverParallelEnv(SPEC)
    e.reset(seed=0)
    with pytest.warns(UserWarning, match="render mode"):
        assert e.render() is None


# ------------------------------------------------------------------------------------------ options


@pytest.mark.parametrize(
    "kwargs,option",
    [
        ({"reward": "shaped"}, "reward"),
        ({"reward_timing": "always"}, "reward_timing"),
        ({"render_mode": "human"}, "render_mode"),
        ({"partner_selector": CyclicPartners(2)}, "partner_selector"),  # reward is "global"
        ({"reward": "dpp", "partner_selector": object()}, "partner_selector"),
        ({"type_seed": -1}, "type_seed"),
        ({"type_seed": 1.5}, "type_seed"),
    ],
)
def test_bad_options_raise_value_error_naming_the_option(kwargs, option):
    with pytest.raises(ValueError, match=f"^{option}: "):
        RoverParallelEnv(SPEC, **kwargs)


def test_bad_spec_and_unsatisfiable_types():
    with pytest.raises(ValueError, match="^spec: "):
        RoverParallelEnv({"n_rovers": 3})
    # q puts all mass on type 1, but a balanced team of 3 over 3 types has one rover of type 1
    spec = WorldSpec(n_rovers=3, n_types=3, coupling=2, type_distribution=[0.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="^coupling: "):
        RoverParallelEnv(spec)


# ------------------------------------------------------------------------------------------ example


def test_example_script_runs(capsys):
    path = Path(__file__).resolve().parents[1] / "examples" / "pettingzoo_random.py"
    mod_spec = importlib.util.spec_from_file_location("pettingzoo_random_example", path)
    module = importlib.util.module_from_spec(mod_spec)
    mod_spec.loader.exec_module(module)
    totals = module.main(["--steps", "6", "--reward", "dpp", "--timing", "step"])
    out = capsys.readouterr().out
    assert len(totals) == 6 and all(isinstance(v, float) for v in totals.values())
    for agent in totals:
        assert agent in out


@pytest.mark.parametrize("selector", ["best", "uniform", "oracle", "dmcs_joint"])
@pytest.mark.parametrize("options", [{}, dict(samples=3, credit="marginal"), dict(stepping_stones="while_g_zero")])
def test_the_env_pays_shape_teams_rewards_for_every_selector_and_option(selector, options):
    """The env's episode reward is cceea.loop.team_fitness.shape_team's on the same trajectory, world and generator."""
    from cceea.loop.team_fitness import shape_team
    from cfselectors import make_selector

    spec = WorldSpec(world_size=12.0, n_rovers=6, n_pois=8, n_types=3, coupling=3, steps=12)
    e = RoverParallelEnv(spec, reward="dpp", **options)
    sel = make_selector(selector, e.rover_types, spec.n_types, type_distribution=e.type_distribution)
    e.partner_selector = sel
    paid = 0
    for seed in range(4):
        acts, rews, infos = play(e, seed)
        world = e.world
        rng = np.random.default_rng(seed)
        sample_world(spec, e.rover_types, e.type_distribution, rng)  # the env's generator, past its world
        team = shape_team(e.trajectory, world, "dpp", spec.coupling, sel, rng, **options)
        np.testing.assert_array_equal(rews[-1], team.rewards)
        for name, i in e.agent_index.items():
            assert infos[name]["stepping_stone"] == team.paid[i]
        paid += int(np.count_nonzero(team.paid))
    assert paid > 0


