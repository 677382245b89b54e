"""The rollout: a team of policies moving through one world, step by step, in one kernel.

Each step every rover senses the current positions (the domain's sensor, :mod:`domains.rover.sensors`),
its policy gives ``(ox, oy)`` in [0, 1]^2 (:mod:`domains.rover.policy`), and all move at once by the move
rule :func:`move`: ``dmax * (2 * clip(o, 0, 1) - 1)`` per axis, clamped to ``[0, world_size]``
(docs/design.md#world). The trajectory kept is the ``steps`` post-move states, what the reward kernels
score. The sensor sees each POI's value V_i, or, with ``domain.sensed_value: remaining``, what the POI can still
add to G this episode: V_i less the best value it has paid in the states so far (the value rule is the reward
kernels' own, :func:`domains.rover.rewards.value_table_arrays_into`, applied to each new state).
:func:`rollout_into` plays all three ways a team is played:

- **exact**: every policy through :func:`~domains.rover.policy.forward_into` (the library ``exp``);
- **fast** (``kernel.precision: fast``): the whole team's units in one
  :func:`~domains.rover.policy.forward_team_fast_into` pass; each output within a few 1e-16 of exact,
  and trajectories drift apart from there;
- **exploring** (a policy gradient's episodes): the policy's output (exact, or under ``fast`` the team-wide
  pass) is the mean of a Gaussian action ``a = mu(s) + sigma_r * eps``, ``eps`` given (drawn by the caller
  from a stream of its own), and the sensor rows, hidden activations, means and actions are recorded for the
  gradient.

The clip in the move rule is the identity for a policy's own output (a sigmoid lies in [0, 1]), so one
rule serves deterministic and noisy actions alike, and the PettingZoo env moves its rovers with it too.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from domains.rover.policy import forward_into, forward_team_fast_into, policy_layout
from domains.rover.rewards import (
    InputError,
    KernelWorld,
    as_float_array,
    as_int_array,
    scratch_width,
    value_table_arrays_into,
)
from domains.rover.sensors import get_sensor

__all__ = ["PRECISIONS", "SENSED_VALUES", "check_precision", "check_sensed_value", "move", "move_positions",
           "Exploration", "no_exploration", "RolloutScratch", "make_rollout_scratch", "rollout_into", "rollout",
           "rollout_arguments", "checked_kernel_world"]

#: The kernel precisions (``kernel.precision``): ``exact`` (the library ``exp``; the kernels of record) and
#: ``fast`` (:mod:`domains.fastexp`'s vectorisable ``exp``, the whole team's units in one loop).
PRECISIONS: tuple[str, ...] = ("exact", "fast")

#: What value of a POI the sensor reads (``domain.sensed_value``): ``full``, its value V_i (the paper's), or
#: ``remaining``, V_i less the best value the POI has paid in the episode's states so far, so that a POI the
#: team has already observed well reads (nearly) empty. The sensor's width and its kernel are the same.
SENSED_VALUES: tuple[str, ...] = ("full", "remaining")


def check_precision(precision) -> str:
    """``precision`` when it is one of :data:`PRECISIONS`; InputError (one line) otherwise."""
    if precision not in PRECISIONS:
        raise InputError(f"precision: {precision!r} is not one of {', '.join(PRECISIONS)}")
    return precision


def check_sensed_value(sensed_value) -> bool:
    """True for ``remaining``, False for ``full`` (:data:`SENSED_VALUES`); InputError (one line) otherwise."""
    if sensed_value not in SENSED_VALUES:
        raise InputError(f"sensed_value: {sensed_value!r} is not one of {', '.join(SENSED_VALUES)}")
    return sensed_value == "remaining"


@njit(cache=True, inline="always")
def move(x: float, action: float, dmax: float, world_size: float) -> float:
    """The move rule on one axis: ``x + dmax * (2 * clip(action, 0, 1) - 1)``, clamped to the world."""
    x = x + dmax * (2.0 * min(max(action, 0.0), 1.0) - 1.0)
    return min(max(x, 0.0), world_size)


@njit(cache=True)
def _move_all(pos, actions, dmax, world_size, out):
    for r in range(pos.shape[0]):
        out[r, 0] = move(pos[r, 0], actions[r, 0], dmax, world_size)
        out[r, 1] = move(pos[r, 1], actions[r, 1], dmax, world_size)


def move_positions(pos: np.ndarray, actions: np.ndarray, dmax: float, world_size: float) -> np.ndarray:
    """Every rover's position after one step of ``actions`` (N, 2) from ``pos`` (N, 2): :func:`move`."""
    out = np.empty_like(pos)
    _move_all(np.ascontiguousarray(pos, dtype=np.float64), np.ascontiguousarray(actions, dtype=np.float64),
              float(dmax), float(world_size), out)
    return out


class Exploration(NamedTuple):
    """What an exploring rollout reads and records; length-0 arrays everywhere: play deterministically.

    ``sigma`` (N, 2) each rover's noise scale per axis and ``noise`` (S, N, 2) standard normals are read;
    ``obs`` (S, N, W) the sensor rows, ``activations`` (S, N, H) the hidden tanh values, ``means`` (S, N, 2)
    the policy outputs and ``actions`` (S, N, 2) the actions (before clipping) are written.
    """

    sigma: np.ndarray
    noise: np.ndarray
    obs: np.ndarray
    activations: np.ndarray
    means: np.ndarray
    actions: np.ndarray


@njit(cache=True)
def no_exploration():
    """An :class:`Exploration` of length-0 arrays: a deterministic rollout (nothing explored or recorded)."""
    e3 = np.empty((0, 0, 0))
    return Exploration(np.empty((0, 2)), e3, e3, e3, e3, e3)


class RolloutScratch(NamedTuple):
    """Scratch of :func:`rollout_into`, allocated once per batch by :func:`make_rollout_scratch`."""

    state: np.ndarray  # (N, W) the sensor rows of the current step
    sensor: np.ndarray  # (N, W) the sensor's own scratch
    hidden: np.ndarray  # (H,) exact, (N * H,) fast
    out: np.ndarray  # (2,) exact, (2N,) fast
    no_record: np.ndarray  # (0,) the activations a deterministic forward pass keeps: none
    # ``sensed_value: remaining`` only (length 0 otherwise, which turns it off):
    remaining: np.ndarray  # (P,) the value each POI can still add, what the sensor reads
    paid: np.ndarray  # (P, 1) each POI's value in the newest state
    dist: np.ndarray  # (1, P, N), (P, N) i8 and (K, M): the value rule's own scratch
    seen: np.ndarray
    observers: np.ndarray


@njit(cache=True)
def make_rollout_scratch(n_rovers, layout, fast, poi_need, remaining):
    """A :class:`RolloutScratch` for ``n_rovers`` policies of ``layout`` (``fast``: the team-wide pass's)
    in worlds of requirements shaped as ``poi_need`` (P, K); ``remaining``: the sensor reads the value
    each POI can still add (``domain.sensed_value: remaining``)."""
    width = layout.n_inputs
    many = n_rovers if fast else 1
    n_pois = poi_need.shape[0] if remaining else 0
    slots = scratch_width(poi_need) if remaining else 0
    return RolloutScratch(np.empty((n_rovers, width)), np.empty((n_rovers, width)),
                          np.empty(many * layout.n_hidden), np.empty(2 * many), np.empty(0),
                          np.empty(n_pois), np.empty((n_pois, 1)), np.empty((1, n_pois, n_rovers)),
                          np.zeros((n_pois, n_rovers), dtype=np.int64), np.empty((poi_need.shape[1], slots)))


@njit(cache=True)
def rollout_into(genomes, layout, sensor, world, fast, explore, xy, scratch):
    """Play a team of ``genomes`` (N, G) for ``world.steps`` steps into ``xy`` (S, N, 2).

    ``layout`` is the policies' :class:`~domains.rover.policy.PolicyLayout`; ``sensor`` a sensor kernel
    (:data:`domains.rover.sensors.SENSOR_SIGNATURE`); ``fast`` the fast team pass;
    ``explore`` an :class:`Exploration` (:func:`no_exploration`: deterministic); ``scratch`` from
    :func:`make_rollout_scratch` with the same ``fast`` (its ``remaining`` decides what the sensor reads).
    """
    s = scratch
    _rollout(genomes, layout, sensor, world.start, world.types, world.poi_xy, world.poi_value, world.poi_radius,
             world.poi_need, world.steps, world.dmax, world.world_size, fast, explore.sigma, explore.noise,
             explore.obs, explore.activations, explore.means, explore.actions, xy, s.state, s.sensor, s.hidden, s.out,
             s.no_record, s.remaining, s.paid, s.dist, s.seen, s.observers)


@njit(cache=True)
def _rollout(genomes, layout, sensor, start, types, poi_xy, poi_value, poi_radius, poi_need, steps, dmax, world_size,
             fast, sigma, noise, obs, activations, means, actions, xy, state, sensor_scratch, hidden, out, no_record,
             remaining, paid, dist, seen, observers):
    # The step loop takes every array as an argument, not as a field of a record (the world, the exploration,
    # the scratch), as rewards.value_table_arrays_into does, where that measured a quarter faster.
    n_rovers = start.shape[0]
    exploring = sigma.shape[0] > 0
    tracking = remaining.shape[0] > 0
    sensed = remaining if tracking else poi_value
    if tracking:
        remaining[:] = poi_value
    prev = start
    for t in range(steps):
        sensor(prev, types, poi_xy, sensed, poi_radius, poi_need, state, sensor_scratch)
        cur = xy[t]
        if exploring:
            if fast:  # the team pass leaves every unit's tanh in ``hidden`` and every mean in ``out``
                forward_team_fast_into(genomes, state, layout, hidden, out)
            n_hidden = layout.n_hidden
            for r in range(n_rovers):
                obs[t, r, :] = state[r]
                mu = means[t, r]
                if fast:
                    for h in range(n_hidden):
                        activations[t, r, h] = hidden[r * n_hidden + h]
                    mu[0] = out[2 * r]
                    mu[1] = out[2 * r + 1]
                else:
                    forward_into(genomes[r], state[r], layout, hidden, activations[t, r], mu)
                a0 = mu[0] + sigma[r, 0] * noise[t, r, 0]
                a1 = mu[1] + sigma[r, 1] * noise[t, r, 1]
                actions[t, r, 0] = a0
                actions[t, r, 1] = a1
                cur[r, 0] = move(prev[r, 0], a0, dmax, world_size)
                cur[r, 1] = move(prev[r, 1], a1, dmax, world_size)
        elif fast:
            forward_team_fast_into(genomes, state, layout, hidden, out)
            for r in range(n_rovers):
                cur[r, 0] = move(prev[r, 0], out[2 * r], dmax, world_size)
                cur[r, 1] = move(prev[r, 1], out[2 * r + 1], dmax, world_size)
        else:
            for r in range(n_rovers):
                forward_into(genomes[r], state[r], layout, hidden, no_record, out)
                cur[r, 0] = move(prev[r, 0], out[0], dmax, world_size)
                cur[r, 1] = move(prev[r, 1], out[1], dmax, world_size)
        if tracking:
            # the reward kernels' value of every POI in the new state; V_i - best so far is what G can still
            # gain from POI i (a POI's value never exceeds V_i, so this stays >= 0)
            value_table_arrays_into(xy[t:t + 1], types, poi_xy, poi_value, poi_radius, poi_need, paid, dist,
                                    seen, observers)
            for i in range(remaining.shape[0]):
                left = poi_value[i] - paid[i, 0]
                if left < remaining[i]:
                    remaining[i] = left
        prev = cur


@njit(cache=True)
def _rollout_alloc(genomes, layout, sensor, world, fast, remaining):
    xy = np.empty((world.steps, world.start.shape[0], 2))
    rollout_into(genomes, layout, sensor, world, fast, no_exploration(), xy,
                 make_rollout_scratch(world.start.shape[0], layout, fast, world.poi_need, remaining))
    return xy


def checked_kernel_world(world) -> KernelWorld:
    """``world`` (a :class:`~domains.rover.world.World` or its :class:`KernelWorld`) as a kernel world of
    contiguous arrays of the right dtypes, checked (InputError naming the field otherwise)."""
    kw = world if isinstance(world, KernelWorld) else world.kernel_world()
    start = as_float_array("start", kw.start, 2, 2)
    types = as_int_array("types", kw.types, 1)
    poi_xy = as_float_array("poi_xy", kw.poi_xy, 2, 2)
    poi_value = as_float_array("poi_value", kw.poi_value, 1)
    poi_need = as_int_array("poi_need", kw.poi_need, 2)
    n_rovers, n_types = start.shape[0], poi_need.shape[1]
    if types.shape[0] != n_rovers or (types.size and (types.min() < 0 or types.max() >= n_types)):
        raise InputError(f"types: expected {n_rovers} types in 0..{n_types - 1}")
    if poi_value.shape[0] != poi_xy.shape[0] or poi_need.shape[0] != poi_xy.shape[0]:
        raise InputError(f"poi_value, poi_need: one row per POI expected ({poi_xy.shape[0]} POIs)")
    if kw.steps < 1:
        raise InputError(f"steps: expected a positive integer, got {kw.steps!r}")
    return KernelWorld(start, types, poi_xy, poi_value, as_float_array("poi_radius", kw.poi_radius, 1), poi_need,
                       float(kw.world_size), int(kw.steps), float(kw.dmax))


def rollout_arguments(genomes, hidden: int, world, precision: str = "exact", sensor: str = "density",
                      sensed_value: str = "full") -> tuple:
    """The checked arguments of :func:`rollout`'s jitted core (``rollout.jitted(*rollout_arguments(...))``)."""
    kw = checked_kernel_world(world)
    chosen = get_sensor(sensor)
    genomes = as_float_array("genomes", genomes, 2)
    n_rovers, n_types = kw.start.shape[0], kw.poi_need.shape[1]
    layout = policy_layout(chosen.row_width(n_types), hidden)
    if genomes.shape != (n_rovers, layout.length):
        raise InputError(
            f"genomes: expected shape ({n_rovers}, {layout.length}) for {n_rovers} rovers, "
            f"{n_types} types, the {sensor} sensor and hidden={hidden}, got {genomes.shape}"
        )
    return genomes, layout, chosen.kernel, kw, check_precision(precision) == "fast", check_sensed_value(sensed_value)


def rollout(genomes, hidden: int, world, precision: str = "exact", sensor: str = "density",
            sensed_value: str = "full") -> np.ndarray:
    """Trajectory (steps, N, 2) of a team whose rover r follows the policy ``genomes[r]`` in ``world``.

    ``precision`` (:data:`PRECISIONS`): ``exact`` or ``fast``; ``sensor`` a registered sensor name;
    ``sensed_value`` (:data:`SENSED_VALUES`): the POI value the sensor reads, ``full`` or ``remaining``.
    ``world`` is a :class:`domains.rover.world.World` (or its :class:`KernelWorld`). The rovers start at
    ``world.start``, the positions before the first move; the trajectory holds the ``world.steps``
    post-move states, which is what the reward kernels score.
    """
    return _rollout_alloc(*rollout_arguments(genomes, hidden, world, precision, sensor, sensed_value))


rollout.py_func = _rollout_alloc.py_func
rollout.jitted = _rollout_alloc
