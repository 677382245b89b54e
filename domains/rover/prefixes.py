"""Every prefix's reward of one trajectory in one pass: what ``credit: step`` pays, without rescoring.

``learner.pg.credit: step`` needs, for every step t, the reward ``R(z[:t])`` the team kernel
(:func:`domains.rover.teams.team_rewards_into`) gives the trajectory's first t states under the team's
draws. Rescoring each prefix costs S team-kernel calls an episode. Every quantity the kernel takes of a
prefix is a running one over the states, so one pass over the states gives them all:

- a state's POI values, clamped distances and observations do not depend on the other states: the full
  trajectory's value table and distances (``RewardScratch.table``, ``.dist``, filled by the episode's own
  scoring) hold every prefix's;
- G of a prefix sums each POI's best value so far (a running maximum) in POI order;
- D of a rover: per POI, the best value over the states the rover does not observe (a running maximum) and
  the best value with the rover removed over the states it observes (another); the kernel's
  ``_best_observed_value`` takes the larger of the two. It skips a state whose value is at most its running
  best, which changes no maximum because removing a rover never raises a state's value (the observer
  distances it sums can only grow, and rounding is monotone); here a state is skipped when its value is at
  most both running maxima so far, for the same reason;
- a D++ gain of a multiset of partners: per POI, the best value with the partners at the rover over the
  states it observes (a running maximum per rover, draw and prefix of the draw).

At each prefix the per-POI terms are then summed in POI order under the kernel's own skip rules, and
Algorithm 1's prefix rule (:func:`~domains.rover.rewards.first_paying_prefix`) and the largest reward over
the draws (ties: the first) are applied as the kernel applies them. Maxima are exact and the sums run in the
kernel's order, so every prefix reward is the rescored one bit for bit (tests/test_pg.py checks it against
the rescoring). The ``best`` selector's exhaustive search is not covered: its alphabet and draws depend on
the prefix, and :func:`domains.rover.teams.play_teams` rescores each prefix for it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from domains.rover.rewards import (
    _NO_PARTNERS,
    MODE_GLOBAL,
    MODE_STEPPING_STONE,
    _poi_step_value,
    draw_beats_d,
    first_paying_prefix,
)

__all__ = ["PrefixScratch", "make_prefix_scratch", "prefix_rewards_into"]


class PrefixScratch(NamedTuple):
    """The running maxima of :func:`prefix_rewards_into`, allocated once per batch."""

    best: np.ndarray  # (P,) each POI's best value so far
    unobserved: np.ndarray  # (P, N) its best value over the states rover a does not observe
    removed: np.ndarray  # (P, N) its best value with rover a removed, over the states a observes
    seen: np.ndarray  # (P, N) i8 the states so far in which rover a observes it
    joined: np.ndarray  # (N, k, n, P) its best value with draw j's first m + 1 partners at rover a
    useful: np.ndarray  # (N, k, n, P) u1 1 when one of those partners is of a type the POI needs
    counts: np.ndarray  # (k, n, K) i8 the multiset of draw j's first m + 1 partners, for the current rover
    gains: np.ndarray  # (n,) D++ gains of one draw's prefixes


@njit(cache=True)
def make_prefix_scratch(n_rovers, poi_need, n_samples, n_partners):
    """A :class:`PrefixScratch` for teams of ``n_rovers`` with ``n_samples`` draws of ``n_partners``."""
    n_pois, n_types = poi_need.shape
    width = max(n_partners, 1)
    return PrefixScratch(np.empty(n_pois), np.empty((n_pois, n_rovers)), np.empty((n_pois, n_rovers)),
                         np.zeros((n_pois, n_rovers), dtype=np.int64),
                         np.empty((n_rovers, max(n_samples, 1), width, n_pois)),
                         np.zeros((n_rovers, max(n_samples, 1), width, n_pois), dtype=np.uint8),
                         np.zeros((max(n_samples, 1), width, n_types), dtype=np.int64), np.empty(width))


@njit(cache=True)
def _set_useful(types, poi_need, partners, ps):
    """``ps.useful``: which POIs each multiset of a draw's first partners can add to (the kernel's test)."""
    n_samples, n_partners = partners.shape[1], partners.shape[2]
    n_types = poi_need.shape[1]
    for a in range(types.shape[0]):
        for j in range(n_samples):
            for m in range(n_partners):
                for i in range(poi_need.shape[0]):
                    u = 0
                    for c in range(m + 1):
                        k = partners[a, j, c]
                        if k < n_types and poi_need[i, k] > 0:
                            u = 1
                    ps.useful[a, j, m, i] = u


@njit(cache=True)
def _observe_state(t, types, poi_value, poi_radius, poi_need, table, dist, observers, partners, stones, ps):
    """Fold state ``t`` into the running maxima of ``ps``."""
    n_rovers = types.shape[0]
    n_samples, n_partners = partners.shape[1], partners.shape[2]
    n_types = poi_need.shape[1]
    best, unobserved, removed, seen, joined, counts = ps.best, ps.unobserved, ps.removed, ps.seen, ps.joined, ps.counts
    for i in range(table.shape[0]):
        value = table[i, t]
        radius = poi_radius[i]
        row = dist[t, i]
        for a in range(n_rovers):
            d = row[a]
            if d > radius:
                if value > unobserved[i, a]:
                    unobserved[i, a] = value
                continue
            seen[i, a] += 1
            # with the rover removed: a state worth no more than both maxima changes neither D to come
            if poi_need[i, types[a]] > 0 and value > unobserved[i, a] and value > removed[i, a]:
                v = _poi_step_value(row, types, i, poi_value, poi_radius, poi_need, a, -1.0, _NO_PARTNERS,
                                    observers)
                if v > removed[i, a]:
                    removed[i, a] = v
            if not stones:
                continue
            for j in range(n_samples):
                for k in range(n_types):
                    counts[j, 0, k] = 0
                for m in range(n_partners):
                    if m > 0:
                        for k in range(n_types):
                            counts[j, m, k] = counts[j, m - 1, k]
                    counts[j, m, partners[a, j, m]] += 1
                    if ps.useful[a, j, m, i] == 0:
                        continue
                    v = _poi_step_value(row, types, i, poi_value, poi_radius, poi_need, -1, d, counts[j, m],
                                        observers)
                    if v > joined[a, j, m, i]:
                        joined[a, j, m, i] = v
        if value > best[i]:
            best[i] = value


@njit(cache=True)
def _difference(types, poi_need, ps, a):
    """D of rover ``a`` over the states so far (:func:`domains.rover.rewards.difference_with`'s sum)."""
    d_total = 0.0
    agent_type = types[a]
    for i in range(ps.best.shape[0]):
        if poi_need[i, agent_type] == 0 or ps.seen[i, a] == 0:
            continue
        base = ps.best[i]
        if base == 0.0:
            continue
        without = ps.unobserved[i, a]
        if without == base:
            continue
        removed = ps.removed[i, a]
        d_total += base - (removed if removed > without else without)
    return d_total


@njit(cache=True)
def _gain(ps, a, j, m):
    """The D++ gain of draw ``j``'s first ``m + 1`` partners at rover ``a`` over the states so far
    (:func:`domains.rover.rewards.dpp_gain_with`'s sum)."""
    gain = 0.0
    for i in range(ps.best.shape[0]):
        if ps.seen[i, a] == 0 or ps.useful[a, j, m, i] == 0:
            continue
        base = ps.best[i]
        joined = ps.joined[a, j, m, i]
        gain += (joined if joined > base else base) - base
    return gain


@njit(cache=True)
def prefix_rewards_into(world, rule, partners, table, dist, observers, ps, out):
    """``out[t, a] = R(z[:t])`` for t = 1 .. S-1 and every rover a, and ``out[0] = 0``: the team kernel's
    reward of every prefix of the trajectory whose value table ``table`` (P, S) and clamped distances
    ``dist`` (S, P, N) the episode's own scoring left in its scratch (``RewardScratch``).

    ``rule`` is the team's ``RewardRule`` (not exhaustive), ``partners`` (N, k, n) its draws (read only),
    ``observers`` the reward scratch's observer buffer and ``ps`` a :class:`PrefixScratch`.
    """
    types, poi_value, poi_radius, poi_need = world.types, world.poi_value, world.poi_radius, world.poi_need
    n_rovers = types.shape[0]
    n_samples, n_partners = partners.shape[1], partners.shape[2]
    n_steps = out.shape[0]
    may_stone = rule.mode == MODE_STEPPING_STONE and n_partners > 0 and n_samples > 0
    ps.best[:] = 0.0
    ps.unobserved[:] = 0.0
    ps.removed[:] = 0.0
    ps.seen[:] = 0
    ps.joined[:] = 0.0
    if may_stone:
        _set_useful(types, poi_need, partners, ps)
    for a in range(n_rovers):
        out[0, a] = 0.0
    gains = ps.gains
    for t in range(1, n_steps):
        _observe_state(t - 1, types, poi_value, poi_radius, poi_need, table, dist, observers, partners, may_stone, ps)
        g = 0.0
        for i in range(ps.best.shape[0]):
            g += ps.best[i]
        stones = may_stone and not (rule.while_g_zero and g > 0.0)
        for a in range(n_rovers):
            if not stones:
                out[t, a] = g if rule.mode == MODE_GLOBAL else _difference(types, poi_need, ps, a)
                continue
            d = _difference(types, poi_need, ps, a)
            top = -np.inf
            for j in range(n_samples):
                gains[n_partners - 1] = _gain(ps, a, j, n_partners - 1)
                if draw_beats_d(gains[n_partners - 1], n_partners, d):
                    for m in range(n_partners - 1):
                        gains[m] = _gain(ps, a, j, m)
                r, _ = first_paying_prefix(d, gains, n_partners)
                if r > top:
                    top = r
            out[t, a] = top
