"""A tiny sweep folder for the statistics and plot tests, laid out as ``python -m cceea.sweep`` writes it."""

from __future__ import annotations

from pathlib import Path

from cceea import train
from tests.test_ccea import SMALL

#: (run folder, overrides): a 2 x 2 grid over the selector and the number of types, 3 seeds each.
GRID = {
    "reward.selector=uniform,domain.types=1": ["reward.selector=uniform", "domain.types=1"],
    "reward.selector=uniform,domain.types=2": ["reward.selector=uniform", "domain.types=2"],
    "reward.selector=dmcs,domain.types=1": ["reward.selector=dmcs", "domain.types=1"],
    "reward.selector=dmcs,domain.types=2": ["reward.selector=dmcs", "domain.types=2"],
}
SEEDS = 3


def make_sweep(folder: Path) -> Path:
    """Train every run of :data:`GRID` into ``folder/<run>/`` (about a second per run) and return ``folder``."""
    for name, overrides in GRID.items():
        train(SMALL, seeds=SEEDS, overrides=overrides, out=folder / name.replace("=", "-").replace(",", "_"),
              progress=False)
    return folder
