"""One episode of random actions in the PettingZoo rover env; prints each agent's episode reward.

Run from the repository root: ``python examples/pettingzoo_random.py [--reward dpp] [--timing step]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # let the script run from a checkout without installing the package
    sys.path.insert(0, str(ROOT))

from domains.rover.pettingzoo import REWARD_TIMINGS, REWARDS, RoverParallelEnv  # noqa: E402
from domains.rover.world import WorldSpec  # noqa: E402


def main(argv: list[str] | None = None) -> dict[str, float]:
    """Play one random-policy episode in a small world; print and return the summed reward per agent."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reward", choices=REWARDS, default="dpp")
    parser.add_argument("--timing", choices=REWARD_TIMINGS, default="episode")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=20)
    args = parser.parse_args(argv)

    spec = WorldSpec(n_rovers=6, n_pois=8, n_types=2, coupling=2, steps=args.steps, rover_start="center")
    env = RoverParallelEnv(spec, reward=args.reward, reward_timing=args.timing)
    observations, infos = env.reset(seed=args.seed)
    for agent in env.possible_agents:
        env.action_space(agent).seed(args.seed + env.agent_index[agent])
    totals = dict.fromkeys(env.possible_agents, 0.0)
    g = 0.0
    while env.agents:
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)
        for agent, r in rewards.items():
            totals[agent] += r
        g = next(iter(infos.values()))["G"]
    print(f"{args.reward} rewards ({args.timing} timing) after {spec.steps} steps, G = {g:.4f}")
    for agent, total in totals.items():
        print(f"  {agent:>14s}: {total:.4f}")
    env.close()
    return totals


if __name__ == "__main__":
    main()
