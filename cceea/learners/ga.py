"""The GA: elites and tournaments over parents and offspring, with Gaussian mutation (DEAP's semantics).

Each generation every parent gets one offspring by Gaussian mutation (DEAP's ``mutGaussian``: each gene with
probability ``mutation_rate`` gains N(0, ``mutation_sigma``)); the candidates are the parents and their
offspring, 2 x ``pop_size`` per rover; the next parents are the ``n_elites`` best and tournament winners
among all of them (``selBest`` and ``selTournament``, vectorised in numpy, or DEAP's own operators with
``operators: deap``). The champion is each population's best-fitness candidate (the first of equals).

A worker that holds the last generation's candidates regenerates the next ones from the survivor indices
alone (:class:`GAShare`): kilobytes instead of the parents' megabytes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from cceea.learners.base import (
    Learner,
    LearnerError,
    LearnerShare,
    StateArray,
    check_count_at_least,
    check_fitness,
    check_non_negative,
)
from cceea.loop.operators import SELECTIONS, apply_mutation, mutate, mutation_draws
from cceea.loop.streams import Stream, generator
from cfselectors.base import Option, OptionError, check_choice, check_real, declare_options

__all__ = ["GALearner", "GAShare", "GA_OPTIONS"]


def _check_rate(name: str, value: Any, n_rovers: int, n_types: int) -> float:
    v = check_real(name, value)
    if not 0.0 <= v <= 1.0:
        raise OptionError(f"{name}: must lie in [0, 1], got {value!r}")
    return v


GA_OPTIONS = declare_options(
    Option("pop_size", 20, check_count_at_least(2),
           "parents per rover; each generation evaluates 2 x pop_size candidates"),
    Option("n_elites", 2, check_count_at_least(0), "best candidates that survive unchanged"),
    Option("tournament_size", 3, check_count_at_least(1), "candidates per survivor tournament"),
    Option("mutation_sigma", 0.3, check_non_negative, "standard deviation of the Gaussian mutation"),
    Option("mutation_rate", 0.2, _check_rate, "probability that a gene mutates"),
    Option("operators", "numpy", check_choice(*SELECTIONS),
           "selection on arrays (numpy) or through DEAP's own operators (deap, ~30 ms a generation at the paper's "
           "size)"),
)


@dataclass
class GAShare(LearnerShare):
    """The GA's next candidates for a worker: vary ``parents``, or the ``survivors`` (N, pop_size) of the
    candidates the worker holds from generation ``requires``."""

    mutation_sigma: float
    mutation_rate: float
    parents: np.ndarray | None = None
    survivors: np.ndarray | None = None
    requires: int | None = None

    def regenerate(self, rng: np.random.Generator, held: np.ndarray | None, ahead: Any = None) -> np.ndarray:
        if self.parents is not None:
            parents = self.parents
        else:
            if held is None:
                raise RuntimeError(f"worker holds no candidates of generation {self.requires} of this run")
            parents = held[np.arange(held.shape[0])[:, None], self.survivors]
        if ahead is None:
            return vary(parents, rng, self.mutation_sigma, self.mutation_rate)
        if ahead[0] != (self.mutation_sigma, self.mutation_rate, parents.shape):
            raise RuntimeError(f"mutation drawn ahead for {ahead[0]}, not for "
                               f"{(self.mutation_sigma, self.mutation_rate, parents.shape)}")
        return np.concatenate([parents, apply_mutation(parents, ahead[1])], axis=1)

    def draw_ahead(self, rng: np.random.Generator, held: np.ndarray) -> Any:
        """The next generation's mutation (the first draws of its ``ask``): its parents are half as many
        per rover as ``held``'s candidates."""
        n_rovers, n_candidates, n_genes = held.shape
        shape = (n_rovers, n_candidates // 2, n_genes)
        draws = mutation_draws(int(np.prod(shape)), rng, self.mutation_sigma, self.mutation_rate)
        return (self.mutation_sigma, self.mutation_rate, shape), draws


def vary(parents: np.ndarray, rng: np.random.Generator, sigma: float, rate: float) -> np.ndarray:
    """Parents and one mutated offspring per parent: (N, 2 * pop_size, G)."""
    return np.concatenate([parents, mutate(parents, rng, sigma, rate)], axis=1)


class GALearner(Learner):
    """The GA (module docstring). State: ``populations`` (N, pop_size, G)."""

    name = "ga"
    options = GA_OPTIONS
    state_arrays = (StateArray("populations", ("n_rovers", "pop_size", "n_genes")),)

    @classmethod
    def check_options(cls, o: Mapping[str, Any]) -> None:
        if o["n_elites"] > o["pop_size"]:
            raise LearnerError(f"n_elites: {o['n_elites']} elites exceed pop_size {o['pop_size']}")
        if o["tournament_size"] > 2 * o["pop_size"]:
            raise LearnerError(f"tournament_size: {o['tournament_size']} exceeds the {2 * o['pop_size']} parents "
                               "and offspring a tournament draws from (2 x pop_size)")

    def __init__(self, n_rovers: int, n_genes: int, **kwargs: Any):
        super().__init__(n_rovers, n_genes, **kwargs)
        o = self.options
        shape = (self.n_rovers, o["pop_size"], self.n_genes)
        self.populations = generator(self.seed, Stream.INIT).normal(0.0, self.init_sigma, shape)

    @property
    def populations(self) -> np.ndarray:
        """The parents of the next generation, (N, pop_size, G)."""
        return self._populations

    @populations.setter
    def populations(self, value: np.ndarray) -> None:
        # Parents set from outside were not selected by tell(): a worker holding the last candidates must
        # then be sent the parents, not survivor indices.
        self._populations = value
        self._survivors: tuple[int, np.ndarray] | None = None

    @property
    def n_candidates(self) -> int:
        return 2 * self.options["pop_size"]

    def tell(self, candidates: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        o = self.options
        fitness = check_fitness(fitness, self.n_rovers, self.n_candidates)
        survivors = SELECTIONS[o["operators"]](fitness, o["pop_size"], o["n_elites"], o["tournament_size"], rng)
        self.populations = candidates[np.arange(self.n_rovers)[:, None], survivors]
        self._survivors = (self.generation, survivors)
        self.generation += 1

    def champion(self, candidates: np.ndarray, fitness: np.ndarray) -> np.ndarray:
        """Each population's best-fitness candidate (the first of equals), as a team (N, G)."""
        return candidates[np.arange(self.n_rovers), np.argmax(fitness, axis=1)]

    def center(self) -> np.ndarray:
        return self.populations[:, 0, :].copy()

    def share(self) -> GAShare:
        o = self.options
        if self._survivors is not None and self._survivors[0] == self.generation - 1:
            return GAShare(o["mutation_sigma"], o["mutation_rate"], survivors=self._survivors[1],
                           requires=self._survivors[0])
        return self.full_share()

    def full_share(self) -> GAShare:
        o = self.options
        return GAShare(o["mutation_sigma"], o["mutation_rate"], parents=self.populations)
