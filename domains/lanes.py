"""Teams in SIMD lanes: the ``kernel.precision: fast`` rollout of a block of teams at once.

A block of L teams is rolled out together, teams innermost (structure of arrays on flat buffers): value v
of lane l sits at ``buffer[v * L + l]``, so every loop over lanes is a loop LLVM vectorises. The design is
commit 7ce0ad6's, which was bit-identical to one team at a time and measured slower, because each lane
still called the scalar library ``exp``; here tanh and the sigmoid go through
:func:`domains.fastexp.exp_fast`, which vectorises.

Each lane's arithmetic depends on its own team only, and a lane's operations are the same IEEE operations
whether LLVM runs them in a vector register or in the scalar remainder loop (no fused multiply-adds, no
reassociation), so a team's trajectory does not depend on which other teams share its block, on the block
size or on the chunk (worker) that plays it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from domains.fastexp import sigmoid_fast, tanh_fast
from domains.rover import sense_into

__all__ = ["TEAM_LANES", "sense_block_into", "forward_block_into", "make_block_scratch", "rollout_block_core",
           "rollout_block"]

#: Teams rolled out together by :func:`rollout_block_core`.
TEAM_LANES = 8


@njit(cache=True, inline="always")
def _quadrant_code(dx: float, dy: float) -> float:
    """``domains.rover._quadrant`` as a float 0..3 computed without branches (so a loop over lanes vectorises)."""
    return (1.0 * ((dx <= 0.0) & (dy > 0.0)) + 2.0 * ((dx < 0.0) & (dy <= 0.0))
            + 3.0 * ((dx >= 0.0) & (dy < 0.0)))


@njit(cache=True, inline="always")
def _scatter_quadrants(out, counts, at, lanes, term, quad):
    """Add lane l's ``term[l]`` (and a count of 1) to its quadrant ``quad[l]``'s column, +0.0 to the other three."""
    for k in range(4):
        o = at + k * lanes
        code = float(k)
        for lane in range(lanes):
            hit = quad[lane] == code
            out[o + lane] += term[lane] if hit else 0.0
            counts[o + lane] += 1.0 if hit else 0.0


@njit(cache=True, error_model="numpy")
def sense_block_into(pos, types, poi_xy, poi_value, n_types, out, counts, term, quad, quad_back):
    """``domains.rover.sense_into`` for a block of L teams at once, teams innermost, on flat buffers:
    ``pos[(r * 2 + c) * L + lane]`` (N * 2 * L), ``out`` and ``counts`` ``[(r * (4+4K) + c) * L + lane]``;
    ``term``, ``quad`` and ``quad_back`` (L,) are scratch, and their length is L.

    Each lane's arithmetic is ``sense_into``'s, term for term and in the same order, so every team's sensor
    is bit-identical to its own call. The quadrant a term falls in differs between lanes, so each term is
    added to all four quadrant columns, as itself in its own and as +0.0 in the others (adding +0.0 to a sum
    of non-negative terms changes no bit). What LLVM vectorises here: flat buffers with explicit offsets (not
    numba's strided 2-d indexing), a lane count known only at run time (a constant one is unrolled into
    scalar code), branch-free loops of few arrays each, and the numpy error model (no divide-by-zero
    branch; every divisor is at least 1).
    """
    lanes = term.shape[0]
    n_rovers = types.shape[0]
    n_pois = poi_xy.shape[0]
    n_cols = 4 + 4 * n_types
    for k in range(n_rovers * n_cols * lanes):
        out[k] = 0.0
        counts[k] = 0.0
    for a in range(n_rovers):
        pa = a * 2 * lanes
        oa = a * n_cols * lanes
        for i in range(n_pois):
            px = poi_xy[i, 0]
            py = poi_xy[i, 1]
            v = poi_value[i]
            for lane in range(lanes):
                dx = px - pos[pa + lane]
                dy = py - pos[pa + lanes + lane]
                d = math.sqrt(dx * dx + dy * dy)
                d = d if d >= 1.0 else 1.0
                term[lane] = v / d
                quad[lane] = _quadrant_code(dx, dy)
            _scatter_quadrants(out, counts, oa, lanes, term, quad)
        for b in range(a + 1, n_rovers):
            pb = b * 2 * lanes
            for lane in range(lanes):
                dx = pos[pb + lane] - pos[pa + lane]
                dy = pos[pb + lanes + lane] - pos[pa + lanes + lane]
                d = math.sqrt(dx * dx + dy * dy)
                d = d if d >= 1.0 else 1.0
                term[lane] = 1.0 / d
                quad[lane] = _quadrant_code(dx, dy)
                quad_back[lane] = _quadrant_code(-dx, -dy)
            _scatter_quadrants(out, counts, oa + (4 + 4 * types[b]) * lanes, lanes, term, quad)  # a sees b
            _scatter_quadrants(out, counts, b * n_cols * lanes + (4 + 4 * types[a]) * lanes, lanes, term,
                               quad_back)  # b sees a
    for k in range(n_rovers * n_cols * lanes):
        n = counts[k]
        out[k] = out[k] / n if n > 0.0 else out[k]


@njit(cache=True, error_model="numpy")
def forward_block_into(genomes, g0, state, s0, n_in, hidden, out):
    """One rover's policy in each of L lanes, teams innermost, on flat buffers: gene k of lane l at
    ``genomes[g0 + k * L + l]``, input j at ``state[s0 + j * L + l]``; writes ``out`` (2 * L); ``hidden``
    (H * L) is scratch. L is ``out``'s length over 2.

    Each unit sums its inputs in ``domains.dynamics.forward_into``'s order (zero inputs are not skipped: a
    branch per lane; ``h + 0.0 * w`` is ``h`` but for the sign of a zero sum), then tanh and the sigmoid
    through :func:`domains.fastexp.exp_fast`.
    """
    lanes = out.shape[0] // 2  # a run-time count: LLVM vectorises the lane loops instead of unrolling them
    n_hidden = hidden.shape[0] // lanes
    b1 = g0 + n_in * n_hidden * lanes
    w2 = b1 + n_hidden * lanes
    b2 = w2 + 2 * n_hidden * lanes
    for k in range(n_hidden * lanes):
        hidden[k] = genomes[b1 + k]
    for j in range(n_in):
        sj = s0 + j * lanes
        row = g0 + j * n_hidden * lanes
        for h in range(n_hidden):
            hh = h * lanes
            for lane in range(lanes):
                hidden[hh + lane] += state[sj + lane] * genomes[row + hh + lane]
    for lane in range(lanes):
        out[lane] = genomes[b2 + lane]
        out[lanes + lane] = genomes[b2 + lanes + lane]
    for k in range(n_hidden * lanes):
        hidden[k] = tanh_fast(hidden[k])
    for h in range(n_hidden):
        w0 = w2 + 2 * h * lanes
        for lane in range(lanes):
            t = hidden[h * lanes + lane]
            out[lane] += t * genomes[w0 + lane]
            out[lanes + lane] += t * genomes[w0 + lanes + lane]
    for k in range(2 * lanes):
        out[k] = sigmoid_fast(out[k])


@njit(cache=True, error_model="numpy")
def make_block_scratch(world, n_genes, n_hidden, lanes):
    """Flat scratch of :func:`rollout_block_core` for ``lanes`` teams: ``(genomes (N*G*L), pos (N*2*L), state,
    counts (N*(4+4K)*L), hidden (H*L), out (2*L), term, quad, quad_back (L))``."""
    n_rovers = world.start.shape[0]
    n_in = 4 + 4 * world.poi_need.shape[1]
    return (np.empty(n_rovers * n_genes * lanes), np.empty(n_rovers * 2 * lanes),
            np.empty(n_rovers * n_in * lanes), np.empty(n_rovers * n_in * lanes),
            np.empty(n_hidden * lanes), np.empty(2 * lanes), np.empty(lanes), np.empty(lanes), np.empty(lanes))


@njit(cache=True, error_model="numpy")
def rollout_block_core(genomes, first, world, xy, scratch):
    """Roll out teams ``first .. first + L - 1`` of ``genomes`` (T, N, G) together, one per lane, into ``xy``
    (L, steps, N, 2), L lanes as allocated by :func:`make_block_scratch`. Lanes past the last team repeat it
    (their trajectories are not wanted)."""
    gblock, pos, state, counts, hidden, out, term, quad, quad_back = scratch
    lanes = term.shape[0]
    n_teams = genomes.shape[0]
    n_rovers = world.start.shape[0]
    n_genes = genomes.shape[2]
    n_types = world.poi_need.shape[1]
    n_in = 4 + 4 * n_types
    dmax = world.dmax
    world_size = world.world_size
    for lane in range(lanes):
        t = min(first + lane, n_teams - 1)
        for r in range(n_rovers):
            base = r * n_genes * lanes + lane
            for k in range(n_genes):
                gblock[base + k * lanes] = genomes[t, r, k]
    for r in range(n_rovers):
        for lane in range(lanes):
            pos[2 * r * lanes + lane] = world.start[r, 0]
            pos[(2 * r + 1) * lanes + lane] = world.start[r, 1]
    for s in range(world.steps):
        sense_block_into(pos, world.types, world.poi_xy, world.poi_value, n_types, state, counts, term, quad,
                         quad_back)
        # every rover senses the previous state before any moves: pos is updated after the loop
        for r in range(n_rovers):
            forward_block_into(gblock, r * n_genes * lanes, state, r * n_in * lanes, n_in, hidden, out)
            for lane in range(lanes):
                x = pos[2 * r * lanes + lane] + dmax * (2.0 * out[lane] - 1.0)
                y = pos[(2 * r + 1) * lanes + lane] + dmax * (2.0 * out[lanes + lane] - 1.0)
                xy[lane, s, r, 0] = min(max(x, 0.0), world_size)
                xy[lane, s, r, 1] = min(max(y, 0.0), world_size)
        for r in range(n_rovers):
            for lane in range(lanes):
                pos[2 * r * lanes + lane] = xy[lane, s, r, 0]
                pos[(2 * r + 1) * lanes + lane] = xy[lane, s, r, 1]


@njit(cache=True, error_model="numpy")
def rollout_block(genomes, n_hidden, world, lanes):
    """Trajectories (T, steps, N, 2) of all T teams of ``genomes`` (T, N, G), ``lanes`` at a time."""
    n_teams, n_rovers = genomes.shape[0], genomes.shape[1]
    xy = np.empty((n_teams, world.steps, n_rovers, 2))
    lanes = max(1, min(lanes, n_teams))
    block = np.empty((lanes, world.steps, n_rovers, 2))
    scratch = make_block_scratch(world, genomes.shape[2], n_hidden, lanes)
    for first in range(0, n_teams, lanes):
        rollout_block_core(genomes, first, world, block, scratch)
        for lane in range(min(lanes, n_teams - first)):
            xy[first + lane] = block[lane]
    return xy


@njit(cache=True, error_model="numpy")
def rollout_block_hybrid(genomes, first, world, xy, scratch, state, counts):
    """Experimental: the sensors one team at a time (``sense_into``), the policies in lanes."""

    gblock, pos, stateb, countsb, hidden, out, term, quad, quad_back = scratch
    lanes = term.shape[0]
    n_teams = genomes.shape[0]
    n_rovers = world.start.shape[0]
    n_genes = genomes.shape[2]
    n_types = world.poi_need.shape[1]
    n_in = 4 + 4 * n_types
    dmax = world.dmax
    world_size = world.world_size
    for lane in range(lanes):
        t = min(first + lane, n_teams - 1)
        for r in range(n_rovers):
            base = r * n_genes * lanes + lane
            for k in range(n_genes):
                gblock[base + k * lanes] = genomes[t, r, k]
    for s in range(world.steps):
        for lane in range(lanes):
            prev = world.start if s == 0 else xy[lane, s - 1]
            sense_into(prev, world.types, world.poi_xy, world.poi_value, n_types, state, counts)
            for r in range(n_rovers):
                for j in range(n_in):
                    stateb[(r * n_in + j) * lanes + lane] = state[r, j]
        for r in range(n_rovers):
            forward_block_into(gblock, r * n_genes * lanes, stateb, r * n_in * lanes, n_in, hidden, out)
            for lane in range(lanes):
                px = world.start[r, 0] if s == 0 else xy[lane, s - 1, r, 0]
                py = world.start[r, 1] if s == 0 else xy[lane, s - 1, r, 1]
                x = px + dmax * (2.0 * out[lane] - 1.0)
                y = py + dmax * (2.0 * out[lanes + lane] - 1.0)
                xy[lane, s, r, 0] = min(max(x, 0.0), world_size)
                xy[lane, s, r, 1] = min(max(y, 0.0), world_size)


@njit(cache=True, error_model="numpy")
def rollout_hybrid(genomes, n_hidden, world, lanes):
    n_teams, n_rovers = genomes.shape[0], genomes.shape[1]
    xy = np.empty((n_teams, world.steps, n_rovers, 2))
    lanes = max(1, min(lanes, n_teams))
    block = np.empty((lanes, world.steps, n_rovers, 2))
    scratch = make_block_scratch(world, genomes.shape[2], n_hidden, lanes)
    n_in = 4 + 4 * world.poi_need.shape[1]
    state = np.empty((n_rovers, n_in))
    counts = np.empty((n_rovers, n_in))
    for first in range(0, n_teams, lanes):
        rollout_block_hybrid(genomes, first, world, block, scratch, state, counts)
        for lane in range(min(lanes, n_teams - first)):
            xy[first + lane] = block[lane]
    return xy
