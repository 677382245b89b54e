"""The learner extension point: one policy per rover, improved from the fitness of the candidates it asks for.

docs/design.md#learners. A :class:`Learner` keeps one search state per rover (the GA's population, an evolution
strategy's distribution). What the training loop calls, in a generation's order:

1. ``share()`` (and ``full_share()``): a small :class:`LearnerShare` from which a worker regenerates the
   candidates of the next ``ask`` (below), and ``ask(rng)``: those candidates in this process, ``(N, M, G)``
   (``n_candidates`` M of G genes per rover);
2. the loop forms teams from them (``ccea.team_formation``), plays them, and aggregates each candidate's
   fitness ``(N, M)`` (``ccea.fitness_aggregation``): team formation and fitness stay learner-agnostic;
3. ``champion(candidates, fitness)``: the team ``(N, G)`` scored on the test worlds;
4. ``tell(candidates, fitness, rng)``: the update.

``center()`` is the team that stands for the state before any generation; ``state_dict()`` and
``load_state_dict()`` checkpoint it. ``rng`` is the generation's generator (the ``EVOLVE`` stream): ``ask``
draws first, team formation next and ``tell`` last, so a generation's numbers depend only on the seed, the
generation and the learner's state.

**The worker protocol.** Workers regenerate the candidates themselves instead of receiving megabytes of
genomes: :meth:`LearnerShare.regenerate` gives exactly ``ask(rng)``'s candidates in any process. A share may
build on what the worker holds from the previous generation (the GA's survivor indices into its last
candidates, ``requires``); ``full_share()`` is self-contained. A worker idle between generations may call
the share's ``draw_ahead`` and pass what it returns to the next share's ``regenerate(..., ahead=...)``. The
evaluation map and the workers (:class:`cceea.loop.evaluation.WorkerState`) know only this protocol, never a
learner's class.

**Exploring learners** (``explores = True``, the policy gradient; the one signal of it): every candidate is
the rover's current policy and candidate e of every rover plays episode e, with Gaussian action noise
described by ``exploration()`` (an :class:`Exploration`); the map returns what each episode recorded (an
:class:`Experience`: observations, actions, rewards), which the loop hands to ``observe`` before ``tell``.

**State** is declared once, on the class: ``state_arrays`` (each a :class:`StateArray`: an attribute, its
shape in terms of the learner's sizes, its dtype) and ``state_counters`` (integer attributes besides
``generation``). The base class's ``state_dict`` saves them (plain values and numpy arrays: a checkpoint is
an ``.npz``, never a pickle) and its ``load_state_dict`` checks every key, shape and dtype against the
learner's own configuration before it restores any.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from cfselectors.base import Option, OptionError, check_count, check_real, resolve_declared

__all__ = ["Learner", "LearnerShare", "LearnerError", "StateArray", "Exploration", "Experience", "check_fitness",
           "check_count_at_least", "check_non_negative", "check_positive"]


class LearnerError(ValueError):
    """Bad input to a learner (an option, a fitness array, a state): one line naming it and what is allowed."""


class LearnerShare(abc.ABC):
    """What a worker needs to regenerate one generation's candidates, bit for bit (the worker protocol).

    ``requires``: the generation whose candidates the worker must hold (from its previous share) for
    ``regenerate`` to work, or None when the share is self-contained.
    """

    requires: int | None = None

    @abc.abstractmethod
    def regenerate(self, rng: np.random.Generator, held: np.ndarray | None, ahead: Any = None) -> np.ndarray:
        """The candidates (N, M, G), drawing from ``rng`` exactly as the learner's ``ask`` does; ``held`` is
        the candidates of generation ``requires`` (None when the share requires none). ``ahead`` is what the
        previous generation's share's :meth:`draw_ahead` returned, its draws already taken from this ``rng``;
        None (always, for a share whose ``draw_ahead`` draws nothing): ``rng`` is at the generation's start."""

    def draw_ahead(self, rng: np.random.Generator, held: np.ndarray) -> Any:
        """Optional: draw from ``rng`` (the next generation's) what the next share's ``regenerate`` draws
        first, before that share exists, from this share's candidates ``held`` (an idle worker calls it).
        Returns what the next ``regenerate(rng, held, ahead=...)`` takes, or None (the default: nothing drawn
        ahead, ``rng`` untouched)."""
        return None


@dataclass(frozen=True)
class StateArray:
    """One array of a learner's state, which the base class saves and checks: the learner's attribute
    ``name``, of ``shape`` and ``dtype``. Each dimension of ``shape`` is a number or the name of the learner's
    attribute (``n_rovers``, ``n_genes``, ``popsize``, ...), else of its option (``pop_size``), that gives it."""

    name: str
    shape: tuple[int | str, ...] = ("n_rovers", "n_genes")
    dtype: type = np.float64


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
    trajectory before that step), or None unless ``Exploration.step_credit``. ``fast``: the policies were
    played with the fast team pass (``kernel.precision: fast``), so an update that recomputes them must too.
    """

    obs: np.ndarray
    activations: np.ndarray
    means: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    to_go: np.ndarray | None = None
    fast: bool = False

    @property
    def n_episodes(self) -> int:
        return int(self.rewards.shape[0])

    @classmethod
    def concatenate(cls, parts: list[Experience]) -> Experience:
        """The episodes of ``parts`` one after another (chunks of one generation, in team order)."""
        if len(parts) == 1:
            return parts[0]
        if len({p.fast for p in parts}) > 1:
            raise ValueError("Experience.concatenate: parts played with the exact and the fast policy pass")
        to_go = None if parts[0].to_go is None else np.concatenate([p.to_go for p in parts], axis=0)
        return cls(*(np.concatenate([getattr(p, k) for p in parts], axis=0)
                     for k in ("obs", "activations", "means", "actions", "rewards")), to_go, parts[0].fast)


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
    ``cfselectors.declare_options(...)`` (the config reads them as ``learner.<name>.<option>``) and its state
    (``state_arrays``, ``state_counters``), and implements ``n_candidates``, ``share``, ``tell`` and
    ``center``; ``ask`` defaults to ``full_share().regenerate(rng, None)`` and ``champion`` to ``center()``.
    An exploring learner also sets ``explores = True`` and implements ``exploration`` and ``observe``. Every
    learner is built as ``cls(n_rovers, n_genes, seed=..., init_sigma=..., **options)``: ``seed`` seeds its
    initial state (the ``INIT`` stream), ``init_sigma`` is the standard deviation of the initial weights
    (``policy.init_sigma``).
    """

    name: ClassVar[str] = ""
    options: ClassVar[Mapping[str, Option]] = MappingProxyType({})
    #: True for learners whose candidates play as episodes with action noise (module docstring): team e is
    #: every rover's candidate e, team formation does not apply, and ``observe`` receives the episodes.
    explores: ClassVar[bool] = False
    #: The arrays of the state, which ``state_dict`` saves and ``load_state_dict`` checks and restores.
    state_arrays: ClassVar[tuple[StateArray, ...]] = ()
    #: Integer attributes of the state besides ``generation`` (each a non-negative integer).
    state_counters: ClassVar[tuple[str, ...]] = ()

    def __init__(self, n_rovers: int, n_genes: int, *, seed: int = 0,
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
    def share(self) -> LearnerShare:
        """What a worker needs to regenerate the candidates of the next ``ask``."""

    def full_share(self) -> LearnerShare:
        """A self-contained share (for a worker that holds nothing of this run); default: :meth:`share`."""
        return self.share()

    def ask(self, rng: np.random.Generator) -> np.ndarray:
        """The candidates of every rover, (N, M, G) float64: by default, what :meth:`full_share` regenerates
        (so ``ask`` and the workers cannot disagree)."""
        return self.full_share().regenerate(rng, None)

    @abc.abstractmethod
    def tell(self, candidates: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        """Update from the fitness (N, M) of the candidates ``ask`` gave (check it with :func:`check_fitness`)."""

    def champion(self, candidates: np.ndarray, fitness: np.ndarray) -> np.ndarray:
        """The team (N, G) to score on the test worlds after this generation (before ``tell``); default:
        :meth:`center`, the distribution's mean (the policy the learner is converging to)."""
        return self.center()

    @abc.abstractmethod
    def center(self) -> np.ndarray:
        """The team (N, G) that stands for the learner's current state (before any generation, the run's
        champion): the GA's first individual of each population, an evolution strategy's mean (a copy)."""

    def exploration(self) -> Exploration:
        """How the next ``ask``'s episodes are played with action noise (exploring learners only)."""
        raise NotImplementedError(f"learner {self.name!r} does not explore: its candidates play as they are")

    def observe(self, experience: Experience) -> None:
        """Receive what the episodes of the last ``ask`` recorded, before ``tell`` (exploring learners only)."""
        raise NotImplementedError(f"learner {self.name!r} does not explore and takes no experience")

    # -- state, declared once by state_arrays and state_counters ----------------------------------------
    def state_shape(self, array: StateArray) -> tuple[int, ...]:
        """The shape ``array`` has in this learner (its named dimensions resolved)."""
        return tuple(d if isinstance(d, int) else int(getattr(self, d) if hasattr(self, d) else self.options[d])
                     for d in array.shape)

    def state_dict(self) -> dict[str, Any]:
        """The declared state: ``learner`` (the name), ``generation``, the counters and copies of the arrays,
        plain values and numpy arrays from which :meth:`load_state_dict` continues bit-identically."""
        out: dict[str, Any] = {"learner": self.name, "generation": int(self.generation)}
        out.update({k: int(getattr(self, k)) for k in self.state_counters})
        out.update({a.name: np.array(getattr(self, a.name), copy=True) for a in self.state_arrays})
        return out

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore a :meth:`state_dict`, all or nothing: LearnerError (one line) for a missing or unknown key,
        another learner's name, a counter that is not a non-negative integer, or an array of another shape or
        dtype than this learner's declaration."""
        where = f"load_state_dict: the {self.name} state"
        if not isinstance(state, Mapping):
            raise LearnerError(f"{where} must be a mapping (a state_dict), got {type(state).__name__}")
        counters = ("generation", *self.state_counters)
        declared = ("learner", *counters, *(a.name for a in self.state_arrays))
        missing = [k for k in declared if k not in state]
        if missing:
            raise LearnerError(f"{where} has no {', '.join(map(repr, missing))}")
        unknown = sorted(str(k) for k in state if k not in declared)
        if unknown:
            raise LearnerError(f"{where} holds unknown keys {', '.join(map(repr, unknown))}; it holds "
                               f"{', '.join(declared)}")
        if state["learner"] != self.name:
            raise LearnerError(f"{where} is the state of learner {state['learner']!r}")
        values: dict[str, Any] = {}
        for k in counters:
            v = state[k]
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
                raise LearnerError(f"{where}: {k} must be a non-negative integer, got {v!r}")
            values[k] = int(v)
        for a in self.state_arrays:
            arr, shape, dtype = np.asarray(state[a.name]), self.state_shape(a), np.dtype(a.dtype)
            if arr.shape != shape or arr.dtype != dtype:
                raise LearnerError(f"{where}: {a.name} is {arr.dtype} of shape {arr.shape}, this {self.name} "
                                   f"learner needs {dtype} of shape {shape}")
            values[a.name] = arr.copy()
        for k, v in values.items():
            setattr(self, k, v)
        self.forget_pending()

    def forget_pending(self) -> None:
        """Drop what lives only between an ``ask`` and its ``tell`` (the last noise, the episodes), which no
        state holds; called after a load. Default: nothing."""
        return None  # an optional hook, not an abstract one

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n_rovers={self.n_rovers}, n_genes={self.n_genes}, {self.options})"
