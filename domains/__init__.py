"""Domains: worlds to learn in, each behind one face (the heterogeneous rover world,
:mod:`domains.rover`); :mod:`domains.registry` names them for configs. Knows nothing about learning.
"""

import os

# numba with Intel's SVML (conda's builds) vectorises exp and log with it, which rounds differently from the C
# library's scalar functions: off unless the user asks, so that a run gives the same numbers on every machine
os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")

# first: drops numba cache files older than the kernel sources they were compiled from (see the module)
from domains import _jit_cache  # noqa: E402, F401
