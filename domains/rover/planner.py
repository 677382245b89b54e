"""The planner reference (docs/design.md#planner): how much G a world allows a team that knows everything.

A centralised heuristic, not a learner. It reads what no rover senses (every POI's requirement, value, radius
and position, every rover's type and start) and plans the whole episode:

- **coalitions**: a POI is served by the ``need_k`` rovers of each type k that can all stand within distance
  1 of it (where the clamped distance is 1 and the POI pays its full value) soonest; they *meet* at the step
  the last of them arrives, the early ones waiting there. A rover is reused in sequence: after a meeting it
  leaves for its next POI from where it stood. A POI no coalition can reach within distance 1 in time is
  still served, at the last step, by the rovers that get closest (within its radius), for the partial value
  ``V m / sum(d)`` the G kernel pays.
- **moves**: a rover heads straight for its POI's centre at ``dmax`` per axis (the largest move the dynamics
  allow: each axis moves by ``clip(target - position, -dmax, dmax)``), stops once within distance 1, and
  holds there until its coalition meets. That is the fewest steps to get there.
- **which POIs, in what order**: a greedy pass commits, one POI at a time, the POI whose coalition scores best
  by value over time (three rules of time: the meeting step, the rover-steps spent, the steps since the
  coalition's first rover was free), with two rules for which rovers fill a coalition (the soonest; or, once
  the meeting step is set by the slowest, the latest that still make it, so fast rovers stay free). The best
  of these passes, of ``restarts`` passes with the scores jittered, and of ``iterations`` steps of a local
  search over the commitment order and over which POIs are served at all (swap two POIs, move one, or leave
  one out or back in; a change is kept unless the plan gets worse) is kept. Plans are compared by their G
  by the G kernel, so a rover that passes another POI on its way counts.

Its trajectories (steps, N, 2) obey the dynamics (every move within ``dmax`` per axis, clamped to
``[0, world_size]``, from ``start``) and are scored by the same G kernel as a learned team
(:func:`planner_reward`). Its own tally of the values it scheduled (:attr:`Plan.value`) never exceeds that G
(a rover that happens to stand near another POI only adds). It is a lower bound on the optimum, not the
optimum: the greedy and the local search can miss better plans, a coalition is filled by a fixed rule (so
with too few steps for a full meeting it can miss the rovers whose way past a second POI pays more), and it
never uses a coalition's waiting time for another POI.

The jitted cores (``_*``) assume valid input; :func:`plan_trajectories` (arrays), :func:`plan` (a
:class:`domains.rover.world.World` or :class:`domains.rover.KernelWorld`), :func:`planner_reward` and
:func:`plan_score` (a list of worlds, as ``cceea.loop.coevolution.score_team`` scores a team) check it and name what is
wrong in one line (:class:`domains.rover.InputError`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numba import njit

from domains.fastexp import exp_elementwise
from domains.rover.rewards import (
    InputError,
    KernelWorld,
    as_float_array,
    global_reward,
    make_scratch,
    poi_value_table_into,
    reward_world,
    table_total,
    validate_reward_inputs,
)
from domains.rover.world import World, max_global_reward

__all__ = ["Plan", "PLAN_DEFAULTS", "plan_trajectories", "plan", "planner_reward", "plan_score"]

#: The planner's search options and their defaults: jittered greedy passes, local-search steps, the jitter's
#: standard deviation (of the log score) and the seed of the jitter and of the local search's moves.
PLAN_DEFAULTS = {"restarts": 24, "iterations": 1500, "jitter": 0.3, "seed": 0}

_NEVER = 1 << 30  # arrival step of a rover that cannot get within distance 1 in time
_N_TIME_RULES = 3  # score = value / (meeting step | rover-steps spent | steps since the first was free)


class Plan(NamedTuple):
    """A planned episode. ``xy`` (steps, N, 2) is what the G kernel scores."""

    xy: np.ndarray  # (steps, N, 2) f8, the post-move states
    value: float  # the planner's own tally of the values it scheduled; G of xy is at least this
    order: np.ndarray  # (n,) i8 the POIs served, in the order their coalitions were committed
    meet: np.ndarray  # (P,) i8 the step (1..steps) each POI is served at, 0 when no coalition serves it


# --------------------------------------------------------------------------------------------------------
# jitted cores
# --------------------------------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _axis_move(x, target, dmax, world_size):
    """One axis of a move toward ``target``: at most ``dmax``, clamped to the world."""
    nx = min(max(x + min(max(target - x, -dmax), dmax), 0.0), world_size)
    while abs(nx - x) > dmax:  # the sum's rounding can leave the move an ulp above dmax: step back
        nx = np.nextafter(nx, x)
    return nx


@njit(cache=True, inline="always")
def _toward(x, y, cx, cy, dmax, world_size):
    """One move straight toward ``(cx, cy)``: at most ``dmax`` per axis, clamped to the world."""
    return _axis_move(x, cx, dmax, world_size), _axis_move(y, cy, dmax, world_size)


@njit(cache=True)
def _approach(x, y, cx, cy, moves, dmax, world_size):
    """Head for ``(cx, cy)`` until within distance 1 or out of ``moves``: ``(moves used, x, y, distance)``."""
    d = math.hypot(cx - x, cy - y)
    k = 0
    while d > 1.0 and k < moves:
        x, y = _toward(x, y, cx, cy, dmax, world_size)
        d = math.hypot(cx - x, cy - y)
        k += 1
    return k, x, y, d


@njit(cache=True)
def _pick(types, kind, n, key, limit, latest, chosen, out, at):
    """Write into ``out[at:at+n]`` the ``n`` rovers of type ``kind`` not yet ``chosen`` with the smallest
    ``key`` below or at ``limit`` (``latest``: the largest); ties go to the lower index. Returns how many
    were found."""
    found = 0
    for _ in range(n):
        best = -1
        for r in range(types.shape[0]):
            if types[r] != kind or chosen[r] or key[r] > limit:
                continue
            if best < 0 or (key[r] > key[best] if latest else key[r] < key[best]):
                best = r
        if best < 0:
            return found
        chosen[best] = True
        out[at + found] = best
        found += 1
    return found


@njit(cache=True)
def _coalition(poi, types, poi_xy, poi_value, poi_radius, poi_need, world_size, steps, dmax, tight,
               pos, free, members, cand_t, cand_x, cand_y, cand_d, chosen):
    """The coalition that serves ``poi`` given every rover's position ``pos`` and free step ``free``.

    Fills ``members[:m]`` and every rover's approach (``cand_t`` arrival step, ``cand_x``/``cand_y`` where
    it stops, ``cand_d`` its distance then) and returns ``(value, meeting step, m)``; value 0 when no
    coalition can observe the POI.
    """
    n_rovers, n_types = types.shape[0], poi_need.shape[1]
    cx, cy = poi_xy[poi, 0], poi_xy[poi, 1]
    radius = poi_radius[poi]
    m = 0
    for k in range(n_types):
        m += poi_need[poi, k]
    if m == 0 or poi_value[poi] <= 0.0 or radius < 1.0:
        return 0.0, 0, 0
    for r in range(n_rovers):
        chosen[r] = False
        cand_t[r] = _NEVER
        if poi_need[poi, types[r]] == 0:
            cand_d[r] = np.inf
            continue
        used, x, y, d = _approach(pos[r, 0], pos[r, 1], cx, cy, steps - free[r], dmax, world_size)
        cand_x[r], cand_y[r], cand_d[r] = x, y, d
        if d <= 1.0:
            cand_t[r] = free[r] + used
    # Everyone within distance 1: the soonest rovers of each type, meeting when the last arrives.
    at = 0
    for k in range(n_types):
        at += _pick(types, k, poi_need[poi, k], cand_t, _NEVER - 1, False, chosen, members, at)
    if at == m:
        meet = 1
        for j in range(m):
            meet = max(meet, cand_t[members[j]])
        if tight:  # the latest rovers that still make the meeting: the fast ones stay free for other POIs
            for r in range(n_rovers):
                chosen[r] = False
            at = 0
            for k in range(n_types):
                at += _pick(types, k, poi_need[poi, k], cand_t, meet, True, chosen, members, at)
        return poi_value[poi], meet, m
    # Nobody in time for all: the closest rovers within the radius at the last step, for a partial value.
    for r in range(n_rovers):
        chosen[r] = False
        cand_d[r] = max(cand_d[r], 1.0)
    at = 0
    for k in range(n_types):
        at += _pick(types, k, poi_need[poi, k], cand_d, radius, False, chosen, members, at)
    if at < m:
        return 0.0, 0, 0
    total_d = 0.0
    for j in range(m):
        total_d += cand_d[members[j]]
    return poi_value[poi] * m / total_d, steps, m


@njit(cache=True)
def _commit(poi, meet, m, members, cand_x, cand_y, pos, free, n_legs, leg_poi, leg_meet, meet_of):
    """Send ``members[:m]`` to ``poi``, meeting at step ``meet``; they are free from there."""
    for j in range(m):
        r = members[j]
        leg_poi[r, n_legs[r]] = poi
        leg_meet[r, n_legs[r]] = meet
        n_legs[r] += 1
        pos[r, 0], pos[r, 1] = cand_x[r], cand_y[r]
        free[r] = meet
    meet_of[poi] = meet


@njit(cache=True)
def _scratch(n_rovers, n_pois):
    """Buffers of a plan: ``(pos, free, n_legs, leg_poi, leg_meet, meet_of, members, cand_t, cand_x,
    cand_y, cand_d, chosen)``."""
    return (np.empty((n_rovers, 2)), np.zeros(n_rovers, np.int64), np.zeros(n_rovers, np.int64),
            np.zeros((n_rovers, max(n_pois, 1)), np.int64), np.zeros((n_rovers, max(n_pois, 1)), np.int64),
            np.zeros(n_pois, np.int64), np.empty(n_rovers, np.int64), np.empty(n_rovers, np.int64),
            np.empty(n_rovers), np.empty(n_rovers), np.empty(n_rovers), np.zeros(n_rovers, np.bool_))


@njit(cache=True)
def _reset(start, s):
    pos, free, n_legs, _, _, meet_of = s[0], s[1], s[2], s[3], s[4], s[5]
    pos[:, :] = start
    free[:] = 0
    n_legs[:] = 0
    meet_of[:] = 0


@njit(cache=True)
def _greedy(start, types, poi_xy, poi_value, poi_radius, poi_need, world_size, steps, dmax, time_rule, tight,
            jitter, order, s):
    """One greedy pass: commit, one at a time, the POI of the best ``value / time`` (times ``jitter[round,
    poi]``). Writes the POIs served into ``order`` and returns ``(total value, how many)``."""
    pos, free, n_legs, leg_poi, leg_meet, meet_of, members, cand_t, cand_x, cand_y, cand_d, chosen = s
    _reset(start, s)
    n_pois = poi_xy.shape[0]
    done = np.zeros(n_pois, np.bool_)
    total = 0.0
    n = 0
    for rnd in range(n_pois):
        best, best_score = -1, 0.0
        for i in range(n_pois):
            if done[i]:
                continue
            value, meet, m = _coalition(i, types, poi_xy, poi_value, poi_radius, poi_need, world_size, steps,
                                        dmax, tight, pos, free, members, cand_t, cand_x, cand_y, cand_d, chosen)
            if value <= 0.0:
                continue
            if time_rule == 0:
                spent = float(meet)
            elif time_rule == 1:
                spent = 0.0
                for j in range(m):
                    spent += meet - free[members[j]]
            else:
                first = meet
                for j in range(m):
                    first = min(first, free[members[j]])
                spent = float(meet - first)
            score = value / max(spent, 1.0) * jitter[rnd, i]
            if score > best_score:
                best, best_score = i, score
        if best < 0:
            break
        value, meet, m = _coalition(best, types, poi_xy, poi_value, poi_radius, poi_need, world_size, steps, dmax,
                                    tight, pos, free, members, cand_t, cand_x, cand_y, cand_d, chosen)
        _commit(best, meet, m, members, cand_x, cand_y, pos, free, n_legs, leg_poi, leg_meet, meet_of)
        done[best] = True
        order[n] = best
        n += 1
        total += value
    return total, n


@njit(cache=True)
def _decode(order, n, active, start, types, poi_xy, poi_value, poi_radius, poi_need, world_size, steps, dmax, tight,
            s):
    """Serve the POIs ``order[:n]`` that are ``active`` in that order, each by its coalition given the plan so
    far (a POI no coalition can observe is passed over). Returns the total value."""
    pos, free, n_legs, leg_poi, leg_meet, meet_of, members, cand_t, cand_x, cand_y, cand_d, chosen = s
    _reset(start, s)
    total = 0.0
    for j in range(n):
        poi = order[j]
        if not active[poi]:
            continue
        value, meet, m = _coalition(poi, types, poi_xy, poi_value, poi_radius, poi_need, world_size, steps, dmax,
                                    tight, pos, free, members, cand_t, cand_x, cand_y, cand_d, chosen)
        if value > 0.0:
            _commit(poi, meet, m, members, cand_x, cand_y, pos, free, n_legs, leg_poi, leg_meet, meet_of)
            total += value
    return total


@njit(cache=True)
def _team_g(start, poi_xy, steps, dmax, world_size, s, xy, kw, rs):
    """G, by the G kernel, of the plan held in ``s``; its trajectory is left in ``xy`` (``kw`` and ``rs``:
    the reward kernel's world record of ``xy`` and its scratch)."""
    _trajectory(start, poi_xy, s[2], s[3], s[4], steps, dmax, world_size, xy)
    poi_value_table_into(xy, kw, rs)
    return table_total(rs.table)


@njit(cache=True)
def _improve(order, active, best_g, moves, start, types, poi_xy, poi_value, poi_radius, poi_need, world_size,
             steps, dmax, tight, s, xy, kw, rs):
    """Local search over the order of the POIs and which of them are served: each row ``(kind, a, b)`` of
    ``moves`` swaps positions a and b (kind 0), moves the POI at a to b (kind 1), or stops or resumes
    serving the POI at a (kind 2: leaving a POI out frees its rovers, and a rover passing by may pay more);
    a change is kept unless G drops. ``order`` and ``active`` end as the best found; returns its G."""
    n = order.shape[0]
    current, trial = order.copy(), order.copy()
    current_active, trial_active = active.copy(), active.copy()
    current_g = best_g
    for it in range(moves.shape[0]):
        kind, a, b = moves[it, 0], moves[it, 1], moves[it, 2]
        if kind < 2 and a == b:
            continue
        trial[:] = current
        trial_active[:] = current_active
        if kind == 0:
            trial[a], trial[b] = current[b], current[a]
        elif kind == 1:
            poi = current[a]
            if a < b:
                trial[a:b] = current[a + 1:b + 1]
            else:
                trial[b + 1:a + 1] = current[b:a]
            trial[b] = poi
        else:
            trial_active[current[a]] = not current_active[current[a]]
        _decode(trial, n, trial_active, start, types, poi_xy, poi_value, poi_radius, poi_need, world_size, steps,
                dmax, tight, s)
        g = _team_g(start, poi_xy, steps, dmax, world_size, s, xy, kw, rs)
        if g >= current_g:
            current[:] = trial
            current_active[:] = trial_active
            current_g = g
            if g > best_g:
                best_g = g
                order[:] = trial
                active[:] = trial_active
    return best_g


@njit(cache=True)
def _trajectory(start, poi_xy, n_legs, leg_poi, leg_meet, steps, dmax, world_size, xy):
    """The states (steps, N, 2) of a plan's legs: each rover heads for its current POI until within
    distance 1, holds until the leg's meeting step, then starts the next leg; after its last, it holds."""
    for r in range(start.shape[0]):
        x, y = start[r, 0], start[r, 1]
        leg = 0
        for t in range(1, steps + 1):
            while leg < n_legs[r] and leg_meet[r, leg] < t:
                leg += 1
            if leg < n_legs[r]:
                cx, cy = poi_xy[leg_poi[r, leg], 0], poi_xy[leg_poi[r, leg], 1]
                if math.hypot(cx - x, cy - y) > 1.0:
                    x, y = _toward(x, y, cx, cy, dmax, world_size)
            xy[t - 1, r, 0] = x
            xy[t - 1, r, 1] = y


@njit(cache=True)
def _plan_core(start, types, poi_xy, poi_value, poi_radius, poi_need, world_size, steps, dmax, jitters, moves):
    """The whole search (see the module docstring): deterministic passes, jittered passes (``jitters``
    (restarts, P, P) score multipliers), then the local search (``moves``) from the best, plans compared by
    their G. Returns ``(xy, value, order, meet)``."""
    n_rovers, n_pois = start.shape[0], poi_xy.shape[0]
    s = _scratch(n_rovers, n_pois)
    xy = np.empty((steps, n_rovers, 2))
    kw = reward_world(xy, types, poi_xy, poi_value, poi_radius, poi_need)
    rs = make_scratch(steps, n_rovers, poi_need, 0)
    ones = np.ones((n_pois, n_pois))
    order = np.empty(n_pois, np.int64)
    best_order = np.arange(n_pois)
    best_g, best_n, best_tight = -1.0, 0, 0
    for rep in range(-1, jitters.shape[0]):
        jitter = ones if rep < 0 else jitters[rep]
        for time_rule in range(_N_TIME_RULES):
            for tight in range(2):
                _, n = _greedy(start, types, poi_xy, poi_value, poi_radius, poi_need, world_size, steps, dmax,
                               time_rule, tight, jitter, order, s)
                g = _team_g(start, poi_xy, steps, dmax, world_size, s, xy, kw, rs)
                if g > best_g:
                    best_g, best_n, best_tight = g, n, tight
                    # the POIs served first, then the rest (none of which a coalition could observe then)
                    seen = np.zeros(n_pois, np.bool_)
                    for j in range(n):
                        best_order[j] = order[j]
                        seen[order[j]] = True
                    j = n
                    for i in range(n_pois):
                        if not seen[i]:
                            best_order[j] = i
                            j += 1
    active = np.ones(n_pois, np.bool_)
    if n_pois > 0 and moves.shape[0] > 0:
        _improve(best_order, active, best_g, moves, start, types, poi_xy, poi_value, poi_radius, poi_need,
                 world_size, steps, dmax, best_tight, s, xy, kw, rs)
        best_n = n_pois
    total = _decode(best_order, best_n, active, start, types, poi_xy, poi_value, poi_radius, poi_need, world_size,
                    steps, dmax, best_tight, s)
    meet_of = s[5]
    served = np.empty(n_pois, np.int64)
    n = 0
    for j in range(best_n):
        if meet_of[best_order[j]] > 0:
            served[n] = best_order[j]
            n += 1
    _trajectory(start, poi_xy, s[2], s[3], s[4], steps, dmax, world_size, xy)
    return xy, total, served[:n].copy(), meet_of.copy()


# --------------------------------------------------------------------------------------------------------
# checked wrappers
# --------------------------------------------------------------------------------------------------------


def _count(name: str, value, lo: int) -> int:
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer) or value < lo:
        raise InputError(f"{name}: expected an integer >= {lo}, got {value!r}")
    return int(value)


def _positive(name: str, value) -> float:
    if (isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer | np.floating)
            or not math.isfinite(value) or value <= 0):
        raise InputError(f"{name}: expected a positive number, got {value!r}")
    return float(value)


def plan_trajectories(start, types, poi_xy, poi_value, poi_radius, poi_need, world_size: float, steps: int,
                      dmax: float, *, restarts: int = PLAN_DEFAULTS["restarts"],
                      iterations: int = PLAN_DEFAULTS["iterations"], jitter: float = PLAN_DEFAULTS["jitter"],
                      seed: int = PLAN_DEFAULTS["seed"]) -> Plan:
    """Plan an episode of a world given as arrays (the fields of :class:`domains.rover.KernelWorld`).

    ``restarts`` jittered greedy passes (their log scores perturbed by normals of standard deviation
    ``jitter``) and ``iterations`` local-search steps, drawn from ``seed``: the same arguments give the same
    plan. Raises :class:`InputError` naming a bad argument.
    """
    start = as_float_array("start", start, 2, 2)
    _, types, poi_xy, poi_value, poi_radius, poi_need = validate_reward_inputs(
        start[None], types, poi_xy, poi_value, poi_radius, poi_need)
    world_size = _positive("world_size", world_size)
    steps = _count("steps", steps, 1)
    dmax = _positive("dmax", dmax)
    restarts = _count("restarts", restarts, 0)
    iterations = _count("iterations", iterations, 0)
    seed = _count("seed", seed, 0)
    if not (isinstance(jitter, int | float | np.integer | np.floating) and not isinstance(jitter, bool)
            and math.isfinite(jitter) and jitter >= 0):
        raise InputError(f"jitter: expected a number >= 0, got {jitter!r}")
    if start.size and (start.min() < 0 or start.max() > world_size):
        raise InputError(f"start: rover starts must lie in the world [0, {world_size:g}]^2, got coordinates "
                         f"{start.min():g}..{start.max():g}")
    n_pois = poi_xy.shape[0]
    rng = np.random.default_rng(seed)
    jitters = exp_elementwise(float(jitter) * rng.standard_normal((restarts, n_pois, n_pois)))
    moves = np.column_stack([rng.integers(0, 3, iterations), rng.integers(0, max(n_pois, 1), (iterations, 2))])
    xy, value, order, meet = _plan_core(start, types, poi_xy, poi_value, poi_radius, poi_need, world_size, steps,
                                        dmax, jitters, np.ascontiguousarray(moves, dtype=np.int64))
    return Plan(xy, float(value), order, meet)


def _arrays(world: World | KernelWorld) -> KernelWorld:
    if isinstance(world, World):
        return world.kernel_world()
    if isinstance(world, KernelWorld):
        return world
    raise InputError(f"world: expected a domains.rover.world.World or a domains.rover.KernelWorld, got "
                     f"{type(world).__name__}")


def plan(world: World | KernelWorld, **options) -> Plan:
    """Plan an episode of ``world`` (options as :func:`plan_trajectories`)."""
    w = _arrays(world)
    return plan_trajectories(w.start, w.types, w.poi_xy, w.poi_value, w.poi_radius, w.poi_need, w.world_size,
                             w.steps, w.dmax, **options)


def planner_reward(world: World | KernelWorld, **options) -> float:
    """G of the planned episode of ``world``, by the G kernel (:func:`domains.rover.global_reward`)."""
    w = _arrays(world)
    return global_reward(plan(w, **options).xy, w.types, w.poi_xy, w.poi_value, w.poi_radius, w.poi_need)


def plan_score(worlds: list[World], on_world: Callable[[], None] | None = None,
               **options) -> tuple[float, float | None]:
    """The planner's mean G over ``worlds`` and its G normalised by the worlds' total ``G_max`` (None when
    that is 0), the two numbers ``cceea.loop.coevolution.score_team`` gives a learned team on the same worlds.
    ``on_world`` (a progress bar's step) is called after each world is planned."""
    if not worlds:
        raise InputError("worlds: expected at least one world to plan")
    gs = []
    for w in worlds:
        gs.append(planner_reward(w, **options))
        if on_world is not None:
            on_world()
    total_max = sum(max_global_reward(w) for w in worlds)
    return float(np.mean(gs)), (float(sum(gs) / total_max) if total_max > 0 else None)


def source_digest() -> str:
    """SHA-256 of the planner's source and of the reward kernels' it is scored by: a cached planner figure
    stays valid while this is unchanged."""
    import hashlib
    from pathlib import Path

    from domains.rover import rewards

    h = hashlib.sha256(Path(__file__).read_bytes())
    h.update(Path(rewards.__file__).read_bytes())
    return h.hexdigest()
