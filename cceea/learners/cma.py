"""CMA-ES per rover through DEAP's ``deap.cma.Strategy`` (Hansen and Ostermeier 2001; DEAP's defaults).

DEAP is already a dependency and its strategy is the reference implementation of the update: one
``Strategy`` per rover, updated by DEAP's own ``update``. Only the sampling is ours: DEAP's ``generate`` draws
from numpy's global generator, which would make runs depend on everything else that touches it, so
:class:`CMAShare` draws the same ``centroid + sigma * z @ BD.T`` from the generation's generator. The update
is DEAP's per-rover Python code (an eigendecomposition of the G x G covariance per rover and generation):
this is the one learner whose update loops over rovers, and the costliest (README, "Learners"). The champion
is each rover's centroid.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from deap import base, cma

from cceea.learners._kernels import cma_candidates
from cceea.learners.base import Learner, LearnerError, LearnerShare, check_fitness, check_positive
from cceea.learners.es import auto_or_int
from cceea.streams import Stream, generator
from cfselectors.base import Option, check_choice, declare_options

__all__ = ["CMALearner", "CMAShare"]


class _Fitness(base.Fitness):
    weights = (1.0,)  # maximise


class _Individual(np.ndarray):
    """A candidate as DEAP's strategy reads it: an array with a ``fitness``."""


CMA_OPTIONS = declare_options(
    Option("popsize", "auto", auto_or_int, "candidates per rover (lambda); auto: DEAP's int(4 + 3 ln d)"),
    Option("sigma_init", 0.3, check_positive, "initial step size (the GA's mutation_sigma)"),
    Option("weights", "superlinear", check_choice("superlinear", "linear", "equal"),
           "recombination weights of the mu best (DEAP's default: superlinear)"),
)


@dataclass
class CMAShare(LearnerShare):
    """The next candidates of every rover's strategy: ``centroid + sigma * z @ BD.T``, z standard normal."""

    centroid: np.ndarray  # (N, G)
    sigma: np.ndarray  # (N,)
    bd: np.ndarray  # (N, G, G)
    popsize: int

    def regenerate(self, rng: np.random.Generator, held: np.ndarray | None) -> np.ndarray:
        n, g = self.centroid.shape
        z = rng.standard_normal((n, self.popsize, g))
        return cma_candidates(self.centroid, self.sigma, self.bd, z)


class CMALearner(Learner):
    """CMA-ES per rover (module docstring). State: each strategy's centroid, sigma, evolution paths,
    covariance and its eigendecomposition, and update count."""

    name = "cma"
    options = CMA_OPTIONS

    def __init__(self, n_rovers: int, n_genes: int, **kwargs: Any):
        super().__init__(n_rovers, n_genes, **kwargs)
        o = self.options
        self.popsize = int(4 + 3 * math.log(self.n_genes)) if o["popsize"] == "auto" else o["popsize"]
        start = generator(self.seed, Stream.INIT).normal(0.0, self.init_sigma, (self.n_rovers, self.n_genes))
        self.strategies = [cma.Strategy(centroid=start[r], sigma=o["sigma_init"], lambda_=self.popsize,
                                        weights=o["weights"]) for r in range(self.n_rovers)]

    @property
    def n_candidates(self) -> int:
        return self.popsize

    def share(self) -> CMAShare:
        return CMAShare(np.stack([s.centroid for s in self.strategies]), np.array([s.sigma for s in self.strategies]),
                        np.stack([s.BD for s in self.strategies]), self.popsize)

    def ask(self, rng: np.random.Generator) -> np.ndarray:
        return self.share().regenerate(rng, None)

    def tell(self, candidates: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        fitness = check_fitness(fitness, self.n_rovers, self.n_candidates)
        if np.shape(candidates) != (self.n_rovers, self.n_candidates, self.n_genes):
            raise LearnerError(f"tell: candidates must have shape {(self.n_rovers, self.n_candidates, self.n_genes)}, "
                               f"got {np.shape(candidates)}")
        for r, strategy in enumerate(self.strategies):
            population = []
            for k in range(self.popsize):
                ind = np.array(candidates[r, k], dtype=np.float64).view(_Individual)
                ind.fitness = _Fitness((float(fitness[r, k]),))
                population.append(ind)
            strategy.update(population)
        self.generation += 1

    def champion(self, candidates: np.ndarray, fitness: np.ndarray) -> np.ndarray:
        """Each rover's centroid (before this generation's update)."""
        return self.center()

    def center(self) -> np.ndarray:
        return np.stack([s.centroid for s in self.strategies]).astype(np.float64)

    _ARRAYS = ("centroid", "pc", "ps", "diagD")
    _MATRICES = ("C", "B")

    def state_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"learner": self.name, "generation": self.generation,
                               "sigma": np.array([s.sigma for s in self.strategies], dtype=np.float64),
                               "update_count": np.array([s.update_count for s in self.strategies], dtype=np.int64)}
        for key in self._ARRAYS + self._MATRICES:
            out[key] = np.stack([getattr(s, key) for s in self.strategies]).astype(np.float64)
        return out

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        n, g = self.n_rovers, self.n_genes
        arrays = {k: self._array(state, k, (n, g)) for k in self._ARRAYS}
        arrays.update({k: self._array(state, k, (n, g, g)) for k in self._MATRICES})
        sigma = self._array(state, "sigma", (n,))
        counts = self._array(state, "update_count", (n,)).astype(np.int64)
        self.generation = self._generation_of(state)
        for r, s in enumerate(self.strategies):
            for key, value in arrays.items():
                setattr(s, key, value[r].copy())
            s.sigma, s.update_count = float(sigma[r]), int(counts[r])
            s.BD = s.B * s.diagD
            s.cond = float(s.diagD[-1] / s.diagD[0])
