"""How a results folder is named on a page: the learner and the rewards its config trains with.

Plain config reading, no plotting, so the summary's table and the report's figures share it without the
summary importing matplotlib.
"""

from __future__ import annotations

from domains.rover import SHAPERS

__all__ = ["reward_label", "treatment_label", "run_label"]


def reward_label(cfg: dict) -> str:
    """The reward a config trains with: ``G``, ``D``, or ``D++ <selector>``, with the options of D++ that are
    not the paper's: ``D++ uniform, best of 4`` (``reward.samples``), ``marginal credit``, ``stepping stones
    while_g_zero``; and a switch of shaping: ``D++ uniform, best of 4, then D after 20000 episodes``."""
    r = cfg["reward"]
    then = r.get("then") or {}
    label = _shaping_label(r, r["shaping"])
    if then.get("after_episodes") is not None:
        label += f", then {_shaping_label(r, then['shaping'])} after {then['after_episodes']} episodes"
    return label


def _shaping_label(r: dict, shaping: str) -> str:
    name = SHAPERS[shaping].label if shaping in SHAPERS else shaping
    if shaping != "dpp":
        return name
    parts = [f"{name} {r['selector']}"]
    if int(r.get("samples", 1)) > 1:
        parts.append(f"best of {r['samples']}")
    if r.get("credit", "prefix") != "prefix":
        parts.append(f"{r['credit']} credit")
    if r.get("stepping_stones", "always") != "always":
        parts.append(f"stepping stones {r['stepping_stones']}")
    return ", ".join(parts)


def treatment_label(cfg: dict) -> str:
    """The learner and the rewards a config trains with, e.g. ``pg, D++ uniform, best of 4`` or ``ga, G``."""
    return f"{cfg['learner']['name']}, {reward_label(cfg)}"


def run_label(cfg: dict) -> str:
    """The default legend entry of a results folder: its config name, learner and reward, e.g.
    ``quick: ga, D++ dmcs``."""
    return f"{cfg['name']}: {treatment_label(cfg)}"
