"""Cooperative coevolution: one population of MLP genomes per rover, evolved against shaped fitness.

One generation (:meth:`Coevolution.step`), in the manner of DEAP's ``algorithms`` module, is a few small
steps:

1. **vary**: every parent gets one offspring by Gaussian mutation (DEAP's ``mutGaussian`` semantics: each
   gene with probability ``mutation_rate`` gains N(0, ``mutation_sigma``); drawn in one vectorised numpy call,
   since DEAP's per-gene Python loop costs more than a whole generation's rollouts here);
2. **world**: a new world is drawn for the generation; every team plays it;
3. **teams**: each of ``teams_per_individual`` rounds permutes every population (parents and offspring) at
   random and lines them up into teams;
4. **evaluate**: the evaluation map rolls out and scores all teams (fitness = mean shaped reward over the
   individual's teams) and collects the selector's feedback, merged here, between generations;
5. **champion**: each population's best individual forms the champion team, scored on fixed test worlds;
6. **select**: ``n_elites`` best survive, the rest of the ``pop_size`` by tournament among parents and
   offspring: DEAP's ``selBest`` and ``selTournament`` semantics, vectorised over all populations in numpy
   (``ccea.operators: numpy``, the default), or DEAP's own operators on lightweight members
   (``ccea.operators: deap``: one Python object per individual, about 30 ms a generation at the paper's
   size of 18 populations of 100, more than the rest of the generation together).

Randomness: every draw comes from ``SeedSequence(seed, spawn_key=(stream, ...))`` with a stream per purpose
(types, test worlds, initial populations, each generation's world, each generation's variation and
selection, each team's partners), so a generation's numbers depend only on the seed, the generation index
and the state it starts from. That is what makes serial, pool and resumed runs identical.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cceea.config import selector_options, world_spec
from cceea.evaluation import Evaluator, GenerationContext, evaluate_chunk, split_teams
from cceea.operators import SELECTIONS, mutate
from domains.dynamics import genome_length, rollout
from domains.rover import global_reward
from domains.world import (
    World,
    assign_types,
    check_satisfiable,
    max_global_reward,
    resolve_type_distribution,
    sample_world,
)

__all__ = ["Coevolution", "score_team", "stream", "PROGRESS_FIELDS"]

TYPES_STREAM, TEST_STREAM, INIT_STREAM, WORLD_STREAM, EVOLVE_STREAM = range(5)
WARMUP_GENERATION = 2**32 - 1

PROGRESS_FIELDS = ("generation", "champion_g", "champion_g_norm", "g_mean", "fitness_mean", "fitness_max",
                   "stepping_stone_rate", "seconds")


def stream(seed: int, *key: int) -> np.random.Generator:
    """The generator of one named random stream of a run."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


def score_team(genomes: np.ndarray, worlds: list[World], hidden: int, steps: int, dmax: float
               ) -> tuple[float, float]:
    """Mean G of a team over ``worlds``, and G normalised by the worlds' total ``G_max``."""
    gs, gmax = [], []
    for w in worlds:
        xy = rollout(genomes, hidden, w.start, w.rover_types, w.poi_xy, w.poi_value, w.n_types, steps, dmax,
                     w.world_size)
        gs.append(global_reward(xy, *w.reward_args()))
        gmax.append(max_global_reward(w))
    total_max = sum(gmax)
    return float(np.mean(gs)), (float(sum(gs) / total_max) if total_max > 0 else 0.0)


@dataclass
class Coevolution:
    """The coevolution of one seed of a resolved config. ``step()`` runs one generation."""

    cfg: dict
    seed: int
    generation: int = 0
    populations: np.ndarray = field(default=None, repr=False)  # (N, pop_size, G)
    history: list[dict[str, Any]] = field(default_factory=list, repr=False)
    posteriors: list[np.ndarray] = field(default_factory=list, repr=False)  # one (N, K) per generation

    def __post_init__(self) -> None:
        cfg = self.cfg
        self.spec = world_spec(cfg)
        rng = stream(self.seed, TYPES_STREAM)
        self.rover_types = assign_types(self.spec, rng)
        self.q = resolve_type_distribution(self.spec, rng)
        check_satisfiable(self.rover_types, self.q, self.spec.coupling)
        rng = stream(self.seed, TEST_STREAM)
        self.test_worlds = [sample_world(self.spec, self.rover_types, self.q, rng)
                            for _ in range(cfg["evaluation"]["test_worlds"])]
        self.n_types = self.spec.n_types
        self.hidden = cfg["policy"]["hidden"]
        self.genome_length = genome_length(self.n_types, self.hidden)
        if self.populations is None:
            shape = (self.spec.n_rovers, cfg["ccea"]["pop_size"], self.genome_length)
            self.populations = stream(self.seed, INIT_STREAM).normal(0.0, cfg["policy"]["init_sigma"], shape)
        self.selector = None
        if cfg["reward"]["shaping"] == "dpp":
            from cfselectors import make_selector

            name = cfg["reward"]["selector"]
            extra = {"type_distribution": self.q} if name == "oracle" else {}
            self.selector = make_selector(name, self.rover_types, self.n_types, seed=self.seed,
                                          **selector_options(cfg), **extra)

    # ------------------------------------------------------------------ state

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue this run bit-identically."""
        return {
            "seed": self.seed,
            "generation": self.generation,
            "populations": self.populations,
            "history": list(self.history),
            "posteriors": list(self.posteriors),
            "selector": self.selector.state_dict() if self.selector is not None else None,
        }

    @classmethod
    def from_state(cls, cfg: dict, state: dict[str, Any]) -> Coevolution:
        run = cls(cfg, state["seed"], generation=state["generation"], populations=state["populations"],
                  history=list(state["history"]), posteriors=list(state["posteriors"]))
        if run.selector is not None and state["selector"] is not None:
            run.selector.load_state_dict(state["selector"])
        return run

    @property
    def done(self) -> bool:
        return self.generation >= self.cfg["generations"]

    # ------------------------------------------------------------------ one generation

    def context(self, world: World, generation: int) -> GenerationContext:
        d = self.cfg["domain"]
        return GenerationContext(
            seed=self.seed, generation=generation, world=world, hidden=self.hidden, steps=d["steps"],
            dmax=d["dmax"], shaping=self.cfg["reward"]["shaping"], coupling=d["coupling"],
            proposer=self.selector.snapshot() if self.selector is not None else None)

    def warm_up(self) -> None:
        """Compile (or load from numba's cache) every kernel a generation uses, in this process.

        Runs one team on a test world with a stream no generation uses, and changes no state.
        """
        genomes = np.ascontiguousarray(self.populations[:, :1, :].transpose(1, 0, 2))
        evaluate_chunk((self.context(self.test_worlds[0], WARMUP_GENERATION), np.array([0]), genomes))
        score_team(genomes[0], self.test_worlds[:1], self.hidden, self.spec.steps, self.spec.dmax)

    def step(self, evaluator: Evaluator) -> dict[str, Any]:
        """Run one generation; returns its progress row."""
        t0 = time.perf_counter()
        cfg, g = self.cfg, self.generation
        c = cfg["ccea"]
        n_rovers, k = self.populations.shape[:2]
        rng = stream(self.seed, EVOLVE_STREAM, g)

        offspring = mutate(self.populations, rng, c["mutation_sigma"], c["mutation_rate"])
        combined = np.concatenate([self.populations, offspring], axis=1)  # (N, 2k, G)
        size = combined.shape[1]
        world = sample_world(self.spec, self.rover_types, self.q, stream(self.seed, WORLD_STREAM, g))

        rounds = c["teams_per_individual"]
        # members[t, r]: index in population r of team t's rover r.
        members = np.concatenate([rng.permuted(np.tile(np.arange(size), (n_rovers, 1)), axis=1).T
                                  for _ in range(rounds)], axis=0)
        genomes = combined[np.arange(n_rovers)[None, :], members]  # (T, N, G)

        if self.selector is not None:
            self.selector.begin_generation(world.poi_need)
        ctx = self.context(world, g)
        chunks = split_teams(members.shape[0], evaluator.n_chunks)
        # Chunks are contiguous team ranges, so each one's genomes are a view, not a copy.
        results = evaluator.map(evaluate_chunk, [(ctx, ids, genomes[ids[0]:ids[-1] + 1]) for ids in chunks])

        rewards = np.concatenate([r.rewards for r in results], axis=0)  # (T, N), teams in order
        team_g = np.concatenate([r.g for r in results])
        fitness = np.zeros((n_rovers, size))
        np.add.at(fitness, (np.broadcast_to(np.arange(n_rovers), members.shape), members), rewards)
        fitness /= rounds
        stones = sum(r.stepping_stones for r in results)
        if self.selector is not None:
            self.selector.update(sum(r.successes for r in results), sum(r.trials for r in results))
            if self.selector.has_posterior:
                self.posteriors.append(self.selector.posterior_means().copy())

        last = g + 1 >= cfg["generations"]
        champion_g = champion_norm = None
        if g % cfg["evaluation"]["eval_every"] == 0 or last:
            best = np.argmax(fitness, axis=1)
            champion = combined[np.arange(n_rovers), best]
            champion_g, champion_norm = score_team(champion, self.test_worlds, self.hidden, self.spec.steps,
                                                   self.spec.dmax)

        survivors = SELECTIONS[c["operators"]](fitness, k, c["n_elites"], c["tournament_size"], rng)
        self.populations = combined[np.arange(n_rovers)[:, None], survivors]
        self.generation = g + 1

        row = {
            "generation": g,
            "champion_g": champion_g,
            "champion_g_norm": champion_norm,
            "g_mean": float(team_g.mean()),
            "fitness_mean": float(fitness.mean()),
            "fitness_max": float(fitness.max()),
            "stepping_stone_rate": (stones / rewards.size) if ctx.proposer is not None else None,
            "seconds": time.perf_counter() - t0,
        }
        self.history.append(row)
        return row

    def champion(self) -> np.ndarray:
        """The first parent of every population, (N, G): with ``n_elites >= 1``, the best individual of the
        last generation (elites lead the survivors)."""
        return self.populations[:, 0, :].copy()

    def target_posterior(self) -> np.ndarray | None:
        """The oracle's proposal averaged over the test worlds (N, K): what a DMCS posterior should approach."""
        if self.cfg["reward"]["shaping"] != "dpp":
            return None
        from cfselectors import make_selector

        oracle = make_selector("oracle", self.rover_types, self.n_types, type_distribution=self.q)
        total = np.zeros((self.spec.n_rovers, self.n_types))
        for w in self.test_worlds:
            oracle.begin_generation(w.poi_need)
            total += oracle.posterior_means()
        return total / len(self.test_worlds)
