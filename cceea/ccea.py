"""Cooperative coevolution: one population of MLP genomes per rover, evolved against shaped fitness.

One generation (:meth:`Coevolution.step`), in the manner of DEAP's ``algorithms`` module, is a few small
steps:

1. **vary**: every parent gets one offspring by Gaussian mutation (DEAP's ``mutGaussian`` semantics: each
   gene with probability ``mutation_rate`` gains N(0, ``mutation_sigma``); drawn in one vectorised numpy call,
   since DEAP's per-gene Python loop costs more than a whole generation's rollouts here);
2. **world**: a new world is drawn for the generation; every team plays it;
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
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cceea.config import selector_options, world_spec
from cceea.evaluation import (
    Breeding,
    ChunkResult,
    Evaluator,
    GenerationContext,
    ShareTask,
    evaluate_chunk,
    split_teams,
)
from cceea.metrics import PROGRESS_FIELDS, GenerationRecord, progress_row
from cceea.operators import FITNESS_AGGREGATIONS, SELECTIONS
from cceea.streams import Stream, generator, seed_sequence
from domains.dynamics import rollout
from domains.rover import global_reward
from domains.shapers import SHAPERS
from domains.world import (
    World,
    assign_types,
    check_satisfiable,
    max_global_reward,
    resolve_type_distribution,
    sample_world,
)

__all__ = ["Coevolution", "score_team", "PROGRESS_FIELDS"]

WARMUP_GENERATION = 2**32 - 1
_RUN_KEYS = itertools.count()  # a process-unique key per Coevolution, for the workers that keep its populations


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


@dataclass
class Coevolution:
    """The coevolution of one seed of a resolved config. ``step()`` runs one generation."""

    cfg: dict
    seed: int
    generation: int = 0
    populations: np.ndarray = field(default=None, repr=False)  # (N, pop_size, G)
    history: list[dict[str, Any]] = field(default_factory=list, repr=False)
    posteriors: list[np.ndarray] = field(default_factory=list, repr=False)  # one (N, K) per generation
    best: np.ndarray | None = field(default=None, repr=False)  # (N, G) last generation's champion team

    def __post_init__(self) -> None:
        cfg = self.cfg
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
        if self.populations is None:
            from domains.dynamics import genome_length

            shape = (self.spec.n_rovers, cfg["ccea"]["pop_size"], genome_length(self.n_types, self.hidden))
            self.populations = generator(self.seed, Stream.INIT).normal(0.0, cfg["policy"]["init_sigma"], shape)
        c = cfg["ccea"]
        self.breeding = Breeding(self.seed, float(c["mutation_sigma"]), float(c["mutation_rate"]), c["team_formation"],
                                 int(c["teams_per_individual"]))
        self._key = f"{os.getpid()}:{next(_RUN_KEYS)}"
        self._selected: tuple[np.ndarray, int, np.ndarray] | None = None  # (populations, generation, survivors)
        self.shaper = SHAPERS[cfg["reward"]["shaping"]]
        self.selector = None
        if self.shaper.uses_partners:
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
            "populations": self.populations,
            "best": self.best,
            "history": list(self.history),
            "posteriors": list(self.posteriors),
            "selector": self.selector.state_dict() if self.selector is not None else None,
        }

    @classmethod
    def from_state(cls, cfg: dict, state: dict[str, Any]) -> Coevolution:
        run = cls(cfg, state["seed"], generation=state["generation"], populations=state["populations"],
                  history=list(state["history"]), posteriors=list(state["posteriors"]), best=state.get("best"))
        if run.selector is not None and state["selector"] is not None:
            run.selector.load_state_dict(state["selector"])
        return run

    @property
    def done(self) -> bool:
        return self.generation >= self.cfg["generations"]

    # ------------------------------------------------------------------ the steps of a generation

    def context(self, world: World, generation: int) -> GenerationContext:
        """What every team of ``generation`` shares (the selector's snapshot as it stands now)."""
        r = self.cfg["reward"]
        return GenerationContext(
            seed=self.seed, generation=generation, world=world, hidden=self.hidden, shaping=self.shaper.name,
            coupling=self.spec.coupling, proposer=self.selector.snapshot() if self.selector is not None else None,
            credit=r.get("credit", "prefix"), samples=int(r.get("samples", 1)),
            stepping_stones=r.get("stepping_stones", "always"),
            record_draws=bool(self.selector is not None and self.selector.needs_draws))

    def vary(self, rng: np.random.Generator) -> np.ndarray:
        """Parents and one mutated offspring per parent: (N, 2 * pop_size, G)."""
        return self.breeding.vary(self.populations, rng)

    def world_of(self, generation: int) -> World:
        """The world every team of ``generation`` plays."""
        return sample_world(self.spec, self.rover_types, self.q, generator(self.seed, Stream.WORLD, generation))

    def form_teams(self, size: int, rng: np.random.Generator) -> np.ndarray:
        """``members`` (T, N): index in population r of team t's rover r (``ccea.team_formation``).

        Index ``size`` stands for the previous generation's champion of population r, with formations that
        use it (``hall_of_fame``), once there is one (from generation 1).
        """
        return self.breeding.form_teams(self.spec.n_rovers, size, rng, self._champions() is not None)

    def _champions(self) -> np.ndarray | None:
        """The previous generation's champion team, when the team formation plays with it."""
        return self.best if self.breeding.uses_champions else None

    def evaluate(self, evaluator: Evaluator, combined: np.ndarray, members: np.ndarray, world: World,
                 generation: int) -> list[ChunkResult]:
        """Roll out and score every team on the evaluator's backend, teams in order."""
        if self.selector is not None:
            self.selector.begin_generation(world.poi_need)
        genomes = combined[np.arange(self.spec.n_rovers)[None, :], members]  # (T, N, G)
        ctx = self.context(world, generation)
        # Chunks are contiguous team ranges, so each one's genomes are a view, not a copy.
        chunks = split_teams(members.shape[0], evaluator.n_chunks)
        return evaluator.map(evaluate_chunk, [(ctx, ids, genomes[ids[0]:ids[-1] + 1]) for ids in chunks])

    def aggregate(self, rewards: np.ndarray, members: np.ndarray, size: int) -> np.ndarray:
        """Fitness (N, size) of every individual from its teams' rewards (``ccea.fitness_aggregation``)."""
        return FITNESS_AGGREGATIONS[self.cfg["ccea"]["fitness_aggregation"]](rewards, members, size)

    def learn(self, results: list[ChunkResult]) -> None:
        """Merge the generation's partner feedback into the selector (between generations, in this process)."""
        if self.selector is None:
            return
        successes, trials = sum(r.successes for r in results), sum(r.trials for r in results)
        if self.selector.needs_draws:  # issue 13: dmcs_joint learns from whole draws
            from cfselectors import PartnerDraws

            drawn = [r.draws for r in results if r.draws is not None]
            n = self.spec.n_rovers
            draws = (PartnerDraws.concatenate(drawn) if drawn else  # no partners (coupling 1): nothing drawn
                     PartnerDraws(np.zeros((0, n, 0), dtype=np.int64), np.zeros((0, n, 0), dtype=bool)))
            self.selector.update(successes, trials, draws=draws)
        else:
            self.selector.update(successes, trials)
        if self.selector.has_posterior:
            self.posteriors.append(self.selector.posterior_means().copy())

    def pick_champion(self, combined: np.ndarray, fitness: np.ndarray) -> np.ndarray:
        """Each population's best-fitness individual (the first of equals), as a team (N, G)."""
        return combined[np.arange(self.spec.n_rovers), np.argmax(fitness, axis=1)]

    def select(self, combined: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The next parents (N, pop_size, G): elites and tournament winners (``ccea.operators``)."""
        c = self.cfg["ccea"]
        survivors = SELECTIONS[c["operators"]](fitness, c["pop_size"], c["n_elites"], c["tournament_size"], rng)
        selected = combined[np.arange(self.spec.n_rovers)[:, None], survivors]
        # Remembered so that workers keeping this generation need only the indices (see step()).
        self._selected = (selected, self.generation, survivors)
        return selected

    def scored(self, generation: int) -> bool:
        """Whether ``generation``'s champion is scored on the test worlds (``eval_every``, and the last one)."""
        return generation % self.cfg["evaluation"]["eval_every"] == 0 or generation + 1 >= self.cfg["generations"]

    def step(self, evaluator: Evaluator) -> dict[str, Any]:
        """Run one generation: vary, world, form teams, evaluate, aggregate, learn, champion, select.

        The world and the selector's snapshot come first, so that pool workers, which keep the last
        generation's populations, can breed (vary, form teams) and score their share of this generation
        from the survivor indices while this process does the same for its own share
        (:meth:`cceea.evaluation.Evaluator.map_generation`); the draws are those of the order above.
        Returns its progress row (:data:`cceea.metrics.PROGRESS_METRICS`).
        """
        t0 = time.perf_counter()
        gen = self.generation
        rng = self.breeding.rng(gen)
        world = self.world_of(gen)
        if self.selector is not None:
            self.selector.begin_generation(world.poi_need)
        ctx = self.context(world, gen)
        size = 2 * self.populations.shape[1]
        champions = self._champions()
        n_teams = self.breeding.n_teams(self.spec.n_rovers, size, champions is not None)
        tasks = [ShareTask(self._key, gen, self.breeding, ctx, ids, champions=champions)
                 for ids in split_teams(n_teams, evaluator.n_chunks)]
        bred: list[np.ndarray] = []

        def breed() -> tuple[np.ndarray, np.ndarray]:
            combined = self.vary(rng)
            bred[:] = [combined, self.form_teams(size, rng)]
            return self.breeding.pool(combined, champions), bred[1]

        # Workers that kept the previous generation get the survivor indices instead of the parents, as
        # long as the populations are still the ones select() made (not replaced from outside).
        kept = self._selected
        survivors = ((self._key, kept[1], kept[2]) if kept is not None and kept[0] is self.populations
                     and kept[1] == gen - 1 else None)
        results = evaluator.map_generation(tasks, self.populations, survivors, breed)
        combined, members = bred
        rewards = np.concatenate([r.rewards for r in results], axis=0)  # (T, N), teams in order
        # The champions' own plays (slot ``size``, with hall_of_fame) are not part of any individual's fitness.
        fitness = self.aggregate(rewards, members, size + (champions is not None))[:, :size]
        self.learn(results)
        self.best = self.pick_champion(combined, fitness)
        champion_g = champion_norm = None
        if self.scored(gen):
            champion_g, champion_norm = score_team(self.best, self.test_worlds, self.hidden)
        self.populations = self.select(combined, fitness, rng)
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

        Runs one team on a test world with a stream no generation uses, and changes no state.
        """
        genomes = np.ascontiguousarray(self.populations[:, :1, :].transpose(1, 0, 2))
        self.breeding.vary(self.populations[:, :1, :], self.breeding.rng(WARMUP_GENERATION))  # the mutation kernel
        evaluate_chunk((self.context(self.test_worlds[0], WARMUP_GENERATION), np.array([0]), genomes))
        score_team(genomes[0], self.test_worlds[:1], self.hidden)

    # ------------------------------------------------------------------ results

    def champion(self) -> np.ndarray:
        """The champion team (N, G): each population's best-fitness individual of the last generation run
        (before any generation: each population's first individual)."""
        return (self.best if self.best is not None else self.populations[:, 0, :]).copy()

    def target_posterior(self) -> np.ndarray | None:
        """The oracle's proposal averaged over the test worlds (N, K): what a DMCS posterior should approach."""
        if not self.shaper.uses_partners:
            return None
        from cfselectors import make_selector

        oracle = make_selector("oracle", self.rover_types, self.n_types, type_distribution=self.q)
        total = np.zeros((self.spec.n_rovers, self.n_types))
        for w in self.test_worlds:
            oracle.begin_generation(w.poi_need)
            total += oracle.posterior_means()
        return total / len(self.test_worlds)
