"""The registry of fitness shapers: one entry per reward a rover can learn from.

Everything that names a reward (the config's ``reward.shaping``, the evaluation map, the PettingZoo
environment's ``reward=``, plot labels) reads :data:`SHAPERS`. A shaper's ``mode`` selects its branch of the
jitted team kernel :func:`domains.rover.team_rewards_into`; numba caches that kernel only when its branches
are fixed at compile time, so a new shaper is a per-rover kernel function, a ``MODE_*`` constant with its
branch there, and one line here.
"""

from __future__ import annotations

from dataclasses import dataclass

from domains.rover import MODE_DIFFERENCE, MODE_GLOBAL, MODE_STEPPING_STONE

__all__ = ["Shaper", "SHAPERS", "SHAPER_NAMES", "STEPPING_STONE_RULES", "get_shaper"]


@dataclass(frozen=True)
class Shaper:
    """One reward: its config name, kernel mode, short label and whether it imagines partners."""

    name: str
    mode: int  # a MODE_* constant of domains.rover
    label: str  # short name in plots and tables
    uses_partners: bool  # draws counterfactual partners from a selector (Algorithm 1)
    doc: str


SHAPERS: dict[str, Shaper] = {s.name: s for s in (
    Shaper("global", MODE_GLOBAL, "G", False, "every rover gets the team reward G"),
    Shaper("difference", MODE_DIFFERENCE, "D", False, "D_i = G(z) - G(z without rover i)"),
    Shaper("dpp", MODE_STEPPING_STONE, "D++", True,
           "Algorithm 1: D, or D++ with counterfactual partners from a selector when that beats D"),
)}

#: The shaper names, in registry order.
SHAPER_NAMES: tuple[str, ...] = tuple(SHAPERS)

#: When a shaper that imagines partners pays stepping stones (the config's ``reward.stepping_stones``):
#: ``always`` is Algorithm 1; ``while_g_zero`` pays them only in teams whose real G is zero, and D to every
#: rover of a team whose G is above zero (kernel mode ``MODE_STEPPING_STONE_WHILE_G_ZERO``; issue 13's control
#: for whether stepping stones drown the signal of real coordination once they are common).
STEPPING_STONE_RULES: tuple[str, ...] = ("always", "while_g_zero")


def get_shaper(name: str) -> Shaper:
    """The shaper called ``name``; ValueError naming the allowed ones otherwise."""
    try:
        return SHAPERS[name]
    except (KeyError, TypeError):
        raise ValueError(f"shaping: {name!r} is not one of {', '.join(SHAPER_NAMES)}") from None
