"""Team formation for any learner: which candidates play together, drawn from the generation's generator.

Learner-agnostic (docs/design.md#learners): a learner's ``ask`` gives M candidates per rover, and
:class:`Teams` lines them up into teams (``ccea.team_formation``, ``ccea.teams_per_individual``), drawing from
the same generator right after ``ask``, so a worker that regenerated the candidates forms the same teams.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cceea.loop.operators import TEAM_FORMATIONS

__all__ = ["Teams", "Bred"]


@dataclass(frozen=True)
class Bred:
    """One generation's candidates and teams (:meth:`Teams.form`)."""

    candidates: np.ndarray  # (N, M, G) what the learner asked to be evaluated
    members: np.ndarray  # (T, N) index into ``roster`` of team t's rover r
    roster: np.ndarray  # what members index: the candidates, then the previous champions when teams use them


@dataclass(frozen=True)
class Teams:
    """A team formation (a name of ``cceea.loop.operators.TEAM_FORMATIONS``) and its rounds per candidate."""

    formation: str
    per_individual: int

    @property
    def uses_champions(self) -> bool:
        """Whether the formation also forms teams with the previous generation's champions."""
        return TEAM_FORMATIONS[self.formation].champion_teams > 0

    def n_teams(self, n_rovers: int, size: int, with_champions: bool) -> int:
        """How many teams :meth:`form` forms for ``size`` candidates per rover."""
        return TEAM_FORMATIONS[self.formation].n_teams(n_rovers, size, self.per_individual, with_champions)

    def form(self, candidates: np.ndarray, rng: np.random.Generator, champions: np.ndarray | None = None) -> Bred:
        """The generation's teams of ``candidates`` (N, M, G), drawn from ``rng`` (right after the learner's
        ``ask``); with ``champions`` (N, G), formations that use them also play them (roster slot M)."""
        n_rovers, size = candidates.shape[0], candidates.shape[1]
        members = TEAM_FORMATIONS[self.formation].form(n_rovers, size, self.per_individual, rng,
                                                       champion_slot=size if champions is not None else None)
        roster = candidates if champions is None else np.concatenate([candidates, champions[:, None, :]], axis=1)
        return Bred(candidates, members, roster)
