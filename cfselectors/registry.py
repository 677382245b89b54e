"""The selector registry: one dict of selector classes that everything reads.

A new selector is one class (a `Selector` subclass that declares its `options`) plus one line in
`SELECTORS`, or, from outside this package, one `register_selector(name, cls)` call at runtime. The
config layer asks the registry for a selector's options (`selector_options`, `resolve_options`,
`inactive_options`) and builds it with `make_selector`; none of them branch on the selector's name.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .base import Option, OptionError, Selector, resolve_declared
from .dmcs import DMCSSelector
from .joint import DMCSJointSelector
from .simple import BestSelector, OracleSelector, StandardSelector, UniformSelector

__all__ = [
    "SELECTORS",
    "SELECTOR_NAMES",
    "register_selector",
    "unregister_selector",
    "selector_class",
    "selector_options",
    "resolve_options",
    "inactive_options",
    "make_selector",
]

#: Registry name -> selector class, in the order they are listed to users.
SELECTORS: dict[str, type[Selector]] = {
    "standard": StandardSelector,
    "uniform": UniformSelector,
    "dmcs": DMCSSelector,
    "dmcs_joint": DMCSJointSelector,
    "best": BestSelector,
    "oracle": OracleSelector,
}
_BUILT_IN = frozenset(SELECTORS)



class _RegisteredNames(Sequence):
    """A read-only sequence of the names in `SELECTORS`, always current (it follows `register_selector`)."""

    def __getitem__(self, index):  # type: ignore[override]
        return tuple(SELECTORS)[index]

    def __len__(self) -> int:
        return len(SELECTORS)

    def __contains__(self, name: object) -> bool:
        return name in SELECTORS

    def __repr__(self) -> str:
        return repr(tuple(SELECTORS))


#: The registered names, in registry order: a live sequence derived from `SELECTORS`.
SELECTOR_NAMES: Sequence[str] = _RegisteredNames()


def register_selector(name: str, cls: type[Selector]) -> None:
    """Add a selector class defined anywhere (e.g. a user's module) under `name`.

    Refuses, with one-line errors, a name already registered, a name that is not a non-empty string
    or differs from `cls.name` (the name checkpoints record), a class that is not a `Selector`
    subclass, and a class with abstract methods left unimplemented.
    """
    if not isinstance(name, str) or not name.strip() or name != name.strip():
        raise ValueError(f"register_selector: name must be a non-empty string without surrounding spaces, got {name!r}")
    if name in SELECTORS:
        raise ValueError(f"register_selector: a selector named {name!r} is already registered "
                         f"({SELECTORS[name].__module__}.{SELECTORS[name].__qualname__})")
    if not (isinstance(cls, type) and issubclass(cls, Selector)):
        raise TypeError(f"register_selector: {name!r} must be a subclass of cfselectors.Selector, got {cls!r}")
    if inspect.isabstract(cls):
        missing = ", ".join(sorted(cls.__abstractmethods__))
        raise TypeError(f"register_selector: {cls.__qualname__} does not implement {missing}")
    if cls.name != name:
        raise ValueError(f"register_selector: {cls.__qualname__}.name is {cls.name!r}; set it to {name!r}")
    SELECTORS[name] = cls


def unregister_selector(name: str) -> None:
    """Remove a selector added with `register_selector` (the built-in ones cannot be removed)."""
    if name in _BUILT_IN:
        raise ValueError(f"unregister_selector: {name!r} is built in and cannot be removed")
    if name not in SELECTORS:
        raise KeyError(f"unregister_selector: no selector named {name!r} is registered")
    del SELECTORS[name]


def selector_class(name: Any) -> type[Selector]:
    """The class registered as `name`; OptionError (one line, listing the names) when there is none."""
    if not isinstance(name, str) or name not in SELECTORS:
        raise OptionError(f"selector: unknown selector {name!r}; allowed: {', '.join(SELECTORS)}")
    return SELECTORS[name]


def selector_options(name: str) -> Mapping[str, Option]:
    """The options selector `name` declares (read-only name -> `Option`, in declaration order)."""
    return selector_class(name).options


def _owners(name: str) -> dict[str, list[str]]:
    """Option name -> the other registered selectors that declare it (for error messages)."""
    out: dict[str, list[str]] = {}
    for other, cls in SELECTORS.items():
        if other != name:
            for opt in cls.options:
                out.setdefault(opt, []).append(other)
    return out


def resolve_options(name: str, options: Mapping[str, Any], *, n_rovers: int, n_types: int) -> dict[str, Any]:
    """Every option of selector `name`, defaults filled in, each given value checked and normalised
    to plain YAML-safe Python (alpha stays a scalar, a list or a path string, never an array).

    A None value counts as not given. Options that are not in force given the others (e.g. dmcs's NUTS
    options with inference exact) are still validated and returned; `inactive_options` names them.
    Raises `OptionError` (one line naming the option) for an unknown option, with a did-you-mean or
    the selector that does own it, and for a bad value.
    """
    cls = selector_class(name)
    if not isinstance(options, Mapping):
        raise OptionError(f"{name}: options must be a mapping of option: value, got {type(options).__name__}")
    _refuse_unknown(name, cls, options)
    return cls.resolve_options(options, n_rovers=n_rovers, n_types=n_types)


def _refuse_unknown(name: str, cls: type[Selector], options: Mapping[str, Any]) -> None:
    """OptionError for the first given option `cls` does not declare, naming its owner if another
    registered selector declares it."""
    unknown = {k: v for k, v in options.items() if v is not None and k not in cls.options}
    if unknown:
        key = next(iter(unknown))
        resolve_declared(name, cls.options, {key: unknown[key]}, n_rovers=1, n_types=1, elsewhere=_owners(name))


def inactive_options(name: str, resolved: Mapping[str, Any]) -> list[str]:
    """The options of selector `name` that change nothing given the `resolved` options."""
    return selector_class(name).inactive_options(resolved)


def make_selector(name: str, rover_types: Any, n_types: int, *, seed: int | np.random.SeedSequence = 0,
                  type_distribution: Any = None, **options: Any) -> Selector:
    """Build the registered selector `name` for a team with types `rover_types` (N,) over `n_types`.

    Every selector takes the same keywords, `seed` and `type_distribution`, and its own options.

    Parameters
    ----------
    name
        A registered selector name (`SELECTOR_NAMES`, or one added with `register_selector`).
    rover_types
        (N,) int array: the type of each rover of the team, in 0..n_types-1.
    n_types
        The number of rover types K.
    seed
        An int or a `numpy.random.SeedSequence`; only dmcs's NUTS refreshes use it.
    type_distribution
        The world's type distribution q; only the oracle uses it.
    **options
        The selector's own options (`selector_options(name)`); None means the default.

    Returns
    -------
    Selector
        The selector, ready to propose partners for this team.

    Raises
    ------
    OptionError
        For an unknown selector, an option the selector does not declare, or a bad value.
    """
    cls = selector_class(name)
    _refuse_unknown(name, cls, options)
    return cls(rover_types, n_types, seed=seed, type_distribution=type_distribution, **options)
