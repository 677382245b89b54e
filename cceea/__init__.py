"""cceea: cooperative coevolution of rover teams with G, D and D++ (with DMCS counterfactual partners).

The public API: :func:`train` (config in, results folder and arrays out), :func:`load_results`,
:func:`resolve_config`, :data:`DEFAULTS` and :func:`config_file` (the path of one of the repository's
``runs/`` configs, from any working directory). The command line ``python -m cceea.run`` wraps :func:`train`.
Sweeps are :mod:`cceea.sweep`'s; statistics, tables, figures and reports :mod:`cceea.analysis`'s.
"""

import os

# numba with Intel's SVML (conda's builds) vectorises exp and log with it, which rounds differently from the C
# library's scalar functions: off unless the user asks, so that a run gives the same numbers on every machine
os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")

from cceea.running.api import RunResult, SeedResult, load_results, train
from cceea.running.config import DEFAULTS, ConfigError, config_file, resolve_config

__all__ = ["train", "load_results", "resolve_config", "config_file", "DEFAULTS", "ConfigError", "RunResult",
           "SeedResult"]
