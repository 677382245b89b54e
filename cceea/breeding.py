"""The GA's breeding: how one generation's parents become the candidates it evaluates, and their teams.

A pure function of the parents, the seed and the generation index (the ``EVOLVE`` stream), so a worker
that holds the previous generation's parents-and-offspring can breed the next one itself, bit-identically
to the main process, from the survivor indices alone (:func:`cceea.evaluation.evaluate_share`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cceea.operators import TEAM_FORMATIONS, mutate
from cceea.streams import Stream, generator

__all__ = ["Breeding", "Bred"]


@dataclass(frozen=True)
class Bred:
    """One generation's candidates and teams (:meth:`Breeding.breed`)."""

    candidates: np.ndarray  # (N, 2 * pop_size, G) parents, then one mutated offspring per parent
    members: np.ndarray  # (T, N) index into ``roster`` of team t's rover r
    roster: np.ndarray  # what members index: the candidates, then the previous champions when teams use them


@dataclass(frozen=True)
class Breeding:
    """Variation (Gaussian mutation, one offspring per parent) and team formation of the GA."""

    seed: int
    mutation_sigma: float
    mutation_rate: float
    team_formation: str  # a name of cceea.operators.TEAM_FORMATIONS
    teams_per_individual: int

    def rng(self, generation: int) -> np.random.Generator:
        """The generation's variation, team-formation and selection generator (in that order of use)."""
        return generator(self.seed, Stream.EVOLVE, generation)

    @staticmethod
    def n_candidates(pop_size: int) -> int:
        """Candidates evaluated per population and generation: the parents and one offspring each."""
        return 2 * int(pop_size)

    def vary(self, parents: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Parents and one mutated offspring per parent: (N, 2 * pop_size, G)."""
        offspring = mutate(parents, rng, self.mutation_sigma, self.mutation_rate)
        return np.concatenate([parents, offspring], axis=1)

    @property
    def uses_champions(self) -> bool:
        """Whether the team formation also forms teams with the previous generation's champions."""
        return TEAM_FORMATIONS[self.team_formation].champion_teams > 0

    def n_teams(self, n_rovers: int, size: int, with_champions: bool) -> int:
        """How many teams :meth:`form_teams` forms for ``size`` candidates per population."""
        return TEAM_FORMATIONS[self.team_formation].n_teams(n_rovers, size, self.teams_per_individual, with_champions)

    def form_teams(self, n_rovers: int, size: int, rng: np.random.Generator, with_champions: bool = False
                   ) -> np.ndarray:
        """``members`` (T, N): index in population r of team t's rover r; index ``size`` is population r's
        previous champion, when ``with_champions``."""
        return TEAM_FORMATIONS[self.team_formation].form(n_rovers, size, self.teams_per_individual, rng,
                                                         champion_slot=size if with_champions else None)

    def breed(self, parents: np.ndarray, rng: np.random.Generator, champions: np.ndarray | None = None) -> Bred:
        """Vary the parents (N, pop_size, G) and form the generation's teams, drawing from ``rng`` (the
        generation's :meth:`rng`, which selection goes on to use). ``champions`` (N, G): the previous
        champions, for team formations that play with them (None otherwise)."""
        candidates = self.vary(parents, rng)
        members = self.form_teams(candidates.shape[0], candidates.shape[1], rng, champions is not None)
        roster = candidates if champions is None else np.concatenate([candidates, champions[:, None, :]], axis=1)
        return Bred(candidates, members, roster)
