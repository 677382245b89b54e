"""The policy-gradient learner: its hand-written gradient, its exploring rollouts, and that it learns."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cceea.learners import Experience, LearnerError, make_learner
from cceea.learners._pg_kernels import (
    forward_batch_into,
    log_probs_into,
    policy_log_probs_into,
    surrogate_gradient_into,
)
from cceea.learners.pg import advantages
from cceea.running.api import train
from cceea.running.config import ConfigError, inactive_keys, resolve_config
from cceea.testing import check_learner
from domains.rover import RoverDomain, global_reward, policy_forward, policy_layout, rollout
from domains.rover.pettingzoo import RoverParallelEnv
from domains.rover.policy import forward_into, forward_team_fast_into
from domains.rover.shapers import RewardOptions, draw_team_partner_set, reward_rule
from domains.rover.teams import new_outcomes, score_trajectory
from domains.rover.world import WorldSpec, assign_types, resolve_type_distribution, sample_world
from tests.reference import genome_length

N, K, H, S = 3, 2, 5, 6
LAYOUT = policy_layout(4 + 4 * K, H)


def random_problem(seed: int, n: int = 9):
    rng = np.random.default_rng(seed)
    n_in = 4 + 4 * K
    params = rng.normal(0.0, 0.7, (N, genome_length(K, H)))
    log_sigma = np.log(rng.uniform(0.05, 0.5, (N, 2)))
    obs = rng.random((n, N, n_in))  # samples (rows) of every rover
    obs[::2, :, 1] = 0.0  # empty quadrants, which the forward pass skips
    actions = rng.random((n, N, 2))
    adv = rng.normal(size=(N, n))
    return params, log_sigma, obs, actions, adv


def objective(params, log_sigma, obs, actions, adv, logp_old=None, clip=None):
    """The surrogate the kernel differentiates, in numpy through the log-prob kernel."""
    logp = np.empty(adv.shape)
    policy_log_probs_into(params, LAYOUT, log_sigma, obs, actions, logp)
    if logp_old is None:
        return (adv * logp).mean(axis=1)
    ratio = np.exp(logp - logp_old)
    return np.minimum(ratio * adv, np.clip(ratio, 1 - clip, 1 + clip) * adv).mean(axis=1)


def finite_difference(f, x, r, j, h=1e-6):
    up, down = x.copy(), x.copy()
    up[r, j] += h
    down[r, j] -= h
    return (f(up)[r] - f(down)[r]) / (2 * h)


def forward_cache(params, obs, fast=False):
    """The hidden activations and means of every sample (n, N, .), as an exploring rollout records them
    (``fast``: under ``kernel.precision: fast``, the team pass)."""
    n, n_rovers = obs.shape[:2]
    activations, means = np.empty((n, n_rovers, H)), np.empty((n, n_rovers, 2))
    if fast:
        hidden, out = np.empty(n_rovers * H), np.empty(2 * n_rovers)
        for i in range(n):
            forward_team_fast_into(params, obs[i], LAYOUT, hidden, out)
            activations[i], means[i] = hidden.reshape(n_rovers, H), out.reshape(n_rovers, 2)
        return activations, means
    for r in range(n_rovers):
        for i in range(n):
            forward_into(params[r], obs[i, r], LAYOUT, np.empty(H), activations[i, r], means[i, r])
    return activations, means


def kernel_gradient(params, log_sigma, obs, actions, adv, logp_old=None, clip=-1.0, kernel=surrogate_gradient_into,
                    cached=False):
    index = np.tile(np.arange(adv.shape[1]), (adv.shape[0], 1))
    grad, grad_ls = np.empty_like(params), np.empty_like(log_sigma)
    activations, means = forward_cache(params, obs)
    clipped = kernel(params, LAYOUT, log_sigma, obs, actions, activations, means, cached, adv,
                     adv if logp_old is None else logp_old, index, clip, grad, grad_ls)
    return grad, grad_ls, clipped


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_reinforce_gradient_matches_finite_differences(seed):
    params, log_sigma, obs, actions, adv = random_problem(seed)
    grad, grad_ls, _ = kernel_gradient(params, log_sigma, obs, actions, adv)
    for r in range(N):
        for j in range(params.shape[1]):
            fd = finite_difference(lambda p: objective(p, log_sigma, obs, actions, adv), params, r, j)
            assert abs(fd - grad[r, j]) <= 1e-6 * max(1.0, abs(fd))
        for k in range(2):
            fd = finite_difference(lambda s: objective(params, s, obs, actions, adv), log_sigma, r, k)
            assert abs(fd - grad_ls[r, k]) <= 1e-6 * max(1.0, abs(fd))


def test_the_ppo_gradient_matches_finite_differences_and_drops_clipped_samples():
    params, log_sigma, obs, actions, adv = random_problem(3, n=40)
    logp_old = np.empty(adv.shape)
    policy_log_probs_into(params + np.random.default_rng(9).normal(0, 0.05, params.shape), LAYOUT, log_sigma, obs,
                          actions, logp_old)
    clip = 0.2
    grad, grad_ls, clipped = kernel_gradient(params, log_sigma, obs, actions, adv, logp_old, clip)
    assert 0 < clipped < adv.size  # both branches are exercised
    for r in range(N):
        for j in range(0, params.shape[1], 3):
            fd = finite_difference(lambda p: objective(p, log_sigma, obs, actions, adv, logp_old, clip), params, r, j)
            assert abs(fd - grad[r, j]) <= 1e-6 * max(1.0, abs(fd))
        for k in range(2):
            fd = finite_difference(lambda s: objective(params, s, obs, actions, adv, logp_old, clip), log_sigma, r, k)
            assert abs(fd - grad_ls[r, k]) <= 1e-6 * max(1.0, abs(fd))
    # at the old policy the ratio is 1: PPO's first step is REINFORCE's (from the recorded forward pass)
    log_probs_into(forward_cache(params, obs)[1], actions, log_sigma, logp_old)
    same, same_ls, clipped = kernel_gradient(params, log_sigma, obs, actions, adv, logp_old, clip, cached=True)
    plain, plain_ls, _ = kernel_gradient(params, log_sigma, obs, actions, adv)
    assert clipped == 0
    np.testing.assert_allclose(same, plain, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(same_ls, plain_ls, rtol=1e-12, atol=1e-15)


def test_the_recorded_forward_pass_gives_the_same_gradient_and_the_policys_outputs():
    params, log_sigma, obs, actions, adv = random_problem(6)
    fresh, fresh_ls, _ = kernel_gradient(params, log_sigma, obs, actions, adv)
    cached, cached_ls, _ = kernel_gradient(params, log_sigma, obs, actions, adv, cached=True)
    np.testing.assert_array_equal(fresh, cached)
    np.testing.assert_array_equal(fresh_ls, cached_ls)
    means = forward_cache(params, obs)[1]
    for r, i in ((0, 0), (2, 5)):
        out = np.empty(2)
        forward_into(params[r], obs[i, r], LAYOUT, np.empty(H), np.empty(0), out)
        np.testing.assert_array_equal(out, means[i, r])  # bit for bit the rollout's forward pass


def test_the_jitted_gradient_equals_its_python_function():
    params, log_sigma, obs, actions, adv = random_problem(4)
    for cached in (False, True):
        jit = kernel_gradient(params, log_sigma, obs, actions, adv, cached=cached)
        py = kernel_gradient(params, log_sigma, obs, actions, adv, kernel=surrogate_gradient_into.py_func,
                             cached=cached)
        np.testing.assert_allclose(jit[0], py[0], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(jit[1], py[1], rtol=1e-12, atol=1e-14)


def reference_gradient(params, log_sigma, obs, actions, activations, means, cached, adv, logp_old, index, clip):
    """The gradient as the kernel computed it before it batched the forward pass and ran the rovers in lanes:
    one sample at a time through ``forward_into``, every sum in sample order (plain Python floats)."""
    n_h, w2, b2, b1 = LAYOUT.n_hidden, LAYOUT.w2, LAYOUT.b2, LAYOUT.b1
    grad, grad_ls, clipped = np.zeros_like(params), np.zeros_like(log_sigma), 0
    for r in range(index.shape[0]):
        g, gs, genome = [0.0] * params.shape[1], [0.0, 0.0], params[r]
        sig = (math.exp(log_sigma[r, 0]), math.exp(log_sigma[r, 1]))
        for i in index[r]:
            act, mean = activations[i, r], means[i, r]
            if not cached:
                act, mean = np.empty(n_h), np.empty(2)
                forward_into(genome, obs[i, r], LAYOUT, np.empty(n_h), act, mean)
            weight = adv[r, i]
            e = [(actions[i, r, k] - mean[k]) / sig[k] for k in range(2)]
            if clip >= 0.0:
                logp = -0.5 * (e[0] * e[0] + e[1] * e[1]) - log_sigma[r, 0] - log_sigma[r, 1] - math.log(2 * math.pi)
                rho = math.exp(logp - logp_old[r, i])
                if (weight > 0.0 and rho > 1.0 + clip) or (weight < 0.0 and rho < 1.0 - clip):
                    clipped += 1
                    continue
                weight = rho * weight
            if weight == 0.0:
                continue
            go = [weight * e[k] / sig[k] * mean[k] * (1.0 - mean[k]) for k in range(2)]
            for k in range(2):
                gs[k] += weight * (e[k] * e[k] - 1.0)
                g[b2 + k] += go[k]
            for h in range(n_h):
                t = act[h]
                g[w2 + 2 * h] += go[0] * t
                g[w2 + 2 * h + 1] += go[1] * t
                err = (go[0] * genome[w2 + 2 * h] + go[1] * genome[w2 + 2 * h + 1]) * (1.0 - t * t)
                g[b1 + h] += err
                for j in range(LAYOUT.n_inputs):
                    g[j * n_h + h] += obs[i, r, j] * err
        grad[r] = np.array(g) * (1.0 / index.shape[1])
        grad_ls[r] = np.array(gs) * (1.0 / index.shape[1])
    return grad, grad_ls, clipped


@pytest.mark.parametrize(("cached", "clip"), [(True, -1.0), (False, -1.0), (False, 0.2), (True, 0.2)])
def test_the_gradient_kernel_is_the_sample_by_sample_gradient_bit_for_bit(cached, clip):
    """Batching the forward pass and running the rovers side by side reorder no sum."""
    params, log_sigma, obs, actions, adv = random_problem(8, n=24)
    obs[3::5] = 0.0  # whole rows of empty quadrants as well
    adv[:, ::7] = 0.0  # zero weights, which the sums skip
    rng = np.random.default_rng(2)
    moved = params + rng.normal(0, 0.3, params.shape)  # the weights after some steps: the forward pass differs
    activations, means = forward_cache(params, obs)
    logp_old = np.empty(adv.shape)
    log_probs_into(means, actions, log_sigma, logp_old)
    index = np.sort(rng.permuted(np.tile(np.arange(24), (N, 1)), axis=1)[:, :17], axis=1)  # a minibatch per rover
    use = params if cached else moved
    grad, grad_ls = np.empty_like(params), np.empty_like(log_sigma)
    clipped = surrogate_gradient_into(use, LAYOUT, log_sigma, obs, actions, activations, means, cached, adv, logp_old,
                                      index, clip, grad, grad_ls)
    want, want_ls, want_clipped = reference_gradient(use, log_sigma, obs, actions, activations, means, cached, adv,
                                                     logp_old, index, clip)
    np.testing.assert_array_equal(grad, want)
    np.testing.assert_array_equal(grad_ls, want_ls)
    assert clipped == want_clipped
    if clip > 0 and not cached:
        assert clipped > 0  # the clipped branch is exercised


def test_the_batched_forward_pass_is_forward_into_bit_for_bit():
    params, _, obs, _, _ = random_problem(9, n=30)
    obs[::4, :, :5] = 0.0
    params[1, :3] = -0.0  # signed zeros among the weights
    index = np.array([0, 3, 4, 7, 8, 29, 12])
    m = index.shape[0]
    act, mean = np.empty((m, H)), np.empty((m, 2))
    for r in range(N):
        forward_batch_into(params[r], obs, r, index, LAYOUT, np.empty((LAYOUT.n_inputs, m)), np.empty((H, m)), act,
                           mean)
        for q, i in enumerate(index):
            one_act, one_mean = np.empty(H), np.empty(2)
            forward_into(params[r], obs[i, r], LAYOUT, np.empty(H), one_act, one_mean)
            np.testing.assert_array_equal(act[q], one_act)
            np.testing.assert_array_equal(mean[q], one_mean)


def test_the_gradient_matches_jax_autodiff_when_jax_is_installed():
    jax = pytest.importorskip("jax")
    jnp = jax.numpy
    jax.config.update("jax_enable_x64", True)
    params, log_sigma, obs, actions, adv = random_problem(5)
    n_in = obs.shape[2]

    def surrogate(p, s):
        w1 = p[:n_in * H].reshape(n_in, H)
        b1 = p[n_in * H:n_in * H + H]
        w2 = p[n_in * H + H:n_in * H + 3 * H].reshape(H, 2)
        b2 = p[n_in * H + 3 * H:]
        mu = jax.nn.sigmoid(jnp.tanh(obs[:, 0] @ w1 + b1) @ w2 + b2)
        e = (actions[:, 0] - mu) / jnp.exp(s)
        logp = (-0.5 * e * e - s - 0.5 * jnp.log(2 * jnp.pi)).sum(axis=1)
        return (adv[0] * logp).mean()

    g_params, g_ls = jax.grad(surrogate, argnums=(0, 1))(jnp.asarray(params[0]), jnp.asarray(log_sigma[0]))
    grad, grad_ls, _ = kernel_gradient(params, log_sigma, obs, actions, adv)
    np.testing.assert_allclose(grad[0], np.asarray(g_params), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(grad_ls[0], np.asarray(g_ls), rtol=1e-9, atol=1e-12)


# ------------------------------------------------------------------ exploring rollouts


def small_spec(n_types: int = K, coupling: int = 2) -> WorldSpec:
    return WorldSpec(n_rovers=N + 1, n_pois=4, n_types=n_types, coupling=coupling, world_size=10.0, steps=S)


def small_world(seed: int = 0, n_types: int = K, coupling: int = 2):
    spec = small_spec(n_types, coupling)
    rng = np.random.default_rng(seed)
    types = assign_types(spec, rng)
    return sample_world(spec, types, resolve_type_distribution(spec, rng), rng)


def explore(world, genomes, sigma, noise, options: RewardOptions, proposer=None, prefixes=True, seed=0):
    n_teams = genomes.shape[0]
    partners = np.stack([draw_team_partner_set(options, proposer, 2, world.rover_types.shape[0],
                                               np.random.default_rng([seed, t])) for t in range(n_teams)])
    rule = reward_rule(options, proposer)
    out = new_outcomes(n_teams, world.rover_types.shape[0], partners.shape[2], partners.shape[3])
    domain = RoverDomain(small_spec(world.n_types), H)
    episodes = domain.episodes(sigma, noise, prefixes)
    domain.play(world, genomes, rule, partners, out, episodes)
    return out, episodes, partners, rule


def test_an_exploring_rollout_without_noise_is_the_deterministic_rollout():
    world = small_world()
    n = world.rover_types.shape[0]
    genomes = np.random.default_rng(1).normal(size=(1, n, genome_length(world.n_types, H)))
    out, episodes, _, _ = explore(world, genomes, np.full((n, 2), 0.3), np.zeros((1, S, n, 2)),
                                  RewardOptions("global"))
    xy = rollout(genomes[0], H, world)
    assert out.g[0] == global_reward(xy, *world.reward_args())
    for t in (0, S - 1):  # the actions were the policy's own outputs, from the recorded sensor rows
        for r in range(n):
            np.testing.assert_array_equal(episodes.actions[0, t, r], policy_forward(genomes[0, r],
                                                                                     episodes.obs[0, t, r], H))


@pytest.mark.parametrize(("shaping", "selector"), [("global", None), ("difference", None), ("dpp", "uniform"),
                                                   ("dpp", "best")])
def test_prefix_rewards_are_the_rewards_of_the_trajectory_so_far(shaping, selector):
    from cfselectors import make_selector

    world = small_world(2)
    n = world.rover_types.shape[0]
    proposer = None
    if selector is not None:
        sel = make_selector(selector, world.rover_types, world.n_types, seed=0)
        sel.begin_generation(world.poi_need)
        proposer = sel.snapshot()
    options = RewardOptions(shaping)
    rng = np.random.default_rng(3)
    genomes = rng.normal(size=(2, n, genome_length(world.n_types, H)))
    noise = rng.standard_normal((2, S, n, 2))
    sigma = np.full((n, 2), 0.2)
    out, episodes, partners, rule = explore(world, genomes, sigma, noise, options, proposer)
    # the trajectory the actions produce, rebuilt in numpy
    for e in range(2):
        pos = world.start.copy()
        xy = np.empty((S, n, 2))
        for t in range(S):
            step = world.dmax * (2 * np.clip(episodes.actions[e, t], 0, 1) - 1)
            pos = np.clip(pos + step, 0, world.world_size)
            xy[t] = pos
        for t in range(1, S):
            again = score_trajectory(xy[:t], world.kernel_world(), rule, partners[e].copy())
            np.testing.assert_allclose(episodes.prefix_rewards[e, t], again.rewards[0], rtol=0, atol=1e-12)
        full = score_trajectory(xy, world.kernel_world(), rule, partners[e].copy())
        np.testing.assert_allclose(out.rewards[e], full.rewards[0], rtol=0, atol=1e-12)
    assert np.all(episodes.prefix_rewards[:, 0] == 0)


def test_rewards_to_go_sum_the_pettingzoo_envs_step_rewards():
    """credit: step pays what ``reward_timing="step"`` pays: the reward-to-go is the sum of the env's rewards."""
    spec = WorldSpec(n_rovers=N + 1, n_pois=4, n_types=K, coupling=2, world_size=10.0, steps=S)
    env = RoverParallelEnv(spec=spec, reward="difference", reward_timing="step", type_seed=0)
    _, _ = env.reset(seed=5)
    world = env.world
    n = world.rover_types.shape[0]
    rng = np.random.default_rng(4)
    genomes = rng.normal(size=(1, n, genome_length(K, H)))
    noise = rng.standard_normal((1, S, n, 2))
    out, episodes, _, _ = explore(world, genomes, np.full((n, 2), 0.25), noise, RewardOptions("difference"))
    to_go = out.rewards[:, None, :] - episodes.prefix_rewards
    paid = np.zeros((S, n))
    for t in range(S):
        actions = {a: episodes.actions[0, t, env.agent_index[a]] for a in env.agents}
        _, rewards, _, _, _ = env.step(actions)
        for a, v in rewards.items():
            paid[t, env.agent_index[a]] = v
    np.testing.assert_allclose(to_go[0], paid[::-1].cumsum(axis=0)[::-1], atol=1e-9)


def test_the_exploring_kernel_refuses_bad_shapes_in_one_line():
    world = small_world()
    n = world.rover_types.shape[0]
    genomes = np.zeros((1, n, genome_length(world.n_types, H)))
    with pytest.raises(ValueError, match=r"^noise: expected shape \(1, 6, 4, 2\)"):
        explore(world, genomes, np.full((n, 2), 0.1), np.zeros((1, S, n, 3)), RewardOptions("global"))
    with pytest.raises(ValueError, match="sigma: every noise scale must be > 0"):
        explore(world, genomes, np.zeros((n, 2)), np.zeros((1, S, n, 2)), RewardOptions("global"))


# ------------------------------------------------------------------ the learner


@pytest.mark.parametrize("options", [{"algorithm": "reinforce"}, {"algorithm": "ppo", "minibatches": 2},
                                     {"credit": "step", "learn_noise": False, "optimizer": "sgd"}])
def test_pg_conforms_to_the_learner_kit(options):
    check_learner("pg", options={"episodes_per_update": 4, **options})


def test_advantages_subtract_the_batch_mean_per_rover_and_step():
    rewards = np.array([[1.0, 0.0], [3.0, 0.0]])  # (T=2 episodes, N=2 rovers)
    exp = Experience(np.zeros((2, 3, 2, 8)), np.zeros((2, 3, 2, 2)), np.zeros((2, 3, 2, 2)), np.zeros((2, 3, 2, 2)),
                     rewards, to_go=np.arange(12.0).reshape(2, 3, 2))
    ep = advantages(exp, "episode", normalize=False)
    np.testing.assert_array_equal(ep[0], [-1, -1, -1, 1, 1, 1])
    np.testing.assert_array_equal(ep[1], 0)  # a rover that earned nothing learns nothing
    step = advantages(exp, "step", normalize=False)
    np.testing.assert_array_equal(step[0], [-3, -3, -3, 3, 3, 3])
    np.testing.assert_allclose(advantages(exp, "episode", normalize=True)[0], [-1, -1, -1, 1, 1, 1])


def test_pg_options_are_refused_in_one_line():
    for key, value, match in (("algorithm", "a2c", "allowed: reinforce, ppo"), ("noise", 2.0, r"\(0, 1.0\]"),
                              ("episodes_per_update", 1, "integer >= 2"), ("learn_noise", "yes", "true or false")):
        with pytest.raises(ConfigError, match=f"learner.pg.{key}: .*{match}"):
            resolve_config({"learner": {"name": "pg", "pg": {key: value}}})
    with pytest.raises(LearnerError, match="min_noise: 0.5 exceeds the initial noise 0.1"):
        make_learner("pg", 2, genome_length(1, 2), noise=0.1, min_noise=0.5)


def test_team_formation_keys_are_inactive_under_pg():
    cfg = resolve_config({"learner": {"name": "pg", "pg": {"algorithm": "reinforce", "clip": 0.3}},
                          "ccea": {"teams_per_individual": 3}})
    keys = inactive_keys(cfg, changed_only=True)
    assert any(k.startswith("ccea.teams_per_individual (learner pg") for k in keys)
    assert any(k.startswith("learner.pg.clip (not in force") for k in keys)


LEARN = {"name": "pglearn", "domain": {"rovers": 3, "pois": 6, "types": 1, "coupling": 1, "world_size": 20,
                                       "steps": 20},
         "reward": {"shaping": "global"}, "evaluation": {"eval_every": 10, "test_worlds": 4},
         "parallel": {"backend": "serial", "workers": 1}}


def _champion_gains(tmp_path, algorithm: str, seeds: int = 10) -> np.ndarray:
    """Per seed: the mean normalised champion G of the last five scorings minus the first scoring's, after 300
    updates of 10 episodes on a coupling-1 world with G."""
    gains = []
    for seed in range(seeds):
        cfg = {**LEARN, "generations": 300, "learner": {"name": "pg", "pg": {
            "algorithm": algorithm, "episodes_per_update": 10, "noise": 0.3}}}
        run = train(cfg, overrides=[f"seed={seed}"], out=tmp_path / f"{algorithm}{seed}", progress=False)
        g = run.seeds[0].progress["champion_g_norm"]
        g = g[~np.isnan(g)]
        gains.append(g[-5:].mean() - g[0])
    return np.array(gains)


@pytest.mark.slow
@pytest.mark.parametrize("algorithm", ["reinforce", "ppo"])
def test_pg_raises_champion_g_on_a_one_type_world(tmp_path, algorithm):
    """Learning, judged over 10 seeds rather than by one seed's last bit: the mean gain in normalised G is above
    0.1 and at least 8 seeds of 10 gain. When written: REINFORCE 0.205 and PPO 0.182, every seed above 0.04. The
    same statistic with the gradient's sign flipped: -0.165 (REINFORCE) and 0.013 (PPO, 5 seeds gaining). With
    the hidden layer's gradient dropped REINFORCE gains 0.092, but PPO 0.166: on this world the output layer
    alone learns, so the finite-difference tests above are what check every derivative."""
    gains = _champion_gains(tmp_path, algorithm)
    assert gains.mean() > 0.1 and (gains > 0).sum() >= 8, gains.round(3).tolist()


def test_pg_with_dpp_and_a_learning_selector_runs_and_feeds_it(tmp_path):
    cfg = {"name": "pgdpp", "generations": 3, "domain": {"rovers": 6, "pois": 4, "types": 2, "coupling": 2,
                                                         "world_size": 10, "steps": 8},
           "learner": {"name": "pg", "pg": {"episodes_per_update": 4, "credit": "step"}},
           "reward": {"shaping": "dpp", "selector": "dmcs"}, "evaluation": {"eval_every": 1, "test_worlds": 2},
           "parallel": {"backend": "serial", "workers": 1}}
    run = train(cfg, out=tmp_path / "a", progress=False)
    p = run.seeds[0].progress
    np.testing.assert_array_equal(p["episodes"], [4, 8, 12])
    assert np.all(p["env_steps"] == p["episodes"] * 8)


def test_the_adam_kernel_is_numpys_adam_step_bit_for_bit():
    from cceea.learners._pg_kernels import adam_ascent_into

    rng = np.random.default_rng(11)
    value, grad = rng.normal(size=(5, 7)), rng.normal(size=(5, 7)) * 10.0 ** rng.integers(-8, 3, (5, 7))
    m, v = rng.normal(size=(5, 7)) * 0.1, rng.random((5, 7)) * 0.01
    want_value, want_m, want_v = value.copy(), m.copy(), v.copy()
    b1, b2, t, lr = 0.9, 0.999, 7, 0.01
    want_m *= b1
    want_m += (1.0 - b1) * grad
    want_v *= b2
    want_v += (1.0 - b2) * grad * grad
    want_value += lr * (want_m / (1.0 - b1 ** t)) / (np.sqrt(want_v / (1.0 - b2 ** t)) + 1e-8)
    adam_ascent_into(value, grad, m, v, lr, b1, b2, 1.0 - b1 ** t, 1.0 - b2 ** t, 1e-8)
    np.testing.assert_array_equal(m, want_m)
    np.testing.assert_array_equal(v, want_v)
    np.testing.assert_array_equal(value, want_value)


# ------------------------------------------------------------------------------------------ kernel.precision: fast


def test_fast_exploring_episodes_record_the_fast_team_pass_within_1e_12_of_exact():
    world = small_world(3)
    n = world.rover_types.shape[0]
    rng = np.random.default_rng(2)
    genomes = rng.normal(size=(2, n, genome_length(world.n_types, H)))
    sigma, noise = np.full((n, 2), 0.2), rng.standard_normal((2, S, n, 2))
    options = RewardOptions("global")
    partners = np.zeros((2, n, 1, 0), dtype=np.int64)
    out = new_outcomes(2, n, 1, 0)
    domain = RoverDomain(small_spec(world.n_types), H, precision="fast")
    episodes = domain.episodes(sigma, noise, False)
    domain.play(world, genomes, reward_rule(options, None), partners, out, episodes)
    hidden, means = np.empty(n * H), np.empty(2 * n)
    for e in range(2):
        for t in range(S):
            forward_team_fast_into(genomes[e], episodes.obs[e, t], LAYOUT, hidden, means)
            np.testing.assert_array_equal(episodes.activations[e, t], hidden.reshape(n, H))
            np.testing.assert_array_equal(episodes.means[e, t], means.reshape(n, 2))
            np.testing.assert_array_equal(episodes.actions[e, t], episodes.means[e, t] + sigma * noise[e, t])
            for r in range(n):  # the error bound against the exact policy on the same sensor row
                exact_act, exact_mean = np.empty(H), np.empty(2)
                forward_into(genomes[e, r], episodes.obs[e, t, r], LAYOUT, np.empty(H), exact_act, exact_mean)
                assert np.abs(episodes.activations[e, t, r] - exact_act).max() <= 1e-12
                assert np.abs(episodes.means[e, t, r] - exact_mean).max() <= 1e-12
    exact_episodes = RoverDomain(small_spec(world.n_types), H).episodes(sigma, noise, False)
    RoverDomain(small_spec(world.n_types), H).play(world, genomes, reward_rule(options, None), partners,
                                                   new_outcomes(2, n, 1, 0), exact_episodes)
    assert not np.array_equal(exact_episodes.means, episodes.means)  # the fast pass really played


def test_the_fast_batched_forward_pass_is_the_fast_team_pass_bit_for_bit():
    params, _, obs, _, _ = random_problem(11, n=40)
    obs[::3, :, :4] = 0.0
    index = np.arange(3, 40, 2)
    m = index.shape[0]
    hidden, means = np.empty(N * H), np.empty(2 * N)
    for r in range(N):
        act, mean = np.empty((m, H)), np.empty((m, 2))
        forward_batch_into(params[r], obs, r, index, LAYOUT, np.empty((LAYOUT.n_inputs, m)), np.empty((H, m)), act,
                           mean, True)
        for q, i in enumerate(index):
            forward_team_fast_into(params, obs[i], LAYOUT, hidden, means)
            np.testing.assert_array_equal(act[q], hidden[r * H:(r + 1) * H])
            np.testing.assert_array_equal(mean[q], means[2 * r:2 * r + 2])


@pytest.mark.parametrize("clip", [-1.0, 0.2])
def test_the_fast_update_recomputes_what_the_fast_episodes_recorded(clip):
    # At the weights that played, recomputing the forward pass (PPO's later minibatches) must give exactly
    # the recorded one: the gradient from a fresh fast pass equals the one from the fast recording.
    params, log_sigma, obs, actions, adv = random_problem(12, n=24)
    n = obs.shape[0]
    activations, means = forward_cache(params, obs, fast=True)
    logp_old = np.empty((N, n))
    log_probs_into(means, actions, log_sigma, logp_old)
    index = np.tile(np.arange(n), (N, 1))
    grads = []
    for cached in (True, False):
        grad, grad_ls = np.empty_like(params), np.empty_like(log_sigma)
        clipped = surrogate_gradient_into(params, LAYOUT, log_sigma, obs, actions, activations, means, cached, adv,
                                          logp_old, index, clip, grad, grad_ls, True)
        grads.append((grad, grad_ls, clipped))
    np.testing.assert_array_equal(grads[0][0], grads[1][0])
    np.testing.assert_array_equal(grads[0][1], grads[1][1])
    assert grads[0][2] == grads[1][2] == 0  # rho is exactly 1 at the weights that played
    # and the fast gradient is within a rounding error of the exact one at the same samples
    exact, exact_ls = np.empty_like(params), np.empty_like(log_sigma)
    surrogate_gradient_into(params, LAYOUT, log_sigma, obs, actions, activations, means, False, adv, logp_old, index,
                            clip, exact, exact_ls, False)
    assert np.abs(exact - grads[0][0]).max() <= 1e-9 * max(1.0, np.abs(exact).max())


SMALL_PG_FAST = {
    "name": "small_pg_fast",
    "generations": 6,
    "checkpoint_every": 2,
    "domain": {"rovers": 4, "pois": 4, "types": 2, "coupling": 2, "world_size": 10, "steps": 8},
    "learner": {"name": "pg", "pg": {"episodes_per_update": 4}},
    "evaluation": {"eval_every": 2, "test_worlds": 2},
    "reward": {"shaping": "dpp", "selector": "uniform"},
    "kernel": {"precision": "fast"},
}


@pytest.mark.parametrize("algorithm", ["reinforce", "ppo"])
def test_fast_pg_runs_give_the_same_numbers_on_one_and_two_workers_and_after_a_resume(tmp_path, algorithm):
    cfg = {**SMALL_PG_FAST, "learner": {"name": "pg", "pg": {"episodes_per_update": 4, "algorithm": algorithm}}}

    def rows(folder):
        return [line.rsplit(",", 1)[0] for line in (folder / "seed_0" / "progress.csv").read_text().splitlines()]

    serial = train(cfg, out=tmp_path / "serial", progress=False)
    pooled = train(cfg, out=tmp_path / "pool", workers=2, progress=False)
    assert rows(serial.out) == rows(pooled.out)
    part = train(cfg, overrides=["generations=3"], out=tmp_path / "part", progress=False)
    resumed = train(resume=part.out, overrides=["generations=6"], progress=False)
    assert rows(resumed.out) == rows(serial.out)
    exact = train({**cfg, "kernel": {"precision": "exact"}}, out=tmp_path / "exact", progress=False)
    assert rows(exact.out) != rows(serial.out)


def test_experience_of_both_precisions_does_not_concatenate():
    parts = [Experience(np.zeros((1, 2, 2, 8)), np.zeros((1, 2, 2, 3)), np.zeros((1, 2, 2, 2)),
                        np.zeros((1, 2, 2, 2)), np.zeros((1, 2)), fast=fast) for fast in (False, True)]
    with pytest.raises(ValueError, match="exact and the fast"):
        Experience.concatenate(parts)
    assert Experience.concatenate([parts[1], parts[1]]).fast
