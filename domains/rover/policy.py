"""The rovers' policies: the genome layout and the one forward pass.

A policy is a one-hidden-layer perceptron with W inputs (the sensor's width), H tanh units and 2 sigmoid
outputs ``(ox, oy)`` in [0, 1]^2. Its genome is one flat float64 vector laid out as
``W1 (W, H) | b1 (H) | W2 (H, 2) | b2 (2)``, row-major, so populations are plain (pop, G) arrays.
:class:`PolicyLayout` is that layout, the one place where a weight's offset is known: the forward pass,
the fast team pass, the policy gradient and the learners' shape checks all read it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from domains.fastexp import sigmoid_into, tanh_into
from domains.rover.rewards import InputError, as_float_array

__all__ = ["PolicyLayout", "policy_layout", "forward_into", "forward_team_fast_into", "policy_forward"]


class PolicyLayout(NamedTuple):
    """Where each weight of a policy's genome lives (a numba-compatible record of offsets).

    ``W1[j, h]`` is at ``j * n_hidden + h``; ``b1[h]`` at ``b1 + h``; ``W2[h, k]`` at ``w2 + 2 * h + k``;
    ``b2[k]`` at ``b2 + k``; ``length`` weights in all.
    """

    n_inputs: int
    n_hidden: int
    b1: int
    w2: int
    b2: int
    length: int


def policy_layout(n_inputs: int, n_hidden: int) -> PolicyLayout:
    """The layout of a policy with ``n_inputs`` inputs and ``n_hidden`` hidden units."""
    n_inputs, n_hidden = int(n_inputs), int(n_hidden)
    b1 = n_inputs * n_hidden
    w2 = b1 + n_hidden
    b2 = w2 + 2 * n_hidden
    return PolicyLayout(n_inputs, n_hidden, b1, w2, b2, b2 + 2)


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


@njit(cache=True, inline="always")
def _preactivations_into(genome, state, layout, hidden, at):
    """``hidden[at + h] = b1[h] + sum_j state[j] W1[j, h]``, inputs in order (zero inputs skipped)."""
    n_hidden = layout.n_hidden
    b1 = layout.b1
    for h in range(n_hidden):
        hidden[at + h] = genome[b1 + h]
    # Input-major so the weights are read contiguously; each unit still sums its inputs in order.
    # Empty sensor quadrants read 0 and are skipped.
    for j in range(state.shape[0]):
        x = state[j]
        if x != 0.0:
            row = j * n_hidden
            for h in range(n_hidden):
                hidden[at + h] += x * genome[row + h]


@njit(cache=True)
def forward_into(genome, state, layout, hidden, activations, out):
    """Evaluate one policy on one sensor row: writes ``out`` (2,), the sigmoid outputs.

    ``hidden`` (H,) is scratch. ``activations`` (H,) receives the hidden units' tanh values (what a
    gradient at the same weights reuses), or has length 0 to keep none: the sums are the
    same either way, so ``out`` is bit for bit the same.
    """
    _preactivations_into(genome, state, layout, hidden, 0)
    record = activations.shape[0] > 0
    w2 = layout.w2
    o0 = genome[layout.b2]
    o1 = genome[layout.b2 + 1]
    for h in range(layout.n_hidden):
        t = _tanh(hidden[h])
        if record:
            activations[h] = t
        o0 += t * genome[w2 + 2 * h]
        o1 += t * genome[w2 + 2 * h + 1]
    out[0] = _sigmoid(o0)
    out[1] = _sigmoid(o1)


@njit(cache=True, error_model="numpy")
def forward_team_fast_into(genomes, state, layout, hidden, out):
    """Every rover's policy on its sensor row at once, under ``kernel.precision: fast``.

    ``genomes`` (N, G), ``state`` (N, W); writes ``out`` (2N,): rover r's outputs at ``2r, 2r + 1``.
    ``hidden`` (N * H,) is left holding every unit's tanh, rover r's at ``r * H .. r * H + H - 1`` (what an
    exploring rollout records). The pre-activations are the sums of :func:`forward_into`; then one
    loop applies tanh to all N * H units and one the sigmoid to all 2N outputs, both through
    :func:`domains.fastexp.exp_fast`, which LLVM vectorises there (the library ``exp`` does not
    vectorise, and a loop over one rover's 10 units is too short to). The numpy error model drops the
    zero-division check that would keep those loops scalar.
    """
    n_rovers = state.shape[0]
    n_hidden = layout.n_hidden
    w2 = layout.w2
    b2 = layout.b2
    for r in range(n_rovers):
        _preactivations_into(genomes[r], state[r], layout, hidden, r * n_hidden)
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


def policy_forward(genome, state, hidden: int) -> np.ndarray:
    """Outputs ``(ox, oy)`` of one policy for one sensor row (checked, for tests and inspection).

    The policy's input width is the row's length (any sensor's).
    """
    state = as_float_array("state", state, 1)
    genome = as_float_array("genome", genome, 1)
    if isinstance(hidden, bool) or not isinstance(hidden, int | np.integer) or hidden < 1:
        raise InputError(f"hidden: expected a positive integer, got {hidden!r}")
    if state.shape[0] < 1:
        raise InputError("state: expected at least one input")
    layout = policy_layout(state.shape[0], hidden)
    if genome.shape[0] != layout.length:
        raise InputError(f"genome: length {genome.shape[0]} does not match {layout.length} weights for "
                         f"{state.shape[0]} inputs and hidden={hidden}")
    out = np.empty(2)
    forward_into(genome, state, layout, np.empty(int(hidden)), np.empty(0), out)
    return out
