"""`make_selector`: build a selector by name from a dict of options (as a config file gives them)."""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from .base import OptionError, Selector
from .dmcs import DEFAULTS as DMCS_DEFAULTS
from .dmcs import DMCSSelector
from .simple import OracleSelector, StandardSelector, UniformSelector

__all__ = ["SELECTOR_NAMES", "SELECTOR_OPTIONS", "make_selector"]

SELECTOR_NAMES: tuple[str, ...] = ("standard", "uniform", "dmcs", "oracle")

_CLASSES: dict[str, type[Selector]] = {
    "standard": StandardSelector,
    "uniform": UniformSelector,
    "dmcs": DMCSSelector,
    "oracle": OracleSelector,
}

# the options each selector accepts (besides `seed`)
SELECTOR_OPTIONS: dict[str, tuple[str, ...]] = {
    "standard": (),
    "uniform": (),
    "dmcs": tuple(DMCS_DEFAULTS),
    "oracle": ("type_distribution",),
}


def make_selector(name: str, rover_types: Any, n_types: int, *, seed: int = 0, **options: Any) -> Selector:
    """Build the selector `name` (one of `SELECTOR_NAMES`) for a team with types `rover_types` (N,)
    over `n_types` types.

    `seed` seeds only the NUTS sampler of `dmcs`. Options whose value is None are treated as absent
    (use the default), so a caller may pass its full dict of reward options. Raises `OptionError` for an
    unknown selector, an option the selector does not take, or a bad option value.
    """
    if not isinstance(name, str) or name not in _CLASSES:
        raise OptionError(f"selector: unknown selector {name!r}; allowed: {', '.join(SELECTOR_NAMES)}")
    if isinstance(seed, bool | np.bool_) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise OptionError(f"seed: must be a non-negative integer, got {seed!r}")
    given = {k: v for k, v in options.items() if v is not None}
    allowed = SELECTOR_OPTIONS[name]
    foreign = sorted(k for k in given if k not in allowed)
    if foreign:
        owners = {k: [s for s, opts in SELECTOR_OPTIONS.items() if k in opts] for k in foreign}
        unknown = [k for k in foreign if not owners[k]]
        if unknown:
            raise OptionError(
                f"{', '.join(unknown)}: unknown option{'s' if len(unknown) > 1 else ''} for selector "
                f"'{name}' (got {', '.join(f'{k}={given[k]!r}' for k in unknown)}); "
                f"allowed: {', '.join(allowed) if allowed else 'none'}"
            )
        k = foreign[0]
        where = " or ".join(f"'{s}'" for s in owners[k])
        raise OptionError(
            f"{', '.join(foreign)}: only used by selector {where}, not '{name}' "
            f"(got {', '.join(f'{k}={given[k]!r}' for k in foreign)})"
        )
    return _CLASSES[name](rover_types, n_types, seed=int(seed), **given)
