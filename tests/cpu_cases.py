"""Short runs for the CPU-independence test (tests/test_cpu_independence.py), one process for all of them.

``python -m tests.cpu_cases OUT [CASE ...]`` trains every case (or the named ones) on ``runs/quick.yaml``'s world,
serially with one worker, into ``OUT/<case>/``. Run from the repository root. One process, so that numba compiles
the kernels once per CPU variant.
"""

from __future__ import annotations

import sys

#: case -> the overrides of ``runs/quick.yaml`` (serial, one worker, and the case's generations)
CASES: dict[str, list[str]] = {
    "ga_dmcs": ["generations=20"],
    "ga_best": ["generations=20", "reward.selector=best"],
    "ga_dmcs_joint": ["generations=20", "reward.selector=dmcs_joint", "reward.credit=marginal"],
    "ga_dmcs_fast": ["generations=20", "reward.samples=4", "kernel.precision=fast"],
    # the learners' four commands of the shared baselines (made before the fixed-order fix; docs/guide/selectors.md)
    "pg_reinforce60": ["generations=60", "learner.name=pg"],
    "pg_ppo60": ["generations=60", "learner.name=pg", "learner.pg.algorithm=ppo"],
    "snes30": ["learner.name=snes"],
    "pgpe30": ["learner.name=pgpe"],
    "pg_step20": ["generations=20", "learner.name=pg", "learner.pg.credit=step"],
    "openai_es20": ["generations=20", "learner.name=openai_es"],
    "cma20": ["generations=20", "learner.name=cma"],
    # pg's fast pass: vectorised tanh in the episodes and in PPO's recomputed minibatches
    "pg_ppo_fast20": ["generations=20", "learner.name=pg", "learner.pg.algorithm=ppo", "kernel.precision=fast"],
}


def main(argv: list[str]) -> int:
    from cceea.run import main as run

    out, names = argv[0], argv[1:] or list(CASES)
    for name in names:
        sets = [a for s in ["parallel.backend=serial", "parallel.workers=1", *CASES[name]] for a in ("--set", s)]
        status = run(["runs/quick.yaml", "--quiet", *sets, "--out", f"{out}/{name}"])
        if status != 0:
            print(f"case {name}: cceea.run exited {status}", file=sys.stderr)
            return status
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
