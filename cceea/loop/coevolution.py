"""Cooperative coevolution: one policy per rover, improved by a learner from shaped team fitness.

One generation (:meth:`Coevolution.step`), in the manner of DEAP's ``algorithms`` module, is a few small
steps:

1. **world**: a new world is drawn for the generation; every team plays it (drawn first, with the
   selector's snapshot, so that pool workers can start on their share while this process does its own);
2. **ask**: the learner (``learner.name``, :mod:`cceea.learners`) gives M candidates per rover; the GA's are
   its parents and one mutated offspring each;
3. **teams**: each of ``teams_per_individual`` rounds permutes every rover's candidates at random and lines
   them up into teams (``ccea.team_formation: random``); ``hall_of_fame`` adds, from generation 1, one team
   per candidate in which every other rover is the previous generation's champion. An exploring learner
   (``pg``) asks copies of its current policies instead, and episode e is every rover's copy e
   (``aligned``), played with action noise;
4. **evaluate**: the evaluation map rolls out and scores all teams (fitness = the candidate's shaped reward,
   aggregated over its teams by ``ccea.fitness_aggregation``) and collects the selector's feedback, merged
   here, between generations; an exploring learner also receives what its episodes recorded
   (``observe``). The shaping is ``reward.shaping``, or ``reward.then.shaping`` from the first generation
   whose earlier generations played ``reward.then.after_episodes`` training episodes
   (:meth:`Coevolution.options_at`);
5. **champion**: the learner's champion team (the GA: each population's best candidate; an evolution
   strategy: its mean), scored on fixed test worlds;
6. **tell**: the learner updates (the GA: ``n_elites`` best and tournaments among parents and offspring).

Randomness: every draw comes from one stream of :mod:`cceea.loop.streams` (types, test worlds, initial
learner state, each generation's world, each generation's ask, teams and tell, each team's partners,
NUTS refreshes), so a generation's numbers depend only on the seed, the generation index and the state it
starts from. That is what makes serial, pool and resumed runs identical.
"""

from __future__ import annotations

import itertools
import os
import time
from typing import Any

import numpy as np

from cceea.learners import Experience, Learner, make_learner
from cceea.loop.allocator import keep_freed_memory
from cceea.loop.evaluation import ChunkResult, ChunkTask, GenerationContext, evaluate_chunk, generation_rng, split_teams
from cceea.loop.metrics import PROGRESS_FIELDS, GenerationRecord, progress_row
from cceea.loop.operators import FITNESS_AGGREGATIONS
from cceea.loop.streams import Stream, generator, seed_sequence
from cceea.loop.teams import Bred, Teams
from cceea.loop.workers import Evaluator
from cceea.running.compat import fill_budget_columns, learner_state_of
from cceea.running.config import learner_options, make_domain, selector_options, uses_partners
from domains.rover import RewardOptions, RoverDomain, World

__all__ = ["Coevolution", "seed_team", "seed_worlds", "reward_options", "PROGRESS_FIELDS"]

WARMUP_GENERATION = 2**32 - 1
_RUN_KEYS = itertools.count()  # a process-unique key per Coevolution, for the workers that hold its candidates


def seed_team(domain: RoverDomain, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A seed's rover types and generating distribution q (stream TYPES); InputError when no requirement
    drawn from q could ever be met by the team."""
    return domain.draw_team(generator(seed, Stream.TYPES))


def seed_worlds(cfg: dict, seed: int) -> tuple[np.ndarray, np.ndarray, list[World]]:
    """A seed's rover types, generating distribution q and fixed test worlds (streams TYPES and TEST_WORLDS):
    the worlds its champions are scored on, and the planner reference (``cceea.analysis.planner_reference``) too."""
    domain = make_domain(cfg)
    rover_types, q = seed_team(domain, seed)
    rng = generator(seed, Stream.TEST_WORLDS)
    return rover_types, q, [domain.sample_world(rover_types, q, rng) for _ in range(cfg["evaluation"]["test_worlds"])]


def reward_options(cfg: dict, then: bool = False) -> RewardOptions:
    """The shaper and Algorithm 1's options of a resolved config (keys a saved config lacks: their defaults):
    ``reward.shaping``'s, or with ``then`` those after the switch (``reward.then.shaping``)."""
    r = cfg["reward"]
    shaping = r["then"]["shaping"] if then else r["shaping"]
    return RewardOptions(shaping, int(r.get("samples", 1)), r.get("credit", "prefix"),
                         r.get("stepping_stones", "always"))


def switch_after(cfg: dict) -> int | None:
    """``reward.then.after_episodes`` of a resolved config: the training episodes after which the shaping
    switches (None: no switch, also for a config saved before the switch existed)."""
    return (cfg["reward"].get("then") or {}).get("after_episodes")


class Coevolution:
    """The coevolution of one seed of a resolved config. ``step()`` runs one generation.

    State: ``generation`` (generations run), ``learner`` (its search state: the GA's populations, an
    evolution strategy's distributions), ``history`` (one progress row per generation), ``posteriors``
    (one (N, K) per generation, for selectors with a posterior) and ``champions`` ((N, G), the last
    generation's champion team, or None before the first generation).
    """

    def __init__(self, cfg: dict, seed: int, generation: int = 0, history: list[dict[str, Any]] | None = None,
                 posteriors: list[np.ndarray] | None = None, champions: np.ndarray | None = None):
        keep_freed_memory()  # a generation's large arrays reuse the last one's pages (cceea.loop.allocator)
        self.cfg, self.seed, self.generation = cfg, seed, generation
        self.history = list(history or [])
        self.posteriors = list(posteriors or [])
        self.champions = champions
        self.domain = make_domain(cfg)
        self.spec = self.domain.spec
        self.rover_types, self.q, self.test_worlds = seed_worlds(cfg, self.seed)
        self.n_types = self.domain.n_types
        self.hidden = self.domain.hidden
        self.learner: Learner = make_learner(cfg["learner"]["name"], self.domain.n_rovers,
                                             self.domain.genome_length, seed=self.seed,
                                             init_sigma=cfg["policy"]["init_sigma"], **learner_options(cfg))
        self.learner.generation = generation
        c = cfg["ccea"]
        # an exploring learner's episode e is every rover's candidate e (its copies of one policy)
        self.teams = Teams("aligned", 1) if self.learner.explores else \
            Teams(c["team_formation"], int(c["teams_per_individual"]))
        self._key = f"{os.getpid()}:{next(_RUN_KEYS)}"
        self.options = reward_options(cfg)
        self.switch_after = switch_after(cfg)
        self.options_then = reward_options(cfg, then=True) if self.switch_after is not None else None
        self.selector = None
        if uses_partners(cfg):  # either shaping imagines partners: the selector lives the whole run
            from cfselectors import make_selector

            self.selector = make_selector(cfg["reward"]["selector"], self.rover_types, self.n_types,
                                          seed=seed_sequence(self.seed, Stream.NUTS), type_distribution=self.q,
                                          **selector_options(cfg))

    # ------------------------------------------------------------------ state

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue this run bit-identically."""
        return {
            "seed": self.seed,
            "generation": self.generation,
            "learner": self.learner.state_dict(),
            "best": self.champions,  # the champion team, under the checkpoint key older versions wrote
            "history": list(self.history),
            "posteriors": list(self.posteriors),
            "selector": self.selector.state_dict() if self.selector is not None else None,
        }

    @classmethod
    def from_state(cls, cfg: dict, state: dict[str, Any]) -> Coevolution:
        """The run a :meth:`state_dict` describes (also one of the GA alone,
        :func:`cceea.running.compat.learner_state_of`)."""
        run = cls(cfg, state["seed"], generation=state["generation"], history=list(state["history"]),
                  posteriors=list(state["posteriors"]), champions=state.get("best"))
        run.learner.load_state_dict(learner_state_of(state, run.learner.name))
        if run.selector is not None and state["selector"] is not None:
            run.selector.load_state_dict(state["selector"])
        fill_budget_columns(run.history, run.episodes_through, run.spec.steps)
        return run

    @property
    def done(self) -> bool:
        return self.generation >= self.cfg["generations"]

    # ------------------------------------------------------------------ the steps of a generation

    def options_at(self, generation: int) -> RewardOptions:
        """The shaper and options ``generation`` trains with: ``reward.then``'s once the generations before it
        played ``reward.then.after_episodes`` training episodes, ``reward``'s before (and always without a
        switch). A pure function of the config and the generation, so resumed runs switch where uninterrupted
        ones do."""
        if self.options_then is None or generation == 0 or self.episodes_through(generation - 1) < self.switch_after:
            return self.options
        return self.options_then

    def world_of(self, generation: int) -> World:
        """The world every team of ``generation`` plays."""
        return self.domain.sample_world(self.rover_types, self.q, generator(self.seed, Stream.WORLD, generation))

    def context(self, world: World, generation: int, options: RewardOptions | None = None) -> GenerationContext:
        """What every team of ``generation`` shares (the selector's snapshot as it stands now); ``options``
        overrides :meth:`options_at` (the warm-up plays each shaping of the run)."""
        options = self.options_at(generation) if options is None else options
        partners = self.selector is not None and options.shaper.uses_partners
        return GenerationContext(
            seed=self.seed, generation=generation, domain=self.domain, world=world, options=options,
            proposer=self.selector.snapshot() if partners else None,
            record_draws=bool(partners and self.selector.needs_draws),
            exploration=self.learner.exploration() if self.learner.explores else None)

    def previous_champions(self) -> np.ndarray | None:
        """The previous generation's champion team, when the team formation plays with it."""
        return self.champions if self.teams.uses_champions else None

    def n_teams(self, with_champions: bool) -> int:
        """Teams (episodes) one generation plays."""
        return self.teams.n_teams(self.spec.n_rovers, self.learner.n_candidates, with_champions)

    def episodes_through(self, generation: int) -> int:
        """Team rollouts of training (episodes) in generations 0..``generation``: the champions' teams join
        from generation 1, with formations that use them; scoring on the test worlds is not training."""
        later = self.n_teams(self.teams.uses_champions)
        return self.n_teams(False) + generation * later

    def chunk_tasks(self, ctx: GenerationContext, champions: np.ndarray | None, n_chunks: int) -> list[ChunkTask]:
        """The generation's teams cut into one contiguous chunk per worker, each with the learner's share."""
        share = self.learner.share()
        return [ChunkTask(self._key, ctx.generation, share, self.teams, ctx, ids, champions=champions)
                for ids in split_teams(self.n_teams(champions is not None), n_chunks)]

    def aggregate(self, rewards: np.ndarray, bred: Bred) -> np.ndarray:
        """Fitness (N, M) of every candidate from its teams' rewards (``ccea.fitness_aggregation``).

        The previous champions' own plays (their roster slot, with hall_of_fame) count for no candidate.
        """
        slots = bred.roster.shape[1]
        fitness = FITNESS_AGGREGATIONS[self.cfg["ccea"]["fitness_aggregation"]](rewards, bred.members, slots)
        return fitness[:, :bred.candidates.shape[1]]

    def update_selector(self, results: list[ChunkResult], options: RewardOptions) -> None:
        """Merge the generation's partner feedback into the selector (between generations, in this process);
        ``options`` are those the generation trained with (:meth:`options_at`)."""
        if self.selector is None:
            return
        if not options.shaper.uses_partners:  # switched to a shaping without partners
            if self.selector.has_posterior:  # the posterior stands: one row per generation all the same
                self.posteriors.append(self.selector.posterior_means().copy())
            return
        successes, trials = sum(r.successes for r in results), sum(r.trials for r in results)
        if self.selector.needs_draws:  # learns from whole draws (dmcs_joint)
            from cfselectors import PartnerDraws

            self.selector.update(successes, trials, draws=PartnerDraws.concatenate([r.draws for r in results]))
        else:
            self.selector.update(successes, trials)
        if self.selector.has_posterior:
            self.posteriors.append(self.selector.posterior_means().copy())

    def scored(self, generation: int) -> bool:
        """Whether ``generation``'s champion is scored on the test worlds (``eval_every``, and the last one)."""
        return generation % self.cfg["evaluation"]["eval_every"] == 0 or generation + 1 >= self.cfg["generations"]

    def step(self, evaluator: Evaluator) -> dict[str, Any]:
        """Run one generation: world, ask, form teams, evaluate, aggregate, update the selector, champion, tell.

        The world and the selector's snapshot come first, so that pool workers, which hold the last
        generation's candidates, can regenerate (ask, form teams) and score their share of this generation
        from the learner's small share while this process does the same for its own share
        (:meth:`cceea.loop.workers.Evaluator.map_generation`). Returns its progress row
        (:data:`cceea.loop.metrics.PROGRESS_METRICS`).
        """
        t0 = time.perf_counter()
        gen = self.generation
        rng = generation_rng(self.seed, gen)  # the learner's ask, then team formation, then its tell
        world = self.world_of(gen)
        if self.selector is not None:
            self.selector.begin_generation(world.poi_need)
        ctx = self.context(world, gen)
        champions = self.previous_champions()
        tasks = self.chunk_tasks(ctx, champions, evaluator.n_chunks)
        results, bred = evaluator.map_generation(tasks, self.learner.full_share,
                                                 lambda: self.teams.form(self.learner.ask(rng), rng, champions))
        rewards = np.concatenate([r.rewards for r in results], axis=0)  # (T, N), teams in order
        fitness = self.aggregate(rewards, bred)
        self.update_selector(results, ctx.options)
        if self.learner.explores:
            self.learner.observe(Experience.concatenate([r.experience for r in results]))
        self.champions = self.learner.champion(bred.candidates, fitness)
        champion_g = champion_norm = None
        if self.scored(gen):
            champion_g, champion_norm = self.domain.score(self.champions, self.test_worlds)
        self.learner.tell(bred.candidates, fitness, rng)
        self.generation = gen + 1
        episodes = self.episodes_through(gen)
        row = progress_row(GenerationRecord(
            generation=gen, fitness=fitness, team_g=np.concatenate([r.g for r in results]),
            stepping_stones=sum(r.stepping_stones for r in results), rover_evaluations=rewards.size,
            uses_partners=self.selector is not None and ctx.options.shaper.uses_partners, champion_g=champion_g,
            champion_g_norm=champion_norm,
            episodes=episodes, env_steps=episodes * self.spec.steps, seconds=time.perf_counter() - t0))
        self.history.append(row)
        return row

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) every kernel a generation uses, in this process.

        Runs one team on a test world with a stream no generation uses, and changes no state of the run
        (an oracle selector is shown the test world, as every generation shows it its own).
        """
        rng = generation_rng(self.seed, WARMUP_GENERATION)
        candidates = self.learner.full_share().regenerate(rng, None)  # the learner's kernels (the GA's mutation)
        genomes = np.ascontiguousarray(candidates[:, :1, :].transpose(1, 0, 2))
        world = self.test_worlds[0]
        if self.selector is not None:
            self.selector.begin_generation(world.poi_need)
        for options in filter(None, (self.options, self.options_then)):  # each shaping of the run
            evaluate_chunk((self.context(world, WARMUP_GENERATION, options), np.array([0]), genomes))
        self.domain.score(genomes[0], self.test_worlds[:1])

    # ------------------------------------------------------------------ results

    def champion(self) -> np.ndarray:
        """The champion team (N, G) of the last generation run (before any generation: the learner's
        :meth:`~cceea.learners.Learner.center`)."""
        return (self.champions if self.champions is not None else self.learner.center()).copy()

    def target_posterior(self) -> np.ndarray | None:
        """The oracle's proposal averaged over the test worlds (N, K): what a DMCS posterior should approach."""
        if not self.options.shaper.uses_partners:
            return None
        from cfselectors import make_selector

        oracle = make_selector("oracle", self.rover_types, self.n_types, type_distribution=self.q)
        total = np.zeros((self.spec.n_rovers, self.n_types))
        for w in self.test_worlds:
            oracle.begin_generation(w.poi_need)
            total += oracle.posterior_means()
        return total / len(self.test_worlds)
