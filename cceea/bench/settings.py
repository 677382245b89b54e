"""What the benchmark measures and how often: the sections, targets and repetition settings."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SECTIONS", "ANCHOR_PYTHON_S", "TARGETS", "NEVER", "SCALING_ROVERS", "SCALING_POIS", "SCALING_TYPES",
           "SCALING_STEPS", "Settings", "make_settings"]


SECTIONS: tuple[str, ...] = ("kernels", "generation", "parallel", "overhead", "nuts", "scaling")

#: Seconds per generation of the anchor configuration in the lab's pure-Python code.
ANCHOR_PYTHON_S = 2.9
TARGETS = {
    "anchor_ms": 6.0,  # >= 500x faster than ANCHOR_PYTHON_S
    "paper_ms": 40.0,
    "speedup_2_workers": 1.7,
    "dmcs_overhead_pct": 5.0,
}
NEVER = 10**9  # generations / eval_every beyond any benchmark run

SCALING_ROVERS = (9, 18, 36, 72)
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
