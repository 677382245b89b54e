"""The heterogeneous, tightly-coupled rover domain: world sampling, sensing, dynamics and reward kernels.

Pure functions of numpy arrays, jitted with numba. Knows nothing about evolution or partner selection.
"""

import os

# numba with Intel's SVML (conda's builds) vectorises exp and log with it, which rounds differently from the C
# library's scalar functions: off unless the user asks, so that a run gives the same numbers on every machine
os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")

# first: drops numba cache files older than the kernel sources they were compiled from (see the module)
from domains import _jit_cache  # noqa: F401
from domains.dynamics import genome_length, n_inputs, policy_forward, rollout
from domains.rover import InputError, difference_reward, dpp_reward, global_reward, sense, stepping_stone_reward
from domains.stepping_stones import team_difference_rewards, team_stepping_stone_rewards
from domains.world import World, WorldSpec, assign_types, max_global_reward, resolve_type_distribution, sample_world

__all__ = [
    "InputError",
    "World",
    "WorldSpec",
    "assign_types",
    "difference_reward",
    "dpp_reward",
    "genome_length",
    "global_reward",
    "max_global_reward",
    "n_inputs",
    "policy_forward",
    "resolve_type_distribution",
    "rollout",
    "sample_world",
    "sense",
    "stepping_stone_reward",
    "team_difference_rewards",
    "team_stepping_stone_rewards",
]
