"""What the benchmark measures and how often: the sections, targets and repetition settings."""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass

__all__ = ["SECTIONS", "ANCHOR_PYTHON_S", "ANCHOR_PYTHON_TEAMS", "ANCHOR_PYTHON_SOURCE", "ANCHOR_PYTHON_DATE",
           "PEER_REPO", "PEER_PARAMETERS", "PEER_WARMUP_GENERATIONS", "TARGETS",
           "NEVER", "SCALING_ROVERS", "SCALING_POIS", "SCALING_TYPES",
           "SCALING_STEPS", "PARALLEL_MEASUREMENTS", "Settings", "make_settings"]


SECTIONS: tuple[str, ...] = ("kernels", "generation", "parallel", "overhead", "nuts", "scaling", "learners", "pg",
                             "throughput")

#: Seconds per D++ generation of the anchor configuration in the lab's pure-Python rover domain
#: (zerbeln/RoverDomain): 1.0 s (0.94-1.13 over three runs; 0.31 s for G), measured on the project's 2-core
#: machines back to back with this project, for 8 rovers, 10 POIs at random, coupling 3, 25 steps,
#: population 40, radius 3, a 100 x 100 world. docs/guide/performance.md says when.
ANCHOR_PYTHON_S = 1.0
#: Teams that peer evaluates per generation (one per individual); this project evaluates parents and
#: offspring, 2 x population, so the fair ratio is per team evaluated.
ANCHOR_PYTHON_TEAMS = 40
#: Where the peer's figure comes from (printed beside the ratio, kept in the bench's JSON).
ANCHOR_PYTHON_SOURCE = "zerbeln/RoverDomain; docs/guide/performance.md"
#: When the stored figure was measured (a property of that figure, printed and kept beside it).
ANCHOR_PYTHON_DATE = _dt.date(2026, 12, 14).isoformat()

#: The peer ``--peer PATH`` checks out.
PEER_REPO = "zerbeln/RoverDomain"
#: The entries of the peer's ``parameters`` dict set (in memory) to time its generation on the anchor world;
#: the rest keep the checkout's values (its 12 hidden units, dmax 1.5, summed quadrant sensors, binary
#: tournament with one elite), which the bench's JSON records as the settings used.
PEER_PARAMETERS = {
    "algorithm": "DPP", "n_configurations": 1, "x_dim": 100.0, "y_dim": 100.0, "n_rovers": 8, "n_poi": 10,
    "steps": 25, "poi_config_type": "Random", "observation_radius": 3.0, "pop_size": 40,
    "sample_rate": 10**9,  # the best team's test scoring only at generation 0 and the last (timed apart)
}
#: Untimed generations before the peer's timed ones (its first pays the imports' and caches' first touches).
PEER_WARMUP_GENERATIONS = 1

TARGETS = {
    "anchor_ms": 2.0,  # one core; at least 1000x the peer per team evaluated
    "peer_ratio_per_team": 1000.0,  # fast anchor, run-counted, against the peer per team evaluated
    "paper_ms": 10.0,  # one core
    "speedup_2_workers": 1.8,
    "dmcs_overhead_pct": 5.0,
    "rollout_ns_per_pair_step_72": 3.0,  # rollout at 72 rovers, per rover-object pair per step
}
NEVER = 10**9  # generations / eval_every beyond any benchmark run

#: 9 to 81 rovers (72 for the rollout target); a generation at 81 rovers takes about 0.2 s, at 288 about 1 s.
SCALING_ROVERS = (9, 18, 27, 36, 54, 72, 81)
SCALING_POIS = (10, 20, 40)
SCALING_TYPES = (1, 5, 15)
SCALING_STEPS = (15, 30, 60)
#: Paired serial/pooled measurements of section ``parallel`` (fresh runs each); the speedup is their median.
PARALLEL_MEASUREMENTS = 5


@dataclass(frozen=True)
class Settings:
    """How much to repeat each measurement."""

    quick: bool
    reps: int  # repetitions per microbenchmark, and generations timed per configuration
    warmup_generations: int  # untimed generations before the timed ones
    loop_s: float  # shortest duration of one microbenchmark repetition
    scaling_generations: int  # generations timed per scaling point
    nuts_draws: int | None  # None: the selector's default (1000)
    nuts_tune: int | None
    nuts_chains: int | None
    nuts_reps: int  # NUTS refreshes timed after the first
    seed: int
    peer_generations: int = 10  # the peer's timed generations (about a second each), after one warm-up
    peer: str | None = None  # a checkout of the peer to time (--peer), or None: its stored figure


def make_settings(quick: bool = False, reps: int | None = None, seed: int = 0, peer: str | None = None) -> Settings:
    """The repetition settings of a full or ``quick`` run; ``reps`` overrides the repetition count; ``peer`` is
    the checkout of the lab's peer to time beside the anchor, if any."""
    n = reps if reps is not None else (10 if quick else 20)
    return Settings(
        quick=quick,
        reps=n,
        warmup_generations=2 if quick else 3,
        loop_s=0.002 if quick else 0.01,
        scaling_generations=max(3, n // 2),
        nuts_draws=200 if quick else None,
        nuts_tune=200 if quick else None,
        nuts_chains=2 if quick else None,
        nuts_reps=2 if quick else 3,
        seed=seed,
        peer_generations=min(n, 5 if quick else 10),
        peer=peer,
    )
