"""Exploring rollouts: Gaussian action noise on the MLP policy, recording what a policy gradient needs.

DESIGN.md section 9 (``pg``). Rover r's policy is the MLP of :mod:`domains.dynamics`; its action is the
policy's output plus Gaussian noise, ``a = mu(s) + sigma_r * eps`` with ``eps ~ N(0, I_2)``, and the
dynamics map the action to a move exactly as they map a deterministic output: ``dmax * (2 * clip(a, 0, 1) -
1)`` per axis, clamped to the world. The noise is given (drawn by the caller from a stream of its own), so a
team's episode is a pure function of its genomes, its noise and the world.

:func:`play_explored_teams` rolls out and scores a batch of such episodes in one call, with the same team
kernel as :func:`domains.stepping_stones.play_teams` (every shaper, Algorithm 1 with any partners, ``best``'s
search), and records each step's sensor rows (the observations), the policy's hidden activations and
mean output (what a gradient at the same weights reuses instead of a second forward pass) and the
actions. With ``prefix_rewards`` it also scores every prefix of the trajectory, ``R(z[:t])`` for
t = 0 .. S-1 (``R`` of the empty trajectory is 0), with the team's same partner draw: the per-step
increments of ``domains.pettingzoo``'s ``reward_timing="step"`` are their differences, and the
reward-to-go from step t is ``R(z) - R(z[:t])``.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.typed import List

from domains.dynamics import forward_record_into, make_rollout_scratch
from domains.rover import InputError, KernelWorld, sense_into
from domains.stepping_stones import (
    RewardRule,
    TeamOutcomes,
    make_team_scratch,
    new_outcomes,
    team_rewards_into,
)

__all__ = ["explore_core", "play_explored_teams", "ExploredEpisodes", "new_explored_episodes"]


@njit(cache=True)
def explore_core(genomes, n_hidden, sigma, noise, world, xy, obs, activations, means, actions, scratch):
    """Run a team with action noise for ``world.steps`` steps.

    ``genomes`` (N, G); ``sigma`` (N, 2) each rover's noise scale per axis; ``noise`` (S, N, 2) standard
    normals. Writes the trajectory ``xy`` (S, N, 2), the sensor rows each action was chosen from ``obs``
    (S, N, 4+4K), the hidden tanh activations ``activations`` (S, N, H), the policy's outputs ``means``
    (S, N, 2) and the actions ``actions`` (S, N, 2), before clipping. ``scratch`` from
    :func:`domains.dynamics.make_rollout_scratch`.
    """
    state, counts, hidden, _ = scratch
    n_rovers = world.start.shape[0]
    n_types = world.poi_need.shape[1]
    n_in = state.shape[1]
    dmax = world.dmax
    world_size = world.world_size
    prev = world.start
    for t in range(world.steps):
        sense_into(prev, world.types, world.poi_xy, world.poi_value, n_types, state, counts)
        cur = xy[t]
        for r in range(n_rovers):
            for j in range(n_in):
                obs[t, r, j] = state[r, j]
            forward_record_into(genomes[r], state[r], hidden, activations[t, r], means[t, r])
            mu = means[t, r]
            a0 = mu[0] + sigma[r, 0] * noise[t, r, 0]
            a1 = mu[1] + sigma[r, 1] * noise[t, r, 1]
            actions[t, r, 0] = a0
            actions[t, r, 1] = a1
            x = prev[r, 0] + dmax * (2.0 * min(max(a0, 0.0), 1.0) - 1.0)
            y = prev[r, 1] + dmax * (2.0 * min(max(a1, 0.0), 1.0) - 1.0)
            cur[r, 0] = min(max(x, 0.0), world_size)
            cur[r, 1] = min(max(y, 0.0), world_size)
        prev = cur


class ExploredEpisodes:
    """What :func:`play_explored_teams` records of T episodes of N rovers, S steps."""

    __slots__ = ("obs", "activations", "means", "actions", "prefix_rewards")

    def __init__(self, obs: np.ndarray, activations: np.ndarray, means: np.ndarray, actions: np.ndarray,
                 prefix_rewards: np.ndarray):
        self.obs = obs  # (T, S, N, 4+4K) the sensor rows the actions were chosen from
        self.activations = activations  # (T, S, N, H) the policy's hidden tanh activations
        self.means = means  # (T, S, N, 2) the policy's outputs, the means of the actions
        self.actions = actions  # (T, S, N, 2) the actions, before clipping
        self.prefix_rewards = prefix_rewards  # (T, S, N) R(z[:t]) per rover, or (T, 0, N) when not asked for


def new_explored_episodes(n_teams: int, n_steps: int, n_rovers: int, n_types: int, n_hidden: int,
                          prefixes: bool) -> ExploredEpisodes:
    """Empty :class:`ExploredEpisodes` arrays (``prefixes``: with room for the prefix rewards)."""
    shape = (n_teams, n_steps, n_rovers)
    return ExploredEpisodes(np.empty((*shape, 4 + 4 * n_types)), np.empty((*shape, n_hidden)), np.empty((*shape, 2)),
                            np.empty((*shape, 2)),
                            np.zeros((n_teams, n_steps if prefixes else 0, n_rovers)))


@njit(cache=True, nogil=True)
def _play_explored_core(world, genomes, n_hidden, sigma, noise, rule, partners, out, obs, activations, means, actions,
                        prefix_rewards, prefix_out):
    n_teams = genomes.shape[0]
    n_rovers = world.start.shape[0]
    n_steps = world.steps
    n_partners = partners.shape[3]
    xy = np.empty((n_steps, n_rovers, 2))
    rollout_scratch = make_rollout_scratch(world, n_hidden)
    scratch = make_team_scratch(n_steps, n_rovers, world.poi_need, n_partners, rule.exhaustive)
    with_prefixes = prefix_rewards.shape[1] > 0
    # One scratch per prefix length (the reward kernels size their tables by the scratch), and a copy of
    # the team's draws: ``best``'s search writes its chosen draw into the row it is given.
    prefix_scratch = List()
    for t in range(1, n_steps if with_prefixes else 1):
        prefix_scratch.append(make_team_scratch(t, n_rovers, world.poi_need, n_partners, rule.exhaustive))
    draws = np.empty(partners.shape[1:], dtype=partners.dtype)
    for e in range(n_teams):
        explore_core(genomes[e], n_hidden, sigma, noise[e], world, xy, obs[e], activations[e], means[e], actions[e],
                     rollout_scratch)
        out.g[e] = team_rewards_into(xy, world, rule, partners[e], out, e, scratch)
        if not with_prefixes:
            continue
        for r in range(n_rovers):
            prefix_rewards[e, 0, r] = 0.0
        for t in range(1, n_steps):
            draws[:] = partners[e]
            team_rewards_into(xy[:t], world, rule, draws, prefix_out, 0, prefix_scratch[t - 1])
            for r in range(n_rovers):
                prefix_rewards[e, t, r] = prefix_out.rewards[0, r]


def play_explored_teams(world: KernelWorld, genomes: np.ndarray, n_hidden: int, sigma: np.ndarray,
                        noise: np.ndarray, rule: RewardRule, partners: np.ndarray, out: TeamOutcomes,
                        episodes: ExploredEpisodes) -> None:
    """Roll out and score T exploring episodes in ``world`` (the kernel world of a :class:`World`).

    ``genomes`` (T, N, G) as in :func:`domains.stepping_stones.play_teams`; ``sigma`` (N, 2) > 0;
    ``noise`` (T, S, N, 2) standard normals; ``rule`` and ``partners`` (T, N, k, n) as for the team kernel,
    which writes ``out`` (:class:`TeamOutcomes` of T teams) from each full trajectory. ``episodes``
    (:func:`new_explored_episodes`) receives the observations, actions and, when it has room for them,
    the prefix rewards. Shapes are checked here, once, so that the kernel never indexes out of bounds.
    """
    n_teams, n_rovers = genomes.shape[0], world.start.shape[0]
    n_steps, n_types = int(world.steps), world.poi_need.shape[1]
    expected = {"sigma": (sigma, (n_rovers, 2)), "noise": (noise, (n_teams, n_steps, n_rovers, 2)),
                "episodes.obs": (episodes.obs, (n_teams, n_steps, n_rovers, 4 + 4 * n_types)),
                "episodes.activations": (episodes.activations, (n_teams, n_steps, n_rovers, int(n_hidden))),
                "episodes.means": (episodes.means, (n_teams, n_steps, n_rovers, 2)),
                "episodes.actions": (episodes.actions, (n_teams, n_steps, n_rovers, 2))}
    for label, (arr, shape) in expected.items():
        if arr.shape != shape:
            raise InputError(f"{label}: expected shape {shape}, got {arr.shape}")
    if genomes.ndim != 3 or genomes.shape[1] != n_rovers:
        raise InputError(f"genomes: expected shape (T, {n_rovers}, G), got {genomes.shape}")
    if partners.ndim != 4 or partners.shape[:2] != (n_teams, n_rovers):
        raise InputError(f"partners: expected shape ({n_teams}, {n_rovers}, k, n), got {partners.shape}")
    if episodes.prefix_rewards.shape not in ((n_teams, n_steps, n_rovers), (n_teams, 0, n_rovers)):
        raise InputError(f"episodes.prefix_rewards: expected shape ({n_teams}, {n_steps}, {n_rovers}) or "
                         f"({n_teams}, 0, {n_rovers}), got {episodes.prefix_rewards.shape}")
    if not np.all(sigma > 0):
        raise InputError("sigma: every noise scale must be > 0")
    prefix_out = new_outcomes(1, n_rovers, partners.shape[2], partners.shape[3])
    _play_explored_core(world, np.ascontiguousarray(genomes, dtype=np.float64), int(n_hidden),
                        np.ascontiguousarray(sigma, dtype=np.float64), np.ascontiguousarray(noise, dtype=np.float64),
                        rule, partners, out, episodes.obs, episodes.activations, episodes.means, episodes.actions,
                        episodes.prefix_rewards, prefix_out)


play_explored_teams.core = _play_explored_core
