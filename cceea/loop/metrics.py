"""The registry of progress metrics: the columns of ``progress.csv``, in order.

Every per-generation number a run reports is one :class:`ProgressMetric` here, and everything that reads or
writes progress (the CSV writer, :mod:`cceea.analysis.plot`, :mod:`cceea.analysis.summary`, the TensorBoard writer)
reads this
one tuple. A metric's ``compute`` turns a :class:`GenerationRecord` (what one generation produced) into the
value for its row, so adding a metric is one entry here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["GenerationRecord", "ProgressMetric", "PROGRESS_METRICS", "PROGRESS_FIELDS", "CURVE_METRICS",
           "progress_row"]


@dataclass
class GenerationRecord:
    """What one generation produced, as the metrics see it."""

    generation: int
    fitness: np.ndarray  # (N, M) shaped fitness of every individual (parents and offspring)
    team_g: np.ndarray  # (T,) G of every team on the generation's world
    stepping_stones: int  # rover evaluations whose reward was a stepping stone
    rover_evaluations: int  # rover evaluations in all (teams x rovers)
    uses_partners: bool  # the shaper imagined counterfactual partners (D++)
    champion_g: float | None  # mean G of the champion team on the test worlds (None: not scored)
    champion_g_norm: float | None  # the same, normalised by the test worlds' G_max
    episodes: int  # team rollouts of training so far, this generation's included
    env_steps: int  # environment steps of training so far (episodes x steps)
    seconds: float  # wall time of the generation


@dataclass(frozen=True)
class ProgressMetric:
    """One column of ``progress.csv``."""

    name: str
    label: str  # axis label in plots
    doc: str  # what the column means (docs/guide/cli.md, "The results folder")
    compute: Callable[[GenerationRecord], Any]
    curve: bool = True  # `python -m cceea.plot curves --metric` may draw it


def _stepping_stone_rate(r: GenerationRecord) -> float | None:
    return r.stepping_stones / r.rover_evaluations if r.uses_partners else None


PROGRESS_METRICS: tuple[ProgressMetric, ...] = (
    ProgressMetric("generation", "generation", "the generation index, from 0", lambda r: r.generation, curve=False),
    ProgressMetric("episodes", "episodes (team rollouts)",
                   "team rollouts of training so far, this generation's included (test-world scoring excluded): "
                   "the budget learners are compared at", lambda r: r.episodes, curve=False),
    ProgressMetric("env_steps", "environment steps", "environment steps of training so far (episodes x steps)",
                   lambda r: r.env_steps, curve=False),
    ProgressMetric("champion_g", "champion G on the test worlds",
                   "mean G of the champion team on the fixed test worlds; empty when not scored",
                   lambda r: r.champion_g),
    ProgressMetric("champion_g_norm", "champion G / G_max on the test worlds",
                   "the champion's G summed over the test worlds, divided by their summed G_max",
                   lambda r: r.champion_g_norm),
    ProgressMetric("g_mean", "mean team G (training world)",
                   "mean G of this generation's teams on this generation's training world",
                   lambda r: float(r.team_g.mean())),
    ProgressMetric("fitness_mean", "mean fitness (shaped reward)",
                   "mean shaped fitness over all individuals of all populations", lambda r: float(r.fitness.mean())),
    ProgressMetric("fitness_max", "max fitness (shaped reward)",
                   "largest shaped fitness over all individuals of all populations", lambda r: float(r.fitness.max())),
    ProgressMetric("stepping_stone_rate", "stepping-stone rate",
                   "fraction of rover evaluations whose reward was a D++ stepping stone (D++ runs)",
                   _stepping_stone_rate),
    ProgressMetric("seconds", "seconds per generation",
                   "wall time of the generation: the only column that depends on the machine",
                   lambda r: r.seconds, curve=False),
)

#: The column names, in order.
PROGRESS_FIELDS: tuple[str, ...] = tuple(m.name for m in PROGRESS_METRICS)

#: Metrics a learning-curve plot can draw, with their axis labels.
CURVE_METRICS: dict[str, str] = {m.name: m.label for m in PROGRESS_METRICS if m.curve}


def progress_row(record: GenerationRecord) -> dict[str, Any]:
    """The progress row of one generation: every metric's value, in registry order."""
    return {m.name: m.compute(record) for m in PROGRESS_METRICS}
