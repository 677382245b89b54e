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
PPO's later minibatches recompute it with :func:`forward_batch_into`, a rover's minibatch at once and bit for
bit ``forward_into`` (tests/test_pg.py); the backward pass runs the rovers side by side, each sum still in
sample order. :func:`adam_ascent_into` is the optimizer's step, the same elementwise operations numpy did.

Episodes played under ``kernel.precision: fast`` recorded the fast team pass
(:func:`domains.rover.policy.forward_team_fast_into`: the same sums, tanh and sigmoid through
:func:`domains.fastexp.exp_fast`). Their update (``fast``) recomputes the forward pass the same way, and PPO's
probability ratio takes ``exp_fast`` too, so the gradient differentiates the policy that played.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from domains.fastexp import exp_fast, sigmoid_fast, tanh_into
from domains.rover import forward_into
from domains.rover.policy import _sigmoid, _tanh  # the forward pass's own nonlinearities, bit for bit

__all__ = ["adam_ascent_into", "forward_batch_into", "log_probs_into", "policy_log_probs_into",
           "surrogate_gradient_into"]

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
def forward_batch_into(genome, obs, rover, index, layout, inputs, pre, out_act, out_mean, fast=False):
    """:func:`domains.rover.forward_into` of one rover's policy ``genome`` on the samples ``index`` (m,) of
    ``obs`` (n, N, W), all at once: ``out_act[q]`` (H) and ``out_mean[q]`` (2) of sample ``index[q]``;
    ``fast``: the fast team pass's arithmetic instead (the same sums; tanh and sigmoid through ``exp_fast``).

    Bit for bit the forward pass: each unit sums its inputs in input order from its bias, and the outputs
    their units in unit order, through the same tanh and sigmoid. The samples run side by side (scratch
    ``inputs`` (W, m) and ``pre`` (H, m), sample-major), so the multiply-adds vectorise across samples; the
    zero inputs the forward pass skips are added here, which changes no sum (x + 0 * w = x for every x but
    a signed zero, and tanh maps both zeros to +0).
    """
    m = index.shape[0]
    n_in = layout.n_inputs
    n_h = layout.n_hidden
    b1, w2, b2 = layout.b1, layout.w2, layout.b2
    for q in range(m):
        i = index[q]
        for j in range(n_in):
            inputs[j, q] = obs[i, rover, j]
    for h in range(n_h):
        p = pre[h]
        bias = genome[b1 + h]
        for q in range(m):
            p[q] = bias
        for j in range(n_in):
            w = genome[j * n_h + h]
            x = inputs[j]
            for q in range(m):
                p[q] += x[q] * w
    for q in range(m):
        out_mean[q, 0] = genome[b2]
        out_mean[q, 1] = genome[b2 + 1]
    for h in range(n_h):
        p = pre[h]
        if fast:
            tanh_into(p, 0, m)  # one vectorised loop
        else:
            for q in range(m):
                p[q] = _tanh(p[q])
        for q in range(m):
            out_act[q, h] = p[q]
        w0 = genome[w2 + 2 * h]
        w1 = genome[w2 + 2 * h + 1]
        for q in range(m):
            out_mean[q, 0] += p[q] * w0
            out_mean[q, 1] += p[q] * w1
    if fast:
        for q in range(m):
            out_mean[q, 0] = sigmoid_fast(out_mean[q, 0])
            out_mean[q, 1] = sigmoid_fast(out_mean[q, 1])
    else:
        for q in range(m):
            out_mean[q, 0] = _sigmoid(out_mean[q, 0])
            out_mean[q, 1] = _sigmoid(out_mean[q, 1])


@njit(cache=True)
def surrogate_gradient_into(params, layout, log_sigma, obs, actions, activations, means, cached, advantages,
                            logp_old, index, clip, grad, grad_log_sigma, fast=False):
    """The gradient of the mean surrogate over the samples ``index`` (N, m) of every rover; the count of
    samples whose term was clipped.

    ``params`` (N, G) are laid out as ``layout`` (a ``PolicyLayout``).
    Samples are rows of the episodes' arrays, ``i = e * S + t``: ``obs`` (n, N, W), ``actions``
    (n, N, 2), per rover ``advantages`` and ``logp_old`` (N, n). With ``cached`` the policies are the ones
    that played, and their recorded ``activations`` (n, N, H) and ``means`` (n, N, 2) replace the forward
    pass; otherwise it is recomputed from ``params`` (``fast``: as the fast team pass computes it, and PPO's
    ratio through ``exp_fast``; for episodes played under ``kernel.precision: fast``).

    With ``clip < 0`` (REINFORCE) the surrogate is ``A * log pi`` and the gradient ``mean(A grad log pi)``.
    With ``clip >= 0`` (PPO) it is ``min(rho A, clip(rho, 1 - clip, 1 + clip) A)``, ``rho = pi / pi_old``:
    its gradient is ``rho A grad log pi`` for a sample, or 0 when the clipped branch is the smaller one.
    Writes ``grad`` (N, G) and ``grad_log_sigma`` (N, 2).
    """
    n_rovers, m = index.shape
    n_in = layout.n_inputs
    n_h = layout.n_hidden
    n_genes = params.shape[1]
    b1 = layout.b1
    w2 = layout.w2
    b2 = layout.b2
    n_fresh = 0 if cached else m
    # the forward pass at the current weights, every rover's minibatch at once (forward_batch_into)
    inputs = np.empty((n_in, n_fresh))
    pre = np.empty((n_h, n_fresh))
    act_all = np.empty((n_rovers, n_fresh, n_h))
    mean_all = np.empty((n_rovers, n_fresh, 2))
    if not cached:
        for r in range(n_rovers):
            forward_batch_into(params[r], obs, r, index[r], layout, inputs, pre, act_all[r], mean_all[r], fast)
    # The rovers run side by side, lane r their q-th sample: every sum still adds its samples in order, and
    # the loops over rovers vectorise (no fastmath, so nothing is reordered). A clipped sample or a zero
    # weight adds +-0 to sums that start at +0 and so are never -0: it changes nothing, as skipping did.
    acc = np.zeros((n_genes, n_rovers))  # acc[k, r]: the sum of weight k's gradient for rover r
    acc_s0 = np.zeros(n_rovers)
    acc_s1 = np.zeros(n_rovers)
    sig0 = np.empty(n_rovers)
    sig1 = np.empty(n_rovers)
    for r in range(n_rovers):
        sig0[r] = math.exp(log_sigma[r, 0])
        sig1[r] = math.exp(log_sigma[r, 1])
    go0 = np.empty(n_rovers)
    go1 = np.empty(n_rovers)
    units = np.empty((n_h, n_rovers))
    err = np.empty((n_h, n_rovers))
    x = np.empty((n_in, n_rovers))
    clipped = 0
    # No array views in these loops: each would cost a reference count (an atomic increment and decrement)
    # per sample, measured as most of the per-sample time.
    for q in range(m):
        for r in range(n_rovers):
            i = index[r, q]
            if cached:
                mean0 = means[i, r, 0]
                mean1 = means[i, r, 1]
            else:
                mean0 = mean_all[r, q, 0]
                mean1 = mean_all[r, q, 1]
            s0 = sig0[r]
            s1 = sig1[r]
            e0 = (actions[i, r, 0] - mean0) / s0
            e1 = (actions[i, r, 1] - mean1) / s1
            weight = advantages[r, i]
            if clip >= 0.0:
                # log pi as _log_prob writes it
                logp = -0.5 * (e0 * e0 + e1 * e1) - log_sigma[r, 0] - log_sigma[r, 1] - 2.0 * _HALF_LOG_2PI
                rho = exp_fast(logp - logp_old[r, i]) if fast else math.exp(logp - logp_old[r, i])
                if (weight > 0.0 and rho > 1.0 + clip) or (weight < 0.0 and rho < 1.0 - clip):
                    clipped += 1
                    weight = 0.0
                else:
                    weight = rho * weight
            acc_s0[r] += weight * (e0 * e0 - 1.0)
            acc_s1[r] += weight * (e1 * e1 - 1.0)
            o0 = weight * e0 / s0 * mean0 * (1.0 - mean0)
            o1 = weight * e1 / s1 * mean1 * (1.0 - mean1)
            go0[r] = o0
            go1[r] = o1
            for h in range(n_h):
                t = activations[i, r, h] if cached else act_all[r, q, h]
                units[h, r] = t
                # the hidden unit's error: back through W2, then tanh' = 1 - tanh^2
                err[h, r] = (o0 * params[r, w2 + 2 * h] + o1 * params[r, w2 + 2 * h + 1]) * (1.0 - t * t)
            for j in range(n_in):
                x[j, r] = obs[i, r, j]
        for r in range(n_rovers):
            acc[b2, r] += go0[r]
            acc[b2 + 1, r] += go1[r]
        for h in range(n_h):
            for r in range(n_rovers):
                acc[w2 + 2 * h, r] += go0[r] * units[h, r]
                acc[w2 + 2 * h + 1, r] += go1[r] * units[h, r]
                acc[b1 + h, r] += err[h, r]
        # the input weights, W1[j, h] at j * H + h
        for j in range(n_in):
            for h in range(n_h):
                k = j * n_h + h
                for r in range(n_rovers):
                    acc[k, r] += x[j, r] * err[h, r]
    inv = 1.0 / m
    for r in range(n_rovers):
        for k in range(n_genes):
            grad[r, k] = acc[k, r] * inv
        grad_log_sigma[r, 0] = acc_s0[r] * inv
        grad_log_sigma[r, 1] = acc_s1[r] * inv
    return clipped


@njit(cache=True)
def adam_ascent_into(value, grad, m, v, learning_rate, beta1, beta2, correction1, correction2, eps):
    """One bias-corrected Adam step of gradient ascent, in place on ``value``, ``m`` and ``v`` (2-d, the
    shape of ``grad``): numpy's ``m = b1 m + (1 - b1) g``, ``v = b2 v + (1 - b2) g g``, ``value += lr (m / c1) /
    (sqrt(v / c2) + eps)`` element by element, each operation as numpy rounds it (``correction1`` and
    ``correction2`` are ``1 - beta ** t``)."""
    for r in range(grad.shape[0]):
        for k in range(grad.shape[1]):
            gk = grad[r, k]
            mk = m[r, k] * beta1
            mk = mk + (1.0 - beta1) * gk
            vk = v[r, k] * beta2
            vk = vk + (1.0 - beta2) * gk * gk
            m[r, k] = mk
            v[r, k] = vk
            value[r, k] = value[r, k] + learning_rate * (mk / correction1) / (math.sqrt(vk / correction2) + eps)
