"""cceea: cooperative coevolution of rover teams with G, D and D++ (with DMCS counterfactual partners).

The public API: :func:`train` (config in, results folder and arrays out), :func:`load_results`,
:func:`resolve_config` and :data:`DEFAULTS`. The command line ``python -m cceea.run`` wraps :func:`train`.
"""

import os

# numba with Intel's SVML (conda's builds) vectorises exp and log with it, which rounds differently from the C
# library's scalar functions: off unless the user asks, so that a run gives the same numbers on every machine
os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")

from cceea.running.api import RunResult, SeedResult, load_results, train
from cceea.running.config import DEFAULTS, ConfigError, resolve_config

__all__ = ["train", "load_results", "resolve_config", "DEFAULTS", "ConfigError", "RunResult", "SeedResult"]
