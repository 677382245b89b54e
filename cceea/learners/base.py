"""The learner extension point: one policy per rover, improved from the fitness of the candidates it asks for.

DESIGN.md section 9. A :class:`Learner` keeps one search state per rover (the GA's population, an evolution
strategy's distribution) and speaks a four-call contract with the training loop:

1. ``ask(rng)``: the candidates of every rover, ``(N, M, G)`` (M candidates of G genes per rover);
2. the loop forms teams from them (``ccea.team_formation``), plays them, and aggregates each candidate's
   fitness ``(N, M)`` (``ccea.fitness_aggregation``): team formation and fitness stay learner-agnostic;
3. ``tell(candidates, fitness, rng)``: the update;
4. ``champion(candidates, fitness)``: the team ``(N, G)`` scored on the test worlds.

``rng`` is the generation's generator (the ``EVOLVE`` stream): ``ask`` draws first, team formation next and
``tell`` last, so a generation's numbers depend only on the seed, the generation and the learner's state.

Workers regenerate the candidates themselves instead of receiving megabytes of genomes: ``share()`` is a
small :class:`LearnerShare` whose ``regenerate(rng, held)`` gives exactly ``ask(rng)``'s candidates in any
process. A share may build on what the worker holds from the previous generation (the GA's survivor indices
into its last candidates, ``requires``); ``full_share()`` is self-contained. The evaluation map and the
workers know only this contract, never a learner's class.

Learners that explore (``explores = True``, the policy gradient): every candidate is the rover's current
policy and candidate e of every rover plays episode e, with Gaussian action noise described by
``exploration()`` (an :class:`Exploration`); the map returns what each episode recorded (an
:class:`Experience`: observations, actions, rewards), which the loop hands to ``observe`` before ``tell``.

State: ``state_dict()`` holds plain values and numpy arrays only (a checkpoint is an ``.npz``, never a
pickle), and ``load_state_dict`` checks every shape against the learner's own configuration.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from cfselectors.base import Option, OptionError, check_count, check_real, resolve_declared

__all__ = ["Learner", "LearnerShare", "LearnerError", "Exploration", "Experience", "check_fitness",
           "check_count_at_least", "check_non_negative", "check_positive"]


class LearnerError(ValueError):
    """Bad input to a learner (an option, a fitness array, a state): one line naming it and what is allowed."""


class LearnerShare(abc.ABC):
    """What a worker needs to regenerate one generation's candidates, bit for bit.

    ``requires``: the generation whose candidates the worker must hold (from its previous share) for
    ``regenerate`` to work, or None when the share is self-contained.
    """

    requires: int | None = None

    @abc.abstractmethod
    def regenerate(self, rng: np.random.Generator, held: np.ndarray | None) -> np.ndarray:
        """The candidates (N, M, G), drawing from ``rng`` exactly as the learner's ``ask`` does; ``held`` is
        the candidates of generation ``requires`` (None when the share requires none)."""

    def draw_ahead(self, rng: np.random.Generator, held: np.ndarray) -> Any:
        """Optional: draw from ``rng`` (the next generation's) what the next share's ``regenerate`` draws
        first, before that share exists, from this share's ``held`` candidates (a fork worker calls it in
        its idle time). Returns what ``regenerate(rng, held, ahead=...)`` then takes, or None (the default:
        nothing drawn ahead, ``rng`` untouched)."""
        return None


@dataclass(frozen=True)
class Exploration:
    """How an exploring learner's episodes are played (:func:`domains.rover.RoverDomain.play`).

    ``sigma`` (N, 2): each rover's standard deviation of the Gaussian noise added to its two action
    outputs. ``step_credit``: also score every prefix of the trajectory, for per-step rewards-to-go.
    """

    sigma: np.ndarray
    step_credit: bool = False


@dataclass
class Experience:
    """What T exploring episodes recorded, in episode (team) order.

    ``obs`` (T, S, N, 4+4K) the sensor rows the actions were chosen from; ``activations`` (T, S, N, H)
    and ``means`` (T, S, N, 2) the policies' hidden tanh activations and outputs there; ``actions``
    (T, S, N, 2) the actions before clipping; ``rewards`` (T, N) each rover's shaped episode reward;
    ``to_go`` (T, S, N) the reward-to-go from each step (the episode reward minus the reward of the
    trajectory before that step), or None unless ``Exploration.step_credit``.
    """

    obs: np.ndarray
    activations: np.ndarray
    means: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    to_go: np.ndarray | None = None

    @property
    def n_episodes(self) -> int:
        return int(self.rewards.shape[0])

    @classmethod
    def concatenate(cls, parts: list[Experience]) -> Experience:
        """The episodes of ``parts`` one after another (chunks of one generation, in team order)."""
        if len(parts) == 1:
            return parts[0]
        to_go = None if parts[0].to_go is None else np.concatenate([p.to_go for p in parts], axis=0)
        return cls(*(np.concatenate([getattr(p, k) for p in parts], axis=0)
                     for k in ("obs", "activations", "means", "actions", "rewards")), to_go)


def check_count_at_least(lo: int) -> Callable[[str, Any, int, int], int]:
    """An option check: an integer >= ``lo`` (``cfselectors.base.check_count``'s rule)."""

    def check(name: str, value: Any, n_rovers: int = 0, n_types: int = 0) -> int:
        return check_count(name, value, lo)

    return check


def check_non_negative(name: str, value: Any, n_rovers: int = 0, n_types: int = 0) -> float:
    """An option check: a finite number >= 0."""
    v = check_real(name, value)
    if not (np.isfinite(v) and v >= 0):
        raise OptionError(f"{name}: must be a finite number >= 0, got {value!r}")
    return v


def check_positive(name: str, value: Any, n_rovers: int = 0, n_types: int = 0) -> float:
    """An option check: a finite number > 0."""
    v = check_real(name, value)
    if not (np.isfinite(v) and v > 0):
        raise OptionError(f"{name}: must be a positive finite number, got {value!r}")
    return v


def check_fitness(fitness: Any, n_rovers: int, n_candidates: int) -> np.ndarray:
    """``fitness`` as a finite float64 (N, M) array; LearnerError naming the problem otherwise."""
    try:
        f = np.asarray(fitness, dtype=np.float64)
    except (TypeError, ValueError):
        raise LearnerError(f"tell: fitness must be a ({n_rovers}, {n_candidates}) array of numbers, got "
                           f"{type(fitness).__name__}") from None
    if f.shape != (n_rovers, n_candidates):
        raise LearnerError(f"tell: fitness must have shape ({n_rovers}, {n_candidates}) (rovers, candidates), got "
                           f"{f.shape}")
    if not np.all(np.isfinite(f)):
        raise LearnerError("tell: fitness holds NaN or infinite values")
    return f


class Learner(abc.ABC):
    """Base class of the learners (see the module docstring for the contract).

    A subclass sets ``name`` (its registry name), declares ``options`` with
    ``cfselectors.declare_options(...)`` (the config reads them as ``learner.<name>.<option>``), and
    implements ``n_candidates``, ``ask``, ``tell``, ``champion``, ``center``, ``share``, ``state_dict`` and
    ``load_state_dict``. Every learner is built as ``cls(n_rovers, n_genes, seed=..., init_sigma=...,
    **options)``: ``seed`` seeds its initial state (the ``INIT`` stream), ``init_sigma`` is the standard
    deviation of the initial weights (``policy.init_sigma``).
    """

    name: ClassVar[str] = ""
    options: ClassVar[Mapping[str, Option]] = MappingProxyType({})
    #: True for learners whose candidates play as episodes with action noise (module docstring): team e is
    #: every rover's candidate e, team formation does not apply, and ``observe`` receives the episodes.
    explores: ClassVar[bool] = False

    def __init__(self, n_rovers: int, n_genes: int, *, seed: int | np.random.SeedSequence = 0,
                 init_sigma: float = 1.0, **options: Any):
        for label, v in (("n_rovers", n_rovers), ("n_genes", n_genes)):
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise LearnerError(f"{label}: expected a positive integer, got {v!r}")
        self.n_rovers, self.n_genes = int(n_rovers), int(n_genes)
        self.seed = seed
        self.init_sigma = float(init_sigma)
        self.options = self.resolve_options(options)
        self.check_options(self.options)
        self.generation = 0  # tell() calls so far

    @classmethod
    def resolve_options(cls, options: Mapping[str, Any]) -> dict[str, Any]:
        """Every declared option, defaults filled and checked (LearnerError naming a bad one)."""
        try:
            return resolve_declared(cls.name or cls.__name__, cls.options, options, n_rovers=0, n_types=0,
                                    kind="learner")
        except OptionError as exc:
            raise LearnerError(str(exc)) from None

    @classmethod
    def check_options(cls, resolved: Mapping[str, Any]) -> None:
        """Checks across options (LearnerError naming one of them); default: none."""
        return None  # an optional hook, not an abstract one

    @classmethod
    def inactive_options(cls, resolved: Mapping[str, Any]) -> list[str]:
        """The declared options that change nothing given the ``resolved`` options."""
        return [name for name, opt in cls.options.items() if not opt.in_force(resolved)]

    # -- the contract -------------------------------------------------------------------------------
    @property
    @abc.abstractmethod
    def n_candidates(self) -> int:
        """M: candidates per rover that each ``ask`` gives."""

    @abc.abstractmethod
    def ask(self, rng: np.random.Generator) -> np.ndarray:
        """The candidates of every rover, (N, M, G) float64."""

    @abc.abstractmethod
    def tell(self, candidates: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        """Update from the fitness (N, M) of the candidates ``ask`` gave (check it with :func:`check_fitness`)."""

    @abc.abstractmethod
    def champion(self, candidates: np.ndarray, fitness: np.ndarray) -> np.ndarray:
        """The team (N, G) to score on the test worlds after this generation (before ``tell``)."""

    @abc.abstractmethod
    def share(self) -> LearnerShare:
        """What a worker needs to regenerate the candidates of the next ``ask``."""

    def full_share(self) -> LearnerShare:
        """A self-contained share (for a worker that holds nothing of this run); default: :meth:`share`."""
        return self.share()

    @abc.abstractmethod
    def state_dict(self) -> dict[str, Any]:
        """Plain values and numpy arrays from which :meth:`load_state_dict` continues bit-identically."""

    @abc.abstractmethod
    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore a :meth:`state_dict`; LearnerError when it does not fit this learner."""

    @abc.abstractmethod
    def center(self) -> np.ndarray:
        """The team (N, G) that stands for the learner's current state (before any generation, the run's
        champion): the GA's first individual of each population, an evolution strategy's mean."""

    def exploration(self) -> Exploration | None:
        """How the next ``ask``'s episodes are played with action noise; None (the default): candidates
        play as they are, deterministically."""
        return None

    def observe(self, experience: Experience) -> None:
        """Receive what the episodes of the last ``ask`` recorded, before ``tell`` (exploring learners)."""
        raise NotImplementedError(f"learner {self.name!r} does not explore and takes no experience")

    # -- helpers for subclasses ---------------------------------------------------------------------
    def _array(self, state: Mapping[str, Any], key: str, shape: tuple[int, ...]) -> np.ndarray:
        """``state[key]`` as a float64 array of ``shape``; LearnerError naming the key otherwise."""
        if not isinstance(state, Mapping) or key not in state:
            raise LearnerError(f"load_state_dict: the {self.name} state has no {key!r}")
        arr = np.asarray(state[key], dtype=np.float64)
        if arr.shape != shape:
            raise LearnerError(f"load_state_dict: {key} has shape {arr.shape}, this {self.name} learner needs {shape}")
        return arr.copy()

    def _generation_of(self, state: Mapping[str, Any]) -> int:
        g = state.get("generation", 0) if isinstance(state, Mapping) else None
        if isinstance(g, bool) or not isinstance(g, int | np.integer) or g < 0:
            raise LearnerError(f"load_state_dict: generation must be a non-negative integer, got {g!r}")
        return int(g)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n_rovers={self.n_rovers}, n_genes={self.n_genes}, {self.options})"
