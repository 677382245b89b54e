"""A plain-Python reading of docs/design.md#world, #sensor and #rewards, written independently of the kernels.

Slow and obvious on purpose: angles with atan2, observers sorted, counterfactuals built by editing the
trajectory, G recomputed from scratch for every counterfactual.
"""

from __future__ import annotations

import math

import numpy as np


def clamp_dist(a, b) -> float:
    return max(math.hypot(b[0] - a[0], b[1] - a[1]), 1.0)


def quadrant(dx: float, dy: float) -> int:
    angle = math.degrees(math.atan2(dy, dx)) % 360.0
    return int(angle // 90.0)


def sense(pos, types, poi_xy, poi_value, n_types):
    n = len(pos)
    out = np.zeros((n, 4 + 4 * n_types))
    for a in range(n):
        buckets: dict[int, list[float]] = {}
        for i in range(len(poi_xy)):
            dx, dy = poi_xy[i][0] - pos[a][0], poi_xy[i][1] - pos[a][1]
            buckets.setdefault(quadrant(dx, dy), []).append(poi_value[i] / clamp_dist(pos[a], poi_xy[i]))
        for b in range(n):
            if b == a:
                continue
            dx, dy = pos[b][0] - pos[a][0], pos[b][1] - pos[a][1]
            col = 4 + 4 * int(types[b]) + quadrant(dx, dy)
            buckets.setdefault(col, []).append(1.0 / clamp_dist(pos[a], pos[b]))
        for col, vals in buckets.items():
            out[a, col] = sum(vals) / len(vals)
    return out


def poi_value_in_state(state, poi, poi_xy, poi_value, poi_radius, poi_need) -> float:
    """``state`` is a list of (x, y, type) observers."""
    need = [int(x) for x in poi_need[poi]]
    if sum(need) == 0:
        return 0.0
    chosen = []
    for k, nk in enumerate(need):
        if nk == 0:
            continue
        ds = sorted(clamp_dist((x, y), poi_xy[poi]) for (x, y, t) in state if t == k)
        ds = [d for d in ds if d <= poi_radius[poi]]
        if len(ds) < nk:
            return 0.0
        chosen += ds[:nk]
    return poi_value[poi] * len(chosen) / sum(chosen)


def global_reward_states(states, poi_xy, poi_value, poi_radius, poi_need) -> float:
    g = 0.0
    for i in range(len(poi_xy)):
        g += max(poi_value_in_state(s, i, poi_xy, poi_value, poi_radius, poi_need) for s in states)
    return g


def to_states(xy, types):
    return [[(float(xy[t][r][0]), float(xy[t][r][1]), int(types[r])) for r in range(len(types))]
            for t in range(len(xy))]


def global_reward(xy, types, poi_xy, poi_value, poi_radius, poi_need) -> float:
    return global_reward_states(to_states(xy, types), poi_xy, poi_value, poi_radius, poi_need)


def difference_reward(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent) -> float:
    states = to_states(xy, types)
    without = [[o for r, o in enumerate(s) if r != agent] for s in states]
    return (global_reward_states(states, poi_xy, poi_value, poi_radius, poi_need)
            - global_reward_states(without, poi_xy, poi_value, poi_radius, poi_need))


def dpp_reward(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent, partner_types) -> float:
    if len(partner_types) == 0:
        return 0.0
    states = to_states(xy, types)
    plus = [s + [(s[agent][0], s[agent][1], int(k)) for k in partner_types] for s in states]
    return (global_reward_states(plus, poi_xy, poi_value, poi_radius, poi_need)
            - global_reward_states(states, poi_xy, poi_value, poi_radius, poi_need)) / len(partner_types)


def algorithm1(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent, partner_types):
    """docs/design.md#algorithm-1 with the given draw; returns (reward, prefix length or 0)."""
    args = (xy, types, poi_xy, poi_value, poi_radius, poi_need, agent)
    d = difference_reward(*args)
    if len(partner_types) == 0:
        return d, 0
    full = dpp_reward(*args, partner_types)
    if full <= d:
        return d, 0
    prev = 0.0
    for n in range(1, len(partner_types) + 1):
        v = dpp_reward(*args, partner_types[:n])
        if v > prev:
            return v, n
        prev = v
    return d, 0


def rollout(genomes, hidden, start, types, poi_xy, poi_value, n_types, steps, dmax, world_size):
    n_in = 4 + 4 * n_types
    pos = np.array(start, dtype=float)
    traj = []
    for _ in range(steps):
        state = sense(pos, types, poi_xy, poi_value, n_types)
        new = pos.copy()
        for r in range(len(pos)):
            g = genomes[r]
            w1 = g[: n_in * hidden].reshape(n_in, hidden)
            b1 = g[n_in * hidden: n_in * hidden + hidden]
            w2 = g[n_in * hidden + hidden: n_in * hidden + 3 * hidden].reshape(hidden, 2)
            b2 = g[n_in * hidden + 3 * hidden:]
            h = np.tanh(state[r] @ w1 + b1)
            o = 1.0 / (1.0 + np.exp(-(h @ w2 + b2)))
            new[r] = np.clip(pos[r] + dmax * (2 * o - 1), 0.0, world_size)
        pos = new
        traj.append(pos.copy())
    return np.array(traj)


def best_algorithm1(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent, coupling):
    """The ``best`` selector (docs/design.md#selectors) by brute force: Algorithm 1 for every ordered draw of
    ``coupling - 1`` types from the types present in the team, in lexicographic order, keeping the first
    largest. Returns (reward, draw, prefix length or 0)."""
    import itertools

    present = sorted({int(t) for t in types})
    best = None
    for draw in itertools.product(present, repeat=coupling - 1):
        r, n = algorithm1(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent, list(draw))
        if best is None or r > best[0]:
            best = (r, list(draw), n)
    return best


def marginal_credit(xy, types, poi_xy, poi_value, poi_radius, poi_need, agent, partner_types, n_prefix):
    """docs/design.md#algorithm-1's ``marginal`` rule: partner j of the prefix counts when the prefix's D++ gain
    (before the division by n) drops without it."""
    args = (xy, types, poi_xy, poi_value, poi_radius, poi_need, agent)
    prefix = list(partner_types[:n_prefix])

    def gain(p):
        return dpp_reward(*args, p) * len(p) if p else 0.0

    full = gain(prefix)
    return [j < n_prefix and gain(prefix[:j] + prefix[j + 1:]) < full for j in range(len(partner_types))]


def genome_length(n_types: int, hidden: int) -> int:
    """Weights of one density-sensor MLP: W1 (4+4K, H), b1 (H), W2 (H, 2), b2 (2)."""
    return (4 + 4 * n_types) * hidden + hidden + 2 * hidden + 2
