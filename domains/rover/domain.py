"""The rover domain's face: the one object through which a learning loop reaches the world.

:class:`RoverDomain` is built from a config's ``domain`` section (and the policy's hidden units and the
kernel precision), validates it, and offers everything a loop needs and nothing more: draw a seed's team
and worlds, the policy's genome layout, play a batch of teams (deterministic, fast, or exploring with
recorded experience) with shaped rewards, score a champion on test worlds, and make the PettingZoo env.
Its state is a few plain values, so it pickles small for pool workers (the sensor travels by name).

A different world behind the same face is a subclass: override :meth:`RoverDomain.sample_world` (and
:meth:`RoverDomain.defaults` for new keys) and register it with :func:`domains.registry.register_domain`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from domains.rover.policy import PolicyLayout, policy_layout
from domains.rover.rewards import InputError, _global_core, as_float_array
from domains.rover.rollout import SENSED_VALUES, _rollout_alloc, check_precision, check_sensed_value
from domains.rover.sensors import get_sensor, sensor_names
from domains.rover.teams import Episodes, RewardRule, TeamOutcomes, new_episodes, no_episodes, play_teams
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
)

__all__ = ["RoverDomain", "DOMAIN_DEFAULTS"]

#: The ``domain`` section of a config, with its defaults (``name`` picks the domain of the registry).
DOMAIN_DEFAULTS: dict[str, Any] = {
    "name": "rover",
    "world_size": 30.0,
    "rovers": 10,
    "pois": 18,
    "types": 3,
    "coupling": 3,
    "steps": 30,
    "dmax": 1.0,
    "poi_radius": [2.0, 5.0],
    "poi_value": [1.0, 5.0],
    "type_assignment": "balanced",
    "type_distribution": "uniform",
    "rover_start": "uniform",
    "start_radius": 5.0,
    "sensor": "density",
    "sensed_value": "full",
}

#: WorldSpec field -> domain key, where the names differ.
_SPEC_KEYS = {"n_rovers": "rovers", "n_pois": "pois", "n_types": "types"}


def spec_of(section: Mapping[str, Any]) -> WorldSpec:
    """The :class:`WorldSpec` of a ``domain`` section (InputError naming the WorldSpec field otherwise)."""
    td = section["type_distribution"]
    return WorldSpec(
        world_size=section["world_size"], n_rovers=section["rovers"], n_pois=section["pois"],
        n_types=section["types"], coupling=section["coupling"], poi_radius=tuple(section["poi_radius"]),
        poi_value=tuple(section["poi_value"]), type_assignment=section["type_assignment"],
        type_distribution=tuple(td) if isinstance(td, list) else td, rover_start=section["rover_start"],
        start_radius=section["start_radius"], steps=section["steps"], dmax=section["dmax"])


@dataclass(frozen=True)
class RoverDomain:
    """The heterogeneous rover world, its policies and its rewards, behind one face.

    ``spec`` the world's parameters; ``hidden`` the policies' hidden units; ``sensor`` a registered sensor
    name (``domain.sensor``); ``precision`` ``exact`` or ``fast`` (``kernel.precision``); ``sensed_value``
    the POI value the sensor reads, ``full`` or ``remaining`` (``domain.sensed_value``,
    :data:`domains.rover.rollout.SENSED_VALUES`).
    """

    spec: WorldSpec
    hidden: int = 10
    sensor: str = "density"
    precision: str = "exact"
    sensed_value: str = "full"
    layout: PolicyLayout = field(init=False, repr=False, compare=False)

    name: ClassVar[str] = "rover"
    #: The choices of the ``domain`` section, for did-you-mean hints.
    choices: ClassVar[dict[str, tuple[str, ...]]] = {"type_assignment": TYPE_ASSIGNMENTS,
                                                      "rover_start": ROVER_STARTS,
                                                      "sensed_value": SENSED_VALUES}

    def __post_init__(self) -> None:
        if not isinstance(self.spec, WorldSpec):
            raise InputError(f"spec: expected a WorldSpec, got {type(self.spec).__name__}")
        if isinstance(self.hidden, bool) or not isinstance(self.hidden, int | np.integer) or self.hidden < 1:
            raise InputError(f"hidden: expected a positive integer, got {self.hidden!r}")
        check_precision(self.precision)
        check_sensed_value(self.sensed_value)
        width = get_sensor(self.sensor).row_width(self.spec.n_types)
        object.__setattr__(self, "layout", policy_layout(width, self.hidden))

    # ------------------------------------------------------------------ building and validating

    @classmethod
    def defaults(cls) -> dict[str, Any]:
        """The ``domain`` section's keys and defaults (a fresh copy)."""
        return {k: list(v) if isinstance(v, list) else v for k, v in DOMAIN_DEFAULTS.items()}

    @classmethod
    def sensors(cls) -> tuple[str, ...]:
        """The sensor names ``domain.sensor`` may take."""
        return sensor_names()

    @classmethod
    def from_section(cls, section: Mapping[str, Any], hidden: int = 10, precision: str = "exact") -> RoverDomain:
        """The domain of a (type-coerced) ``domain`` section; InputError naming the section's key otherwise."""
        try:
            spec = spec_of(section)
        except InputError as exc:
            key, _, rest = str(exc).partition(":")
            raise InputError(f"{_SPEC_KEYS.get(key, key)}:{rest}") from None
        # get_sensor and check_sensed_value check the names
        return cls(spec, int(hidden), section.get("sensor", "density"), precision,
                   section.get("sensed_value", "full"))

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> RoverDomain:
        """The domain of a resolved config (keys a saved config lacks: their defaults)."""
        return cls.from_section(cfg["domain"], cfg["policy"]["hidden"],
                                cfg.get("kernel", {}).get("precision", "exact"))

    # ------------------------------------------------------------------ the world

    @property
    def remembers(self) -> bool:
        """Whether the sensor reads the value each POI can still add (``sensed_value: remaining``)."""
        return self.sensed_value == "remaining"

    @property
    def n_rovers(self) -> int:
        return int(self.spec.n_rovers)

    @property
    def n_types(self) -> int:
        return int(self.spec.n_types)

    @property
    def coupling(self) -> int:
        return int(self.spec.coupling)

    @property
    def steps(self) -> int:
        return int(self.spec.steps)

    @property
    def genome_length(self) -> int:
        """Weights of one policy."""
        return self.layout.length

    @property
    def n_inputs(self) -> int:
        """The policy's input width, the sensor's."""
        return self.layout.n_inputs

    def draw_team(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """A seed's rover types and generating distribution q over types, drawn from ``rng`` in that order;
        InputError when no requirement drawn from q could ever be met by the team."""
        rover_types = assign_types(self.spec, rng)
        q = resolve_type_distribution(self.spec, rng)
        check_satisfiable(rover_types, q, self.spec.coupling)
        return rover_types, q

    def sample_world(self, rover_types: np.ndarray, q: np.ndarray, rng: np.random.Generator) -> World:
        """One world for a team of ``rover_types``, with POI requirements from q, drawn from ``rng``."""
        return sample_world(self.spec, rover_types, q, rng)

    # ------------------------------------------------------------------ playing

    def episodes(self, sigma: np.ndarray, noise: np.ndarray, prefixes: bool) -> Episodes:
        """Room for what exploring teams record (:class:`~domains.rover.teams.Episodes`): action noise
        ``noise`` (T, S, N, 2) scaled by ``sigma`` (N, 2) > 0; ``prefixes``: with the prefix rewards."""
        n_teams = noise.shape[0] if noise.ndim else 1
        if noise.shape != (n_teams, self.steps, self.n_rovers, 2):
            raise InputError(f"noise: expected shape ({n_teams}, {self.steps}, {self.n_rovers}, 2), got {noise.shape}")
        if sigma.shape != (self.n_rovers, 2):
            raise InputError(f"sigma: expected shape ({self.n_rovers}, 2), got {sigma.shape}")
        if not np.all(sigma > 0):
            raise InputError("sigma: every noise scale must be > 0")
        return new_episodes(sigma, noise, self.n_inputs, self.hidden, prefixes)

    def play(self, world: World, genomes: np.ndarray, rule: RewardRule, partners: np.ndarray, out: TeamOutcomes,
             episodes: Episodes | None = None) -> None:
        """Roll out and score T teams in ``world``: ``genomes`` (T, N, G), ``rule`` and ``partners``
        (T, N, k, n) as for the team kernel, which writes ``out``. ``episodes`` (:meth:`episodes`): play
        exploring episodes and record them; None: deterministic. Either way at this domain's precision.
        Shapes are checked here, once, so the kernel never indexes out of bounds."""
        genomes = np.ascontiguousarray(genomes, dtype=np.float64)
        n_teams = genomes.shape[0]
        if genomes.ndim != 3 or genomes.shape[1:] != (self.n_rovers, self.genome_length):
            raise InputError(f"genomes: expected shape (T, {self.n_rovers}, {self.genome_length}), "
                             f"got {genomes.shape}")
        if partners.ndim != 4 or partners.shape[:2] != (n_teams, self.n_rovers):
            raise InputError(f"partners: expected shape ({n_teams}, {self.n_rovers}, k, n), got {partners.shape}")
        if episodes is None:
            episodes = no_episodes(n_teams)
        elif episodes.noise.shape[0] != n_teams:
            raise InputError(f"episodes: room for {episodes.noise.shape[0]} teams, {n_teams} played")
        play_teams(world.kernel_world(), genomes, self.layout, get_sensor(self.sensor).kernel, rule, partners, out,
                   self.precision == "fast", episodes, self.remembers)

    def rollout(self, genomes: np.ndarray, world: World, precision: str | None = None) -> np.ndarray:
        """Trajectory (S, N, 2) of one team ``genomes`` (N, G) in ``world`` (this domain's precision unless
        ``precision`` is given)."""
        genomes = self._team(genomes)
        fast = check_precision(precision or self.precision) == "fast"
        return _rollout_alloc(genomes, self.layout, get_sensor(self.sensor).kernel, world.kernel_world(), fast,
                              self.remembers)

    def score(self, genomes: np.ndarray, worlds: list[World]) -> tuple[float, float | None]:
        """Mean G of a team over ``worlds`` (exact rollouts, whatever the precision), and G normalised by
        the worlds' total ``G_max`` (None when that is 0: nothing to normalise by)."""
        genomes = self._team(genomes)
        kernel = get_sensor(self.sensor).kernel
        gs, gmax = [], []
        for w in worlds:
            xy = _rollout_alloc(genomes, self.layout, kernel, w.kernel_world(), False, self.remembers)
            gs.append(float(_global_core(xy, *w.reward_args())))
            gmax.append(max_global_reward(w))
        total_max = sum(gmax)
        return float(np.mean(gs)), (float(sum(gs) / total_max) if total_max > 0 else None)

    def _team(self, genomes: np.ndarray) -> np.ndarray:
        genomes = as_float_array("genomes", genomes, 2)
        if genomes.shape != (self.n_rovers, self.genome_length):
            raise InputError(f"genomes: expected shape ({self.n_rovers}, {self.genome_length}) for "
                             f"{self.n_rovers} rovers, {self.n_types} types, the {self.sensor} sensor and "
                             f"hidden={self.hidden}, got {genomes.shape}")
        return genomes

    def env(self, **options: Any):
        """The PettingZoo ``ParallelEnv`` of this world and sensor (options: those of
        :class:`domains.rover.pettingzoo.RoverParallelEnv`)."""
        from domains.rover.pettingzoo import RoverParallelEnv

        # the domain's sensor and sensed value unless the options name others
        return RoverParallelEnv(self.spec, **{"sensor": self.sensor, "sensed_value": self.sensed_value, **options})

