"""Sensing and reward kernels of the heterogeneous, tightly-coupled rover domain.

Everything here is a pure function of numpy arrays (docs/design.md#world, #rewards, #kernel-contract). The jitted cores
(``_*_core`` and the kernels without a leading underscore that take scratch buffers) assume valid input;
the public names of the kernel contract (:func:`sense`, :func:`global_reward`, :func:`difference_reward`,
:func:`dpp_reward`) are thin checked wrappers that coerce dtypes, validate shapes and values, and then call
the jitted core. Each wrapper carries the core's pure-Python version as ``.py_func`` and the jitted
dispatcher as ``.jitted``, so tests can compare the two. The team kernel that applies a shaper to every
rover of a team (Algorithm 1 with its options included) is :mod:`domains.rover.teams`; the one prefix
rule of Algorithm 1 that every caller shares is :func:`first_paying_prefix` here.

Array conventions (all C-contiguous):

======================  ===========  ======================================================
name                    shape/dtype  meaning
======================  ===========  ======================================================
``xy``                  (S, N, 2) f8 rover positions in each of the S post-move states
``pos``                 (N, 2) f8    rover positions in one state
``types``               (N,) i8      rover type, 0 .. K-1
``poi_xy``              (P, 2) f8    POI positions
``poi_value``           (P,) f8      POI values V_i
``poi_radius``          (P,) f8      observation radii R_i
``poi_need``            (P, K) i8    rovers of each type POI i needs (row sums: coupling m)
``partner_types``       (n,) i8      types of counterfactual partners (D++)
======================  ===========  ======================================================

Distances are clamped below at 1, a rover observes POI i when its clamped distance is at most R_i, and a
POI pays ``V_i / mean(d)`` over the ``need_ik`` closest observers of every type k when every type's need is
met, 0 otherwise. G sums each POI's best value over the trajectory. A POI whose need row sums to 0 pays 0.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = [
    "InputError",
    "KernelWorld",
    "MODE_GLOBAL",
    "MODE_DIFFERENCE",
    "MODE_STEPPING_STONE",
    "RewardScratch",
    "as_float_array",
    "as_int_array",
    "difference_from_table",
    "difference_with",
    "dpp_gain_with",
    "dpp_gain_from_table",
    "first_paying_prefix",
    "make_scratch",
    "observation_reach",
    "reach_distance",
    "PoiOutcomes",
    "poi_outcomes",
    "poi_value_table_into",
    "value_table_arrays_into",
    "reward_world",
    "global_reward",
    "difference_reward",
    "dpp_reward",
    "stepping_stone_given_d",
    "stepping_stone_with",
    "stepping_stone_reward",
    "poi_value_table",
    "table_total",
    "validate_reward_inputs",
    "writable",
]


class InputError(ValueError):
    """Bad array input to a domain function: the message names the argument and what is allowed."""


class KernelWorld(NamedTuple):
    """Everything the jitted rollout and reward kernels read of one world, as one record.

    A numba-compatible named tuple (``domains.rover.world.World.kernel_world()`` builds it), so a kernel takes one
    argument instead of ten, and a new world feature is a new field here plus the kernels that read it.
    """

    start: np.ndarray  # (N, 2) f8 rover positions before the first move
    types: np.ndarray  # (N,) i8 rover types
    poi_xy: np.ndarray  # (P, 2) f8
    poi_value: np.ndarray  # (P,) f8
    poi_radius: np.ndarray  # (P,) f8
    poi_need: np.ndarray  # (P, K) i8
    world_size: float  # side of the square world; positions are clamped to [0, world_size]
    steps: int  # steps per episode
    dmax: float  # largest move per axis per step


# --------------------------------------------------------------------------------------------------------
# jitted cores
# --------------------------------------------------------------------------------------------------------


# The team kernel's reward modes (domains.rover.teams.team_rewards_into), one per kind of shaper of
# ``domains.rover.shapers.SHAPERS``; here, below both the team kernel and its prefix pass, so each reads the same.
MODE_GLOBAL = 0  # every rover gets G
MODE_DIFFERENCE = 1  # D_i
MODE_STEPPING_STONE = 2  # Algorithm 1: D, or the D++ of counterfactual partners when that beats D

# No counterfactual partners: never indexed, since partners are read only when their distance is >= 0.
_NO_PARTNERS = np.zeros(0, dtype=np.int64)


@njit(cache=True, inline="always")
def observation_reach(radius: float) -> float:
    """The squared distance within which :func:`reach_distance` takes a square root, for a POI of radius
    ``radius``: ``radius**2`` with a margin of 1e-9, far above the rounding of either side, so a rover it
    rules out is truly beyond the radius."""
    return radius * radius * (1.0 + 1e-9)


@njit(cache=True, inline="always")
def reach_distance(dx: float, dy: float, reach: float) -> float:
    """The observation rule's distance of a rover at offset ``(dx, dy)`` from a POI: ``max(|(dx, dy)|, 1)``
    when its square is within ``reach`` (:func:`observation_reach`), else +inf (it compares as "beyond" with
    everything it is compared with). The rover observes the POI when the result is at most the radius; every
    kernel that asks whether a rover observes a POI asks it through these two functions."""
    d2 = dx * dx + dy * dy
    if d2 <= reach:
        d = math.sqrt(d2)
        return d if d > 1.0 else 1.0
    return np.inf


@njit(cache=True)
def _poi_step_value(dist_row, types, poi, poi_value, poi_radius, poi_need, exclude, extra_d, extra_counts, observers):
    """Value of POI ``poi`` in one state, from ``dist_row`` (N,), every rover's clamped distance to it.

    ``exclude``: a rover index left out of the state (-1 for none). ``extra_counts[k]`` counterfactual
    partners of type k observe from clamped distance ``extra_d`` (ignored when ``extra_d < 0``).
    ``observers`` (K, M) is scratch holding, per type, the ``need_k`` smallest observer distances in order.
    """
    n_types = poi_need.shape[1]
    radius = poi_radius[poi]
    total = 0
    for k in range(n_types):
        nk = poi_need[poi, k]
        if nk > 0:
            total += nk
            for j in range(nk):
                observers[k, j] = np.inf
    if total == 0:
        return 0.0
    if extra_d >= 0.0 and extra_d <= radius:
        # Partners all stand at one distance, so they fill the front of each type's buffer.
        for k in range(n_types):
            c = min(extra_counts[k], poi_need[poi, k])
            for j in range(c):
                observers[k, j] = extra_d
    for r in range(types.shape[0]):
        if r == exclude:
            continue
        k = types[r]
        nk = poi_need[poi, k]
        if nk == 0:
            continue
        d = dist_row[r]
        if d <= radius and d < observers[k, nk - 1]:
            j = nk - 1
            while j > 0 and observers[k, j - 1] > d:
                observers[k, j] = observers[k, j - 1]
                j -= 1
            observers[k, j] = d
    s = 0.0
    for k in range(n_types):
        for j in range(poi_need[poi, k]):
            if observers[k, j] == np.inf:
                return 0.0
            s += observers[k, j]
    return poi_value[poi] * total / s


@njit(cache=True)
def scratch_width(poi_need):
    """Width of the per-type observer buffer: the largest single-type need (at least 1)."""
    m = 1
    for i in range(poi_need.shape[0]):
        for k in range(poi_need.shape[1]):
            if poi_need[i, k] > m:
                m = poi_need[i, k]
    return m


class RewardScratch(NamedTuple):
    """Scratch of the reward kernels, allocated once per batch of teams by :func:`make_scratch`."""

    table: np.ndarray  # (P, S) f8 every POI's value in every state of the real trajectory
    dist: np.ndarray  # (S, P, N) f8 clamped rover-POI distances, +inf beyond the POI's radius
    seen: np.ndarray  # (P, N) i8 the states in which each rover is within each POI's radius
    observers: np.ndarray  # (K, M) f8 per type, the closest observer distances of one POI in one state
    counts: np.ndarray  # (K,) i8 counterfactual partners per type (the multiset a D++ gain is taken of)
    gains: np.ndarray  # (n,) f8 D++ gains of the prefixes of one draw (Algorithm 1's prefix rule)


@njit(cache=True)
def make_scratch(n_steps, n_rovers, poi_need, n_partners):
    """A :class:`RewardScratch` for trajectories of ``n_steps`` states of ``n_rovers`` rovers and draws of
    ``n_partners`` partners."""
    n_pois, n_types = poi_need.shape
    return RewardScratch(np.empty((n_pois, n_steps)), np.empty((n_steps, n_pois, n_rovers)),
                         np.zeros((n_pois, n_rovers), dtype=np.int64),
                         np.empty((n_types, scratch_width(poi_need))), np.zeros(n_types, dtype=np.int64),
                         np.empty(max(n_partners, 1)))


@njit(cache=True)
def reward_world(xy, types, poi_xy, poi_value, poi_radius, poi_need):
    """The :class:`KernelWorld` of the reward kernels' array arguments, for the trajectory ``xy``.

    The reward kernels never read ``start``, ``world_size`` or ``dmax`` (the rollout alone does): ``start``
    is the first state, a view, so that building the record allocates nothing.
    """
    return KernelWorld(xy[0], types, poi_xy, poi_value, poi_radius, poi_need, 0.0, xy.shape[0], 0.0)


@njit(cache=True)
def poi_value_table_into(xy, world, s):
    """Fill ``s.dist`` (S, P, N) with clamped rover-POI distances (+inf for a rover beyond the POI's radius:
    the kernels only compare those with it) and ``s.table`` (P, S) with every POI's value in every state of
    the real trajectory ``xy``."""
    value_table_arrays_into(xy, world.types, world.poi_xy, world.poi_value, world.poi_radius, world.poi_need,
                            s.table, s.dist, s.seen, s.observers)


@njit(cache=True)
def value_table_arrays_into(xy, types, poi_xy, poi_value, poi_radius, poi_need, table, dist, seen, observers):
    """:func:`poi_value_table_into` on the arrays themselves: ``table`` (P, S), ``dist`` (S, P, N), ``seen``
    (P, N) and ``observers`` (K, M) are a :class:`RewardScratch`'s (for the rollout, which keeps its arrays
    out of records in its step loop)."""
    # The loops take the arrays as arguments, not as fields of the records: measured, a quarter less time than
    # the same loops reading them out of the records (80 tables of the bench's anchor world); likely the
    # reference counts and the aliasing numba assumes of a record's arrays, not established.
    #
    # Two shortcuts that change no number. A rover farther than the radius can only be compared with it, so its
    # entry is +inf (it compares the same) and its square root is not taken: the test on the squared distance
    # has a margin of 1e-9, far above the rounding of either side, so a rover it rules out is truly beyond. And
    # a state where fewer rovers of the needed types are in range than the POI needs is worth 0 without
    # sorting its observers (:func:`_poi_step_value` would leave a slot empty and return 0).
    n_steps, n_rovers = xy.shape[0], xy.shape[1]
    n_types = poi_need.shape[1]
    for i in range(poi_xy.shape[0]):
        px = poi_xy[i, 0]
        py = poi_xy[i, 1]
        radius = poi_radius[i]
        reach = observation_reach(radius)
        need = 0
        for k in range(n_types):
            need += poi_need[i, k]
        for r in range(n_rovers):
            seen[i, r] = 0
        for t in range(n_steps):
            in_range = 0
            for r in range(n_rovers):
                d = reach_distance(xy[t, r, 0] - px, xy[t, r, 1] - py, reach)
                dist[t, i, r] = d
                if d <= radius:
                    seen[i, r] += 1
                    if poi_need[i, types[r]] > 0:
                        in_range += 1
            if in_range < need:
                table[i, t] = 0.0
            else:
                table[i, t] = _poi_step_value(dist[t, i], types, i, poi_value, poi_radius, poi_need, -1, -1.0,
                                              _NO_PARTNERS, observers)


@njit(cache=True, inline="always")
def _best_value(table, i):
    """POI ``i``'s best value over the trajectory, ``max_t table[i, t]`` (0 when it never pays)."""
    best = 0.0
    for t in range(table.shape[1]):
        if table[i, t] > best:
            best = table[i, t]
    return best


@njit(cache=True)
def table_total(table):
    """G from a POI value table: the sum over POIs of each POI's best value over the states."""
    g = 0.0
    for i in range(table.shape[0]):
        g += _best_value(table, i)
    return g


@njit(cache=True, inline="always")
def _best_observed_value(types, poi_value, poi_radius, poi_need, dist, table, counts, observers, agent, i, floor,
                         removing):
    """The larger of ``floor`` and POI ``i``'s best value over the states the agent observes, with the agent
    removed (``removing``: D) or with the partners of ``counts`` at its position (D++). Removing never raises
    a value, so there a state whose value is already at most the running best is skipped. The arrays come
    from the callers, read out of their records once (a field read in a loop costs a reference count)."""
    radius = poi_radius[i]
    best = floor
    for t in range(table.shape[1]):
        d = dist[t, i, agent]
        if d <= radius:
            if removing:
                if table[i, t] > best:
                    v = _poi_step_value(dist[t, i], types, i, poi_value, poi_radius, poi_need, agent, -1.0,
                                        _NO_PARTNERS, observers)
                    if v > best:
                        best = v
            else:
                v = _poi_step_value(dist[t, i], types, i, poi_value, poi_radius, poi_need, -1, d, counts, observers)
                if v > best:
                    best = v
    return best


@njit(cache=True)
def difference_from_table(world, agent, s):
    """D of ``agent``: only POI/state pairs the agent observes can change when it is removed."""
    return difference_with(world.types, world.poi_value, world.poi_radius, world.poi_need, s.table, s.dist, s.seen,
                           s.counts, s.observers, agent)


@njit(cache=True)
def difference_with(types, poi_value, poi_radius, poi_need, table, dist, seen, counts, observers, agent):
    """:func:`difference_from_table` on the world's and the scratch's arrays themselves (what the team kernel
    calls once per rover: arguments cost no reference count, a record's fields do)."""
    d_total = 0.0
    agent_type = types[agent]
    n_steps = table.shape[1]
    for i in range(table.shape[0]):
        if poi_need[i, agent_type] == 0 or seen[i, agent] == 0:
            continue  # the agent is never a counted observer of this POI: removing it changes nothing
        base = _best_value(table, i)
        if base == 0.0:
            continue
        # Removing a rover never raises a value; if a state the agent does not observe already
        # reaches the maximum, the maximum stands.
        radius = poi_radius[i]
        without = 0.0
        for t in range(n_steps):
            if dist[t, i, agent] > radius and table[i, t] > without:
                without = table[i, t]
        if without == base:
            continue
        d_total += base - _best_observed_value(types, poi_value, poi_radius, poi_need, dist, table, counts,
                                               observers, agent, i, without, True)
    return d_total


@njit(cache=True)
def dpp_gain_from_table(world, agent, s):
    """G(z with partners of ``s.counts`` at the agent) - G(z): only states the agent observes can gain."""
    return dpp_gain_with(world.types, world.poi_value, world.poi_radius, world.poi_need, s.table, s.dist, s.seen,
                         s.counts, s.observers, agent)


@njit(cache=True)
def dpp_gain_with(types, poi_value, poi_radius, poi_need, table, dist, seen, counts, observers, agent):
    """:func:`dpp_gain_from_table` on the world's and the scratch's arrays themselves (see
    :func:`difference_with`)."""
    gain = 0.0
    n_types = poi_need.shape[1]
    for i in range(table.shape[0]):
        if seen[i, agent] == 0:
            continue  # partners stand at the agent, which never observes this POI: no state gains
        useful = False
        for k in range(n_types):
            if counts[k] > 0 and poi_need[i, k] > 0:
                useful = True
                break
        if not useful:
            continue  # no partner is of a type this POI counts
        base = _best_value(table, i)
        gain += _best_observed_value(types, poi_value, poi_radius, poi_need, dist, table, counts, observers, agent,
                                     i, base, False) - base
    return gain


@njit(cache=True)
def first_paying_prefix(d, gains, n_partners):
    """Algorithm 1's prefix rule (docs/design.md#algorithm-1, steps 2-4), the one place it is written.

    ``gains[n - 1]`` is the D++ gain (G with the first n partners of the draw minus G, before the division
    by n) of each prefix. Returns ``(reward, n)``: the D++ of the shortest prefix that pays a stepping stone
    and its length n > 0 when the full draw's D++ beats ``d``; ``(d, 0)`` otherwise. Callers may leave the
    gains of the shorter prefixes unset when :func:`draw_beats_d` is False: they are read only when it is
    True.
    """
    if n_partners == 0 or not draw_beats_d(gains[n_partners - 1], n_partners, d):
        return d, 0
    full = gains[n_partners - 1] / n_partners
    prev = 0.0
    for n in range(1, n_partners + 1):
        v = full if n == n_partners else gains[n - 1] / n
        if v > prev:
            return v, n
        prev = v
    return d, 0


@njit(cache=True, inline="always")
def draw_beats_d(full_gain, n_partners, d):
    """Whether a draw's full D++ beats D (step 2 of Algorithm 1); only then are its prefixes tried."""
    return full_gain / n_partners > d


@njit(cache=True)
def stepping_stone_given_d(world, agent, d, partner_types, s):
    """Algorithm 1 for one agent and one draw of partners, its D already computed: ``(reward, n)``.

    n > 0 is the length of the prefix of ``partner_types`` whose D++ was the stepping-stone reward, n = 0
    when the difference reward ``d`` was returned (see :func:`first_paying_prefix`).
    """
    return stepping_stone_with(world.types, world.poi_value, world.poi_radius, world.poi_need, s.table, s.dist,
                               s.seen, s.counts, s.observers, s.gains, agent, d, partner_types)


@njit(cache=True)
def stepping_stone_with(types, poi_value, poi_radius, poi_need, table, dist, seen, counts, observers, gains, agent,
                        d, partner_types):
    """:func:`stepping_stone_given_d` on the world's and the scratch's arrays themselves: what the team kernel
    calls once per rover and draw (a field read out of a record costs a reference count, arguments do not)."""
    n_partners = partner_types.shape[0]
    if n_partners == 0:
        return d, 0
    for k in range(counts.shape[0]):
        counts[k] = 0
    for j in range(n_partners):
        counts[partner_types[j]] += 1
    gains[n_partners - 1] = dpp_gain_with(types, poi_value, poi_radius, poi_need, table, dist, seen, counts, observers,
                                                   agent)
    if draw_beats_d(gains[n_partners - 1], n_partners, d):
        for k in range(counts.shape[0]):
            counts[k] = 0
        for n in range(1, n_partners):
            counts[partner_types[n - 1]] += 1
            gains[n - 1] = dpp_gain_with(types, poi_value, poi_radius, poi_need, table, dist, seen, counts, observers,
                                                   agent)
    return first_paying_prefix(d, gains, n_partners)


@njit(cache=True)
def _global_core(xy, types, poi_xy, poi_value, poi_radius, poi_need):
    world = reward_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    s = make_scratch(xy.shape[0], xy.shape[1], poi_need, 0)
    poi_value_table_into(xy, world, s)
    return table_total(s.table)


@njit(cache=True)
def _difference_core(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent):
    world = reward_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    s = make_scratch(xy.shape[0], xy.shape[1], poi_need, 0)
    poi_value_table_into(xy, world, s)
    return difference_from_table(world, agent, s)


@njit(cache=True)
def _dpp_core(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent, partner_types):
    n = partner_types.shape[0]
    if n == 0:
        return 0.0
    world = reward_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    s = make_scratch(xy.shape[0], xy.shape[1], poi_need, n)
    poi_value_table_into(xy, world, s)
    for j in range(n):
        s.counts[partner_types[j]] += 1
    return dpp_gain_from_table(world, agent, s) / n


@njit(cache=True)
def _stepping_stone_core(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent, partner_types):
    world = reward_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    s = make_scratch(xy.shape[0], xy.shape[1], poi_need, partner_types.shape[0])
    poi_value_table_into(xy, world, s)
    d = difference_from_table(world, agent, s)
    return stepping_stone_given_d(world, agent, d, partner_types, s)


@njit(cache=True)
def _poi_value_table_core(xy, types, poi_xy, poi_value, poi_radius, poi_need):
    world = reward_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    s = make_scratch(xy.shape[0], xy.shape[1], poi_need, 0)
    poi_value_table_into(xy, world, s)
    return s.table


# --------------------------------------------------------------------------------------------------------
# checked wrappers (the kernel contract)
# --------------------------------------------------------------------------------------------------------


def writable(a: np.ndarray) -> np.ndarray:
    """``a``, or a copy of it when it is read-only (as Ray's object store hands arrays out): numba types
    read-only and writable arrays apart, and the sensor kernels' signature takes writable ones."""
    return a if a.flags.writeable else a.copy()


def as_float_array(name: str, a, ndim: int, last: int | None = None) -> np.ndarray:
    """``a`` as a C-contiguous float64 array of ``ndim`` dimensions (and ``last`` entries on the last axis),
    finite; InputError naming ``name`` otherwise (complex, boolean, text or object input included)."""
    try:
        raw = np.asarray(a)
        if raw.dtype.kind in "cbOSUV":
            raise InputError(f"{name}: expected real numbers, got an array of dtype {raw.dtype}")
        arr = np.ascontiguousarray(raw, dtype=np.float64)
    except InputError:
        raise
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected a float array, got {type(a).__name__} ({exc})") from None
    if arr.ndim != ndim or (last is not None and arr.shape[-1] != last):
        want = f"{ndim}-d" + (f" with last axis {last}" if last is not None else "")
        raise InputError(f"{name}: expected a {want} array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: contains NaN or infinite values")
    return writable(arr)


def as_int_array(name: str, a, ndim: int) -> np.ndarray:
    """``a`` as a C-contiguous int64 array of ``ndim`` dimensions (integral floats accepted); InputError
    naming ``name`` otherwise (complex, boolean and fractional input included)."""
    try:
        arr = np.asarray(a)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected an integer array, got {type(a).__name__} ({exc})") from None
    if arr.dtype.kind in "cbOSUV":
        raise InputError(f"{name}: expected integers, got dtype {arr.dtype}")
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        if not (np.issubdtype(arr.dtype, np.floating) and np.all(np.mod(arr, 1) == 0)):
            raise InputError(f"{name}: expected integers, got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.int64)
    if arr.ndim != ndim:
        raise InputError(f"{name}: expected a {ndim}-d integer array, got shape {arr.shape}")
    return writable(arr)


def validate_reward_inputs(xy, types, poi_xy, poi_value, poi_radius, poi_need):
    """Coerce and check the world arrays shared by every reward kernel; return them as contiguous arrays.

    Raises :class:`InputError` naming the offending argument.
    """
    xy = as_float_array("xy", xy, 3, 2)
    types = as_int_array("types", types, 1)
    poi_xy = as_float_array("poi_xy", poi_xy, 2, 2)
    poi_value = as_float_array("poi_value", poi_value, 1)
    poi_radius = as_float_array("poi_radius", poi_radius, 1)
    poi_need = as_int_array("poi_need", poi_need, 2)
    n_rovers, n_pois = xy.shape[1], poi_xy.shape[0]
    if types.shape[0] != n_rovers:
        raise InputError(f"types: length {types.shape[0]} differs from the {n_rovers} rovers of xy (S, N, 2)")
    for name, arr in (("poi_value", poi_value), ("poi_radius", poi_radius)):
        if arr.shape[0] != n_pois:
            raise InputError(f"{name}: length {arr.shape[0]} differs from the {n_pois} POIs of poi_xy")
    if poi_need.shape[0] != n_pois:
        raise InputError(f"poi_need: {poi_need.shape[0]} rows differ from the {n_pois} POIs of poi_xy")
    n_types = poi_need.shape[1]
    if n_types < 1:
        raise InputError("poi_need: needs at least one column (one per rover type)")
    if np.any(poi_radius < 0):
        raise InputError("poi_radius: radii must be non-negative")
    if np.any(poi_value < 0):
        raise InputError("poi_value: values must be non-negative")
    if np.any(poi_need < 0):
        raise InputError("poi_need: requirements must be non-negative counts")
    if types.size and (types.min() < 0 or types.max() >= n_types):
        raise InputError(
            f"types: rover types must lie in 0..{n_types - 1} (poi_need has {n_types} type columns), "
            f"got {types.min()}..{types.max()}"
        )
    if xy.shape[0] < 1:
        raise InputError("xy: the trajectory needs at least one state")
    return xy, types, poi_xy, poi_value, poi_radius, poi_need


def _check_agent(agent, n_rovers: int) -> int:
    if isinstance(agent, bool) or not isinstance(agent, int | np.integer):
        raise InputError(f"agent: expected an integer rover index, got {agent!r}")
    if not 0 <= int(agent) < n_rovers:
        raise InputError(f"agent: index {agent} out of range 0..{n_rovers - 1}")
    return int(agent)


def _check_partners(partner_types, n_types: int) -> np.ndarray:
    p = as_int_array("partner_types", partner_types, 1)
    if p.size and (p.min() < 0 or p.max() >= n_types):
        raise InputError(f"partner_types: types must lie in 0..{n_types - 1}, got {p.min()}..{p.max()}")
    return p


def _with_cores(wrapper, core):
    wrapper.py_func = core.py_func
    wrapper.jitted = core
    return wrapper


def global_reward(xy, types, poi_xy, poi_value, poi_radius, poi_need) -> float:
    """Team reward ``G = sum_i max_t value_i(t)`` over the trajectory ``xy`` (S, N, 2)."""
    args = validate_reward_inputs(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    return float(_global_core(*args))


def difference_reward(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent: int) -> float:
    """Difference reward ``D_i = G(z) - G(z without rover agent)``, the rover removed from every state."""
    args = validate_reward_inputs(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    return float(_difference_core(*args, _check_agent(agent, args[1].shape[0])))


def dpp_reward(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent: int, partner_types) -> float:
    """D++ (eq. 2): ``(G(z with partners) - G(z)) / n`` for n partners of ``partner_types``.

    The partners stand at rover ``agent``'s position in every state. With no partners it is 0.
    """
    args = validate_reward_inputs(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    agent = _check_agent(agent, args[1].shape[0])
    partners = _check_partners(partner_types, args[5].shape[1])
    return float(_dpp_core(*args, agent, partners))


def stepping_stone_reward(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent: int,
                          partner_types) -> tuple[float, int]:
    """Algorithm 1's reward for one rover, given its one draw of ``N_A - 1`` partner types.

    Returns ``(reward, n)``: n > 0 when the D++ of the first n partners was returned as a stepping stone,
    n = 0 when the difference reward was returned (no partners, or no draw beat D).
    """
    args = validate_reward_inputs(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    agent = _check_agent(agent, args[1].shape[0])
    partners = _check_partners(partner_types, args[5].shape[1])
    r, n = _stepping_stone_core(*args, agent, partners)
    return float(r), int(n)


def poi_value_table(xy, types, poi_xy, poi_value, poi_radius, poi_need) -> np.ndarray:
    """Value of every POI in every state, shape (P, S); G is the sum over POIs of the row maxima."""
    return _poi_value_table_core(*validate_reward_inputs(xy, types, poi_xy, poi_value, poi_radius, poi_need))


class PoiOutcomes(NamedTuple):
    """What became of every POI in one episode (:func:`poi_outcomes`), each array of length P."""

    best: np.ndarray  # (P,) f8 the POI's best value over the states (its value table's row maximum)
    observed: np.ndarray  # (P,) bool some rover observed it in some state
    most_observers: np.ndarray  # (P,) i8 the largest number of rovers, of any type, observing it in one state
    satisfied: np.ndarray  # (P,) bool in some state its observers met every type's need (a need of 0 never is)


@njit(cache=True)
def _poi_outcomes_core(xy, types, poi_xy, poi_value, poi_radius, poi_need):
    # The value table's own pass fills the distances and the counts of states observed, so "observes" is the
    # kernels' rule itself; the type counts then decide satisfaction apart from the table, which a test
    # compares with the table's row maxima.
    world = reward_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    s = make_scratch(xy.shape[0], xy.shape[1], poi_need, 0)
    poi_value_table_into(xy, world, s)
    n_pois, n_types = poi_need.shape
    best = np.zeros(n_pois)
    observed = np.zeros(n_pois, dtype=np.bool_)
    most = np.zeros(n_pois, dtype=np.int64)
    satisfied = np.zeros(n_pois, dtype=np.bool_)
    counts = np.zeros(n_types, dtype=np.int64)
    for i in range(n_pois):
        best[i] = _best_value(s.table, i)
        need = 0
        for k in range(n_types):
            need += poi_need[i, k]
        for r in range(xy.shape[1]):
            if s.seen[i, r] > 0:
                observed[i] = True
        for t in range(xy.shape[0]):
            counts[:] = 0
            n = 0
            for r in range(xy.shape[1]):
                if s.dist[t, i, r] <= poi_radius[i]:
                    counts[types[r]] += 1
                    n += 1
            if n > most[i]:
                most[i] = n
            met = need > 0
            for k in range(n_types):
                if counts[k] < poi_need[i, k]:
                    met = False
            if met:
                satisfied[i] = True
    return best, observed, most, satisfied


def poi_outcomes(xy, types, poi_xy, poi_value, poi_radius, poi_need) -> PoiOutcomes:
    """What became of every POI over the trajectory ``xy`` (S, N, 2): its best value, whether any rover
    observed it, the most observers it had in one state, and whether it was satisfied.

    A rover observes POI i when its clamped distance ``max(|rover - poi|, 1)`` is at most R_i, by the reward
    kernels' own test (the same tolerance); a POI is satisfied in a state when its observers include
    ``need_ik`` rovers of every type k, and then it pays (``best > 0`` exactly when ``satisfied``, for V_i > 0).
    """
    best, observed, most, satisfied = _poi_outcomes_core(
        *validate_reward_inputs(xy, types, poi_xy, poi_value, poi_radius, poi_need))
    return PoiOutcomes(best, observed, most, satisfied)


_with_cores(global_reward, _global_core)
_with_cores(difference_reward, _difference_core)
_with_cores(dpp_reward, _dpp_core)
_with_cores(stepping_stone_reward, _stepping_stone_core)
_with_cores(poi_value_table, _poi_value_table_core)
_with_cores(poi_outcomes, _poi_outcomes_core)
