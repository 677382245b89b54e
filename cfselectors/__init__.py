"""Counterfactual-partner selectors for D++ in heterogeneous teams (DESIGN.md section 5).

`make_selector(name, rover_types, n_types, *, seed=0, **options)` builds one of `SELECTOR_NAMES`:
`standard` (own type), `uniform` (types present in the team), `dmcs` (Dirichlet-multinomial
counterfactual selection, exact or pymc NUTS inference) and `oracle` (the world's remaining need).

Pure Python + numpy: pymc is imported only when a `dmcs` selector with `inference: nuts` refreshes its
trace, and `Selector.snapshot()` (what worker processes receive) holds numpy arrays only. The package is
not called `selectors` because that would shadow the standard-library module `subprocess` imports.
"""

from .base import OptionError, Proposer, Selector
from .dmcs import DMCSSelector, load_posterior
from .factory import SELECTOR_NAMES, SELECTOR_OPTIONS, make_selector
from .simple import OracleSelector, StandardSelector, UniformSelector, oracle_proposals

__all__ = [
    "make_selector",
    "Selector",
    "Proposer",
    "OptionError",
    "SELECTOR_NAMES",
    "SELECTOR_OPTIONS",
    "load_posterior",
    "DMCSSelector",
    "OracleSelector",
    "StandardSelector",
    "UniformSelector",
    "oracle_proposals",
]
