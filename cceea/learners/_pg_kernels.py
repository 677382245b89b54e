"""Jitted kernels of the policy gradient: log pi of Gaussian actions on the MLP, and its gradient by hand.

The policy of rover r is ``a ~ N(mu(s), diag(sigma_r^2))`` with ``mu`` the domain's MLP (its one forward
pass, ``domains.rover.forward_into``, the very one the rollout used, with the weights where the domain's
``PolicyLayout`` puts them) and ``sigma_r = exp(log_sigma_r)`` per axis.
With ``eps = (a - mu) / sigma``:

    log pi(a | s) = sum_k ( -eps_k^2 / 2 - log_sigma_k - log(2 pi) / 2 )
    d log pi / d mu_k = eps_k / sigma_k,         d log pi / d log_sigma_k = eps_k^2 - 1

and ``mu_k = sigmoid(o_k)`` so ``d mu_k / d o_k = mu_k (1 - mu_k)``; the rest is backpropagation through
``o = b2 + W2^T tanh(W1^T s + b1)``. Gradients are sums over samples in the order given (fixed, so the
numbers do not depend on how many workers played the episodes), divided by the sample count.

At the weights that played the episodes, the rollout's recorded hidden activations and means stand in for
the forward pass (``cached``): REINFORCE's one step and PPO's first minibatch need no forward pass at all.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from domains.rover import forward_into

__all__ = ["log_probs_into", "policy_log_probs_into", "surrogate_gradient_into"]

_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


@njit(cache=True)
def _log_prob(mean, action, sigma0, sigma1, log_sigma):
    e0 = (action[0] - mean[0]) / sigma0
    e1 = (action[1] - mean[1]) / sigma1
    return -0.5 * (e0 * e0 + e1 * e1) - log_sigma[0] - log_sigma[1] - 2.0 * _HALF_LOG_2PI


@njit(cache=True)
def log_probs_into(means, actions, log_sigma, out_logp):
    """``out_logp[r, i] = log pi_r(actions[i, r])`` for Gaussians of mean ``means`` (n, N, 2) and
    ``exp(log_sigma)`` (N, 2): the log-probabilities of the actions under the policies that chose them."""
    for r in range(means.shape[1]):
        s0, s1 = math.exp(log_sigma[r, 0]), math.exp(log_sigma[r, 1])
        for i in range(means.shape[0]):
            out_logp[r, i] = _log_prob(means[i, r], actions[i, r], s0, s1, log_sigma[r])


@njit(cache=True)
def policy_log_probs_into(params, layout, log_sigma, obs, actions, out_logp):
    """``out_logp[r, i] = log pi_r(actions[i, r] | obs[i, r])`` through the MLP with weights ``params``
    (N, G) laid out as ``layout`` (a ``PolicyLayout``); ``obs`` (n, N, W), ``actions`` (n, N, 2)."""
    pre = np.empty(layout.n_hidden)
    act = np.empty(layout.n_hidden)
    mean = np.empty(2)
    for r in range(params.shape[0]):
        s0, s1 = math.exp(log_sigma[r, 0]), math.exp(log_sigma[r, 1])
        for i in range(obs.shape[0]):
            forward_into(params[r], obs[i, r], layout, pre, act, mean)
            out_logp[r, i] = _log_prob(mean, actions[i, r], s0, s1, log_sigma[r])


@njit(cache=True)
def surrogate_gradient_into(params, layout, log_sigma, obs, actions, activations, means, cached, advantages,
                            logp_old, index, clip, grad, grad_log_sigma):
    """The gradient of the mean surrogate over the samples ``index`` (N, m) of every rover; the count of
    samples whose term was clipped.

    ``params`` (N, G) are laid out as ``layout`` (a ``PolicyLayout``).
    Samples are rows of the episodes' arrays, ``i = e * S + t``: ``obs`` (n, N, W), ``actions``
    (n, N, 2), per rover ``advantages`` and ``logp_old`` (N, n). With ``cached`` the policies are the ones
    that played, and their recorded ``activations`` (n, N, H) and ``means`` (n, N, 2) replace the forward
    pass; otherwise it is recomputed from ``params``.

    With ``clip < 0`` (REINFORCE) the surrogate is ``A * log pi`` and the gradient ``mean(A grad log pi)``.
    With ``clip >= 0`` (PPO) it is ``min(rho A, clip(rho, 1 - clip, 1 + clip) A)``, ``rho = pi / pi_old``:
    its gradient is ``rho A grad log pi`` for a sample, or 0 when the clipped branch is the smaller one.
    Writes ``grad`` (N, G) and ``grad_log_sigma`` (N, 2).
    """
    n_rovers, m = index.shape
    n_in = layout.n_inputs
    n_h = layout.n_hidden
    b1 = layout.b1
    w2 = layout.w2
    b2 = layout.b2
    pre = np.empty(n_h)
    act_buf = np.empty(n_h)
    mean_buf = np.empty(2)
    err = np.empty(n_h)
    clipped = 0
    for r in range(n_rovers):
        g = grad[r]
        genome = params[r]
        for j in range(g.shape[0]):
            g[j] = 0.0
        gs0 = 0.0
        gs1 = 0.0
        sig0 = math.exp(log_sigma[r, 0])
        sig1 = math.exp(log_sigma[r, 1])
        for q in range(m):
            i = index[r, q]
            state = obs[i, r]
            if cached:
                act = activations[i, r]
                mean = means[i, r]
            else:
                forward_into(genome, state, layout, pre, act_buf, mean_buf)
                act = act_buf
                mean = mean_buf
            adv = advantages[r, i]
            weight = adv
            if clip >= 0.0:
                rho = math.exp(_log_prob(mean, actions[i, r], sig0, sig1, log_sigma[r]) - logp_old[r, i])
                if (adv > 0.0 and rho > 1.0 + clip) or (adv < 0.0 and rho < 1.0 - clip):
                    clipped += 1
                    continue
                weight = rho * adv
            if weight == 0.0:
                continue
            e0 = (actions[i, r, 0] - mean[0]) / sig0
            e1 = (actions[i, r, 1] - mean[1]) / sig1
            gs0 += weight * (e0 * e0 - 1.0)
            gs1 += weight * (e1 * e1 - 1.0)
            go0 = weight * e0 / sig0 * mean[0] * (1.0 - mean[0])
            go1 = weight * e1 / sig1 * mean[1] * (1.0 - mean[1])
            g[b2] += go0
            g[b2 + 1] += go1
            for h in range(n_h):
                t = act[h]
                g[w2 + 2 * h] += go0 * t
                g[w2 + 2 * h + 1] += go1 * t
                # the hidden unit's error: back through W2, then tanh' = 1 - tanh^2
                err[h] = (go0 * genome[w2 + 2 * h] + go1 * genome[w2 + 2 * h + 1]) * (1.0 - t * t)
                g[b1 + h] += err[h]
            # the input weights, W1[j, h] at j * H + h: each a sum over the samples in order; the loop over h
            # runs the H sums side by side, which vectorises without reordering any of them (no fastmath)
            for j in range(n_in):
                x = state[j]
                row = j * n_h
                for h in range(n_h):
                    g[row + h] += x * err[h]
        inv = 1.0 / m
        for j in range(g.shape[0]):
            g[j] *= inv
        grad_log_sigma[r, 0] = gs0 * inv
        grad_log_sigma[r, 1] = gs1 * inv
    return clipped
