"""The heterogeneous rover domain as a PettingZoo ``ParallelEnv`` (docs/design.md#world, #rewards, #algorithm-1).

:class:`RoverParallelEnv` plays one world at a time with the same sensor, dynamics and reward kernels the
evolutionary code uses, so a policy trained through this interface sees exactly the domain of the paper.

Agents
    One agent per rover, named ``f"rover_t{type}_{index}"`` where ``index`` is the rover's index in the team
    (0 .. N-1, the row of the kernels' arrays) and ``type`` its rover type; ``env.agent_index[name]`` gives
    the index back. Rover types are fixed for the life of the env: :func:`domains.rover.world.assign_types` and
    then :func:`domains.rover.world.resolve_type_distribution` with ``np.random.default_rng(type_seed)``, and
    :func:`domains.rover.world.check_satisfiable` is checked at construction.

Spaces
    Observation: ``Box(0, inf, (W,), float64)``, the rover's row of the sensor (``sensor=``, by default the
    paper's density sensor, W = 4 + 4K; :func:`domains.rover.sense`) at the current positions, reading each
    POI's value V_i, or with ``sensed_value="remaining"`` what it can still add to G (V_i less its best value
    in the states so far), as the rollout does. Action:
    ``Box(0, 1, (2,), float64)``, the policy outputs ``(ox, oy)``; each rover moves by the one move rule of
    :func:`domains.rover.rollout.move` (the action clipped to [0, 1], ``dmax * (2 * a - 1)``, clamped to
    ``[0, world_size]``), as :func:`domains.rover.rollout.rollout` moves it (float64 throughout, so driving
    the env with :func:`domains.rover.policy_forward` reproduces ``rollout`` bit for bit).
    ``state()`` is the flattened (2N,) rover positions, with ``state_space`` to match.

Episodes and randomness
    ``reset(seed)`` draws a new world (:func:`domains.rover.world.sample_world`) from ``np.random.default_rng(seed)``
    and keeps that generator as the env's own; ``reset()`` without a seed continues it (a fresh env that was
    never seeded starts from OS entropy, as Gymnasium envs do). The env's generator is also the ``rng``
    handed to the partner proposer. ``reset(options={"world": world})`` plays a given :class:`World` instead
    (its rover types must be the env's); other option keys are ignored. The trajectory scored by the
    rewards is the ``spec.steps`` post-move states; after ``spec.steps`` steps every agent is truncated
    (never terminated) and ``env.agents`` becomes empty.

Rewards (``reward=``)
    ``"global"``: G for every agent. ``"difference"``: D_i. ``"dpp"``: Algorithm 1 of docs/design.md#algorithm-1
    (D_i, or the D++ of the shortest prefix of the partner draw that pays a stepping stone), through
    :func:`domains.rover.shapers.shape_trajectory`, the function behind ``cceea.loop.team_fitness.shape_team`` and the
    training map, with the same options (``samples``, ``credit``, ``stepping_stones``). The team's draws are
    :func:`domains.rover.shapers.draw_partner_sets` of ``partner_selector`` (a
    :class:`domains.rover.partners.PartnerProposer`: the ``cfselectors`` selectors and their snapshots qualify; this
    module does not import them), i.e. ``partner_selector.sample_team(coupling - 1, rng)`` (k times with
    ``samples=k``): the draws the evaluation map makes for a team with the same generator. The exhaustive
    ``best`` selector runs its search in the kernel. A selector with a ``begin_generation`` method (the
    oracle reads the world's requirements) is shown each new world at reset. ``partner_selector=None`` with
    ``"dpp"`` means the standard D++ of Rahmattalabi et al.: ``coupling - 1`` copies of the rover's own type
    (:func:`domains.rover.partners.own_type_partners`). With coupling 1 there is no draw and the reward is D_i.

Reward timing (``reward_timing=``)
    ``"episode"`` (default): every agent gets 0 until the last step, which pays the episode reward computed on
    the full trajectory (S, N, 2); with ``"dpp"`` the partners are drawn once, at that last step.
    ``"step"``: the reward of step t is the increment ``R(z[:t]) - R(z[:t-1])`` of the same episode reward
    over the trajectory so far (``R`` of the empty trajectory is 0), so the per-step rewards sum to the
    episode reward (up to float rounding). For ``"dpp"`` one partner draw, made at reset, serves the whole
    episode, so the increments telescope. G only grows along the trajectory, so its increments are >= 0;
    D and Algorithm 1 are not monotone in the trajectory, and their increments can be negative.

Infos
    Every agent's info holds ``"type"`` (its rover type) and ``"G"`` (G of the trajectory so far, 0 at
    reset). Whenever an Algorithm 1 reward is computed (each step for ``"step"``, the last step for
    ``"episode"``) it also holds ``"partners"`` (the rover's draw, (coupling-1,) int64) and ``"stepping_stone"``
    (the prefix length n > 0 whose D++ was paid, 0 when D was paid): what a learning selector needs as
    feedback (every draw was tried; ``partners[:n]`` succeeded), and ``"credited"`` (bool, the shape of
    ``"partners"``: the partners that count as successes under ``credit``). With ``samples=k > 1``,
    ``"partners"`` and ``"credited"`` are (k, coupling-1), one row per draw, and ``"stepping_stone"`` is the
    paid draw's prefix length. With ``"step"`` timing the reset infos already carry ``"partners"``.

Rendering
    ``render_mode="rgb_array"``: ``render()`` returns a (400, 400, 3) uint8 image drawn with numpy: POIs as
    squares (green once satisfied somewhere on the trajectory so far, grey otherwise) with their observation
    radius as a ring, rovers as dots coloured by type with their trajectory as a faint trail.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from domains.rover.partners import PartnerProposer, check_proposer_shape, is_exhaustive, own_type_partners
from domains.rover.rewards import InputError, global_reward, poi_value_table
from domains.rover.rollout import check_sensed_value, move_positions
from domains.rover.sensors import get_sensor, sense
from domains.rover.shapers import SHAPER_NAMES, SHAPERS, RewardOptions, draw_team_partner_set, shape_trajectory
from domains.rover.teams import check_best_budget
from domains.rover.world import (
    World,
    WorldSpec,
    assign_types,
    check_satisfiable,
    resolve_type_distribution,
    sample_world,
)

__all__ = [
    "REWARDS",
    "REWARD_TIMINGS",
    "RENDER_MODES",
    "PartnerProposer",
    "RoverParallelEnv",
    "parallel_env",
    "env",
]

REWARDS = SHAPER_NAMES  # the built-in shapers of domains.rover.shapers (a registered one is accepted too)
REWARD_TIMINGS = ("episode", "step")
RENDER_MODES = ("rgb_array",)


def _choice_error(option: str, value: object, allowed: tuple) -> ValueError:
    names = ", ".join(repr(a) for a in allowed)
    return ValueError(f"{option}: {value!r} is not one of {names}")


class RoverParallelEnv(ParallelEnv):
    """Heterogeneous, tightly-coupled rovers as a PettingZoo parallel environment (see the module docstring).

    Parameters
    ----------
    spec
        the world parameters; ``None`` for the defaults of :class:`WorldSpec`.
    reward
        ``"global"``, ``"difference"`` or ``"dpp"`` (Algorithm 1).
    partner_selector
        for ``"dpp"`` only: a :class:`domains.rover.partners.PartnerProposer` for this env's team
        (``n_rovers``, ``n_types``, ``uses_rng``, ``sample``, ``sample_team``); ``None`` means standard D++
        (copies of the rover's own type).
    reward_timing
        ``"episode"`` (pay the episode reward at the last step) or ``"step"`` (pay its increments).
    render_mode
        ``None`` or ``"rgb_array"``.
    type_seed
        seed of the generator that fixes the rover types (and a Dirichlet q) for this env.
    samples, credit, stepping_stones
        Algorithm 1's options, as the config's ``reward.samples``,
        ``reward.credit`` and ``reward.stepping_stones`` (:class:`domains.rover.shapers.RewardOptions`).
    sensor
        a registered sensor (``domain.sensor``, :mod:`domains.rover.sensors`); ``"density"``, the paper's.
    sensed_value
        the POI value the sensor reads (``domain.sensed_value``, :data:`domains.rover.rollout.SENSED_VALUES`):
        ``"full"`` (V_i, the paper's) or ``"remaining"``.
    """

    metadata = {"render_modes": list(RENDER_MODES), "name": "heterogeneous_rovers_v0", "is_parallelizable": True}
    render_size = 400

    def __init__(
        self,
        spec: WorldSpec | None = None,
        *,
        reward: str = "global",
        partner_selector: PartnerProposer | None = None,
        reward_timing: str = "episode",
        render_mode: str | None = None,
        type_seed: int = 0,
        samples: int = 1,
        credit: str = "prefix",
        stepping_stones: str = "always",
        sensor: str = "density",
        sensed_value: str = "full",
    ) -> None:
        if spec is None:
            spec = WorldSpec()
        if not isinstance(spec, WorldSpec):
            raise ValueError(f"spec: expected a domains.rover.world.WorldSpec or None, got {type(spec).__name__}")
        if reward not in SHAPERS:
            raise _choice_error("reward", reward, tuple(SHAPERS))
        if reward_timing not in REWARD_TIMINGS:
            raise _choice_error("reward_timing", reward_timing, REWARD_TIMINGS)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise _choice_error("render_mode", render_mode, (None, *RENDER_MODES))
        self.reward_options = RewardOptions(reward, samples, credit, stepping_stones)
        self.sensor = get_sensor(sensor).name  # InputError naming the registered sensors otherwise
        self.sensed_value = sensed_value
        self._remembers = check_sensed_value(sensed_value)
        if isinstance(type_seed, bool) or not isinstance(type_seed, int | np.integer) or type_seed < 0:
            raise ValueError(f"type_seed: expected a non-negative integer, got {type_seed!r}")

        self.spec = spec
        self.reward = reward
        self.reward_timing = reward_timing
        self.render_mode = render_mode
        self.type_seed = int(type_seed)

        type_rng = np.random.default_rng(self.type_seed)
        self.rover_types = assign_types(spec, type_rng)
        self.type_distribution = resolve_type_distribution(spec, type_rng)
        check_satisfiable(self.rover_types, self.type_distribution, spec.coupling)
        self.n_types = spec.n_types
        self.n_partners = self.reward_options.n_partners(spec.coupling)
        self.partner_selector = partner_selector  # checked by the property's setter

        n = spec.n_rovers
        self.possible_agents = [f"rover_t{int(k)}_{i}" for i, k in enumerate(self.rover_types)]
        self.agent_index = {name: i for i, name in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        n_obs = get_sensor(self.sensor).row_width(self.n_types)
        self.observation_spaces = {
            a: spaces.Box(low=0.0, high=np.inf, shape=(n_obs,), dtype=np.float64) for a in self.possible_agents
        }
        self.action_spaces = {
            a: spaces.Box(low=0.0, high=1.0, shape=(2,), dtype=np.float64) for a in self.possible_agents
        }
        self.state_space = spaces.Box(low=0.0, high=float(spec.world_size), shape=(2 * n,), dtype=np.float64)

        self._rng = np.random.default_rng()
        self.world: World | None = None
        self._world_args: tuple[np.ndarray, ...] = ()
        self.t = 0
        self._xy = np.zeros((spec.steps, n, 2))
        self._pos = np.zeros((n, 2))
        self._partners = np.zeros((n, self.reward_options.samples, self.n_partners), dtype=np.int64)
        self._last_rewards = np.zeros(n)
        self._last_paid = np.zeros(n, dtype=np.int64)
        self._last_credited = None
        self._g = 0.0

    # ------------------------------------------------------------------ spaces

    @property
    def partner_selector(self) -> PartnerProposer | None:
        """The proposer of counterfactual partners (``reward="dpp"`` only; None: standard D++). Set it at any
        time between episodes; it is checked as the constructor checks it."""
        return self._partner_selector

    @partner_selector.setter
    def partner_selector(self, proposer: PartnerProposer | None) -> None:
        if proposer is not None:
            if not self.reward_options.shaper.uses_partners:
                raise ValueError(f"partner_selector: only used with reward='dpp', got reward={self.reward!r}")
            if isinstance(proposer, str):
                raise ValueError(f"partner_selector: expected a selector object, got the string {proposer!r}; "
                                 "build one with cfselectors.make_selector(name, env.rover_types, env.n_types)")
            try:
                check_proposer_shape(proposer, self.spec.n_rovers, self.spec.n_types)
                if is_exhaustive(proposer):
                    check_best_budget(int(np.unique(self.rover_types).size), self.spec.coupling)
            except ValueError as exc:
                raise ValueError(f"partner_selector: {str(exc).removeprefix('selector: ')}") from None
        self._partner_selector = proposer

    def observation_space(self, agent: str) -> spaces.Box:
        """The (same, cached) observation space of ``agent``: ``Box(0, inf, (4 + 4K,), float64)``."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        """The (same, cached) action space of ``agent``: ``Box(0, 1, (2,), float64)``."""
        return self.action_spaces[agent]

    # ------------------------------------------------------------------ episode

    @property
    def trajectory(self) -> np.ndarray:
        """Copy of the post-move states so far, shape (t, N, 2)."""
        return self._xy[: self.t].copy()

    @property
    def positions(self) -> np.ndarray:
        """Copy of the current rover positions, shape (N, 2)."""
        return self._pos.copy()

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Start an episode in a new world; returns ``(observations, infos)`` keyed by agent.

        ``seed``: None or a non-negative integer; ``options``: None or a mapping (``{"world": World}`` plays
        that world; other keys are ignored, as PettingZoo's API test expects). A bad type raises InputError naming
        the argument.
        """
        if seed is not None:
            if isinstance(seed, bool | np.bool_) or not isinstance(seed, int | np.integer) or seed < 0:
                raise InputError(f"reset: seed must be None or a non-negative integer, got {seed!r}")
        if options is not None and not isinstance(options, Mapping):
            raise InputError(f"reset: options must be None or a mapping such as {{'world': World}}, got {options!r}")
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        world = None if options is None else options.get("world")
        if world is None:
            world = sample_world(self.spec, self.rover_types, self.type_distribution, self._rng)
        else:
            world = self._check_world(world)
        self.world = world
        # a selector that reads the world's requirements (the oracle) is shown each new world, as training
        # shows it each generation's
        if self.partner_selector is not None and callable(getattr(self.partner_selector, "begin_generation", None)):
            self.partner_selector.begin_generation(world.poi_need)
        self._kernel_world = world.kernel_world()
        self._world_args = (
            np.ascontiguousarray(world.rover_types, dtype=np.int64),
            np.ascontiguousarray(world.poi_xy, dtype=np.float64),
            np.ascontiguousarray(world.poi_value, dtype=np.float64),
            np.ascontiguousarray(world.poi_radius, dtype=np.float64),
            np.ascontiguousarray(world.poi_need, dtype=np.int64),
        )
        self.t = 0
        self._xy[:] = 0.0
        self._pos = np.array(world.start, dtype=np.float64, copy=True)
        self._remaining = self._world_args[2].copy()  # what each POI can still add: all of it, before any move
        self._g = 0.0
        self._last_rewards = np.zeros(self.spec.n_rovers)
        self._last_paid = np.zeros(self.spec.n_rovers, dtype=np.int64)
        self._last_credited = None
        self.agents = list(self.possible_agents)
        if SHAPERS[self.reward].uses_partners and self.reward_timing == "step":
            self._draw_partners()
        infos = self._infos(with_partners=SHAPERS[self.reward].uses_partners and self.reward_timing == "step")
        return self._observations(), infos

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Move every rover by its action; returns ``(obs, rewards, terminations, truncations, infos)``."""
        if self.world is None or not self.agents:
            raise RuntimeError("step: the episode is over (or never started); call reset() first")
        new = move_positions(self._pos, self._read_actions(actions), self.spec.dmax, self.world.world_size)
        self._xy[self.t] = new
        self._pos = new.copy()
        self.t += 1
        if self._remembers:
            # the new state's value of every POI, by the value rule; V_i - value, kept at its smallest, is the
            # rollout's own update of what each POI can still add
            paid = poi_value_table(new[None], *self._world_args)[:, 0]
            np.minimum(self._remaining, self._world_args[2] - paid, out=self._remaining)
        last = self.t >= self.spec.steps
        xy = self._xy[: self.t]

        with_partners = False
        if self.reward_timing == "step":
            g, rewards_now = self._score(xy)
            rewards = rewards_now - self._last_rewards
            self._last_rewards = rewards_now
            with_partners = SHAPERS[self.reward].uses_partners
        elif last:
            if SHAPERS[self.reward].uses_partners:
                self._draw_partners()
            g, rewards = self._score(xy)
            self._last_rewards = rewards
            with_partners = SHAPERS[self.reward].uses_partners
        else:
            g = float(global_reward.jitted(xy, *self._world_args))
            rewards = np.zeros(self.spec.n_rovers)
        self._g = g

        agents = list(self.agents)
        observations = self._observations()
        reward_dict = {a: float(rewards[self.agent_index[a]]) for a in agents}
        terminations = dict.fromkeys(agents, False)
        truncations = dict.fromkeys(agents, last)
        infos = self._infos(with_partners=with_partners)
        if last:
            self.agents = []
        return observations, reward_dict, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """The flattened current rover positions, shape (2N,)."""
        return self._pos.ravel().copy()

    def close(self) -> None:
        """Nothing to release."""

    # ------------------------------------------------------------------ internals

    def _check_world(self, world: object) -> World:
        if not isinstance(world, World):
            raise ValueError(f"options['world']: expected a domains.rover.world.World, got {type(world).__name__}")
        if not np.array_equal(world.rover_types, self.rover_types):
            raise ValueError(
                f"options['world']: rover types {np.asarray(world.rover_types).tolist()} differ from the env's "
                f"{self.rover_types.tolist()}"
            )
        if np.asarray(world.poi_need).ndim != 2 or world.poi_need.shape[1] != self.n_types:
            raise ValueError(f"options['world']: poi_need must have {self.n_types} type columns")
        if np.asarray(world.start).shape != (self.spec.n_rovers, 2):
            raise ValueError(f"options['world']: start must have shape ({self.spec.n_rovers}, 2)")
        return world

    def _read_actions(self, actions: dict[str, Any]) -> np.ndarray:
        if not isinstance(actions, dict):
            raise ValueError(f"actions: expected a dict agent -> (2,) array, got {type(actions).__name__}")
        unknown = sorted(set(actions) - set(self.agents))
        missing = [a for a in self.agents if a not in actions]
        if unknown or missing:
            raise ValueError(f"actions: need one action per live agent; missing {missing}, unknown {unknown}")
        moves = np.empty((self.spec.n_rovers, 2))
        for a in self.agents:
            try:
                v = np.asarray(actions[a], dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"actions[{a!r}]: expected 2 numbers, got {actions[a]!r}") from None
            if v.shape != (2,) or not np.all(np.isfinite(v)):
                raise ValueError(f"actions[{a!r}]: expected 2 finite numbers, got {actions[a]!r}")
            moves[self.agent_index[a]] = np.clip(v, 0.0, 1.0)
        return moves

    def _draw_partners(self) -> None:
        n, k = self.n_partners, self.reward_options.samples
        if self.partner_selector is None:  # standard D++: k identical draws of the rover's own type
            self._partners = np.repeat(own_type_partners(self.rover_types, n)[:, None, :], k, axis=1)
            return
        try:
            self._partners = draw_team_partner_set(self.reward_options, self.partner_selector, self.spec.coupling,
                                                   self.spec.n_rovers, self._rng)
        except ValueError as exc:
            raise ValueError(f"partner_selector: {exc}") from None

    def _score(self, xy: np.ndarray) -> tuple[float, np.ndarray]:
        """(G, shaped rewards (N,)) of the trajectory ``xy``; keeps the draws' outcome for the infos."""
        n = self.spec.n_rovers
        partners = (self._partners if SHAPERS[self.reward].uses_partners
                    else np.zeros((n, self.reward_options.samples, 0), dtype=np.int64))
        team = shape_trajectory(np.ascontiguousarray(xy), self._kernel_world, self.reward_options,
                                self.spec.coupling, self.partner_selector, partners=partners, checked=False)
        self._last_paid, self._last_credited = team.paid, team.credited
        return team.g, team.rewards

    def _observations(self) -> dict[str, np.ndarray]:
        w = self.world
        value = self._remaining if self._remembers else w.poi_value
        obs = sense(self._pos, self.rover_types, w.poi_xy, value, self.n_types, sensor=self.sensor,
                    poi_radius=w.poi_radius, poi_need=w.poi_need)
        return {a: obs[self.agent_index[a]].copy() for a in self.agents}

    def _infos(self, with_partners: bool) -> dict[str, dict]:
        infos = {}
        for a in self.agents:
            i = self.agent_index[a]
            info: dict[str, Any] = {"type": int(self.rover_types[i]), "G": self._g}
            if with_partners:
                # one draw: (n,) as Algorithm 1 states it; reward.samples k > 1: (k, n)
                one = self._partners.shape[1] == 1
                info["partners"] = (self._partners[i, 0] if one else self._partners[i]).copy()
                info["stepping_stone"] = int(self._last_paid[i])
                if self._last_credited is not None:
                    c = self._last_credited[i]
                    info["credited"] = (c[0] if one else c).copy()
            infos[a] = info
        return infos

    # ------------------------------------------------------------------ rendering

    def render(self) -> np.ndarray | None:
        """An (H, W, 3) uint8 picture of the world in ``"rgb_array"`` mode; ``None`` (with a warning) otherwise."""
        if self.render_mode is None:
            gymnasium.logger.warn(
                "You are calling render method without specifying any render mode. "
                "Pass render_mode='rgb_array' to RoverParallelEnv to get images."
            )
            return None
        if self.world is None:
            raise RuntimeError("render: call reset() first")
        return _draw_world(self.world, self._xy[: self.t], self._pos, self.rover_types, self.render_size)


def parallel_env(**kwargs: Any) -> RoverParallelEnv:
    """PettingZoo-style factory: ``RoverParallelEnv(**kwargs)``."""
    return RoverParallelEnv(**kwargs)


def env(**kwargs: Any):
    """PettingZoo-style factory of the AEC version (``parallel_to_aec`` of :class:`RoverParallelEnv`)."""
    return parallel_to_aec(RoverParallelEnv(**kwargs))


# ---------------------------------------------------------------------------------------------------------
# numpy drawing
# ---------------------------------------------------------------------------------------------------------

_BACKGROUND = np.array([250, 250, 245], dtype=np.float64)
_FRAME = np.array([60, 60, 60], dtype=np.float64)
_POI_MET = np.array([40, 170, 70], dtype=np.float64)
_POI_UNMET = np.array([150, 150, 150], dtype=np.float64)
# Rover colours by type (no greens or greys, which mark POIs).
_TYPE_COLOURS = np.array(
    [[31, 119, 180], [255, 127, 14], [148, 103, 189], [214, 39, 40], [140, 86, 75], [227, 119, 194],
     [23, 190, 207], [188, 189, 34], [0, 0, 128], [128, 0, 64]],
    dtype=np.float64,
)


def _blend(img: np.ndarray, mask: np.ndarray, r0: int, c0: int, colour: np.ndarray, alpha: float) -> None:
    """Blend ``colour`` into ``img`` where ``mask`` (a window whose top-left pixel is (r0, c0)) is True."""
    h, w = mask.shape
    window = img[r0:r0 + h, c0:c0 + w]
    window[mask] = (1.0 - alpha) * window[mask] + alpha * colour


def _window(img: np.ndarray, cx: float, cy: float, reach: float):
    size = img.shape[0]
    r0, r1 = max(int(math.floor(cy - reach)) - 1, 0), min(int(math.ceil(cy + reach)) + 2, size)
    c0, c1 = max(int(math.floor(cx - reach)) - 1, 0), min(int(math.ceil(cx + reach)) + 2, img.shape[1])
    rows, cols = np.mgrid[r0:r1, c0:c1]
    return r0, c0, rows + 0.5 - cy, cols + 0.5 - cx


def _disc(img, cx, cy, radius, colour, alpha=1.0):
    r0, c0, dy, dx = _window(img, cx, cy, radius)
    _blend(img, dx * dx + dy * dy <= radius * radius, r0, c0, colour, alpha)


def _ring(img, cx, cy, radius, width, colour, alpha=1.0):
    r0, c0, dy, dx = _window(img, cx, cy, radius + width)
    _blend(img, np.abs(np.sqrt(dx * dx + dy * dy) - radius) <= width / 2, r0, c0, colour, alpha)


def _square(img, cx, cy, half, colour, alpha=1.0):
    r0, c0, dy, dx = _window(img, cx, cy, half)
    _blend(img, (np.abs(dx) <= half) & (np.abs(dy) <= half), r0, c0, colour, alpha)


def _polyline(img, points: np.ndarray, colour, alpha: float) -> None:
    """Blend a 2-pixel-wide path through ``points`` (M, 2) of (col, row) pixel coordinates, once per pixel."""
    if points.shape[0] < 2:
        return
    samples = [points[:1]]
    for a, b in zip(points[:-1], points[1:], strict=True):
        n = max(int(math.ceil(np.hypot(*(b - a)) * 2)), 1)
        f = np.linspace(0.0, 1.0, n + 1)[1:, None]
        samples.append(a + f * (b - a))
    pts = np.concatenate(samples)
    h, w = img.shape[:2]
    mask = np.zeros((h, w), dtype=bool)
    for off in (0.0, 1.0):
        cols = np.clip(np.floor(pts[:, 0] + off - 0.5).astype(int), 0, w - 1)
        rows = np.clip(np.floor(pts[:, 1] + off - 0.5).astype(int), 0, h - 1)
        mask[rows, cols] = True
    _blend(img, mask, 0, 0, colour, alpha)


def _draw_world(world: World, xy: np.ndarray, pos: np.ndarray, types: np.ndarray, size: int) -> np.ndarray:
    """The picture of :meth:`RoverParallelEnv.render`: POIs, their rings, rover trails and rovers."""
    img = np.empty((size, size, 3), dtype=np.float64)
    img[:] = _BACKGROUND
    margin = 12.0
    scale = (size - 2 * margin) / float(world.world_size)

    def to_px(p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=np.float64)
        return np.stack([margin + p[..., 0] * scale, size - margin - p[..., 1] * scale], axis=-1)

    # World frame.
    lo, hi = int(margin) - 1, int(size - margin)
    img[lo:hi + 1, [lo, hi]] = _FRAME
    img[[lo, hi], lo:hi + 1] = _FRAME

    if xy.shape[0] > 0:
        met = poi_value_table(xy, *world.reward_args()).max(axis=1) > 0.0
    else:
        met = np.zeros(world.poi_xy.shape[0], dtype=bool)
    poi_px = to_px(world.poi_xy)
    for i in range(world.poi_xy.shape[0]):
        colour = _POI_MET if met[i] else _POI_UNMET
        cx, cy = poi_px[i]
        _ring(img, cx, cy, float(world.poi_radius[i]) * scale, 1.5, colour, 0.6)
        _square(img, cx, cy, 5.0, colour)

    path = np.concatenate([world.start[None], xy], axis=0)  # (t+1, N, 2), start first
    path_px = to_px(path)
    for r in range(pos.shape[0]):
        colour = _TYPE_COLOURS[int(types[r]) % len(_TYPE_COLOURS)]
        _polyline(img, path_px[:, r], colour, 0.3)
    cur_px = to_px(pos)
    for r in range(pos.shape[0]):
        colour = _TYPE_COLOURS[int(types[r]) % len(_TYPE_COLOURS)]
        _disc(img, cur_px[r, 0], cur_px[r, 1], 5.0, colour)
        _ring(img, cur_px[r, 0], cur_px[r, 1], 5.0, 1.0, _FRAME, 0.8)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)
