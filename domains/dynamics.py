"""Rover dynamics: MLP policies as flat weight vectors, and the jitted team rollout.

A policy is a one-hidden-layer perceptron with ``4 + 4K`` inputs (the density sensor), ``hidden`` tanh
units and 2 sigmoid outputs ``(ox, oy)`` in [0, 1]^2. Its genome is one flat float64 vector laid out as
``W1 (n_in, hidden) | b1 (hidden) | W2 (hidden, 2) | b2 (2)``, row-major, so populations are plain
(pop, genome_length) arrays (the team loop that rolls out and scores a batch of teams is
:func:`domains.stepping_stones.play_teams`). Each step, every rover senses the current positions, then all move at once
by ``dmax * (2 * o - 1)``, clamped to ``[0, world_size]`` (DESIGN.md section 2).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from domains.fastexp import sigmoid_into, tanh_into
from domains.rover import InputError, KernelWorld, as_float_array, as_int_array, sense_into

__all__ = ["n_inputs", "genome_length", "policy_forward", "forward_into", "forward_record_into", "rollout",
           "rollout_core", "make_rollout_scratch", "PRECISIONS", "check_precision", "forward_team_fast_into",
           "rollout_core_fast", "make_fast_rollout_scratch"]

#: The kernel precisions (``kernel.precision``): ``exact`` (the library ``exp``; DESIGN.md's kernels) and
#: ``fast`` (:mod:`domains.fastexp`'s vectorisable ``exp``, the whole team's units in one loop).
PRECISIONS: tuple[str, ...] = ("exact", "fast")


def n_inputs(n_types: int) -> int:
    """Sensor width ``4 + 4K``."""
    return 4 + 4 * n_types


def genome_length(n_types: int, hidden: int) -> int:
    """Number of weights of one policy for ``n_types`` types and ``hidden`` hidden units."""
    n_in = n_inputs(n_types)
    return n_in * hidden + hidden + 2 * hidden + 2


@njit(cache=True, inline="always")
def _tanh(x: float) -> float:
    # Through exp: measurably cheaper than math.tanh in this loop, and exact to a few ulp.
    if x > 20.0:
        return 1.0
    if x < -20.0:
        return -1.0
    e = math.exp(2.0 * x)
    return (e - 1.0) / (e + 1.0)


@njit(cache=True, inline="always")
def _sigmoid(x: float) -> float:
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


@njit(cache=True)
def forward_into(genome, state, hidden, out):
    """Evaluate one policy on one sensor row; writes ``out`` (2,). ``hidden`` is scratch (H,)."""
    n_in = state.shape[0]
    n_hidden = hidden.shape[0]
    b1 = n_in * n_hidden
    w2 = b1 + n_hidden
    b2 = w2 + 2 * n_hidden
    for h in range(n_hidden):
        hidden[h] = genome[b1 + h]
    # Input-major so the weights are read contiguously; each unit still sums its inputs in order.
    # Empty sensor quadrants read 0 and are skipped.
    for j in range(n_in):
        x = state[j]
        if x != 0.0:
            row = j * n_hidden
            for h in range(n_hidden):
                hidden[h] += x * genome[row + h]
    o0 = genome[b2]
    o1 = genome[b2 + 1]
    for h in range(n_hidden):
        t = _tanh(hidden[h])
        o0 += t * genome[w2 + 2 * h]
        o1 += t * genome[w2 + 2 * h + 1]
    out[0] = _sigmoid(o0)
    out[1] = _sigmoid(o1)


@njit(cache=True)
def forward_record_into(genome, state, hidden, activations, out):
    """:func:`forward_into` that also keeps the hidden units' tanh ``activations`` (H,): the same sums in
    the same order, so ``out`` is bit for bit what :func:`forward_into` gives (what a gradient reuses)."""
    n_in = state.shape[0]
    n_hidden = hidden.shape[0]
    b1 = n_in * n_hidden
    w2 = b1 + n_hidden
    b2 = w2 + 2 * n_hidden
    for h in range(n_hidden):
        hidden[h] = genome[b1 + h]
    for j in range(n_in):
        x = state[j]
        if x != 0.0:
            row = j * n_hidden
            for h in range(n_hidden):
                hidden[h] += x * genome[row + h]
    o0 = genome[b2]
    o1 = genome[b2 + 1]
    for h in range(n_hidden):
        t = _tanh(hidden[h])
        activations[h] = t
        o0 += t * genome[w2 + 2 * h]
        o1 += t * genome[w2 + 2 * h + 1]
    out[0] = _sigmoid(o0)
    out[1] = _sigmoid(o1)


@njit(cache=True)
def rollout_core(genomes, n_hidden, world, xy, scratch):
    """Run a team for ``world.steps`` steps into ``xy`` (steps, N, 2); ``scratch`` from
    :func:`make_rollout_scratch`."""
    state, counts, hidden, out = scratch
    n_rovers = world.start.shape[0]
    n_types = world.poi_need.shape[1]
    dmax = world.dmax
    world_size = world.world_size
    prev = world.start
    for t in range(world.steps):
        sense_into(prev, world.types, world.poi_xy, world.poi_value, n_types, state, counts)
        cur = xy[t]
        for r in range(n_rovers):
            forward_into(genomes[r], state[r], hidden, out)
            x = prev[r, 0] + dmax * (2.0 * out[0] - 1.0)
            y = prev[r, 1] + dmax * (2.0 * out[1] - 1.0)
            cur[r, 0] = min(max(x, 0.0), world_size)
            cur[r, 1] = min(max(y, 0.0), world_size)
        prev = cur


@njit(cache=True)
def make_rollout_scratch(world, n_hidden):
    """Scratch of :func:`rollout_core`: ``(state, counts (N, 4+4K), hidden (H,), out (2,))``."""
    n_rovers = world.start.shape[0]
    n_in = 4 + 4 * world.poi_need.shape[1]
    return (np.empty((n_rovers, n_in)), np.empty((n_rovers, n_in)), np.empty(n_hidden), np.empty(2))


@njit(cache=True, error_model="numpy")
def forward_team_fast_into(genomes, state, hidden, out):
    """Every rover's policy on its sensor row at once, under ``kernel.precision: fast``.

    ``genomes`` (N, G), ``state`` (N, 4+4K); writes ``out`` (2N,): rover r's outputs at ``2r, 2r + 1``.
    ``hidden`` (N * H,) is scratch; H is its length over N. The pre-activations are summed exactly as in
    :func:`forward_into` (zero inputs skipped); then one loop applies tanh to all N * H units and one the
    sigmoid to all 2N outputs, both through :func:`domains.fastexp.exp_fast`, which LLVM vectorises there
    (the library ``exp`` does not vectorise, and a loop over one rover's 10 units is too short to).
    The numpy error model drops the zero-division check that would keep those loops scalar.
    """
    n_rovers, n_in = state.shape
    n_hidden = hidden.shape[0] // n_rovers
    b1 = n_in * n_hidden
    w2 = b1 + n_hidden
    b2 = w2 + 2 * n_hidden
    for r in range(n_rovers):
        g = genomes[r]
        at = r * n_hidden
        for h in range(n_hidden):
            hidden[at + h] = g[b1 + h]
        for j in range(n_in):
            x = state[r, j]
            if x != 0.0:
                row = j * n_hidden
                for h in range(n_hidden):
                    hidden[at + h] += x * g[row + h]
    tanh_into(hidden, 0, n_rovers * n_hidden)
    for r in range(n_rovers):
        g = genomes[r]
        at = r * n_hidden
        o0 = g[b2]
        o1 = g[b2 + 1]
        for h in range(n_hidden):
            t = hidden[at + h]
            o0 += t * g[w2 + 2 * h]
            o1 += t * g[w2 + 2 * h + 1]
        out[2 * r] = o0
        out[2 * r + 1] = o1
    sigmoid_into(out, 0, 2 * n_rovers)


@njit(cache=True)
def make_fast_rollout_scratch(world, n_hidden):
    """Scratch of :func:`rollout_core_fast`: ``(state, counts (N, 4+4K), hidden (N * H,), out (2N,))``."""
    n_rovers = world.start.shape[0]
    n_in = 4 + 4 * world.poi_need.shape[1]
    return (np.empty((n_rovers, n_in)), np.empty((n_rovers, n_in)), np.empty(n_rovers * n_hidden),
            np.empty(2 * n_rovers))


@njit(cache=True)
def rollout_core_fast(genomes, n_hidden, world, xy, scratch):
    """:func:`rollout_core` under ``kernel.precision: fast`` (:func:`forward_team_fast_into`); ``scratch``
    from :func:`make_fast_rollout_scratch`. Not bit-identical to :func:`rollout_core`: each policy output
    differs from it by at most a few 1e-16 (:mod:`domains.fastexp`), and trajectories drift apart from there."""
    state, counts, hidden, out = scratch
    n_rovers = world.start.shape[0]
    n_types = world.poi_need.shape[1]
    dmax = world.dmax
    world_size = world.world_size
    prev = world.start
    for t in range(world.steps):
        sense_into(prev, world.types, world.poi_xy, world.poi_value, n_types, state, counts)
        forward_team_fast_into(genomes, state, hidden, out)
        cur = xy[t]
        for r in range(n_rovers):
            x = prev[r, 0] + dmax * (2.0 * out[2 * r] - 1.0)
            y = prev[r, 1] + dmax * (2.0 * out[2 * r + 1] - 1.0)
            cur[r, 0] = min(max(x, 0.0), world_size)
            cur[r, 1] = min(max(y, 0.0), world_size)
        prev = cur


@njit(cache=True)
def _rollout_fast_alloc(genomes, n_hidden, world):
    xy = np.empty((world.steps, world.start.shape[0], 2))
    rollout_core_fast(genomes, n_hidden, world, xy, make_fast_rollout_scratch(world, n_hidden))
    return xy


@njit(cache=True)
def _rollout_alloc(genomes, n_hidden, world):
    xy = np.empty((world.steps, world.start.shape[0], 2))
    rollout_core(genomes, n_hidden, world, xy, make_rollout_scratch(world, n_hidden))
    return xy


def policy_forward(genome, state, hidden: int) -> np.ndarray:
    """Outputs ``(ox, oy)`` of one policy for one sensor row (checked, for tests and inspection)."""
    state = as_float_array("state", state, 1)
    genome = as_float_array("genome", genome, 1)
    n_types = (state.shape[0] - 4) // 4
    if state.shape[0] != n_inputs(max(n_types, 0)) or n_types < 1:
        raise InputError(f"state: length must be 4 + 4K for some K >= 1, got {state.shape[0]}")
    if genome.shape[0] != genome_length(n_types, hidden):
        raise InputError(
            f"genome: length {genome.shape[0]} does not match {genome_length(n_types, hidden)} weights "
            f"for {n_types} types and hidden={hidden}"
        )
    out = np.empty(2)
    forward_into(genome, state, np.empty(hidden), out)
    return out


def check_precision(precision) -> str:
    """``precision`` when it is one of :data:`PRECISIONS`; InputError (one line) otherwise."""
    if precision not in PRECISIONS:
        raise InputError(f"precision: {precision!r} is not one of {', '.join(PRECISIONS)}")
    return precision


def rollout(genomes, hidden: int, world, precision: str = "exact") -> np.ndarray:
    """Trajectory (steps, N, 2) of a team whose rover r follows the policy ``genomes[r]`` in ``world``.

    ``precision`` (:data:`PRECISIONS`): ``exact`` is :func:`rollout_core`, ``fast`` :func:`rollout_core_fast`.

    ``world`` is a :class:`domains.world.World` (or its :class:`domains.rover.KernelWorld`). The rovers start
    at ``world.start``, the positions before the first move; the trajectory holds the ``world.steps``
    post-move states, which is what the reward kernels score.
    """
    kw = world if isinstance(world, KernelWorld) else world.kernel_world()
    genomes = as_float_array("genomes", genomes, 2)
    start = as_float_array("start", kw.start, 2, 2)
    types = as_int_array("types", kw.types, 1)
    poi_xy = as_float_array("poi_xy", kw.poi_xy, 2, 2)
    poi_value = as_float_array("poi_value", kw.poi_value, 1)
    poi_need = as_int_array("poi_need", kw.poi_need, 2)
    n_rovers, n_types = start.shape[0], poi_need.shape[1]
    if genomes.shape != (n_rovers, genome_length(n_types, hidden)):
        raise InputError(
            f"genomes: expected shape ({n_rovers}, {genome_length(n_types, hidden)}) for {n_rovers} rovers, "
            f"{n_types} types and hidden={hidden}, got {genomes.shape}"
        )
    if types.shape[0] != n_rovers or (types.size and (types.min() < 0 or types.max() >= n_types)):
        raise InputError(f"types: expected {n_rovers} types in 0..{n_types - 1}")
    if poi_value.shape[0] != poi_xy.shape[0] or poi_need.shape[0] != poi_xy.shape[0]:
        raise InputError(f"poi_value, poi_need: one row per POI expected ({poi_xy.shape[0]} POIs)")
    if kw.steps < 1:
        raise InputError(f"steps: expected a positive integer, got {kw.steps!r}")
    kw = KernelWorld(start, types, poi_xy, poi_value, as_float_array("poi_radius", kw.poi_radius, 1), poi_need,
                     float(kw.world_size), int(kw.steps), float(kw.dmax))
    core = _rollout_fast_alloc if check_precision(precision) == "fast" else _rollout_alloc
    return core(genomes, int(hidden), kw)


rollout.py_func = _rollout_alloc.py_func
rollout.jitted = _rollout_alloc
rollout.fast_py_func = _rollout_fast_alloc.py_func
rollout.fast_jitted = _rollout_fast_alloc
