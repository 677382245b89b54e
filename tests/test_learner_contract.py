"""The learner contract from outside the packages: a learner written here (as docs/guide/extending.md's
shows) passes the kit, trains and resumes; the base class saves and checks the declared state, the kit catches
a learner whose state is not what it declares, and the worker protocol's state lives in a WorkerState."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

import cceea.learners
from cceea import train
from cceea.learners import LEARNERS, Learner, LearnerError, LearnerShare, StateArray, check_fitness, make_learner
from cceea.learners.base import check_count_at_least, check_positive
from cceea.testing import check_learner
from cfselectors import Option, declare_options
from tests.test_ccea import progress_without_seconds


@dataclass
class StepsShare(LearnerShare):
    best: np.ndarray  # (N, G)
    tries: int
    step: float

    def regenerate(self, rng: np.random.Generator, held: np.ndarray | None, ahead: Any = None) -> np.ndarray:
        n, g = self.best.shape
        steps = self.best[:, None, :] + self.step * rng.standard_normal((n, self.tries, g))
        return np.concatenate([self.best[:, None, :], steps], axis=1)


class RandomSteps(Learner):
    """Keep each rover's best genome; try ``tries`` Gaussian steps around it every generation."""

    name = "random_steps"
    options = declare_options(Option("tries", 5, check_count_at_least(1), "steps tried per rover"),
                              Option("step", 0.1, check_positive, "standard deviation of a step"))
    state_arrays = (StateArray("best"),)

    def __init__(self, n_rovers: int, n_genes: int, **kwargs: Any):
        super().__init__(n_rovers, n_genes, **kwargs)
        self.best = np.random.default_rng(self.seed).normal(0.0, self.init_sigma, (self.n_rovers, self.n_genes))

    @property
    def n_candidates(self) -> int:
        return 1 + self.options["tries"]

    def share(self) -> StepsShare:
        return StepsShare(self.best, self.options["tries"], self.options["step"])

    def tell(self, candidates: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        fitness = check_fitness(fitness, self.n_rovers, self.n_candidates)
        self.best = candidates[np.arange(self.n_rovers), np.argmax(fitness, axis=1)]
        self.generation += 1

    def center(self) -> np.ndarray:
        return self.best.copy()


@pytest.fixture
def random_steps():
    cceea.learners.register_learner("random_steps", RandomSteps)
    yield RandomSteps
    cceea.learners.unregister_learner("random_steps")


def test_a_learner_from_outside_passes_the_kit_trains_and_resumes(random_steps, tmp_path):
    check_learner("random_steps")
    over = ["learner.name=random_steps", "learner.random_steps.tries=3", "parallel.backend=serial",
            "checkpoint_every=2", "evaluation.eval_every=1"]
    whole = train("runs/quick.yaml", overrides=[*over, "generations=4"], out=tmp_path / "whole", progress=False)
    half = train("runs/quick.yaml", overrides=[*over, "generations=2"], out=tmp_path / "half", progress=False)
    resumed = train(resume=half.out, overrides=["generations=4"], progress=False)
    assert progress_without_seconds(resumed.out) == progress_without_seconds(whole.out)
    pooled = train("runs/quick.yaml", overrides=[*over, "generations=4", "parallel.backend=multiprocess",
                                                 "parallel.workers=2"], out=tmp_path / "pooled", progress=False)
    assert progress_without_seconds(pooled.out) == progress_without_seconds(whole.out)


def test_the_base_class_saves_and_checks_the_declared_state():
    ga = make_learner("ga", 3, 4, pop_size=5)
    state = ga.state_dict()
    assert sorted(state) == ["generation", "learner", "populations"]
    assert state["populations"] is not ga.populations  # a copy
    for bad, match in [({**state, "extra": 1}, "unknown keys 'extra'"),
                       ({k: v for k, v in state.items() if k != "populations"}, "has no 'populations'"),
                       ({**state, "populations": state["populations"][:, :4]},
                        r"populations is float64 of shape \(3, 4, 4\), this ga learner needs float64 of shape "
                        r"\(3, 5, 4\)"),
                       ({**state, "populations": state["populations"].astype(np.float32)}, "float32"),
                       ({**state, "learner": "snes"}, "state of learner 'snes'"),
                       ({**state, "generation": -1}, "generation must be a non-negative integer"),
                       ([1, 2], "must be a mapping")]:
        with pytest.raises(LearnerError, match=match) as err:
            ga.load_state_dict(bad)
        assert "\n" not in str(err.value)
    cma = make_learner("cma", 2, 3)
    cma_state = cma.state_dict()
    assert cma_state["update_count"].dtype == np.int64 and cma_state["C"].shape == (2, 3, 3)
    with pytest.raises(LearnerError, match="update_count is float64"):
        cma.load_state_dict({**cma_state, "update_count": cma_state["update_count"].astype(np.float64)})


def test_the_kit_catches_a_state_that_is_not_the_declared_one():
    class Undeclared(RandomSteps):
        """Keeps a second array it does not declare, and saves it."""

        name = "undeclared"

        def state_dict(self) -> dict[str, Any]:
            return {**super().state_dict(), "velocity": np.zeros_like(self.best)}

    with pytest.raises(AssertionError, match="not the declared state"):
        check_learner(Undeclared)

    class Lax(RandomSteps):
        """Loads whatever it is given."""

        name = "lax"

        def load_state_dict(self, state) -> None:
            self.best = np.asarray(state.get("best", self.best), dtype=np.float64)

    with pytest.raises(AssertionError, match="load_state_dict accepted"):
        check_learner(Lax)


def test_the_kit_checks_a_share_against_what_the_previous_share_drew_ahead():
    class WrongAhead(StepsShare):
        def draw_ahead(self, rng: np.random.Generator, held: np.ndarray) -> Any:
            return rng.standard_normal(3)  # draws, but the next regenerate ignores what it drew

    class DrawsAhead(RandomSteps):
        name = "draws_ahead"

        def share(self) -> WrongAhead:
            return WrongAhead(self.best, self.options["tries"], self.options["step"])

    with pytest.raises(AssertionError, match=r"ahead=draw_ahead"):
        check_learner(DrawsAhead)


def test_exploring_is_one_member_of_the_contract():
    """Only ``explores`` says a learner explores: a learner that does not gives no exploration at all."""
    for name, cls in LEARNERS.items():
        learner = make_learner(name, 2, 58)
        if cls.explores:
            assert learner.exploration().sigma.shape == (2, 2)
        else:
            with pytest.raises(NotImplementedError, match="does not explore"):
                learner.exploration()


def test_a_worker_state_holds_one_run_and_refuses_what_it_does_not_hold():
    from cceea import resolve_config
    from cceea.loop.coevolution import Coevolution
    from cceea.loop.evaluation import WorkerState

    cfg = resolve_config({"generations": 3, "domain": {"rovers": 4, "pois": 4, "types": 2, "coupling": 2,
                                                       "world_size": 15, "steps": 8},
                          "learner": {"ga": {"pop_size": 4}}, "reward": {"shaping": "global"},
                          "evaluation": {"eval_every": 1, "test_worlds": 1}})
    run, other = Coevolution(cfg, 0), Coevolution(cfg, 1)

    def task(of: Coevolution, share: LearnerShare):
        ctx = of.context(of.world_of(of.generation), of.generation)
        return dataclasses.replace(of.chunk_tasks(ctx, None, 1)[0], share=share)

    worker = WorkerState()
    worker.evaluate(task(run, run.learner.full_share()))
    assert worker.candidates.shape == (4, 8, run.learner.n_genes) and worker.generation == 0
    run.learner.tell(worker.candidates, np.zeros((4, 8)), np.random.default_rng(0))
    run.generation = 1
    assert run.learner.share().requires == 0  # survivor indices into what the worker holds
    held = worker.candidates
    worker.evaluate(task(other, other.learner.full_share()))  # another run replaces what it holds
    assert worker.key == other._key and worker.candidates is not held
    with pytest.raises(RuntimeError, match="holds no candidates of generation 0"):
        worker.evaluate(task(run, run.learner.share()))
