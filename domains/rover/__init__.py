"""The heterogeneous, tightly-coupled rover domain, behind one face.

A learning loop reaches the world through this module only: :class:`RoverDomain` (build and validate from
config, draw a seed's team and worlds, the policy layout, play teams, score a champion, make the env) and
the reward vocabulary the loop configures (shapers, Algorithm 1's options, the partner draws and the
feedback they produce). The kernel contract's functions (:func:`sense`, :func:`global_reward`,
:func:`difference_reward`, :func:`dpp_reward`) are here too, for tests, benchmarks and outside checks.

Inside, one module per rule of the world, each written once: ``world`` (sampling), ``sensors`` (the
sensor registry), ``policy`` (the genome layout and the forward pass), ``rollout`` (the one rollout and
the move rule), ``rewards`` (G, D, D++ kernels), ``teams`` (the team kernel and the one team loop),
``shapers``, ``partners`` (the partner-draw contract; the draws themselves are ``cfselectors``'),
``pettingzoo`` (the env) and ``planner`` (the reference). See docs/design.md#layout.
"""

from domains.rover.domain import DOMAIN_DEFAULTS, RoverDomain, spec_of
from domains.rover.partners import CounterKey, PartnerProposer, check_proposer_shape
from domains.rover.planner import PLAN_DEFAULTS, plan, plan_score, planner_reward
from domains.rover.planner import source_digest as planner_source_digest
from domains.rover.policy import PolicyLayout, forward_into, policy_forward, policy_layout
from domains.rover.rewards import (
    InputError,
    KernelWorld,
    PoiOutcomes,
    difference_reward,
    dpp_reward,
    global_reward,
    poi_outcomes,
    poi_value_table,
    stepping_stone_reward,
)
from domains.rover.rollout import PRECISIONS, SENSED_VALUES, move_positions, rollout, rollout_arguments
from domains.rover.sensors import SENSOR_SIGNATURE, SENSORS, Sensor, get_sensor, register_sensor, sense
from domains.rover.shapers import (
    SHAPER_NAMES,
    SHAPERS,
    STEPPING_STONE_RULES,
    RewardOptions,
    ShapedTeam,
    Shaper,
    draw_partner_sets,
    register_shaper,
    reward_rule,
    shape_trajectory,
    tried_draws,
)
from domains.rover.teams import (
    CREDIT_NAMES,
    KERNEL_MODES,
    MODE_DIFFERENCE,
    MODE_GLOBAL,
    MODE_STEPPING_STONE,
    Episodes,
    RewardRule,
    TeamOutcomes,
    check_best_budget,
    new_outcomes,
    score_trajectory,
    team_difference_rewards,
    team_stepping_stone_rewards,
)
from domains.rover.world import (
    ROVER_STARTS,
    TYPE_ASSIGNMENTS,
    World,
    WorldSpec,
    assign_types,
    check_satisfiable,
    max_global_reward,
    resolve_type_distribution,
    sample_world,
    satisfiable_pois,
)

__all__ = [
    "assign_types", "check_best_budget", "check_proposer_shape", "check_satisfiable", "CounterKey", "CREDIT_NAMES",
    "difference_reward", "DOMAIN_DEFAULTS", "dpp_reward", "draw_partner_sets", "Episodes", "forward_into",
    "get_sensor", "global_reward", "InputError", "KERNEL_MODES", "KernelWorld", "max_global_reward",
    "MODE_DIFFERENCE", "MODE_GLOBAL", "MODE_STEPPING_STONE", "move_positions", "new_outcomes", "PartnerProposer",
    "plan", "PLAN_DEFAULTS", "plan_score", "planner_reward", "planner_source_digest", "poi_value_table",
    "poi_outcomes", "PoiOutcomes", "policy_forward", "policy_layout", "PolicyLayout", "PRECISIONS", "register_sensor",
    "register_shaper",
    "resolve_type_distribution", "reward_rule", "RewardOptions", "RewardRule", "rollout", "rollout_arguments",
    "SENSED_VALUES", "ROVER_STARTS", "RoverDomain", "sample_world", "satisfiable_pois", "score_trajectory", "sense",
    "Sensor",
    "SENSOR_SIGNATURE", "SENSORS", "shape_trajectory", "ShapedTeam", "Shaper", "SHAPER_NAMES", "SHAPERS", "spec_of",
    "stepping_stone_reward", "STEPPING_STONE_RULES", "team_difference_rewards", "team_stepping_stone_rewards",
    "TeamOutcomes", "tried_draws", "TYPE_ASSIGNMENTS", "World", "WorldSpec",
]
