"""Fitness shapers: G, D, and Algorithm 1 (D++ with counterfactual partners from a selector).

A shaper turns one team's trajectory into one reward per rover, plus the feedback a selector learns from.
The selector is injected (anything with ``sample(rover, n, rng)`` and ``sample_team(n, rng)``: a
``cfselectors`` selector or its read-only snapshot), so a new selector needs no change here.

Algorithm 1 (DESIGN.md section 4) for rover i with coupling ``N_A = m``: draw ``m - 1`` partner types
once; if D++ of the full draw does not beat ``D_i`` return ``D_i``; otherwise return the D++ of the
shortest prefix of the draw whose D++ is positive, and report that prefix as the partners that produced a
stepping-stone reward. Every partner of the draw counts as tried. The arithmetic runs in the numba kernel
:func:`domains.rover.team_rewards_core`; this module draws the partners and keeps the books.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from domains.partners import draw_team_partners
from domains.rover import stepping_stone_reward, team_rewards_core, validate_reward_inputs
from domains.shapers import get_shaper
from domains.world import World

__all__ = ["TeamRewards", "shape_team", "algorithm1", "partner_feedback"]


@dataclass
class TeamRewards:
    """Shaped rewards of one team and the selector feedback it produced."""

    rewards: np.ndarray  # (N,) shaped reward of each rover
    g: float  # the team's G
    successes: np.ndarray  # (N, K) int64: partners per type that produced a stepping stone
    trials: np.ndarray  # (N, K) int64: partners per type proposed


def partner_feedback(partners: np.ndarray, n_success: np.ndarray, n_types: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-rover counts by type of the partners tried (the whole draw) and of the successful prefixes.

    ``partners`` (N, n) holds each rover's draw, ``n_success`` (N,) the length of its successful prefix.
    """
    onehot = partners[:, :, None] == np.arange(n_types)[None, None, :]
    trials = onehot.sum(axis=1, dtype=np.int64)
    used = np.arange(partners.shape[1])[None, :] < n_success[:, None]
    successes = (onehot & used[:, :, None]).sum(axis=1, dtype=np.int64)
    return successes, trials


def shape_team(xy: np.ndarray, world: World, shaping: str, coupling: int, selector=None,
               rng: np.random.Generator | None = None, *, checked: bool = True) -> TeamRewards:
    """Shaped reward of every rover of a team whose trajectory is ``xy`` (S, N, 2) in ``world``.

    ``shaping`` is ``"global"`` (every rover gets G), ``"difference"`` (D_i) or ``"dpp"`` (Algorithm 1 with
    partners drawn from ``selector`` with ``rng``). ``checked=False`` skips input validation (the
    evaluation loop validates its world once per generation).
    """
    shaper = get_shaper(shaping)
    args = world.reward_args()
    if checked:
        xy, *args = validate_reward_inputs(xy, *args)
    n_rovers = args[0].shape[0]
    n_types = args[4].shape[1]
    if shaper.uses_partners and coupling > 1:
        if selector is None or (rng is None and selector.uses_rng):
            raise ValueError(f"shaping {shaping!r} needs a selector and a random generator")
        partners = draw_team_partners(selector, coupling - 1, rng)
    else:
        partners = np.zeros((n_rovers, 0), dtype=np.int64)
    rewards = np.empty(n_rovers)
    n_success = np.zeros(n_rovers, dtype=np.int64)
    g = team_rewards_core(xy, *args, shaper.mode, partners, rewards, n_success)
    successes, trials = partner_feedback(partners, n_success, n_types)
    return TeamRewards(rewards, float(g), successes, trials)


def algorithm1(xy: np.ndarray, world: World, rover: int, coupling: int, selector,
               rng: np.random.Generator) -> tuple[float, np.ndarray, np.ndarray]:
    """Algorithm 1 for one rover: ``(reward, successes (K,), trials (K,))``.

    The same kernel as :func:`shape_team`; here the draw is ``selector.sample(rover, coupling - 1, rng)``.
    """
    n_types = world.n_types
    partners = (np.asarray(selector.sample(rover, coupling - 1, rng), dtype=np.int64)
                if coupling > 1 else np.zeros(0, dtype=np.int64))
    reward, n = stepping_stone_reward(xy, *world.reward_args(), rover, partners)
    successes, trials = partner_feedback(partners[None, :], np.array([n]), n_types)
    return reward, successes[0], trials[0]
