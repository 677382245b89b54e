"""World sampling for the heterogeneous rover domain (docs/design.md#world).

A :class:`WorldSpec` holds the domain parameters and validates them once. A run assigns rover types once
(:func:`assign_types`) and resolves the generating distribution ``q`` over types once
(:func:`resolve_type_distribution`); then :func:`sample_world` draws a :class:`World` (rover start
positions, POI positions, values, radii and requirement vectors) from a numpy Generator. Everything is a
deterministic function of the generator's state.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from domains.rover.rewards import InputError, KernelWorld, writable

__all__ = [
    "WorldSpec",
    "World",
    "assign_types",
    "resolve_type_distribution",
    "sample_world",
    "check_satisfiable",
    "check_type_distribution",
    "satisfiable_pois",
    "max_global_reward",
    "TYPE_ASSIGNMENTS",
    "ROVER_STARTS",
]

TYPE_ASSIGNMENTS = ("balanced", "uniform")
ROVER_STARTS = ("uniform", "center")


@dataclass(frozen=True)
class WorldSpec:
    """Parameters of the rover world.

    ``type_distribution`` is the generating distribution q of POI requirements: ``"uniform"``, an explicit
    K-vector summing to 1, or ``{"dirichlet": alpha}`` (scalar or K-vector) for a q drawn once per run.
    """

    world_size: float = 30.0
    n_rovers: int = 10
    n_pois: int = 18
    n_types: int = 3
    coupling: int = 3
    poi_radius: tuple[float, float] = (2.0, 5.0)
    poi_value: tuple[float, float] = (1.0, 5.0)
    type_assignment: str = "balanced"
    type_distribution: object = "uniform"
    rover_start: str = "uniform"
    start_radius: float = 5.0
    steps: int = 30
    dmax: float = 1.0

    def __post_init__(self) -> None:
        for name in ("n_rovers", "n_pois", "n_types", "coupling", "steps"):
            v = getattr(self, name)
            if isinstance(v, bool | np.bool_) or not isinstance(v, int | np.integer) or v < 1:
                raise InputError(f"{name}: expected an integer >= 1, got {v!r}")
        for name in ("world_size", "dmax", "start_radius"):
            v = getattr(self, name)
            if not _is_real(v) or not np.isfinite(v) or v <= 0:
                raise InputError(f"{name}: expected a positive number, got {v!r}")
        for name in ("poi_radius", "poi_value"):
            v = getattr(self, name)
            if (not isinstance(v, tuple | list | np.ndarray) or len(v) != 2 or not all(_is_real(x) for x in v)
                    or not np.all(np.isfinite(v)) or v[0] > v[1] or v[0] < 0):
                shown = list(v) if isinstance(v, tuple | list | np.ndarray) else v
                raise InputError(f"{name}: expected [low, high] with 0 <= low <= high, got {shown!r}")
        # Distances are clamped to >= 1 and a rover observes a POI when d <= radius: below 1 it never can.
        if self.poi_radius[1] < 1:
            raise InputError(f"poi_radius: a POI is observed within its radius of distances clamped to >= 1, so "
                             f"a radius range {list(self.poi_radius)!r} below 1 makes every POI unobservable")
        if self.poi_value[1] <= 0:
            raise InputError(f"poi_value: {list(self.poi_value)!r} makes every POI worth 0 (G is always 0); "
                             "give a high value above 0")
        if self.coupling > self.n_rovers:
            raise InputError(
                f"coupling: {self.coupling} rovers per POI can never be met by a team of {self.n_rovers}"
            )
        if self.type_assignment not in TYPE_ASSIGNMENTS:
            raise InputError(
                f"type_assignment: {self.type_assignment!r} is not one of {', '.join(TYPE_ASSIGNMENTS)}"
            )
        if self.type_assignment == "balanced" and self.n_types > self.n_rovers:
            raise InputError(f"n_types: {self.n_types} types but {self.n_rovers} rovers; type_assignment balanced "
                             "gives every type a rover, so types may not exceed rovers")
        if self.rover_start not in ROVER_STARTS:
            raise InputError(f"rover_start: {self.rover_start!r} is not one of {', '.join(ROVER_STARTS)}")
        check_type_distribution(self.type_distribution, self.n_types)


def _is_real(v: object) -> bool:
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool | np.bool_)


def check_type_distribution(td, n_types: int) -> None:
    """Raise :class:`InputError` unless ``td`` is a valid ``type_distribution`` for ``n_types`` types."""
    if isinstance(td, str):
        if td != "uniform":
            raise InputError(
                f"type_distribution: {td!r} is not 'uniform', a list of {n_types} probabilities, "
                "or {dirichlet: alpha}"
            )
        return
    if isinstance(td, dict):
        if set(td) != {"dirichlet"}:
            raise InputError(f"type_distribution: a mapping must be {{dirichlet: alpha}}, got keys {sorted(td)}")
        try:
            a = np.asarray(td["dirichlet"], dtype=float)
        except (TypeError, ValueError):
            a = np.array([np.nan])  # not numbers: reported below
        if a.ndim > 1 or (a.ndim == 1 and a.shape[0] != n_types) or not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise InputError(
                f"type_distribution.dirichlet: expected a positive scalar or {n_types} positive numbers, "
                f"got {td['dirichlet']!r}"
            )
        return
    if isinstance(td, bool | np.bool_) or (isinstance(td, list | tuple) and any(isinstance(x, bool) for x in td)):
        raise InputError(f"type_distribution: cannot read {td!r} as probabilities")
    try:
        q = np.asarray(td, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"type_distribution: cannot read {td!r} as probabilities") from None
    if q.ndim != 1 or q.shape[0] != n_types:
        raise InputError(f"type_distribution: expected {n_types} probabilities (one per type), got {td!r}")
    if not np.all(np.isfinite(q)) or np.any(q < 0) or abs(q.sum() - 1.0) > 1e-6:
        raise InputError(f"type_distribution: probabilities must be non-negative and sum to 1, got {td!r}")


@dataclass(frozen=True)
class World:
    """One sampled world: what a generation's teams play, or one fixed test world."""

    rover_types: np.ndarray  # (N,) int64
    start: np.ndarray  # (N, 2) float64, positions before the first move
    poi_xy: np.ndarray  # (P, 2) float64
    poi_value: np.ndarray  # (P,) float64
    poi_radius: np.ndarray  # (P,) float64
    poi_need: np.ndarray  # (P, K) int64
    world_size: float = field(default=30.0)
    steps: int = 30  # steps per episode
    dmax: float = 1.0  # largest move per axis per step

    @property
    def n_types(self) -> int:
        return int(self.poi_need.shape[1])

    def kernel_world(self) -> KernelWorld:
        """This world as the one record the jitted rollout and reward kernels take.

        Its arrays are writable ones (a read-only array, as Ray's object store hands out, is copied): the
        sensor kernels take writable arrays, and numba types the two kinds apart."""
        return KernelWorld(*(writable(a) for a in (self.start, self.rover_types, self.poi_xy, self.poi_value,
                                                    self.poi_radius, self.poi_need)),
                           float(self.world_size), int(self.steps), float(self.dmax))

    def reward_args(self) -> tuple[np.ndarray, ...]:
        """``(types, poi_xy, poi_value, poi_radius, poi_need)``: the arguments after ``xy`` of every
        reward kernel."""
        return self.rover_types, self.poi_xy, self.poi_value, self.poi_radius, self.poi_need


def assign_types(spec: WorldSpec, rng: np.random.Generator) -> np.ndarray:
    """Rover types: round-robin (``balanced``) or each uniform on 0..K-1 (``uniform``, as in the paper)."""
    if spec.type_assignment == "balanced":
        return np.arange(spec.n_rovers, dtype=np.int64) % spec.n_types
    return rng.integers(0, spec.n_types, size=spec.n_rovers).astype(np.int64)


def resolve_type_distribution(spec: WorldSpec, rng: np.random.Generator) -> np.ndarray:
    """The generating distribution q over types as a K-vector (a Dirichlet one is drawn from ``rng``)."""
    td = spec.type_distribution
    if isinstance(td, str):
        return np.full(spec.n_types, 1.0 / spec.n_types)
    if isinstance(td, dict):
        a = np.broadcast_to(np.asarray(td["dirichlet"], dtype=float), (spec.n_types,))
        return rng.dirichlet(a)
    q = np.asarray(td, dtype=float)
    return q / q.sum()


def check_satisfiable(rover_types: np.ndarray, q: np.ndarray, coupling: int) -> None:
    """Raise :class:`InputError` when no requirement drawn from Multinomial(coupling, q) can ever be met.

    A requirement can be met exactly when the rovers of the types q can require number at least
    ``coupling``.
    """
    counts = np.bincount(rover_types, minlength=q.shape[0])
    reachable = int(counts[q > 0].sum())
    if reachable < coupling:
        raise InputError(
            f"coupling: POIs need {coupling} rovers of the types {np.flatnonzero(q > 0).tolist()}, "
            f"but the team has only {reachable} such rovers (type counts {counts.tolist()})"
        )


def sample_world(spec: WorldSpec, rover_types: np.ndarray, q: np.ndarray, rng: np.random.Generator) -> World:
    """Draw rover starts and POIs (positions, values, radii, requirements) for a team with ``rover_types``."""
    n, p, w = spec.n_rovers, spec.n_pois, float(spec.world_size)
    if spec.rover_start == "uniform":
        start = rng.uniform(0.0, w, size=(n, 2))
    else:
        # Uniform over the disc of start_radius around the centre, clipped to the world.
        r = spec.start_radius * np.sqrt(rng.uniform(size=n))
        phi = rng.uniform(0.0, 2.0 * np.pi, size=n)
        start = np.clip(np.column_stack([w / 2 + r * np.cos(phi), w / 2 + r * np.sin(phi)]), 0.0, w)
    poi_xy = rng.uniform(0.0, w, size=(p, 2))
    poi_value = rng.uniform(spec.poi_value[0], spec.poi_value[1], size=p)
    poi_radius = rng.uniform(spec.poi_radius[0], spec.poi_radius[1], size=p)
    poi_need = rng.multinomial(spec.coupling, q, size=p).astype(np.int64)
    return World(
        rover_types=np.ascontiguousarray(rover_types, dtype=np.int64),
        start=np.ascontiguousarray(start),
        poi_xy=poi_xy,
        poi_value=poi_value,
        poi_radius=poi_radius,
        poi_need=np.ascontiguousarray(poi_need),
        world_size=w,
        steps=int(spec.steps),
        dmax=float(spec.dmax),
    )


def satisfiable_pois(world: World) -> np.ndarray:
    """Boolean mask (P,) of the POIs whose requirement the team's type counts can meet."""
    counts = np.bincount(world.rover_types, minlength=world.n_types)
    return np.all(world.poi_need <= counts[None, :], axis=1)


def max_global_reward(world: World) -> float:
    """``G_max``: the sum of V_i over satisfiable POIs, what G would be with every observer at distance <= 1."""
    return float(world.poi_value[satisfiable_pois(world)].sum())
