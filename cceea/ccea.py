"""Cooperative coevolution: one population of MLP genomes per rover, evolved against shaped fitness.

One generation (:meth:`Coevolution.step`), in the manner of DEAP's ``algorithms`` module, is a few small
steps:

1. **world**: a new world is drawn for the generation; every team plays it (drawn first, with the
   selector's snapshot, so that pool workers can start on their share while this process breeds its own);
2. **vary**: every parent gets one offspring by Gaussian mutation (DEAP's ``mutGaussian`` semantics: each
   gene with probability ``mutation_rate`` gains N(0, ``mutation_sigma``); drawn in one vectorised numpy call,
   since DEAP's per-gene Python loop costs more than a whole generation's rollouts here);
3. **teams**: each of ``teams_per_individual`` rounds permutes every population (parents and offspring) at
   random and lines them up into teams (``ccea.team_formation: random``); ``hall_of_fame`` adds, from
   generation 1, one team per individual in which every other rover is the previous generation's champion
   of its population;
4. **evaluate**: the evaluation map rolls out and scores all teams (fitness = mean shaped reward over the
   individual's teams) and collects the selector's feedback, merged here, between generations;
5. **champion**: each population's best individual forms the champion team, scored on fixed test worlds;
6. **select**: ``n_elites`` best survive, the rest of the ``pop_size`` by tournament among parents and
   offspring: DEAP's ``selBest`` and ``selTournament`` semantics, vectorised over all populations in numpy
   (``ccea.operators: numpy``, the default), or DEAP's own operators on lightweight members
   (``ccea.operators: deap``: one Python object per individual, about 30 ms a generation at the paper's
   size of 18 populations of 100, more than the rest of the generation together).

Randomness: every draw comes from one stream of :mod:`cceea.streams` (types, test worlds, initial
populations, each generation's world, each generation's variation, teams and selection, each team's partners,
NUTS refreshes), so a generation's numbers depend only on the seed, the generation index and the state it
starts from. That is what makes serial, pool and resumed runs identical.
"""

from __future__ import annotations

import itertools
import os
import time
from typing import Any

import numpy as np

from cceea.breeding import Bred, Breeding
from cceea.config import selector_options, world_spec
from cceea.evaluation import ChunkResult, GenerationContext, ShareTask, evaluate_chunk, split_teams
from cceea.metrics import PROGRESS_FIELDS, GenerationRecord, progress_row
from cceea.operators import FITNESS_AGGREGATIONS, SELECTIONS
from cceea.streams import Stream, generator, seed_sequence
from cceea.workers import Evaluator
from domains.dynamics import genome_length, rollout
from domains.rover import global_reward
from domains.shapers import RewardOptions
from domains.world import (
    World,
    assign_types,
    check_satisfiable,
    max_global_reward,
    resolve_type_distribution,
    sample_world,
)

__all__ = ["Coevolution", "score_team", "reward_options", "PROGRESS_FIELDS"]

WARMUP_GENERATION = 2**32 - 1
_RUN_KEYS = itertools.count()  # a process-unique key per Coevolution, for the workers that hold its populations


def score_team(genomes: np.ndarray, worlds: list[World], hidden: int) -> tuple[float, float | None]:
    """Mean G of a team over ``worlds``, and G normalised by the worlds' total ``G_max`` (None when that is 0:
    no POI of any test world can be satisfied, so there is nothing to normalise by)."""
    gs, gmax = [], []
    for w in worlds:
        xy = rollout(genomes, hidden, w)
        gs.append(global_reward(xy, *w.reward_args()))
        gmax.append(max_global_reward(w))
    total_max = sum(gmax)
    return float(np.mean(gs)), (float(sum(gs) / total_max) if total_max > 0 else None)


def reward_options(cfg: dict) -> RewardOptions:
    """The shaper and Algorithm 1's options of a resolved config (keys a saved config lacks: their defaults)."""
    r = cfg["reward"]
    return RewardOptions(r["shaping"], int(r.get("samples", 1)), r.get("credit", "prefix"),
                         r.get("stepping_stones", "always"))


class Coevolution:
    """The coevolution of one seed of a resolved config. ``step()`` runs one generation.

    State: ``generation`` (generations run), ``populations`` (N, pop_size, G), ``history`` (one progress
    row per generation), ``posteriors`` (one (N, K) per generation, for selectors with a posterior) and
    ``champions`` ((N, G), the last generation's champion team, or None before the first generation).
    """

    def __init__(self, cfg: dict, seed: int, generation: int = 0, populations: np.ndarray | None = None,
                 history: list[dict[str, Any]] | None = None, posteriors: list[np.ndarray] | None = None,
                 champions: np.ndarray | None = None):
        self.cfg, self.seed, self.generation = cfg, seed, generation
        self.history = list(history or [])
        self.posteriors = list(posteriors or [])
        self.champions = champions
        self.spec = world_spec(cfg)
        rng = generator(self.seed, Stream.TYPES)
        self.rover_types = assign_types(self.spec, rng)
        self.q = resolve_type_distribution(self.spec, rng)
        check_satisfiable(self.rover_types, self.q, self.spec.coupling)
        rng = generator(self.seed, Stream.TEST_WORLDS)
        self.test_worlds = [sample_world(self.spec, self.rover_types, self.q, rng)
                            for _ in range(cfg["evaluation"]["test_worlds"])]
        self.n_types = self.spec.n_types
        self.hidden = cfg["policy"]["hidden"]
        c = cfg["ccea"]
        self.pop_size = int(c["pop_size"])
        self.n_candidates = Breeding.n_candidates(self.pop_size)
        if populations is None:
            shape = (self.spec.n_rovers, self.pop_size, genome_length(self.n_types, self.hidden))
            populations = generator(self.seed, Stream.INIT).normal(0.0, cfg["policy"]["init_sigma"], shape)
        self.populations = populations
        self.breeding = Breeding(self.seed, float(c["mutation_sigma"]), float(c["mutation_rate"]), c["team_formation"],
                                 int(c["teams_per_individual"]))
        self._key = f"{os.getpid()}:{next(_RUN_KEYS)}"
        self.options = reward_options(cfg)
        self.selector = None
        if self.options.shaper.uses_partners:
            from cfselectors import make_selector

            self.selector = make_selector(cfg["reward"]["selector"], self.rover_types, self.n_types,
                                          seed=seed_sequence(self.seed, Stream.NUTS), type_distribution=self.q,
                                          **selector_options(cfg))

    @property
    def populations(self) -> np.ndarray:
        """The parents of the next generation, (N, pop_size, G)."""
        return self._populations

    @populations.setter
    def populations(self, value: np.ndarray) -> None:
        # Populations set from outside were not selected by select(): workers holding the last generation
        # must then be sent the parents, not survivor indices.
        self._populations = value
        self._survivors: tuple[int, np.ndarray] | None = None

    # ------------------------------------------------------------------ state

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue this run bit-identically."""
        return {
            "seed": self.seed,
            "generation": self.generation,
            "populations": self.populations,
            "best": self.champions,  # the champion team, under the checkpoint key older versions wrote
            "history": list(self.history),
            "posteriors": list(self.posteriors),
            "selector": self.selector.state_dict() if self.selector is not None else None,
        }

    @classmethod
    def from_state(cls, cfg: dict, state: dict[str, Any]) -> Coevolution:
        run = cls(cfg, state["seed"], generation=state["generation"], populations=state["populations"],
                  history=list(state["history"]), posteriors=list(state["posteriors"]), champions=state.get("best"))
        if run.selector is not None and state["selector"] is not None:
            run.selector.load_state_dict(state["selector"])
        return run

    @property
    def done(self) -> bool:
        return self.generation >= self.cfg["generations"]

    # ------------------------------------------------------------------ the steps of a generation

    def world_of(self, generation: int) -> World:
        """The world every team of ``generation`` plays."""
        return sample_world(self.spec, self.rover_types, self.q, generator(self.seed, Stream.WORLD, generation))

    def context(self, world: World, generation: int) -> GenerationContext:
        """What every team of ``generation`` shares (the selector's snapshot as it stands now)."""
        return GenerationContext(
            seed=self.seed, generation=generation, world=world, hidden=self.hidden, options=self.options,
            coupling=self.spec.coupling, proposer=self.selector.snapshot() if self.selector is not None else None,
            record_draws=bool(self.selector is not None and self.selector.needs_draws))

    def previous_champions(self) -> np.ndarray | None:
        """The previous generation's champion team, when the team formation plays with it."""
        return self.champions if self.breeding.uses_champions else None

    def share_tasks(self, ctx: GenerationContext, champions: np.ndarray | None, n_chunks: int) -> list[ShareTask]:
        """The generation's teams cut into one contiguous share per chunk."""
        n_teams = self.breeding.n_teams(self.spec.n_rovers, self.n_candidates, champions is not None)
        return [ShareTask(self._key, ctx.generation, self.breeding, ctx, ids, champions=champions)
                for ids in split_teams(n_teams, n_chunks)]

    def held_survivors(self) -> tuple[str, int, np.ndarray] | None:
        """``(run key, generation, survivor indices)`` of the last select(), while the populations are still
        the ones it made (workers holding that generation then need only the indices)."""
        if self._survivors is None or self._survivors[0] != self.generation - 1:
            return None
        return self._key, self._survivors[0], self._survivors[1]

    def aggregate(self, rewards: np.ndarray, bred: Bred) -> np.ndarray:
        """Fitness (N, 2 * pop_size) of every candidate from its teams' rewards (``ccea.fitness_aggregation``).

        The previous champions' own plays (their roster slot, with hall_of_fame) count for no candidate.
        """
        slots = bred.roster.shape[1]
        fitness = FITNESS_AGGREGATIONS[self.cfg["ccea"]["fitness_aggregation"]](rewards, bred.members, slots)
        return fitness[:, :self.n_candidates]

    def learn(self, results: list[ChunkResult]) -> None:
        """Merge the generation's partner feedback into the selector (between generations, in this process)."""
        if self.selector is None:
            return
        successes, trials = sum(r.successes for r in results), sum(r.trials for r in results)
        if self.selector.needs_draws:  # learns from whole draws (dmcs_joint)
            from cfselectors import PartnerDraws

            self.selector.update(successes, trials, draws=PartnerDraws.concatenate([r.draws for r in results]))
        else:
            self.selector.update(successes, trials)
        if self.selector.has_posterior:
            self.posteriors.append(self.selector.posterior_means().copy())

    def pick_champions(self, candidates: np.ndarray, fitness: np.ndarray) -> np.ndarray:
        """Each population's best-fitness candidate (the first of equals), as a team (N, G)."""
        return candidates[np.arange(self.spec.n_rovers), np.argmax(fitness, axis=1)]

    def select(self, candidates: np.ndarray, fitness: np.ndarray, rng: np.random.Generator
               ) -> tuple[np.ndarray, np.ndarray]:
        """The next parents (N, pop_size, G), elites and tournament winners (``ccea.operators``), and their
        indices among the candidates (N, pop_size)."""
        c = self.cfg["ccea"]
        survivors = SELECTIONS[c["operators"]](fitness, self.pop_size, c["n_elites"], c["tournament_size"], rng)
        return candidates[np.arange(self.spec.n_rovers)[:, None], survivors], survivors

    def scored(self, generation: int) -> bool:
        """Whether ``generation``'s champion is scored on the test worlds (``eval_every``, and the last one)."""
        return generation % self.cfg["evaluation"]["eval_every"] == 0 or generation + 1 >= self.cfg["generations"]

    def step(self, evaluator: Evaluator) -> dict[str, Any]:
        """Run one generation: world, vary, form teams, evaluate, aggregate, learn, champion, select.

        The world and the selector's snapshot come first, so that pool workers, which hold the last
        generation's candidates, can breed (vary, form teams) and score their share of this generation
        from the survivor indices while this process does the same for its own share
        (:meth:`cceea.workers.Evaluator.map_generation`). Returns its progress row
        (:data:`cceea.metrics.PROGRESS_METRICS`).
        """
        t0 = time.perf_counter()
        gen = self.generation
        rng = self.breeding.rng(gen)  # variation, then team formation, then selection
        world = self.world_of(gen)
        if self.selector is not None:
            self.selector.begin_generation(world.poi_need)
        ctx = self.context(world, gen)
        champions = self.previous_champions()
        parents = self.populations
        results, bred = evaluator.map_generation(self.share_tasks(ctx, champions, evaluator.n_chunks), parents,
                                                 self.held_survivors(),
                                                 lambda: self.breeding.breed(parents, rng, champions))
        rewards = np.concatenate([r.rewards for r in results], axis=0)  # (T, N), teams in order
        fitness = self.aggregate(rewards, bred)
        self.learn(results)
        self.champions = self.pick_champions(bred.candidates, fitness)
        champion_g = champion_norm = None
        if self.scored(gen):
            champion_g, champion_norm = score_team(self.champions, self.test_worlds, self.hidden)
        self.populations, survivors = self.select(bred.candidates, fitness, rng)
        self._survivors = (gen, survivors)
        self.generation = gen + 1
        row = progress_row(GenerationRecord(
            generation=gen, fitness=fitness, team_g=np.concatenate([r.g for r in results]),
            stepping_stones=sum(r.stepping_stones for r in results), rover_evaluations=rewards.size,
            uses_partners=self.selector is not None, champion_g=champion_g, champion_g_norm=champion_norm,
            seconds=time.perf_counter() - t0))
        self.history.append(row)
        return row

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) every kernel a generation uses, in this process.

        Runs one team on a test world with a stream no generation uses, and changes no state of the run
        (an oracle selector is shown the test world, as every generation shows it its own).
        """
        genomes = np.ascontiguousarray(self.populations[:, :1, :].transpose(1, 0, 2))
        self.breeding.vary(self.populations[:, :1, :], self.breeding.rng(WARMUP_GENERATION))  # the mutation kernel
        world = self.test_worlds[0]
        if self.selector is not None:
            self.selector.begin_generation(world.poi_need)
        evaluate_chunk((self.context(world, WARMUP_GENERATION), np.array([0]), genomes))
        score_team(genomes[0], self.test_worlds[:1], self.hidden)

    # ------------------------------------------------------------------ results

    def champion(self) -> np.ndarray:
        """The champion team (N, G): each population's best-fitness candidate of the last generation run
        (before any generation: each population's first individual)."""
        return (self.champions if self.champions is not None else self.populations[:, 0, :]).copy()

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
