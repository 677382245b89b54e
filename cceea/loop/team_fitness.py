"""Fitness shapers for one team, as a user calls them: G, D, and Algorithm 1 with a selector.

:func:`shape_team` turns one team's trajectory into one reward per rover, plus the feedback a selector
learns from. It is :func:`domains.rover.shapers.shape_trajectory`, the function the PettingZoo env uses and whose
three steps the evaluation map takes for a whole generation (the same draws, the same team kernel, the
same feedback count), so a reward computed here is the reward training pays for the same team and draws.
Every option of the config's ``reward`` section is accepted: ``shaping``, any registered selector (the
exhaustive ``best`` runs its search; ``dmcs_joint``'s feedback carries its draws), ``samples``, ``credit``
and ``stepping_stones``.

Algorithm 1 (docs/design.md#algorithm-1) for rover i with coupling ``N_A = m``: draw ``m - 1`` partner types
once; if D++ of the full draw does not beat ``D_i`` return ``D_i``; otherwise return the D++ of the
shortest prefix of the draw whose D++ is positive, and report that prefix as the partners that produced a
stepping-stone reward. Every partner of the draw counts as tried.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cfselectors import PartnerDraws, Selector
from domains.rover import RewardOptions, World, check_proposer_shape, shape_trajectory

__all__ = ["TeamRewards", "shape_team", "algorithm1"]


@dataclass
class TeamRewards:
    """Shaped rewards of one team and the selector feedback it produced.

    Feed it back as training does: ``selector.update(team.successes, team.trials, draws=team.draws)``
    (``draws`` is required by selectors that learn from whole draws, such as ``dmcs_joint``, and checked
    against the counts by the others).
    """

    rewards: np.ndarray  # (N,) shaped reward of each rover
    g: float  # the team's G
    successes: np.ndarray  # (N, K) int64: partners per type that produced a stepping stone (under credit)
    trials: np.ndarray  # (N, K) int64: partners per type proposed
    draws: PartnerDraws  # the draws Algorithm 1 tried, (E, N, n), and which of their partners were credited
    paid: np.ndarray  # (N,) int64: prefix length of the draw whose stepping stone was paid (0: D or G)


def shape_team(xy: np.ndarray, world: World, shaping: str, coupling: int | None = None, selector=None,
               rng: np.random.Generator | None = None, *, samples: int = 1, credit: str = "prefix",
               stepping_stones: str = "always", checked: bool = True) -> TeamRewards:
    """Shaped reward of every rover of a team whose trajectory is ``xy`` (S, N, 2) in ``world``.

    ``shaping`` is ``"global"`` (every rover gets G), ``"difference"`` (D_i) or ``"dpp"`` (Algorithm 1 with
    partners drawn from ``selector`` with ``rng``: a ``cfselectors`` selector or its snapshot, built for this
    team's rovers and types). ``coupling`` defaults to the world's (the rovers every POI needs) and must
    equal it when given. ``samples``, ``credit`` and ``stepping_stones`` are the config's ``reward.*``
    options. A selector that reads the world (``oracle``) is shown ``world.poi_need`` first
    (``begin_generation``), as training shows it each generation's. ``checked=False`` skips validating the
    arrays. Bad input raises ValueError naming the argument.
    """
    options = RewardOptions(shaping, samples, credit, stepping_stones)
    if isinstance(selector, Selector) and options.shaper.uses_partners:
        check_proposer_shape(selector, world.rover_types.shape[0], world.n_types)
        selector.begin_generation(world.poi_need)
    team = shape_trajectory(xy, world, options, coupling, selector, rng, checked=checked)
    draws = PartnerDraws(team.tried_partners, team.tried_credited)
    successes, trials = draws.counts(world.n_types)
    return TeamRewards(team.rewards, team.g, successes, trials, draws, team.paid)


def algorithm1(xy: np.ndarray, world: World, rover: int, coupling: int | None, selector,
               rng: np.random.Generator | None, **options) -> tuple[float, np.ndarray, np.ndarray]:
    """Algorithm 1 for one rover: ``(reward, successes (K,), trials (K,))``, rover ``rover``'s row of
    :func:`shape_team` with ``shaping="dpp"`` (the same draw, kernel and options; ``options`` are
    ``shape_team``'s keywords)."""
    team = shape_team(xy, world, "dpp", coupling, selector, rng, **options)
    n_rovers = team.rewards.shape[0]
    if isinstance(rover, bool) or not isinstance(rover, int | np.integer) or not 0 <= rover < n_rovers:
        raise ValueError(f"rover: expected a rover index in 0..{n_rovers - 1}, got {rover!r}")
    return float(team.rewards[rover]), team.successes[rover], team.trials[rover]
