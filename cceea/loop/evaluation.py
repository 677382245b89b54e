"""The evaluation map: teams in, shaped rewards and selector feedback out.

One generation's work is a list of teams. It is cut into contiguous chunks, one per worker
(:func:`split_teams`); a chunk is plain numpy arrays, integers and the selector's small read-only snapshot
(never DEAP objects, pools or pymc models), so it pickles fast. Each team draws its partners from its own
stream (:func:`team_rng`, keyed by generation and team), so any chunking on any backend gives the same
numbers. The process management that carries chunks to workers is :mod:`cceea.loop.workers`.

A chunk is scored in three steps, the same three every caller of the team kernel takes
(:mod:`domains.rover.shapers`): draw each team's partners, roll out and score the teams
(the domain's :meth:`~domains.rover.RoverDomain.play`), and count the selector's feedback from the draws Algorithm 1
tried (:meth:`cfselectors.PartnerDraws.counts`, the one feedback count).

A worker receives a :class:`ChunkTask`: the learner's small share (``cceea.learners.LearnerShare``, for
example the GA's survivor indices into the candidates the worker holds from the previous generation) from
which it regenerates the generation's candidates and teams itself, bit for bit. What a worker holds between
generations is a :class:`WorkerState` (:meth:`WorkerState.evaluate`, :meth:`WorkerState.work_ahead`). This
module knows only the learners' worker protocol, never a learner's class.

An exploring learner (``pg``) describes its action noise in the context (``GenerationContext.exploration``):
its episodes are then played exploring (:meth:`domains.rover.RoverDomain.play` with episodes), each with
noise from its own stream (:func:`episode_noise`, keyed like the partners by generation and team), and the
chunk's result carries what they recorded (``ChunkResult.experience``). Same teams, same shaping, same
selector feedback.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from cceea.learners.base import Experience, Exploration, LearnerShare
from cceea.loop.streams import Stream, generator
from cceea.loop.teams import Teams
from cfselectors import PartnerDraws
from domains.rover import (
    CounterKey,
    RewardOptions,
    RoverDomain,
    World,
    draw_partner_sets,
    new_outcomes,
    reward_rule,
    tried_draws,
)

__all__ = ["GenerationContext", "ChunkResult", "ChunkTask", "WorkerState", "evaluate_chunk", "evaluate_share",
           "team_genomes", "team_rng", "episode_noise", "generation_rng", "split_teams"]


def team_rng(seed: int, generation: int, team: int) -> np.random.Generator:
    """The random generator of one team in one generation (its counterfactual partners)."""
    return generator(seed, Stream.TEAM, generation, team)


def episode_noise(seed: int, generation: int, team: int, n_steps: int, n_rovers: int) -> np.ndarray:
    """The standard normal action noise (S, N, 2) of one exploring episode (the ``EXPLORE`` stream)."""
    return generator(seed, Stream.EXPLORE, generation, team).standard_normal((n_steps, n_rovers, 2))


@dataclass
class GenerationContext:
    """What every team of one generation shares."""

    seed: int
    generation: int
    domain: RoverDomain  # the world's face: its parameters, sensor, policy layout and kernel precision
    world: World
    options: RewardOptions  # the shaper and Algorithm 1's options (reward.shaping, samples, credit, ...)
    proposer: Any = None  # a selector's read-only snapshot (domains.rover.partners), for shapers that use partners
    record_draws: bool = False  # return the draws (for selectors with needs_draws)
    exploration: Exploration | None = None  # an exploring learner's action noise (None: play deterministically)


@dataclass
class ChunkResult:
    """The scores of one chunk's teams and the selector feedback they produced."""

    team_ids: np.ndarray  # (T,)
    rewards: np.ndarray  # (T, N)
    g: np.ndarray  # (T,)
    successes: np.ndarray  # (N, K) summed over the chunk's teams
    trials: np.ndarray  # (N, K)
    stepping_stones: int  # rover evaluations whose reward was a stepping stone
    draws: PartnerDraws | None = None  # the draws behind successes and trials, when ctx.record_draws
    experience: Experience | None = None  # what exploring episodes recorded, when ctx.exploration
    seconds: float = 0.0  # a worker's time on its share (regenerate and score), for balancing the chunks


def evaluate_chunk(task: tuple[GenerationContext, np.ndarray, np.ndarray]) -> ChunkResult:
    """Roll out and score the teams of one chunk: ``(context, team_ids (T,), genomes (T, N, G))``."""
    ctx, team_ids, genomes = task
    domain = ctx.domain
    n_teams, n_rovers = genomes.shape[0], genomes.shape[1]
    fast = domain.precision == "fast"
    counter = CounterKey(ctx.seed, ctx.generation, np.asarray(team_ids), Stream.TEAM) if fast else None
    partners = draw_partner_sets(ctx.options, ctx.proposer, domain.coupling, n_rovers, n_teams,
                                 lambda j: team_rng(ctx.seed, ctx.generation, int(team_ids[j])), counter)
    rule = reward_rule(ctx.options, ctx.proposer)
    out = new_outcomes(n_teams, n_rovers, partners.shape[2], partners.shape[3])
    experience = None
    if ctx.exploration is None:
        domain.play(ctx.world, genomes, rule, partners, out)
    else:  # exploring episodes, with the domain's precision (the learner's update recomputes the same pass)
        experience = _explore(ctx, team_ids, genomes, rule, partners, out)
    draws = PartnerDraws(*tried_draws(partners, out, rule))
    successes, trials = draws.counts(domain.n_types)
    return ChunkResult(np.asarray(team_ids), out.rewards, out.g, successes, trials, int(np.count_nonzero(out.paid)),
                       draws if ctx.record_draws else None, experience)


def _explore(ctx: GenerationContext, team_ids: np.ndarray, genomes: np.ndarray, rule, partners: np.ndarray,
             out) -> Experience:
    """Play the chunk's teams as exploring episodes; what they recorded."""
    domain, step_credit = ctx.domain, ctx.exploration.step_credit
    n_teams, n_rovers, n_steps = genomes.shape[0], genomes.shape[1], domain.steps
    noise = np.empty((n_teams, n_steps, n_rovers, 2))
    for j, team in enumerate(team_ids):
        noise[j] = episode_noise(ctx.seed, ctx.generation, int(team), n_steps, n_rovers)
    episodes = domain.episodes(ctx.exploration.sigma, noise, prefixes=step_credit)
    domain.play(ctx.world, genomes, rule, partners, out, episodes)
    to_go = out.rewards[:, None, :] - episodes.prefix_rewards if step_credit else None
    return Experience(episodes.obs, episodes.activations, episodes.means, episodes.actions, out.rewards, to_go,
                      fast=domain.precision == "fast")


def team_genomes(roster: np.ndarray, members: np.ndarray, team_ids: np.ndarray) -> np.ndarray:
    """Genomes (T, N, G) of the teams ``team_ids`` (a contiguous range) from the genomes team members index,
    ``roster`` (N, M, G), and ``members`` (T_all, N)."""
    lo, hi = int(team_ids[0]), int(team_ids[-1]) + 1
    return roster[np.arange(roster.shape[0])[None, :], members[lo:hi]]


def generation_rng(seed: int, generation: int) -> np.random.Generator:
    """The generation's generator (the ``EVOLVE`` stream): the learner's ``ask``, then team formation, then
    the learner's ``tell`` draw from it, in that order."""
    return generator(seed, Stream.EVOLVE, generation)


@dataclass
class ChunkTask:
    """One worker's chunk of a generation: regenerate the candidates from the learner's ``share`` (its
    message, :class:`~cceea.learners.LearnerShare`), form the teams, score the teams ``team_ids``."""

    key: str  # identifies the run (one Coevolution object) whose candidates the worker holds
    generation: int
    share: LearnerShare
    teams: Teams
    ctx: GenerationContext
    team_ids: np.ndarray
    champions: np.ndarray | None = None  # (N, G) the previous champions, for formations that use them


class WorkerState:
    """What one worker holds between the generations it evaluates: the candidates of the last generation of
    one run (one run at a time, so memory stays bounded by one generation's candidates) and the first draws
    of the next generation, taken ahead in idle time (:meth:`LearnerShare.draw_ahead`).

    Its lifetime is the worker's (a forked worker makes one when it starts, :mod:`cceea.loop.workers`); a share of
    another run replaces what it holds. Results never depend on it: a share that requires candidates the
    worker does not hold raises, and the parent sends the self-contained share instead.
    """

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        """Hold nothing."""
        self.key: str | None = None  # the run (one Coevolution object) whose candidates are held
        self.generation: int | None = None  # the generation they are of
        self.seed: int | None = None  # the run's seed: the next generation's generator
        self.share: LearnerShare | None = None  # the share they were regenerated from
        self.candidates: np.ndarray | None = None  # (N, M, G)
        self.ahead: tuple[np.random.Generator, Any] | None = None  # generation + 1's generator, share.draw_ahead's

    def evaluate(self, task: ChunkTask) -> ChunkResult:
        """Regenerate the generation's candidates and teams from the task's share, hold the candidates for
        the next share, and score the task's teams."""
        t0 = time.perf_counter()
        held = None
        if task.share.requires is not None:
            if (self.key, self.generation) != (task.key, task.share.requires):
                raise RuntimeError(f"worker holds no candidates of generation {task.share.requires} of this run")
            held = self.candidates
        if self.ahead is not None and (self.key, self.generation) == (task.key, task.generation - 1):
            rng, ahead = self.ahead  # the generation's generator, its first draws already taken by work_ahead
            candidates = task.share.regenerate(rng, held, ahead=ahead)
        else:
            rng = generation_rng(task.ctx.seed, task.generation)
            candidates = task.share.regenerate(rng, held)
        bred = task.teams.form(candidates, rng, task.champions)
        self.clear()
        self.key, self.generation, self.seed = task.key, task.generation, task.ctx.seed
        self.share, self.candidates = task.share, candidates
        result = evaluate_chunk((task.ctx, task.team_ids, team_genomes(bred.roster, bred.members, task.team_ids)))
        result.seconds = time.perf_counter() - t0
        return result

    def work_ahead(self) -> None:
        """In an idle worker (its reply sent): draw the first random numbers of the next generation's
        ``regenerate`` (``LearnerShare.draw_ahead``: the GA's mutation) from that generation's own generator,
        so they leave the critical path. Results do not change: :meth:`evaluate` continues from the same
        generator where the draws left it."""
        if self.candidates is None or self.ahead is not None:
            return
        rng = generation_rng(self.seed, self.generation + 1)
        ahead = self.share.draw_ahead(rng, self.candidates)
        if ahead is not None:
            self.ahead = (rng, ahead)


def evaluate_share(task: ChunkTask) -> ChunkResult:
    """Score a self-contained share (``share.requires`` None) in a worker that holds nothing between tasks
    (Ray's)."""
    return WorkerState().evaluate(task)


def split_teams(n_teams: int, n_chunks: int) -> list[np.ndarray]:
    """Contiguous, nearly equal team-index chunks (empty chunks dropped)."""
    return [c for c in np.array_split(np.arange(n_teams), max(1, n_chunks)) if c.size]
