"""DEAP's CMA-ES update (``deap.cma.Strategy.update``) in numba loops with a fixed order of arithmetic.

DEAP computes its update with ``numpy.dot``, ``numpy.outer``, ``numpy.linalg.norm`` and
``numpy.linalg.eigh``: OpenBLAS and LAPACK pick their kernels (and so their summation order) by the CPU at
run time, and LAPACK's eigenvectors come back with signs that depend on that rounding. A sign flip changes
``BD``, so the next candidates, so the whole run: the same seed gave another run on a machine without
AVX-512. Here every sum runs in index order, the exponentials and roots are ``math`` calls on scalars
(never numpy's SIMD ufuncs on arrays), the loops are compiled without ``fastmath`` (no reassociation, no
fused multiply-add), and the eigendecomposition is a fixed sequence of operations with a fixed sign rule.
The equations, their operands' order and DEAP's default parameters are kept: ``cma_update``'s comments
quote the line of DEAP's ``update`` each step computes. (``math.exp`` and ``**`` are glibc's scalar
``exp`` and ``pow``, which pick one variant on every x86-64 CPU with FMA, AVX2 and AVX-512 machines alike.)

The eigendecomposition is Householder tridiagonalisation followed by the implicit QL algorithm (``tred2``
and ``tql2`` of EISPACK, as in JAMA and in Hansen's own CMA-ES codes): O(G^3) like LAPACK's, where a Jacobi
method costs several times more at the paper's 192 genes. The loops run on the transpose of JAMA's matrix
so the inner loops walk rows (contiguous memory).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cceea.learners._kernels import vector_norm

__all__ = ["symmetric_eigh", "cma_update", "recombine", "whitened_step", "vector_norm", "covariance_step",
           "tridiagonalize", "tridiagonal_ql", "root_eigenvalues", "hypot", "MAX_QL_ITERATIONS"]

MAX_QL_ITERATIONS = 30  # per eigenvalue, EISPACK's tql2 limit; implicit QL needs 1-3 in practice


@njit(cache=True)
def hypot(a, b):
    """sqrt(a^2 + b^2) without overflow, in IEEE operations only (JAMA's ``Maths.hypot``)."""
    a = abs(a)
    b = abs(b)
    if a < b:
        a, b = b, a
    if a == 0.0:
        return 0.0
    r = b / a
    return a * math.sqrt(1.0 + r * r)


@njit(cache=True)
def tridiagonalize(w, d, e):
    """Householder reduction of the symmetric ``w`` (G, G) to tridiagonal form, in place (EISPACK ``tred2``).

    ``w`` holds the transpose of JAMA's ``V``: on entry the matrix (its upper triangle is read, which for
    ``w = a.T`` is ``a``'s lower one, as ``numpy.linalg.eigh`` reads), on exit the rows of the orthogonal
    transformation. ``d`` gets the diagonal, ``e`` the subdiagonal in ``e[1:]`` (``e[0] = 0``)."""
    n = w.shape[0]
    for j in range(n):
        d[j] = w[j, n - 1]
    for i in range(n - 1, 0, -1):
        scale = 0.0
        h = 0.0
        for k in range(i):
            scale += abs(d[k])
        if scale == 0.0:
            e[i] = d[i - 1]
            for j in range(i):
                d[j] = w[j, i - 1]
                w[j, i] = 0.0
                w[i, j] = 0.0
        else:
            for k in range(i):
                d[k] /= scale
                h += d[k] * d[k]
            f = d[i - 1]
            g = math.sqrt(h)
            if f > 0:
                g = -g
            e[i] = scale * g
            h = h - f * g
            d[i - 1] = f - g
            for j in range(i):
                e[j] = 0.0
            for j in range(i):
                f = d[j]
                w[i, j] = f
                g = e[j] + w[j, j] * f
                for k in range(j + 1, i):
                    g += w[j, k] * d[k]
                    e[k] += w[j, k] * f
                e[j] = g
            f = 0.0
            for j in range(i):
                e[j] /= h
                f += e[j] * d[j]
            hh = f / (h + h)
            for j in range(i):
                e[j] -= hh * d[j]
            for j in range(i):
                f = d[j]
                g = e[j]
                for k in range(j, i):
                    w[j, k] -= f * e[k] + g * d[k]
                d[j] = w[j, i - 1]
                w[j, i] = 0.0
        d[i] = h
    # accumulate the transformations
    for i in range(n - 1):
        w[i, n - 1] = w[i, i]
        w[i, i] = 1.0
        h = d[i + 1]
        if h != 0.0:
            for k in range(i + 1):
                d[k] = w[i + 1, k] / h
            for j in range(i + 1):
                g = 0.0
                for k in range(i + 1):
                    g += w[i + 1, k] * w[j, k]
                for k in range(i + 1):
                    w[j, k] -= g * d[k]
        for k in range(i + 1):
            w[i + 1, k] = 0.0
    for j in range(n):
        d[j] = w[j, n - 1]
        w[j, n - 1] = 0.0
    w[n - 1, n - 1] = 1.0
    e[0] = 0.0


@njit(cache=True)
def tridiagonal_ql(w, d, e):
    """Eigenvalues and vectors of the tridiagonal ``(d, e)`` by the implicit QL method, in place (EISPACK
    ``tql2``): ``d`` gets the eigenvalues (unsorted), row j of ``w`` (the rows ``tridiagonalize`` left)
    the eigenvector of ``d[j]``. Returns the number of eigenvalues that did not converge within
    ``MAX_QL_ITERATIONS`` (0; a matrix holding NaN or inf also ends, with NaN)."""
    n = w.shape[0]
    for i in range(1, n):
        e[i - 1] = e[i]
    e[n - 1] = 0.0
    f = 0.0
    tst1 = 0.0
    eps = 2.0 ** -52
    failed = 0
    for low in range(n):
        tst1 = max(tst1, abs(d[low]) + abs(e[low]))
        m = low
        while m < n - 1 and not abs(e[m]) <= eps * tst1:  # e[n-1] is 0: the bound also holds for NaN
            m += 1
        if m > low:
            iterations = 0
            while True:
                iterations += 1
                g = d[low]
                p = (d[low + 1] - g) / (2.0 * e[low])
                r = hypot(p, 1.0)
                if p < 0:
                    r = -r
                d[low] = e[low] / (p + r)
                d[low + 1] = e[low] * (p + r)
                dl1 = d[low + 1]
                h = g - d[low]
                for i in range(low + 2, n):
                    d[i] -= h
                f = f + h
                p = d[m]
                c = 1.0
                c2 = c
                c3 = c
                el1 = e[low + 1]
                s = 0.0
                s2 = 0.0
                for i in range(m - 1, low - 1, -1):
                    c3 = c2
                    c2 = c
                    s2 = s
                    g = c * e[i]
                    h = c * p
                    r = hypot(p, e[i])
                    e[i + 1] = s * r
                    s = e[i] / r
                    c = p / r
                    p = c * d[i] - s * g
                    d[i + 1] = h + s * (c * g + s * d[i])
                    for k in range(n):
                        h = w[i + 1, k]
                        w[i + 1, k] = s * w[i, k] + c * h
                        w[i, k] = c * w[i, k] - s * h
                p = -s * s2 * c3 * el1 * e[low] / dl1
                e[low] = s * p
                d[low] = c * p
                if not abs(e[low]) > eps * tst1:
                    break
                if iterations >= MAX_QL_ITERATIONS:
                    failed += 1
                    break
        d[low] = d[low] + f
        e[low] = 0.0
    return failed


@njit(cache=True)
def symmetric_eigh(a):
    """Eigenvalues (ascending) and eigenvectors (columns) of the symmetric ``a`` (G, G), the same on every
    CPU. Reads ``a``'s lower triangle (as ``numpy.linalg.eigh``). Equal eigenvalues keep the order QL
    found them in (a stable sort); each eigenvector's sign is set so that its largest component in
    absolute value (the first such on ties) is positive. Returns ``(values, vectors, failed)``, ``failed``
    the count of eigenvalues QL did not converge on (:func:`tridiagonal_ql`)."""
    n = a.shape[0]
    w = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            w[i, j] = a[j, i]
    d = np.empty(n)
    e = np.empty(n)
    tridiagonalize(w, d, e)
    failed = tridiagonal_ql(w, d, e)
    order = np.arange(n)
    for i in range(1, n):  # insertion sort: stable
        k = order[i]
        j = i - 1
        while j >= 0 and d[order[j]] > d[k]:
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = k
    values = np.empty(n)
    vectors = np.empty((n, n))
    for col in range(n):
        row = order[col]
        values[col] = d[row]
        big = 0
        for i in range(1, n):
            if abs(w[row, i]) > abs(w[row, big]):
                big = i
        sign = -1.0 if w[row, big] < 0 else 1.0
        for i in range(n):
            vectors[i, col] = sign * w[row, i]
    return values, vectors, failed


@njit(cache=True)
def root_eigenvalues(values):
    """DEAP's ``diagD = eigenvalues ** 0.5`` for ascending ``values``. C is positive semi-definite by
    construction, so a value at or below 0 is rounding noise, where DEAP's root would be NaN or 0 and its
    next ``1. / diagD`` NaN or inf: such a value counts as ``2^-52`` times the largest (the size of that
    noise) before its root is taken. Positive values keep DEAP's root exactly."""
    n = values.shape[0]
    floor = 2.0 ** -52 * values[n - 1]
    if not floor > 0.0:
        floor = 2.0 ** -1022  # the smallest normal, should every value be 0 or below
    out = np.empty(n)
    for j in range(n):
        out[j] = math.sqrt(floor if values[j] <= 0.0 else values[j])  # NaN stays NaN
    return out


@njit(cache=True)
def recombine(x, order, weights):
    """``numpy.dot(weights, population[0:mu])``: sum_k weights[k] x[order[k]], k in order (G,)."""
    n_g = x.shape[1]
    out = np.zeros(n_g)
    for k in range(weights.shape[0]):
        for g in range(n_g):
            out[g] += weights[k] * x[order[k], g]
    return out


@njit(cache=True)
def whitened_step(b, diag_d, v):
    """``numpy.dot(B, (1. / diagD) * numpy.dot(B.T, v))``: C^(-1/2) v, both sums in index order (G,)."""
    n = v.shape[0]
    y = np.zeros(n)
    for i in range(n):
        for j in range(n):
            y[j] += b[i, j] * v[i]
    for j in range(n):
        y[j] = (1.0 / diag_d[j]) * y[j]
    out = np.zeros(n)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += b[i, j] * y[j]
        out[i] = s
    return out


@njit(cache=True)
def covariance_step(c, keep, ccov1, pc, ccovmu, weights, x, order, old_centroid, sigma):
    """DEAP's new covariance, ``keep * C + ccov1 * outer(pc, pc) + ccovmu * dot(weights * artmp.T, artmp)
    / sigma ** 2`` with ``artmp = population[0:mu] - old_centroid`` (rank one, then rank mu, the k-sum in
    rank order). The lower triangle is computed and mirrored, so the result is exactly symmetric."""
    n = c.shape[0]
    mu = weights.shape[0]
    artmp = np.empty((mu, n))
    for k in range(mu):
        for g in range(n):
            artmp[k, g] = x[order[k], g] - old_centroid[g]
    sigma2 = sigma * sigma
    out = np.empty((n, n))
    for i in range(n):
        for j in range(i + 1):
            s = 0.0
            for k in range(mu):
                s += (weights[k] * artmp[k, i]) * artmp[k, j]
            value = keep * c[i, j] + ccov1 * (pc[i] * pc[j]) + ccovmu * s / sigma2
            out[i, j] = value
            out[j, i] = value
    return out


@njit(cache=True)
def cma_update(x, order, weights, params, centroid, sigma, pc, ps, c, b, diag_d, update_count):
    """One DEAP update of one rover's strategy from its candidates ``x`` (lambda, G) ranked by ``order``
    (best first). ``params`` = (cs, cc, ccov1, ccovmu, damps, mueff, chiN). Returns the new
    ``(centroid, sigma, pc, ps, C, diagD, B, failed)``, ``failed`` as :func:`symmetric_eigh`'s."""
    cs, cc, ccov1, ccovmu, damps, mueff, chin = params[0], params[1], params[2], params[3], params[4], params[5], \
        params[6]
    n = centroid.shape[0]
    # self.centroid = numpy.dot(self.weights, population[0:self.mu]); c_diff = self.centroid - old_centroid
    new_centroid = recombine(x, order, weights)
    c_diff = np.empty(n)
    for g in range(n):
        c_diff[g] = new_centroid[g] - centroid[g]
    # self.ps = (1 - cs) * ps + sqrt(cs * (2 - cs) * mueff) / sigma * dot(B, (1. / diagD) * dot(B.T, c_diff))
    step = whitened_step(b, diag_d, c_diff)
    coefficient = math.sqrt(cs * (2 - cs) * mueff) / sigma
    new_ps = np.empty(n)
    for g in range(n):
        new_ps[g] = (1 - cs) * ps[g] + coefficient * step[g]
    # hsig = float(norm(ps) / sqrt(1. - (1. - cs) ** (2. * (update_count + 1.))) / chiN < 1.4 + 2. / (dim + 1.))
    ps_norm = vector_norm(new_ps)
    below = ps_norm / math.sqrt(1. - (1. - cs) ** (2. * (update_count + 1.))) / chin < (1.4 + 2. / (n + 1.))
    hsig = 1.0 if below else 0.0
    # self.pc = (1 - cc) * pc + hsig * sqrt(cc * (2 - cc) * mueff) / sigma * c_diff
    coefficient = hsig * math.sqrt(cc * (2 - cc) * mueff) / sigma
    new_pc = np.empty(n)
    for g in range(n):
        new_pc[g] = (1 - cc) * pc[g] + coefficient * c_diff[g]
    # self.C = (1 - ccov1 - ccovmu + (1 - hsig) * ccov1 * cc * (2 - cc)) * C + ccov1 * outer(pc, pc)
    #          + ccovmu * dot((weights * artmp.T), artmp) / sigma ** 2
    keep = 1 - ccov1 - ccovmu + (1 - hsig) * ccov1 * cc * (2 - cc)
    new_c = covariance_step(c, keep, ccov1, new_pc, ccovmu, weights, x, order, centroid, sigma)
    # self.sigma *= numpy.exp((numpy.linalg.norm(self.ps) / self.chiN - 1.) * self.cs / self.damps)
    new_sigma = sigma * math.exp((ps_norm / chin - 1.) * cs / damps)
    # self.diagD, self.B = numpy.linalg.eigh(self.C), sorted ascending; self.diagD = self.diagD ** 0.5
    values, new_b, failed = symmetric_eigh(new_c)
    return new_centroid, new_sigma, new_pc, new_ps, new_c, root_eigenvalues(values), new_b, failed
