"""What the benchmark measures and how often: the sections, targets and repetition settings."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SECTIONS", "ANCHOR_PYTHON_S", "ANCHOR_PYTHON_TEAMS", "ANCHOR_PYTHON_SOURCE", "TARGETS",
           "NEVER", "SCALING_ROVERS", "SCALING_POIS", "SCALING_TYPES",
           "SCALING_STEPS", "SCALING_LARGE_ROVERS", "Settings", "make_settings"]


SECTIONS: tuple[str, ...] = ("kernels", "generation", "parallel", "overhead", "nuts", "scaling", "learners", "pg")

#: Seconds per D++ generation of the anchor configuration in the lab's pure-Python rover domain
#: (zerbeln/RoverDomain): 1.0 s (0.94-1.13 over three runs; 0.31 s for G), measured on the project's 2-core
#: machines back to back with this project, for 8 rovers, 10 POIs at random, coupling 3, 25 steps,
#: population 40, radius 3, a 100 x 100 world. The README's "Performance" says when.
ANCHOR_PYTHON_S = 1.0
#: Teams that peer evaluates per generation (one per individual); this project evaluates parents and
#: offspring, 2 x population, so the fair ratio is per team evaluated.
ANCHOR_PYTHON_TEAMS = 40
#: Where the peer's figure comes from (printed beside the ratio, kept in the bench's JSON).
ANCHOR_PYTHON_SOURCE = "zerbeln/RoverDomain; README, Performance"
TARGETS = {
    "anchor_ms": 2.0,  # one core; at least 1000x the peer per team evaluated
    "paper_ms": 10.0,  # one core
    "speedup_2_workers": 1.8,
    "dmcs_overhead_pct": 5.0,
    "rollout_ns_per_pair_step_72": 3.0,  # rollout at 72 rovers, per rover-object pair per step
}
NEVER = 10**9  # generations / eval_every beyond any benchmark run

SCALING_ROVERS = (9, 18, 36, 72, 144, 288)
#: From this many rovers on, a scaling point times 3 generations (each takes about a second or more).
SCALING_LARGE_ROVERS = 144
SCALING_POIS = (10, 20, 40)
SCALING_TYPES = (1, 5, 15)
SCALING_STEPS = (15, 30, 60)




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


def make_settings(quick: bool = False, reps: int | None = None, seed: int = 0) -> Settings:
    """The repetition settings of a full or ``quick`` run; ``reps`` overrides the repetition count."""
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
    )
