"""Jitted kernels of the policy gradient: log pi of Gaussian actions on the MLP, and its gradient by hand.

The policy of rover r is ``a ~ N(mu(s), diag(sigma_r^2))`` with ``mu`` the MLP of :mod:`domains.dynamics`
(``forward_into``, the very forward pass the rollout used) and ``sigma_r = exp(log_sigma_r)`` per axis.
With ``eps = (a - mu) / sigma``:

    log pi(a | s) = sum_k ( -eps_k^2 / 2 - log_sigma_k - log(2 pi) / 2 )
    d log pi / d mu_k = eps_k / sigma_k,         d log pi / d log_sigma_k = eps_k^2 - 1

and ``mu_k = sigmoid(o_k)`` so ``d mu_k / d o_k = mu_k (1 - mu_k)``; the rest is backpropagation through
``o = b2 + W2^T tanh(W1^T s + b1)``. Gradients are sums over samples in the order given (fixed, so the
numbers do not depend on how many workers played the episodes), divided by the sample count.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from domains.dynamics import _tanh, forward_into

__all__ = ["log_probs_into", "surrogate_gradient_into"]

_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


@njit(cache=True)
def _log_prob(out, action, log_sigma):
    lp = 0.0
    for k in range(2):
        e = (action[k] - out[k]) / math.exp(log_sigma[k])
        lp += -0.5 * e * e - log_sigma[k] - _HALF_LOG_2PI
    return lp


@njit(cache=True)
def log_probs_into(params, log_sigma, obs, actions, n_hidden, out_logp):
    """``out_logp[r, i] = log pi_r(actions[r, i] | obs[r, i])`` for every rover r and sample i.

    ``params`` (N, G) the policies; ``log_sigma`` (N, 2); ``obs`` (N, n, 4+4K); ``actions`` (N, n, 2).
    """
    hidden = np.empty(n_hidden)
    out = np.empty(2)
    for r in range(params.shape[0]):
        for i in range(obs.shape[1]):
            forward_into(params[r], obs[r, i], hidden, out)
            out_logp[r, i] = _log_prob(out, actions[r, i], log_sigma[r])


@njit(cache=True)
def surrogate_gradient_into(params, log_sigma, obs, actions, advantages, logp_old, index, clip, n_hidden, grad,
                            grad_log_sigma):
    """The gradient of the mean surrogate over the samples ``index`` (N, m) of every rover; the count of
    samples whose term was clipped.

    With ``clip < 0`` (REINFORCE) the surrogate is ``A * log pi`` and the gradient ``mean(A grad log pi)``.
    With ``clip >= 0`` (PPO) it is ``min(rho A, clip(rho, 1 - clip, 1 + clip) A)``, ``rho = pi / pi_old``
    (``logp_old`` (N, n)): its gradient is ``rho A grad log pi`` for a sample, or 0 when the clipped branch is
    the smaller one. Writes ``grad`` (N, G) and ``grad_log_sigma`` (N, 2).
    """
    n_rovers, m = index.shape
    n_in = obs.shape[2]
    n_h = n_hidden
    b1 = n_in * n_h
    w2 = b1 + n_h
    b2 = w2 + 2 * n_h
    hidden = np.empty(n_h)
    err = np.empty(n_h)
    out = np.empty(2)
    g_out = np.empty(2)
    clipped = 0
    for r in range(n_rovers):
        g = grad[r]
        genome = params[r]
        for j in range(g.shape[0]):
            g[j] = 0.0
        grad_log_sigma[r, 0] = 0.0
        grad_log_sigma[r, 1] = 0.0
        sig0 = math.exp(log_sigma[r, 0])
        sig1 = math.exp(log_sigma[r, 1])
        for q in range(m):
            i = index[r, q]
            state = obs[r, i]
            forward_into(genome, state, hidden, out)
            adv = advantages[r, i]
            weight = adv
            if clip >= 0.0:
                rho = math.exp(_log_prob(out, actions[r, i], log_sigma[r]) - logp_old[r, i])
                if (adv > 0.0 and rho > 1.0 + clip) or (adv < 0.0 and rho < 1.0 - clip):
                    clipped += 1
                    continue
                weight = rho * adv
            if weight == 0.0:
                continue
            e0 = (actions[r, i, 0] - out[0]) / sig0
            e1 = (actions[r, i, 1] - out[1]) / sig1
            grad_log_sigma[r, 0] += weight * (e0 * e0 - 1.0)
            grad_log_sigma[r, 1] += weight * (e1 * e1 - 1.0)
            g_out[0] = weight * e0 / sig0 * out[0] * (1.0 - out[0])
            g_out[1] = weight * e1 / sig1 * out[1] * (1.0 - out[1])
            g[b2] += g_out[0]
            g[b2 + 1] += g_out[1]
            for h in range(n_h):
                t = _tanh(hidden[h])
                g[w2 + 2 * h] += g_out[0] * t
                g[w2 + 2 * h + 1] += g_out[1] * t
                # the hidden unit's error: back through W2, then tanh' = 1 - tanh^2
                err[h] = (g_out[0] * genome[w2 + 2 * h] + g_out[1] * genome[w2 + 2 * h + 1]) * (1.0 - t * t)
                g[b1 + h] += err[h]
            for j in range(n_in):
                x = state[j]
                if x != 0.0:
                    row = j * n_h
                    for h in range(n_h):
                        g[row + h] += x * err[h]
        inv = 1.0 / m
        for j in range(g.shape[0]):
            g[j] *= inv
        grad_log_sigma[r, 0] *= inv
        grad_log_sigma[r, 1] *= inv
    return clipped
