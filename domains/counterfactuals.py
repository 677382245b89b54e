"""Algorithm 1 beyond one draw: the `best` search, ``reward.samples: k`` and ``reward.credit`` (issue 13).

DESIGN.md sections 4 and 5. Three generalisations of the team kernel :func:`domains.rover.team_rewards_into`,
in one jitted team function :func:`team_counterfactual_rewards_into` and its team loop
:func:`play_teams_counterfactual`:

- **k draws** (``reward.samples``): Algorithm 1 runs for each of k given draws of ``N_A - 1`` partners and
  the largest reward is kept (ties: the first draw). D is computed once per rover and shared by the draws.
  Every draw's stepping-stone prefix and credited partners are reported.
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

With one draw and ``prefix`` credit this is today's Algorithm 1 arithmetic, operation for operation; the
evaluation map still takes the original kernel there, so existing results do not move at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from domains.dynamics import make_rollout_scratch, rollout_core
from domains.rover import (
    InputError,
    algorithm1_given_d,
    as_int_array,
    difference_from_table,
    dpp_gain_from_table,
    make_scratch,
    poi_value_table_into,
    table_total,
    validate_reward_inputs,
)

__all__ = [
    "CREDIT_PREFIX",
    "CREDIT_MARGINAL",
    "CreditRule",
    "CREDIT_RULES",
    "CREDIT_NAMES",
    "get_credit_rule",
    "MAX_BEST_DRAWS",
    "best_draw_count",
    "check_best_budget",
    "team_counterfactual_rewards_into",
    "play_teams_counterfactual",
    "best_stepping_stone_rewards",
    "sampled_stepping_stone_rewards",
]

CREDIT_PREFIX = 0
CREDIT_MARGINAL = 1


@dataclass(frozen=True)
class CreditRule:
    """One ``reward.credit`` rule: its config name, kernel constant and meaning."""

    name: str
    code: int
    doc: str


#: ``reward.credit`` rules (DESIGN.md section 4), in the order they are listed to users.
CREDIT_RULES: dict[str, CreditRule] = {r.name: r for r in (
    CreditRule("prefix", CREDIT_PREFIX, "every partner of the successful prefix counts as a success (the paper)"),
    CreditRule("marginal", CREDIT_MARGINAL,
               "a partner of the successful prefix counts only if the prefix's D++ gain drops without it"),
)}
CREDIT_NAMES: tuple[str, ...] = tuple(CREDIT_RULES)

#: The most ordered draws the ``best`` search may try per rover evaluation (DESIGN.md section 5).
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


# --------------------------------------------------------------------------------------------------------
# jitted kernels
# --------------------------------------------------------------------------------------------------------


@njit(cache=True)
def credit_partners_into(types, poi_value, poi_radius, poi_need, agent, partner_types, n_prefix, rule, table,
                         dist, best, counts, credited):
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
    for k in range(counts.shape[0]):
        counts[k] = 0
    for j in range(n_prefix):
        counts[partner_types[j]] += 1
    full = dpp_gain_from_table(types, poi_value, poi_radius, poi_need, agent, counts, table, dist, best)
    for j in range(n_prefix):
        counts[partner_types[j]] -= 1
        without = dpp_gain_from_table(types, poi_value, poi_radius, poi_need, agent, counts, table, dist, best)
        counts[partner_types[j]] += 1
        if without < full:
            credited[j] = 1


@njit(cache=True)
def make_search_scratch(n_types, n_partners):
    """Scratch of :func:`best_draw_into`: alphabet (K,), digits, sorted prefix and memo offsets (n,), the
    multiset gain memo (sum of K^L for L = 1..n) and type flags (K,)."""
    size = 0
    p = 1
    for _ in range(n_partners):
        p *= n_types
        size += p
    width = max(n_partners, 1)
    return (np.empty(n_types, dtype=np.int64), np.empty(width, dtype=np.int64), np.empty(width, dtype=np.int64),
            np.empty(width, dtype=np.int64), np.empty(max(size, 1)), np.zeros(n_types, dtype=np.int64))


@njit(cache=True)
def _multiset_gain(types, poi_value, poi_radius, poi_need, agent, alphabet, digits, length, base, offsets,
                   order, memo, table, dist, best, counts):
    """D++ gain (before the division) of the multiset of the first ``length`` digits, memoised by multiset."""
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
    for k in range(counts.shape[0]):
        counts[k] = 0
    for j in range(length):
        counts[alphabet[digits[j]]] += 1
    g = dpp_gain_from_table(types, poi_value, poi_radius, poi_need, agent, counts, table, dist, best)
    memo[slot] = g
    return g


@njit(cache=True)
def best_draw_into(types, poi_value, poi_radius, poi_need, agent, d, table, dist, best, counts, search, out_draw):
    """The ``best`` selector for one agent: the largest Algorithm 1 reward over every ordered draw of
    ``out_draw.shape[0]`` types from the team's types (first in lexicographic order on ties).

    Writes the chosen draw into ``out_draw`` and returns ``(reward, n)`` as Algorithm 1 does for it.
    """
    alphabet, digits, order, offsets, memo, flags = search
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
        radius = poi_radius[i]
        observed = False
        for t in range(table.shape[1]):
            if dist[t, i, agent] <= radius:
                observed = True
                break
        if observed:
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
    for s in range(total):
        memo[s] = np.nan
    for j in range(n_partners):
        digits[j] = 0
    best_r = -np.inf
    best_n = 0
    while True:
        full_gain = _multiset_gain(types, poi_value, poi_radius, poi_need, agent, alphabet, digits, n_partners,
                                   base, offsets, order, memo, table, dist, best, counts)
        full = full_gain / n_partners
        r = d
        n_pay = 0
        if full > d:
            prev = 0.0
            for n in range(1, n_partners + 1):
                if n == n_partners:
                    v = full
                else:
                    v = _multiset_gain(types, poi_value, poi_radius, poi_need, agent, alphabet, digits, n, base,
                                       offsets, order, memo, table, dist, best, counts) / n
                if v > prev:
                    r = v
                    n_pay = n
                    break
                prev = v
        if r > best_r:
            best_r = r
            best_n = n_pay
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
    return best_r, best_n


@njit(cache=True)
def team_counterfactual_rewards_into(xy, types, poi_xy, poi_value, poi_radius, poi_need, partners, rule,
                                     exhaustive, while_g_zero, rewards, kept, n_success, credited, table, dist,
                                     best, counts, search):
    """Algorithm 1 for every rover of one team with k draws each, or the exhaustive search; returns G.

    ``partners`` (N, k, n): rover i's draws (``exhaustive``: k = 1 and row i receives the chosen draw).
    Writes ``rewards`` (N,), ``kept`` (N,) (the kept draw's stepping-stone prefix length, 0 if none),
    ``n_success`` (N, k) and ``credited`` (N, k, n) (uint8, by ``rule``, a ``CREDIT_*`` constant).
    ``while_g_zero``: a team whose G is above zero pays D to every rover, tries no draw and credits no
    partner (``reward.stepping_stones: while_g_zero``).
    """
    poi_value_table_into(xy, types, poi_xy, poi_value, poi_radius, poi_need, table, dist, best)
    g = table_total(table)
    n_rovers = types.shape[0]
    n_samples = partners.shape[1]
    for a in range(n_rovers):
        d = difference_from_table(types, poi_value, poi_radius, poi_need, a, table, dist, best)
        if while_g_zero and g > 0.0:
            rewards[a] = d
            kept[a] = 0
            n_success[a, :] = 0
            credited[a, :, :] = 0
            continue
        if exhaustive:
            r, n = best_draw_into(types, poi_value, poi_radius, poi_need, a, d, table, dist, best, counts, search,
                                  partners[a, 0])
            rewards[a] = r
            kept[a] = n
            n_success[a, 0] = n
            credit_partners_into(types, poi_value, poi_radius, poi_need, a, partners[a, 0], n, rule, table, dist,
                                 best, counts, credited[a, 0])
            continue
        best_r = -np.inf
        best_n = 0
        for s in range(n_samples):
            r, n = algorithm1_given_d(types, poi_value, poi_radius, poi_need, a, d, partners[a, s], table, dist,
                                      best, counts)
            n_success[a, s] = n
            credit_partners_into(types, poi_value, poi_radius, poi_need, a, partners[a, s], n, rule, table, dist,
                                 best, counts, credited[a, s])
            if r > best_r:
                best_r = r
                best_n = n
        rewards[a] = best_r
        kept[a] = best_n
    return g


@njit(cache=True, nogil=True)
def play_teams_counterfactual(world, genomes, n_hidden, partners, rule, exhaustive, while_g_zero, rewards, g, kept,
                              n_success, credited):
    """:func:`domains.dynamics.play_teams` for :func:`team_counterfactual_rewards_into`: T teams in one call.

    ``partners`` (T, N, k, n); writes ``rewards`` (T, N), ``g`` (T,), ``kept`` (T, N), ``n_success``
    (T, N, k) and ``credited`` (T, N, k, n). All scratch is allocated once, before the loop.
    """
    n_teams = genomes.shape[0]
    n_rovers = world.start.shape[0]
    xy = np.empty((world.steps, n_rovers, 2))
    scratch = make_rollout_scratch(world, n_hidden)
    table, dist, best, type_counts = make_scratch(world.steps, n_rovers, world.poi_need)
    search = make_search_scratch(world.poi_need.shape[1], partners.shape[3])
    for t in range(n_teams):
        rollout_core(genomes[t], n_hidden, world, xy, scratch)
        g[t] = team_counterfactual_rewards_into(xy, world.types, world.poi_xy, world.poi_value, world.poi_radius,
                                                world.poi_need, partners[t], rule, exhaustive, while_g_zero,
                                                rewards[t], kept[t], n_success[t], credited[t], table, dist, best,
                                                type_counts, search)


@njit(cache=True)
def _team_counterfactual_core(xy, types, poi_xy, poi_value, poi_radius, poi_need, partners, rule, exhaustive,
                              while_g_zero, rewards, kept, n_success, credited):
    table, dist, best, counts = make_scratch(xy.shape[0], xy.shape[1], poi_need)
    search = make_search_scratch(poi_need.shape[1], partners.shape[2])
    return team_counterfactual_rewards_into(xy, types, poi_xy, poi_value, poi_radius, poi_need, partners, rule,
                                            exhaustive, while_g_zero, rewards, kept, n_success, credited, table,
                                            dist, best, counts, search)


# --------------------------------------------------------------------------------------------------------
# checked wrappers
# --------------------------------------------------------------------------------------------------------


def _check_coupling(coupling) -> int:
    if isinstance(coupling, bool) or not isinstance(coupling, int | np.integer) or coupling < 1:
        raise InputError(f"coupling: expected a positive integer, got {coupling!r}")
    return int(coupling)


def best_stepping_stone_rewards(xy, types, poi_xy, poi_value, poi_radius, poi_need, coupling: int,
                                credit: str = "prefix", while_g_zero: bool = False
                                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``best`` selector's Algorithm 1 reward for every rover (DESIGN.md section 5).

    ``while_g_zero``: a team whose G is above zero gets D for every rover (no search, zero draws).

    Returns ``(rewards (N,), draws (N, coupling - 1) int64, n_success (N,))``: the chosen draw of each rover
    (the first in lexicographic order among the best) and its stepping-stone prefix length (0: D paid).
    InputError when the search would try more than :data:`MAX_BEST_DRAWS` draws.
    """
    args = validate_reward_inputs(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    coupling = _check_coupling(coupling)
    n_rovers = args[1].shape[0]
    check_best_budget(int(np.unique(args[1]).size), coupling)
    n = coupling - 1
    partners = np.zeros((n_rovers, 1, n), dtype=np.int64)
    rewards, kept = np.empty(n_rovers), np.empty(n_rovers, dtype=np.int64)
    n_success, credited = np.empty((n_rovers, 1), dtype=np.int64), np.empty((n_rovers, 1, n), dtype=np.uint8)
    if n == 0:
        from domains.rover import team_difference_rewards

        return team_difference_rewards(*args), partners[:, 0], np.zeros(n_rovers, dtype=np.int64)
    _team_counterfactual_core(*args, partners, get_credit_rule(credit).code, True, bool(while_g_zero), rewards,
                              kept, n_success, credited)
    return rewards, partners[:, 0], kept


def sampled_stepping_stone_rewards(xy, types, poi_xy, poi_value, poi_radius, poi_need, partner_types,
                                   credit: str = "prefix", while_g_zero: bool = False
                                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Algorithm 1 with k draws per rover: ``partner_types`` (N, k, n) holds rover i's draws.

    ``while_g_zero``: a team whose G is above zero gets D for every rover, and no draw is tried.

    Returns ``(rewards (N,), kept (N,), n_success (N, k), credited (N, k, n) bool)``: the largest reward over
    the draws (ties: the first), the kept draw's prefix length, every draw's prefix length, and which
    partners of every draw count as successes under ``credit`` (``prefix`` or ``marginal``).
    """
    args = validate_reward_inputs(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    n_rovers, n_types = args[1].shape[0], args[5].shape[1]
    partners = as_int_array("partner_types", partner_types, 3)
    if partners.shape[0] != n_rovers or partners.shape[1] < 1:
        raise InputError(f"partner_types: expected shape ({n_rovers}, k >= 1, n), got {partners.shape}")
    if partners.size and (partners.min() < 0 or partners.max() >= n_types):
        raise InputError(f"partner_types: types must lie in 0..{n_types - 1}, got {partners.min()}..{partners.max()}")
    rule = get_credit_rule(credit).code
    k, n = partners.shape[1], partners.shape[2]
    rewards, kept = np.empty(n_rovers), np.empty(n_rovers, dtype=np.int64)
    n_success, credited = np.empty((n_rovers, k), dtype=np.int64), np.empty((n_rovers, k, n), dtype=np.uint8)
    _team_counterfactual_core(*args, partners, rule, False, bool(while_g_zero), rewards, kept, n_success, credited)
    return rewards, kept, n_success, credited.astype(bool)

