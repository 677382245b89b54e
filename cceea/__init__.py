"""cceea: cooperative coevolution of rover teams with G, D and D++ (with DMCS counterfactual partners).

The public API: :func:`train` (config in, results folder and arrays out), :func:`load_results`,
:func:`resolve_config` and :data:`DEFAULTS`. The command line ``python -m cceea.run`` wraps :func:`train`.
"""

from cceea.api import RunResult, SeedResult, load_results, train
from cceea.config import DEFAULTS, ConfigError, resolve_config

__all__ = ["train", "load_results", "resolve_config", "DEFAULTS", "ConfigError", "RunResult", "SeedResult"]
