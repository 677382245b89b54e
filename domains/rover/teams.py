"""The team kernel: every shaper's reward for every rover of a team, Algorithm 1 and its options included.

docs/design.md#rewards, #algorithm-1, #selectors. One jitted function, :func:`team_rewards_into`, scores one
team's trajectory under a :class:`RewardRule` (the shaper's kernel mode, the credit rule, the exhaustive search
and the stepping-stone gate), and :func:`play_teams`, the one team loop, rolls out (exact, fast or exploring)
and scores a batch of teams with it. Every caller reaches it: the
evaluation map, ``cceea.loop.team_fitness.shape_team``, the PettingZoo env (through :mod:`domains.rover.shapers`)
and the
checked wrappers at the end of this module.

- **modes** (:data:`KERNEL_MODES`): G for every rover, D, or Algorithm 1's stepping-stone reward. A shaper's
  own mode is always the one applied; the options below change only how Algorithm 1 draws and credits.
- **k draws** (``reward.samples``): Algorithm 1 runs for each of k given draws of ``N_A - 1`` partners and
  the largest reward is paid (ties: the first draw). D is computed once per rover and shared by the draws.
  Every draw's stepping-stone prefix and credited partners are reported. k = 1 is Algorithm 1 itself.
- **credit** (``reward.credit``, :data:`CREDIT_RULES`): which partners of a draw's successful prefix
  ``types[:n]`` count as successes. ``prefix``: all of them (the paper). ``marginal``: partner j only if the
  D++ gain of ``types[:n]`` without j is below that of ``types[:n]`` (it was needed).
- **exhaustive** (the ``best`` selector): every ordered draw of ``N_A - 1`` types from the types present in
  the team is tried and the draw with the largest Algorithm 1 reward kept (ties: the first in lexicographic
  order). Two prunings keep it exact and cheap. (1) A partner of a type that no POI the rover observes
  needs adds nothing to any POI, so all such types behave alike; the smallest of them stands for all, and
  that keeps the lexicographic tie rule (it is the smallest spelling of every draw it stands for).
  (2) A prefix's D++ gain depends only on its multiset, so gains are memoised by multiset; only the order
  decides which prefix pays first.
- **the stepping-stone gate** (``reward.stepping_stones: while_g_zero``): a team whose G is above zero pays
  D to every rover, tries no draw and credits no partner.

Algorithm 1's prefix rule itself is :func:`domains.rover.first_paying_prefix`, shared by the draws and the
search.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit
from numba.typed import List

from domains.rover.prefixes import make_prefix_scratch, prefix_rewards_into
from domains.rover.rewards import (
    MODE_DIFFERENCE,
    MODE_GLOBAL,
    MODE_STEPPING_STONE,
    InputError,
    KernelWorld,
    RewardScratch,
    as_int_array,
    difference_with,
    dpp_gain_from_table,
    draw_beats_d,
    first_paying_prefix,
    make_scratch,
    poi_value_table_into,
    reward_world,
    stepping_stone_with,
    table_total,
    validate_reward_inputs,
)
from domains.rover.rollout import Exploration, make_rollout_scratch, rollout_into

__all__ = [
    "MODE_GLOBAL",
    "MODE_DIFFERENCE",
    "MODE_STEPPING_STONE",
    "KERNEL_MODES",
    "CREDIT_PREFIX",
    "CREDIT_MARGINAL",
    "CreditRule",
    "CREDIT_RULES",
    "CREDIT_NAMES",
    "get_credit_rule",
    "MAX_BEST_DRAWS",
    "best_draw_count",
    "check_best_budget",
    "check_coupling",
    "RewardRule",
    "SearchScratch",
    "TeamScratch",
    "TeamOutcomes",
    "make_team_scratch",
    "new_outcomes",
    "team_rewards_into",
    "play_teams",
    "Episodes",
    "new_episodes",
    "no_episodes",
    "score_trajectory",
    "team_difference_rewards",
    "team_stepping_stone_rewards",
    "best_stepping_stone_rewards",
    "sampled_stepping_stone_rewards",
]

#: The modes :func:`team_rewards_into` has a branch for (a shaper's ``mode`` must be one of them).
KERNEL_MODES: dict[int, str] = {MODE_GLOBAL: "G", MODE_DIFFERENCE: "D", MODE_STEPPING_STONE: "stepping stone"}

CREDIT_PREFIX = 0
CREDIT_MARGINAL = 1


@dataclass(frozen=True)
class CreditRule:
    """One ``reward.credit`` rule: its config name, kernel constant and meaning."""

    name: str
    code: int
    doc: str


#: ``reward.credit`` rules (docs/design.md#algorithm-1), in the order they are listed to users.
CREDIT_RULES: dict[str, CreditRule] = {r.name: r for r in (
    CreditRule("prefix", CREDIT_PREFIX, "every partner of the successful prefix counts as a success (the paper)"),
    CreditRule("marginal", CREDIT_MARGINAL,
               "a partner of the successful prefix counts only if the prefix's D++ gain drops without it"),
)}
CREDIT_NAMES: tuple[str, ...] = tuple(CREDIT_RULES)

#: The most ordered draws the ``best`` search may try per rover evaluation (docs/design.md#selectors).
MAX_BEST_DRAWS = 10_000


def get_credit_rule(name: str) -> CreditRule:
    """The credit rule called ``name``; ValueError naming the allowed ones otherwise."""
    try:
        return CREDIT_RULES[name]
    except (KeyError, TypeError):
        raise ValueError(f"credit: {name!r} is not one of {', '.join(CREDIT_NAMES)}") from None


def best_draw_count(n_types: int, n_partners: int) -> int:
    """Ordered draws of ``n_partners`` types from ``n_types`` types: ``n_types ** n_partners``."""
    return int(n_types) ** max(int(n_partners), 0)


def check_best_budget(n_types: int, coupling: int) -> None:
    """InputError (one line) when the ``best`` search would try more than :data:`MAX_BEST_DRAWS` draws."""
    n = best_draw_count(n_types, coupling - 1)
    if n > MAX_BEST_DRAWS:
        raise InputError(
            f"best: {n_types} types and coupling {coupling} make {n_types}^{coupling - 1} = {n} ordered draws "
            f"per rover evaluation, above the limit of {MAX_BEST_DRAWS}; use fewer types or a lower coupling")


class RewardRule(NamedTuple):
    """How :func:`team_rewards_into` scores a team: the shaper's mode and Algorithm 1's options.

    A numba-compatible named tuple of plain values; :func:`domains.rover.shapers.reward_rule` builds it from a
    shaper and its options. ``k`` (``reward.samples``) is not here: it is the draws' second axis.
    """

    mode: int  # a KERNEL_MODES key: the shaper's own mode, always honoured
    credit: int  # a CREDIT_* constant (reward.credit)
    exhaustive: bool  # try every ordered draw instead of the given ones (the best selector)
    while_g_zero: bool  # pay stepping stones only in teams whose G is zero (reward.stepping_stones)


class SearchScratch(NamedTuple):
    """Scratch of the exhaustive search (:func:`best_draw_into`)."""

    alphabet: np.ndarray  # (K,) i8 the types the search draws from
    digits: np.ndarray  # (n,) i8 the current ordered draw, as indices into alphabet
    order: np.ndarray  # (n,) i8 a prefix's digits sorted (its multiset's key)
    offsets: np.ndarray  # (n,) i8 where the memo of multisets of each length starts
    memo: np.ndarray  # D++ gain of every multiset of 1..n types tried so far (NaN: not yet)
    flags: np.ndarray  # (K,) i8 1: type present in the team, 2: present and needed by an observed POI


class TeamScratch(NamedTuple):
    """All scratch of :func:`team_rewards_into`, allocated once per batch by :func:`make_team_scratch`."""

    reward: RewardScratch
    search: SearchScratch


class TeamOutcomes(NamedTuple):
    """What :func:`team_rewards_into` writes for a batch of T teams of N rovers, k draws of n partners each."""

    rewards: np.ndarray  # (T, N) f8 each rover's shaped reward
    g: np.ndarray  # (T,) f8 each team's G
    paid: np.ndarray  # (T, N) i8 the stepping-stone prefix length of the draw whose reward was paid (0: D or G)
    prefix: np.ndarray  # (T, N, k) i8 every draw's stepping-stone prefix length (0: none)
    credited: np.ndarray  # (T, N, k, n) u1 1 for the partners of every draw that count as successes


@njit(cache=True)
def new_outcomes_core(n_teams, n_rovers, n_samples, n_partners):
    """Zeroed :class:`TeamOutcomes` for ``n_teams`` teams (jitted: what :func:`new_outcomes` returns)."""
    return TeamOutcomes(np.zeros((n_teams, n_rovers)), np.zeros(n_teams), np.zeros((n_teams, n_rovers), np.int64),
                        np.zeros((n_teams, n_rovers, n_samples), np.int64),
                        np.zeros((n_teams, n_rovers, n_samples, n_partners), np.uint8))


def new_outcomes(n_teams: int, n_rovers: int, n_samples: int, n_partners: int) -> TeamOutcomes:
    """Zeroed :class:`TeamOutcomes` for ``n_teams`` teams."""
    return new_outcomes_core(int(n_teams), int(n_rovers), int(n_samples), int(n_partners))


# --------------------------------------------------------------------------------------------------------
# jitted kernels
# --------------------------------------------------------------------------------------------------------


@njit(cache=True)
def make_team_scratch(n_steps, n_rovers, poi_need, n_partners, exhaustive):
    """A :class:`TeamScratch`; the search's memo (sum of K^L for L = 1..n) only when ``exhaustive``."""
    n_types = poi_need.shape[1]
    size = 0
    if exhaustive:
        p = 1
        for _ in range(n_partners):
            p *= n_types
            size += p
    width = max(n_partners, 1)
    search = SearchScratch(np.empty(n_types, dtype=np.int64), np.empty(width, dtype=np.int64),
                           np.empty(width, dtype=np.int64), np.empty(width, dtype=np.int64), np.empty(max(size, 1)),
                           np.zeros(n_types, dtype=np.int64))
    return TeamScratch(make_scratch(n_steps, n_rovers, poi_need, n_partners), search)


@njit(cache=True)
def credit_partners_into(world, agent, partner_types, n_prefix, rule, s, credited):
    """Write ``credited`` (n,): 1 for the partners of the draw that count as successes, else 0.

    ``n_prefix`` is the draw's stepping-stone prefix length (0: none). ``prefix``: the first ``n_prefix``.
    ``marginal``: partner j < n_prefix when the gain of the prefix without j is below the prefix's gain.
    """
    for j in range(credited.shape[0]):
        credited[j] = 0
    if n_prefix == 0:
        return
    if rule == CREDIT_PREFIX or n_prefix == 1:
        for j in range(n_prefix):
            credited[j] = 1
        return
    counts = s.counts
    for k in range(counts.shape[0]):
        counts[k] = 0
    for j in range(n_prefix):
        counts[partner_types[j]] += 1
    full = dpp_gain_from_table(world, agent, s)
    for j in range(n_prefix):
        counts[partner_types[j]] -= 1
        without = dpp_gain_from_table(world, agent, s)
        counts[partner_types[j]] += 1
        if without < full:
            credited[j] = 1


@njit(cache=True)
def _multiset_gain(world, agent, search, length, base, s):
    """D++ gain (before the division) of the multiset of the first ``length`` digits, memoised by multiset."""
    alphabet, digits, order, offsets, memo = search.alphabet, search.digits, search.order, search.offsets, search.memo
    # the multiset's key: its digits sorted, read in base |alphabet| (insertion sort: length is tiny)
    for j in range(length):
        order[j] = digits[j]
    for j in range(1, length):
        x = order[j]
        i = j - 1
        while i >= 0 and order[i] > x:
            order[i + 1] = order[i]
            i -= 1
        order[i + 1] = x
    key = 0
    for j in range(length):
        key = key * base + order[j]
    slot = offsets[length - 1] + key
    if memo[slot] == memo[slot]:  # not NaN: known
        return memo[slot]
    counts = s.counts
    for k in range(counts.shape[0]):
        counts[k] = 0
    for j in range(length):
        counts[alphabet[digits[j]]] += 1
    g = dpp_gain_from_table(world, agent, s)
    memo[slot] = g
    return g


@njit(cache=True)
def best_draw_into(world, agent, d, s, search, out_draw):
    """The ``best`` selector for one agent: the largest Algorithm 1 reward over every ordered draw of
    ``out_draw.shape[0]`` types from the team's types (first in lexicographic order on ties).

    Writes the chosen draw into ``out_draw`` and returns ``(reward, n)`` as Algorithm 1 does for it.
    """
    alphabet, digits, offsets, memo, flags = search.alphabet, search.digits, search.offsets, search.memo, search.flags
    types, poi_need = world.types, world.poi_need
    n_types = poi_need.shape[1]
    n_partners = out_draw.shape[0]
    if n_partners == 0:
        return d, 0
    # flags[k]: 1 type k is present, 2 present and needed by a POI the agent observes at some state
    for k in range(n_types):
        flags[k] = 0
    for r in range(types.shape[0]):
        flags[types[r]] = 1
    for i in range(poi_need.shape[0]):
        if s.seen[i, agent] > 0:
            for k in range(n_types):
                if poi_need[i, k] > 0 and flags[k] == 1:
                    flags[k] = 2
    base = 0
    useful = False
    stand_in = False  # one type no observed POI needs stands for all such types
    for k in range(n_types):
        if flags[k] == 2 or (flags[k] == 1 and not stand_in):
            if flags[k] == 1:
                stand_in = True
            else:
                useful = True
            alphabet[base] = k
            base += 1
    if not useful:
        # no partner can add anything: every draw pays D; the first draw in lexicographic order is kept
        for j in range(n_partners):
            out_draw[j] = alphabet[0]
        return d, 0
    # memo offsets: multisets of length L are keyed in [offsets[L-1], offsets[L-1] + base**L)
    total = 0
    p = 1
    for length in range(n_partners):
        offsets[length] = total
        p *= base
        total += p
    for slot in range(total):
        memo[slot] = np.nan
    for j in range(n_partners):
        digits[j] = 0
    gains = s.gains
    top_reward = -np.inf
    top_n = 0
    while True:
        gains[n_partners - 1] = _multiset_gain(world, agent, search, n_partners, base, s)
        if draw_beats_d(gains[n_partners - 1], n_partners, d):
            for n in range(1, n_partners):
                gains[n - 1] = _multiset_gain(world, agent, search, n, base, s)
        r, n_pay = first_paying_prefix(d, gains, n_partners)
        if r > top_reward:
            top_reward = r
            top_n = n_pay
            for j in range(n_partners):
                out_draw[j] = alphabet[digits[j]]
        # next ordered draw, the last digit fastest (lexicographic order)
        j = n_partners - 1
        while j >= 0 and digits[j] == base - 1:
            digits[j] = 0
            j -= 1
        if j < 0:
            break
        digits[j] += 1
    return top_reward, top_n


@njit(cache=True)
def team_rewards_into(xy, world, rule, partners, out, t, scratch):
    """Score team ``t`` of a batch whose trajectory is ``xy`` (S, N, 2) in ``world``; returns its G.

    ``rule`` is a :class:`RewardRule`; ``partners`` (N, k, n) the team's draws (row i: rover i's k draws;
    with ``rule.exhaustive``, k = 1 and row i receives the chosen draw). Writes row ``t`` of every array of
    ``out`` (:class:`TeamOutcomes`) but ``g``. ``scratch`` is a :class:`TeamScratch`.
    """
    s = scratch.reward
    # the arrays the per-rover kernels read, out of the records once per team (each field read is a reference
    # count; the arguments of a call are not)
    types, poi_value, poi_radius, poi_need = world.types, world.poi_value, world.poi_radius, world.poi_need
    table, dist, seen, counts, observers, gains = s.table, s.dist, s.seen, s.counts, s.observers, s.gains
    poi_value_table_into(xy, world, s)
    g = table_total(s.table)
    n_rovers = world.types.shape[0]
    n_samples, n_partners = partners.shape[1], partners.shape[2]
    rewards, paid, prefix, credited = out.rewards[t], out.paid[t], out.prefix[t], out.credited[t]
    stones = (rule.mode == MODE_STEPPING_STONE and n_partners > 0 and n_samples > 0
              and not (rule.while_g_zero and g > 0.0))
    for a in range(n_rovers):
        paid[a] = 0
        if not stones:
            for j in range(n_samples):
                prefix[a, j] = 0
                for c in range(n_partners):
                    credited[a, j, c] = 0
            rewards[a] = g if rule.mode == MODE_GLOBAL else difference_with(types, poi_value, poi_radius, poi_need,
                                                                            table, dist, seen, counts, observers, a)
            continue
        d = difference_with(types, poi_value, poi_radius, poi_need, table, dist, seen, counts, observers, a)
        if rule.exhaustive:
            r, n = best_draw_into(world, a, d, s, scratch.search, partners[a, 0])
            rewards[a] = r
            paid[a] = n
            prefix[a, 0] = n
            credit_partners_into(world, a, partners[a, 0], n, rule.credit, s, credited[a, 0])
            continue
        top_reward = -np.inf
        top_n = 0
        for j in range(n_samples):
            r, n = stepping_stone_with(types, poi_value, poi_radius, poi_need, table, dist, seen, counts, observers,
                                       gains, a, d, partners[a, j])
            prefix[a, j] = n
            credit_partners_into(world, a, partners[a, j], n, rule.credit, s, credited[a, j])
            if r > top_reward:
                top_reward = r
                top_n = n
        rewards[a] = top_reward
        paid[a] = top_n
    return g


class Episodes(NamedTuple):
    """What :func:`play_teams` records of T exploring episodes of N rovers, S steps (a policy gradient's
    experience), and the noise it plays them with; :func:`no_episodes` for deterministic play."""

    sigma: np.ndarray  # (N, 2) each rover's action noise scale per axis (> 0); (0, 2): deterministic
    noise: np.ndarray  # (T, S, N, 2) standard normals
    obs: np.ndarray  # (T, S, N, W) the sensor rows the actions were chosen from
    activations: np.ndarray  # (T, S, N, H) the policy's hidden tanh activations
    means: np.ndarray  # (T, S, N, 2) the policy's outputs, the means of the actions
    actions: np.ndarray  # (T, S, N, 2) the actions, before clipping
    prefix_rewards: np.ndarray  # (T, S, N) R(z[:t]) per rover, or (T, 0, N) when not asked for


def new_episodes(sigma: np.ndarray, noise: np.ndarray, n_inputs: int, n_hidden: int, prefixes: bool) -> Episodes:
    """Empty :class:`Episodes` arrays for exploring teams with action noise ``noise`` (T, S, N, 2) scaled by
    ``sigma`` (N, 2); ``prefixes``: with room for the prefix rewards."""
    n_teams, n_steps, n_rovers = noise.shape[:3]
    shape = (n_teams, n_steps, n_rovers)
    return Episodes(np.ascontiguousarray(sigma, dtype=np.float64), np.ascontiguousarray(noise, dtype=np.float64),
                    np.empty((*shape, int(n_inputs))), np.empty((*shape, int(n_hidden))), np.empty((*shape, 2)),
                    np.empty((*shape, 2)), np.zeros((n_teams, n_steps if prefixes else 0, n_rovers)))


def no_episodes(n_teams: int) -> Episodes:
    """:class:`Episodes` of length-0 arrays: :func:`play_teams` plays deterministically."""
    e4 = np.empty((n_teams, 0, 0, 0))
    return Episodes(np.empty((0, 2)), e4, e4, e4, e4, e4, np.zeros((n_teams, 0, 0)))


@njit(cache=True, nogil=True)
def play_teams(world, genomes, layout, sensor, rule, partners, out, fast, episodes, remaining):
    """Roll out and score T teams in one world in one call: the hot loop of a generation.

    ``world`` is a :class:`domains.rover.rewards.KernelWorld`; ``genomes`` (T, N, G): team t's rover r
    follows ``genomes[t, r]``, a policy of ``layout`` reading ``sensor``; ``rule`` and ``partners``
    (T, N, k, n) are as in :func:`team_rewards_into`, which writes ``out`` (:class:`TeamOutcomes` of T
    teams). ``fast``: the fast pass (``kernel.precision: fast``). ``episodes`` (:class:`Episodes`):
    explore with its noise and record into it, with, when it has room for them, the prefix rewards
    ``R(z[:t])`` for t = 0 .. S-1 (``R`` of the empty trajectory is 0) under the team's same draws, whose
    differences are the per-step increments of a reward-to-go; :func:`no_episodes`: play
    deterministically. ``remaining``: the sensor reads the value each POI can still add
    (``domain.sensed_value: remaining``, :mod:`domains.rover.rollout`). All scratch is allocated once,
    before the loop. Releases the GIL, so a process can feed its pool's workers while it evaluates teams
    itself.
    """
    n_teams = genomes.shape[0]
    n_rovers = world.start.shape[0]
    n_steps = world.steps
    n_partners = partners.shape[3]
    exploring = episodes.sigma.shape[0] > 0
    xy = np.empty((n_steps, n_rovers, 2))
    rollout_scratch = make_rollout_scratch(n_rovers, layout, fast, world.poi_need, remaining)
    scratch = make_team_scratch(n_steps, n_rovers, world.poi_need, n_partners, rule.exhaustive)
    with_prefixes = exploring and episodes.prefix_rewards.shape[1] > 0
    # The prefix rewards come from one pass over the episode's own scoring (domains.rover.prefixes), but for
    # ``best``, whose search depends on the prefix: it rescores each prefix, with one scratch per prefix
    # length (the reward kernels size their tables by the scratch) and a copy of the team's draws (the
    # search writes its chosen draw into the row it is given).
    rescore = with_prefixes and rule.exhaustive
    one_pass = make_prefix_scratch(n_rovers, world.poi_need, partners.shape[2], n_partners)
    prefix_scratch = List()
    for t in range(1, n_steps if rescore else 1):
        prefix_scratch.append(make_team_scratch(t, n_rovers, world.poi_need, n_partners, rule.exhaustive))
    prefix_out = new_outcomes_core(1, n_rovers, partners.shape[2], n_partners)
    draws = np.empty(partners.shape[1:], dtype=partners.dtype)
    for e in range(n_teams):
        # deterministic play reads the episodes' length-0 arrays (sigma has no rows)
        explore = Exploration(episodes.sigma, episodes.noise[e], episodes.obs[e], episodes.activations[e],
                              episodes.means[e], episodes.actions[e])
        rollout_into(genomes[e], layout, sensor, world, fast, explore, xy, rollout_scratch)
        out.g[e] = team_rewards_into(xy, world, rule, partners[e], out, e, scratch)
        if not with_prefixes:
            continue
        if not rescore:
            prefix_rewards_into(world, rule, partners[e], scratch.reward.table, scratch.reward.dist,
                                scratch.reward.observers, one_pass, episodes.prefix_rewards[e])
            continue
        prefix_rewards = episodes.prefix_rewards
        for r in range(n_rovers):
            prefix_rewards[e, 0, r] = 0.0
        for t in range(1, n_steps):
            draws[:] = partners[e]
            team_rewards_into(xy[:t], world, rule, draws, prefix_out, 0, prefix_scratch[t - 1])
            for r in range(n_rovers):
                prefix_rewards[e, t, r] = prefix_out.rewards[0, r]


@njit(cache=True)
def _score_trajectory_core(xy, world, rule, partners, out):
    scratch = make_team_scratch(xy.shape[0], xy.shape[1], world.poi_need, partners.shape[2], rule.exhaustive)
    out.g[0] = team_rewards_into(xy, world, rule, partners, out, 0, scratch)


def score_trajectory(xy: np.ndarray, world: KernelWorld, rule: RewardRule, partners: np.ndarray) -> TeamOutcomes:
    """Score one team's trajectory ``xy`` (S, N, 2) with the team kernel: :class:`TeamOutcomes` of one team.

    Unchecked: the arrays must be valid (the checked callers are :func:`domains.rover.shapers.shape_trajectory`
    and the wrappers below). ``partners`` (N, k, n) is written into when ``rule.exhaustive``.
    """
    out = new_outcomes(1, partners.shape[0], partners.shape[1], partners.shape[2])
    _score_trajectory_core(xy, world, rule, partners, out)
    return out


score_trajectory.py_func = _score_trajectory_core.py_func
score_trajectory.jitted = _score_trajectory_core


# --------------------------------------------------------------------------------------------------------
# checked wrappers
# --------------------------------------------------------------------------------------------------------


def _checked_world(xy, types, poi_xy, poi_value, poi_radius, poi_need) -> tuple[np.ndarray, KernelWorld]:
    xy, types, poi_xy, poi_value, poi_radius, poi_need = validate_reward_inputs(xy, types, poi_xy, poi_value,
                                                                               poi_radius, poi_need)
    return xy, reward_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)


def check_coupling(coupling) -> int:
    """``coupling`` as an int when it is a positive integer; InputError (one line) otherwise."""
    if isinstance(coupling, bool) or not isinstance(coupling, int | np.integer) or coupling < 1:
        raise InputError(f"coupling: expected a positive integer, got {coupling!r}")
    return int(coupling)


def _check_draws(partner_types, n_rovers: int, n_types: int, ndim: int) -> np.ndarray:
    partners = as_int_array("partner_types", partner_types, ndim)
    want = f"({n_rovers}, n)" if ndim == 2 else f"({n_rovers}, k >= 1, n)"
    if partners.shape[0] != n_rovers or (ndim == 3 and partners.shape[1] < 1):
        raise InputError(f"partner_types: expected shape {want} (one row per rover), got {partners.shape}")
    if partners.size and (partners.min() < 0 or partners.max() >= n_types):
        raise InputError(f"partner_types: types must lie in 0..{n_types - 1}, got {partners.min()}..{partners.max()}")
    return partners


def _rule(mode: int, credit: str = "prefix", exhaustive: bool = False, while_g_zero: bool = False) -> RewardRule:
    return RewardRule(int(mode), get_credit_rule(credit).code, bool(exhaustive), bool(while_g_zero))


def team_difference_rewards(xy, types, poi_xy, poi_value, poi_radius, poi_need) -> np.ndarray:
    """D of every rover, (N,), computed from one shared value table."""
    xy, world = _checked_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    n = world.types.shape[0]
    return score_trajectory(xy, world, _rule(MODE_DIFFERENCE), np.zeros((n, 1, 0), np.int64)).rewards[0]


def team_stepping_stone_rewards(xy, types, poi_xy, poi_value, poi_radius, poi_need,
                                partner_types, while_g_zero: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 1 for every rover: ``partner_types`` (N, n) holds rover i's draw in row i.

    Returns ``(rewards (N,), prefix (N,))``: the prefix length n > 0 whose D++ was paid, 0 when D was.
    ``while_g_zero``: when the team's G is above zero every rover gets D instead
    (``reward.stepping_stones: while_g_zero``).
    """
    xy, world = _checked_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    partners = _check_draws(partner_types, world.types.shape[0], world.poi_need.shape[1], 2)
    out = score_trajectory(xy, world, _rule(MODE_STEPPING_STONE, while_g_zero=while_g_zero), partners[:, None, :])
    return out.rewards[0], out.paid[0]


def best_stepping_stone_rewards(xy, types, poi_xy, poi_value, poi_radius, poi_need, coupling: int,
                                credit: str = "prefix", while_g_zero: bool = False
                                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``best`` selector's Algorithm 1 reward for every rover (docs/design.md#selectors).

    ``while_g_zero``: a team whose G is above zero gets D for every rover (no search, zero draws).

    Returns ``(rewards (N,), draws (N, coupling - 1) int64, prefix (N,))``: the chosen draw of each rover
    (the first in lexicographic order among the best) and its stepping-stone prefix length (0: D paid).
    InputError when the search would try more than :data:`MAX_BEST_DRAWS` draws.
    """
    xy, world = _checked_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    coupling = check_coupling(coupling)
    check_best_budget(int(np.unique(world.types).size), coupling)
    partners = np.zeros((world.types.shape[0], 1, coupling - 1), dtype=np.int64)
    rule = _rule(MODE_STEPPING_STONE, credit, exhaustive=True, while_g_zero=while_g_zero)
    out = score_trajectory(xy, world, rule, partners)
    return out.rewards[0], partners[:, 0], out.paid[0]


def sampled_stepping_stone_rewards(xy, types, poi_xy, poi_value, poi_radius, poi_need, partner_types,
                                   credit: str = "prefix", while_g_zero: bool = False
                                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Algorithm 1 with k draws per rover: ``partner_types`` (N, k, n) holds rover i's draws.

    ``while_g_zero``: a team whose G is above zero gets D for every rover, and no draw is tried.

    Returns ``(rewards (N,), paid (N,), prefix (N, k), credited (N, k, n) bool)``: the largest reward over
    the draws (ties: the first), the paid draw's prefix length, every draw's prefix length, and which
    partners of every draw count as successes under ``credit`` (``prefix`` or ``marginal``).
    """
    xy, world = _checked_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    partners = _check_draws(partner_types, world.types.shape[0], world.poi_need.shape[1], 3)
    out = score_trajectory(xy, world, _rule(MODE_STEPPING_STONE, credit, while_g_zero=while_g_zero), partners)
    return out.rewards[0], out.paid[0], out.prefix[0], out.credited[0].astype(bool)
