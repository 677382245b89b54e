"""Learners: the extension point for how each rover's policy improves (docs/design.md#learners).

``LEARNERS`` maps ``learner.name`` to a :class:`Learner` subclass. A new learner is one class (declaring its
options, which the config reads as ``learner.<name>.<option>``, and its state, :class:`StateArray`) plus one
registry line here, or :func:`register_learner` at runtime; :func:`cceea.testing.check_learner` is its
conformance kit.

- ``ga``: the genetic algorithm of the original D++ line of work (:mod:`cceea.learners.ga`);
- ``snes``, ``openai_es``, ``pgpe``: evolution strategies with one search distribution per rover, batched
  over the rovers in numpy (:mod:`cceea.learners.es`);
- ``cma``: full CMA-ES per rover, DEAP's ``deap.cma.Strategy`` in a fixed order of arithmetic
  (:mod:`cceea.learners.cma`);
- ``pg``: policy gradient (REINFORCE or PPO) on Gaussian policies, the paper's learner (:mod:`cceea.learners.pg`).
"""

from __future__ import annotations

from typing import Any

from cceea.learners.base import Experience, Exploration, Learner, LearnerError, LearnerShare, StateArray, check_fitness
from cceea.learners.cma import CMALearner
from cceea.learners.es import OpenAIESLearner, PGPELearner, SNESLearner
from cceea.learners.ga import GALearner
from cceea.learners.pg import PGLearner

__all__ = ["Learner", "LearnerError", "LearnerShare", "StateArray", "Experience", "Exploration", "LEARNERS",
           "register_learner", "unregister_learner", "learner_class", "make_learner", "check_fitness"]

#: ``learner.name`` -> class, in the order they are listed to users.
LEARNERS: dict[str, type[Learner]] = {cls.name: cls for cls in (GALearner, SNESLearner, OpenAIESLearner,
                                                                PGPELearner, CMALearner, PGLearner)}


def register_learner(name: str, cls: type[Learner]) -> None:
    """Add a learner class defined anywhere under ``name`` (its ``name`` attribute); TypeError or ValueError
    in one line for a name already taken, a mismatched name, or a class that is not a complete Learner."""
    if not isinstance(cls, type) or not issubclass(cls, Learner):
        raise TypeError(f"register_learner: {name!r} must be a subclass of cceea.learners.Learner, got {cls!r}")
    if getattr(cls, "__abstractmethods__", None):
        raise TypeError(f"register_learner: {cls.__name__} leaves {', '.join(sorted(cls.__abstractmethods__))} "
                        "unimplemented")
    if not isinstance(name, str) or not name or name != cls.name:
        raise ValueError(f"register_learner: the name {name!r} must equal the class's name attribute {cls.name!r}")
    if name in LEARNERS and LEARNERS[name] is not cls:
        raise ValueError(f"register_learner: {name!r} is already the learner {LEARNERS[name].__name__}")
    LEARNERS[name] = cls


def unregister_learner(name: str) -> None:
    """Remove a learner registered with :func:`register_learner` (for tests and notebooks)."""
    LEARNERS.pop(name, None)


def learner_class(name: Any) -> type[Learner]:
    """The class registered as ``name``; LearnerError (one line, listing the names) when there is none."""
    try:
        return LEARNERS[name]
    except (KeyError, TypeError):
        raise LearnerError(f"learner.name: {name!r} is not one of {', '.join(LEARNERS)}") from None


def make_learner(name: str, n_rovers: int, n_genes: int, **kwargs: Any) -> Learner:
    """A learner by registry name: ``learner_class(name)(n_rovers, n_genes, **kwargs)``."""
    return learner_class(name)(n_rovers, n_genes, **kwargs)
