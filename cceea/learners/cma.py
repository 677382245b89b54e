"""CMA-ES per rover: DEAP's ``deap.cma.Strategy`` (Hansen and Ostermeier 2001), with DEAP's defaults and
update, computed in a fixed order of arithmetic so a run is the same on every CPU.

The algorithm is DEAP's: its parameters (``computeParams``: mu, the superlinear, linear or equal weights,
mueff, cc, cs, ccov1, ccovmu, damps, chiN; :func:`deap_parameters`) and its update's equations in its
order (:func:`cceea.learners._cma_kernels.cma_update`, which quotes DEAP's lines). DEAP's own code does the
update with numpy and LAPACK, whose kernels and summation order (and so the signs of ``eigh``'s
eigenvectors) depend on the CPU: the same seed gave another run from the first update on a machine without
AVX-512. Here the update is numba loops summing in index order, with ``math`` functions on scalars and a
deterministic eigendecomposition (Householder and implicit QL, eigenvalues ascending, each eigenvector's
largest component positive); a test checks one update against DEAP's ``Strategy.update`` to 1e-10. One
guard DEAP lacks: an eigenvalue at or below 0 (rounding's; C is positive semi-definite) counts as 2^-52 times
the largest before its root is taken, where DEAP's root would be NaN or 0 (``root_eigenvalues``).

Sampling is ours too (DEAP's ``generate`` draws from numpy's global generator): :class:`CMAShare` draws
``centroid + sigma * z @ BD.T`` from the generation's generator. One eigendecomposition of the G x G
covariance per rover and generation makes this the costliest learner's update (docs/guide/learners.md). The
champion is each rover's centroid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from cceea.learners._cma_kernels import cma_update, root_eigenvalues, symmetric_eigh
from cceea.learners._kernels import cma_candidates
from cceea.learners.base import Learner, LearnerError, LearnerShare, StateArray, check_fitness, check_positive
from cceea.learners.es import auto_or_int, auto_popsize
from cceea.loop.streams import Stream, generator
from cfselectors.base import Option, check_choice, declare_options

__all__ = ["CMALearner", "CMAShare", "CMAParameters", "deap_parameters"]


CMA_OPTIONS = declare_options(
    Option("popsize", "auto", auto_or_int, "candidates per rover (lambda); auto: DEAP's int(4 + 3 ln d)"),
    Option("sigma_init", 0.3, check_positive, "initial step size (the GA's mutation_sigma)"),
    Option("weights", "superlinear", check_choice("superlinear", "linear", "equal"),
           "recombination weights of the mu best (DEAP's default: superlinear)"),
)


@dataclass(frozen=True)
class CMAParameters:
    """DEAP's strategy parameters for ``dim`` genes and ``lambda_`` candidates (``Strategy.computeParams``)."""

    mu: int
    weights: np.ndarray  # (mu,)
    mueff: float
    cc: float
    cs: float
    ccov1: float
    ccovmu: float
    damps: float
    chi_n: float  # DEAP's chiN

    def as_array(self) -> np.ndarray:
        """``(cs, cc, ccov1, ccovmu, damps, mueff, chiN)``, as :func:`cma_update` takes them."""
        return np.array([self.cs, self.cc, self.ccov1, self.ccovmu, self.damps, self.mueff, self.chi_n])


def deap_parameters(dim: int, lambda_: int, weights: str = "superlinear") -> CMAParameters:
    """``deap.cma.Strategy``'s ``chiN`` and ``computeParams`` (no parameter overridden), DEAP's expressions
    in DEAP's order; the weights' logarithms are ``math.log`` (glibc) where DEAP calls ``numpy.log`` on an
    array (numpy's SIMD kernel, whose last bit may depend on the CPU), and the sums run left to right as
    DEAP's ``sum`` over a numpy array does."""
    mu = int(lambda_ / 2)
    if weights == "superlinear":
        raw = [math.log(mu + 0.5) - math.log(i) for i in range(1, mu + 1)]
    elif weights == "linear":
        raw = [mu + 0.5 - i for i in range(1, mu + 1)]
    elif weights == "equal":
        raw = [1.0] * mu
    else:
        raise LearnerError(f"cma: weights must be superlinear, linear or equal, got {weights!r}")
    total = 0.0
    for w in raw:
        total += w
    normed = [w / total for w in raw]
    squares = 0.0
    for w in normed:
        squares += w * w  # DEAP's weights ** 2: numpy squares by a multiplication
    mueff = 1. / squares
    cc = 4. / (dim + 4.)
    cs = (mueff + 2.) / (dim + mueff + 3.)
    ccov1 = 2. / ((dim + 1.3) ** 2 + mueff)
    ccovmu = min(1 - ccov1, 2. * (mueff - 2. + 1. / mueff) / ((dim + 2.) ** 2 + mueff))
    damps = 1. + 2. * max(0, math.sqrt((mueff - 1.) / (dim + 1.)) - 1.) + cs
    chi_n = math.sqrt(dim) * (1 - 1. / (4. * dim) + 1. / (21. * dim ** 2))
    return CMAParameters(mu, np.array(normed), mueff, cc, cs, ccov1, ccovmu, damps, chi_n)


@dataclass
class CMAShare(LearnerShare):
    """The next candidates of every rover's strategy: ``centroid + sigma * z @ BD.T``, z standard normal."""

    centroid: np.ndarray  # (N, G)
    sigma: np.ndarray  # (N,)
    bd: np.ndarray  # (N, G, G)
    popsize: int

    def regenerate(self, rng: np.random.Generator, held: np.ndarray | None, ahead: Any = None) -> np.ndarray:
        n, g = self.centroid.shape
        z = rng.standard_normal((n, self.popsize, g))
        return cma_candidates(self.centroid, self.sigma, self.bd, z)


class CMALearner(Learner):
    """CMA-ES per rover (module docstring). State: each strategy's centroid, sigma, evolution paths,
    covariance and its eigendecomposition, and update count."""

    name = "cma"
    options = CMA_OPTIONS
    state_arrays = (StateArray("sigma", ("n_rovers",)), StateArray("update_count", ("n_rovers",), np.int64),
                    *(StateArray(k) for k in ("centroid", "pc", "ps", "diagD")),
                    *(StateArray(k, ("n_rovers", "n_genes", "n_genes")) for k in ("C", "B")))

    def __init__(self, n_rovers: int, n_genes: int, **kwargs: Any):
        super().__init__(n_rovers, n_genes, **kwargs)
        o = self.options
        n, g = self.n_rovers, self.n_genes
        self.popsize = auto_popsize(g) if o["popsize"] == "auto" else o["popsize"]
        self.params = deap_parameters(g, self.popsize, o["weights"])
        self.centroid = generator(self.seed, Stream.INIT).normal(0.0, self.init_sigma, (n, g))
        self.sigma = np.full(n, float(o["sigma_init"]))
        self.pc = np.zeros((n, g))
        self.ps = np.zeros((n, g))
        self.C = np.tile(np.identity(g), (n, 1, 1))
        values, vectors, _ = symmetric_eigh(np.identity(g))  # DEAP's start: eigh of the identity
        self.diagD = np.tile(root_eigenvalues(values), (n, 1))
        self.B = np.tile(vectors, (n, 1, 1))
        self.update_count = np.zeros(n, dtype=np.int64)

    @property
    def n_candidates(self) -> int:
        return self.popsize

    def share(self) -> CMAShare:
        return CMAShare(self.centroid.copy(), self.sigma.copy(), self.B * self.diagD[:, None, :], self.popsize)

    def tell(self, candidates: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        """DEAP's update of every rover's strategy (:func:`cma_update`), candidates ranked best first by a
        stable sort, so ties keep their order as in DEAP's ``population.sort(reverse=True)``."""
        fitness = check_fitness(fitness, self.n_rovers, self.n_candidates)
        if np.shape(candidates) != (self.n_rovers, self.n_candidates, self.n_genes):
            raise LearnerError(f"tell: candidates must have shape {(self.n_rovers, self.n_candidates, self.n_genes)}, "
                               f"got {np.shape(candidates)}")
        x = np.ascontiguousarray(candidates, dtype=np.float64)
        params = self.params.as_array()
        new = {k: np.empty_like(getattr(self, k)) for k in ("centroid", "sigma", "pc", "ps", "C", "diagD", "B")}
        for r in range(self.n_rovers):
            order = np.argsort(-fitness[r], kind="stable")
            *out, failed = cma_update(x[r], order, self.params.weights, params, self.centroid[r], self.sigma[r],
                                      self.pc[r], self.ps[r], self.C[r], self.B[r], self.diagD[r],
                                      self.update_count[r])
            if failed or not (np.isfinite(out[1]) and np.isfinite(out[4]).all()):
                raise LearnerError(f"cma: rover {r}'s covariance has no eigendecomposition at generation "
                                   f"{self.generation} (not finite, or QL did not converge)")
            for key, value in zip(("centroid", "sigma", "pc", "ps", "C", "diagD", "B"), out, strict=True):
                new[key][r] = value
        for key, value in new.items():
            setattr(self, key, value)
        self.update_count = self.update_count + 1
        self.generation += 1

    def center(self) -> np.ndarray:
        """Each rover's centroid (the champion, before this generation's update)."""
        return self.centroid.copy()
