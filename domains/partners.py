"""Counterfactual partners: drawing them for a block of teams (placeholder; the selectors work replaces it)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["draw_partners"]


def draw_partners(proposer, n_partners: int, n_teams: int,
                  rng_of: Callable[[int], np.random.Generator]) -> np.ndarray:
    """(T, N, n) partner types: team j's rows from ``proposer.sample_team(n, rng_of(j))``."""
    partners = np.zeros((n_teams, proposer.n_rovers, n_partners), dtype=np.int64)
    if n_partners == 0:
        return partners
    if not getattr(proposer, "uses_rng", True):  # placeholder until the Protocol lands
        partners[:] = proposer.sample_team(n_partners, None)
        return partners
    for j in range(n_teams):
        partners[j] = proposer.sample_team(n_partners, rng_of(j))
    return partners
