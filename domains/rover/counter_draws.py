"""Counter-based partner draws for ``kernel.precision: fast``: every team's draws in one jitted call.

Under ``exact``, each team draws its partners from its own numpy ``Generator`` (``SeedSequence(seed,
spawn_key=(TEAM, generation, team))``), which costs about 12 us per team to build: 2.7 ms of a 28 ms
paper-size generation with DMCS. Here a team's random numbers come from a counter-based stream instead:
uniform i of team t is ``mix(key(seed, generation, t) + i * golden)``, with ``mix`` the SplitMix64
finaliser (a bijection of 64-bit words with full avalanche) and ``key`` that finaliser chained over the
seed, the ``TEAM`` stream number, the generation and the team index. A team's draws therefore depend only
on (seed, generation, team), never on which worker plays it or which teams share its chunk.

A proposer opts in structurally (``domains`` may not import ``cfselectors``) through a method
``kernel_draw()`` returning ``(kind, params)`` (:data:`DRAW_KINDS`):

- ``"categorical"``, params (N, K): each rover's cumulative distribution (last column exactly 1), partners
  i.i.d. from it;
- ``"dirichlet"``, params (N, K): each rover's concentration; per sample and rover p ~ Dirichlet, then the
  partners i.i.d. Categorical(p). Gamma variates by Marsaglia and Tsang (2000) from Box-Muller normals; a
  concentration below 1 through ``Gamma(a) = Gamma(a + 1) U^(1/a)`` in log space, so tiny shapes cannot
  underflow;
- ``"trace"``, params (N, S, K): per sample and rover one of the S stored posterior samples uniformly,
  then the partners i.i.d. from it.

These draw from the same distributions as the proposers' numpy ``sample_team`` (tests check the
frequencies), not the same numbers. A proposer without ``kernel_draw`` (a multiset proposer, one defined
outside the package) keeps the per-team generators under ``fast`` too.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = ["DRAW_KINDS", "CounterKey", "kernel_draw_of", "counter_uniforms", "counter_partner_samples"]

#: The ``kind`` names a proposer's ``kernel_draw()`` may return, with their kernel codes.
DRAW_KINDS: dict[str, int] = {"categorical": 0, "dirichlet": 1, "trace": 2}

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TEAM_STREAM = np.uint64(5)  # cceea.streams.Stream.TEAM (domains may not import cceea)
_TWO_PI = 2.0 * math.pi


class CounterKey(NamedTuple):
    """What keys a chunk's counter-based draws: the run's seed, the generation, and each team's index."""

    seed: int
    generation: int
    team_ids: np.ndarray  # (T,) int64 the chunk's team indices


@njit(cache=True, inline="always")
def _mix(z):
    z = np.uint64(z)  # numba may type a sum of uint64 as int64, whose shift would be arithmetic
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(cache=True)
def _team_key(seed, generation, team):
    k = _mix(np.uint64(seed) + _GOLDEN)
    k = _mix(k ^ _TEAM_STREAM)
    k = _mix(k ^ np.uint64(generation))
    return _mix(k ^ np.uint64(team))


@njit(cache=True, inline="always")
def _uniform(key, i):
    """Uniform i of a stream, in (0, 1): 53 random bits, offset by half a step so it is never 0."""
    z = _mix(np.uint64(key) + np.uint64(np.uint64(i + 1) * _GOLDEN))
    return (float(z >> _S11) + 0.5) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def counter_uniforms(seed, generation, team, n):
    """The first ``n`` uniforms of team ``team``'s stream in ``generation`` (for tests and inspection)."""
    key = _team_key(seed, generation, team)
    out = np.empty(n)
    for i in range(n):
        out[i] = _uniform(key, i)
    return out


@njit(cache=True)
def _log_gamma_variate(shape, key, c):
    """``(log g, counter)`` for g ~ Gamma(shape, 1), shape >= 1 (Marsaglia-Tsang), uniforms from ``c`` on."""
    d = shape - 1.0 / 3.0
    s = 1.0 / math.sqrt(9.0 * d)
    while True:
        u1 = _uniform(key, c)
        u2 = _uniform(key, c + 1)
        c += 2
        x = math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2)
        v = 1.0 + s * x
        if v <= 0.0:
            continue
        v = v * v * v
        u = _uniform(key, c)
        c += 1
        if math.log(u) < 0.5 * x * x + d - d * v + d * math.log(v):
            return math.log(d) + math.log(v), c


@njit(cache=True)
def _categorical(cdf_row, u):
    """Index of the first entry of ``cdf_row`` above ``u`` (the numpy proposers' ``u >= cdf`` count)."""
    k = 0
    for j in range(cdf_row.shape[0]):
        if u >= cdf_row[j]:
            k += 1
    return min(k, cdf_row.shape[0] - 1)


@njit(cache=True)
def _draw_into(kind, params, seed, generation, team_ids, out, weights, cdf):
    n_teams, n_rovers, n_samples, n_partners = out.shape
    n_types = weights.shape[0]
    for t in range(n_teams):
        key = _team_key(seed, generation, team_ids[t])
        c = 0
        for s in range(n_samples):
            for r in range(n_rovers):
                if kind == 0:
                    row = params[r, 0]
                elif kind == 2:
                    j = min(int(_uniform(key, c) * params.shape[1]), params.shape[1] - 1)
                    c += 1
                    total = 0.0
                    for k in range(n_types):
                        total += params[r, j, k]
                        cdf[k] = total
                    for k in range(n_types):
                        cdf[k] = cdf[k] / total
                    row = cdf
                else:
                    top = -np.inf
                    for k in range(n_types):
                        a = params[r, 0, k]
                        if a < 1.0:
                            lg, c = _log_gamma_variate(a + 1.0, key, c)
                            lg += math.log(_uniform(key, c)) / a
                            c += 1
                        else:
                            lg, c = _log_gamma_variate(a, key, c)
                        weights[k] = lg
                        top = max(top, lg)
                    total = 0.0
                    for k in range(n_types):
                        total += math.exp(weights[k] - top)
                        cdf[k] = total
                    for k in range(n_types):
                        cdf[k] = cdf[k] / total
                    row = cdf
                for j in range(n_partners):
                    out[t, r, s, j] = _categorical(row, _uniform(key, c))
                    c += 1


def kernel_draw_of(proposer) -> tuple[int, np.ndarray] | None:
    """``(kernel code, params as (N, S, K) float64)`` of a proposer's ``kernel_draw()``, None when it has none
    (or returns None); ValueError (one line) for an unknown kind or params of the wrong shape."""
    method = getattr(proposer, "kernel_draw", None)
    spec = method() if callable(method) else None
    if spec is None:
        return None
    kind, params = spec
    if kind not in DRAW_KINDS:
        raise ValueError(f"kernel_draw: kind {kind!r} is not one of {', '.join(DRAW_KINDS)}")
    params = np.ascontiguousarray(params, dtype=np.float64)
    n_rovers, n_types = int(proposer.n_rovers), int(proposer.n_types)
    want = 3 if kind == "trace" else 2
    if params.ndim != want or params.shape[0] != n_rovers or params.shape[-1] != n_types:
        raise ValueError(f"kernel_draw: {kind} params must have shape ({n_rovers}, {'S, ' if want == 3 else ''}"
                         f"{n_types}), got {params.shape}")
    if want == 2:
        params = params[:, None, :]
    return DRAW_KINDS[kind], params


def counter_partner_samples(proposer, n_partners: int, n_samples: int, key: CounterKey) -> np.ndarray | None:
    """Every team's draws, int64 (T, N, n_samples, n_partners), from the counter-based streams of
    ``key`` (see the module); None when the proposer has no ``kernel_draw`` (draw with generators then)."""
    spec = kernel_draw_of(proposer)
    if spec is None:
        return None
    code, params = spec
    team_ids = np.ascontiguousarray(key.team_ids, dtype=np.int64)
    out = np.zeros((team_ids.shape[0], int(proposer.n_rovers), n_samples, n_partners), dtype=np.int64)
    if n_partners > 0 and team_ids.shape[0] > 0:
        n_types = params.shape[2]
        _draw_into(code, params, int(key.seed), int(key.generation), team_ids, out, np.empty(n_types),
                   np.empty(n_types))
    return out
