"""What the policy gradient costs: episodes per second at the paper's size, against the GA and a Python loop.

Section ``pg`` of ``python -m cceea.bench`` (also ``python -m cceea.bench.pg``). At the paper's size (18
rovers, 10 POIs, 3 types, 30 steps, uniform D++, 192 genes), for ``pg`` with REINFORCE and with PPO (the
defaults otherwise: 10 episodes an update): episodes per second of whole iterations (rollouts, shaping,
the selector, the update; champion scoring off), serial and with 2 workers, and the update's share of an
iteration; beside it the GA's episodes per second (serial), and the same Gaussian policy stepped through
the project's PettingZoo env (:class:`domains.rover.pettingzoo.RoverParallelEnv`, ``reward="dpp"`` with the
uniform selector) in a Python loop, one ``policy_forward`` per rover per step, the way a MARL library
would drive it. Target: ``pg`` at least 20x that loop; the update at most 30% of an iteration.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from cceea.cli_args import run_with_count

__all__ = ["bench_pg", "table_pg", "pettingzoo_episode_seconds", "main"]

TARGET_VS_LOOP = 20.0
TARGET_UPDATE_SHARE = 0.30


def _pg_config(algorithm: str) -> dict[str, Any]:
    from cceea.bench.configs import paper_config
    from cceea.running.config import resolve_config

    return resolve_config(paper_config("uniform"), ["learner.name=pg", f"learner.pg.algorithm={algorithm}"])


def _time_iterations(cfg: dict, seed: int, workers: int, warmup: int, timed: int) -> dict[str, Any]:
    """Median seconds per iteration, and of its update (``tell``), over ``timed`` iterations."""
    from cceea.loop.coevolution import Coevolution
    from cceea.loop.workers import Evaluator

    run = Coevolution(cfg, seed)
    run.warm_up()
    tells: list[float] = []
    tell = run.learner.tell

    def timed_tell(*args: Any) -> None:
        t0 = time.perf_counter()
        tell(*args)
        tells.append(time.perf_counter() - t0)

    run.learner.tell = timed_tell
    times = []
    backend = "serial" if workers == 1 else "multiprocess"
    with Evaluator(backend, workers) as ev:
        for g in range(warmup + timed):
            t0 = time.perf_counter()
            run.step(ev)
            if g >= warmup:
                times.append(time.perf_counter() - t0)
    iteration = statistics.median(times)
    update = statistics.median(tells[warmup:])
    return {"iteration_ms": iteration * 1e3, "update_ms": update * 1e3, "update_share": update / iteration,
            "episodes_per_s": run.learner.n_candidates / iteration, "episodes": run.learner.n_candidates}


def pettingzoo_episode_seconds(cfg: dict, episodes: int, seed: int = 0) -> float:
    """Median seconds per episode of a Gaussian MLP policy per rover driven through the PettingZoo env."""
    from cceea.loop.coevolution import Coevolution
    from cfselectors import make_selector
    from domains.rover import policy_forward

    run = Coevolution(cfg, seed)
    spec = run.spec
    env = run.domain.env(reward="dpp", type_seed=seed)
    env.partner_selector = make_selector("uniform", env.rover_types, spec.n_types, seed=seed)
    params, sigma = run.learner.center(), np.exp(run.learner.log_sigma)
    hidden = cfg["policy"]["hidden"]
    rng = np.random.default_rng(seed)
    times = []
    for e in range(episodes + 1):  # the first episode compiles
        t0 = time.perf_counter()
        obs, _ = env.reset(seed=seed + e)
        while env.agents:
            actions = {}
            for a in env.agents:
                i = env.agent_index[a]
                actions[a] = policy_forward(params[i], obs[a], hidden) + sigma[i] * rng.standard_normal(2)
            obs, _, _, _, _ = env.step(actions)
        if e:
            times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_pg(s) -> dict[str, Any]:
    """Section ``pg``: REINFORCE and PPO, serial and 2 workers; the GA; the PettingZoo loop."""
    from cceea.bench.configs import paper_config
    from cceea.bench.measure import time_generations
    from cceea.loop.workers import Evaluator

    timed = max(3, s.reps)
    out: dict[str, Any] = {"pg": {}}
    for algorithm in ("reinforce", "ppo"):
        cfg = _pg_config(algorithm)
        out["pg"][algorithm] = {w: _time_iterations(cfg, s.seed, w, max(1, s.warmup_generations), timed)
                                for w in (1, 2)}
    ga_cfg = paper_config("uniform")
    with Evaluator("serial") as ev:
        run, times, _ = time_generations(ga_cfg, s.seed, ev, max(1, s.warmup_generations), timed)
    out["ga"] = {"episodes_per_s": run.n_teams(False) / statistics.median(times),
                 "ms_per_generation": statistics.median(times) * 1e3, "episodes": run.n_teams(False)}
    loop = pettingzoo_episode_seconds(_pg_config("reinforce"), max(3, min(s.reps, 10)), s.seed)
    out["pettingzoo"] = {"episodes_per_s": 1.0 / loop, "ms_per_episode": loop * 1e3}
    out["vs_pettingzoo"] = {a: {w: r["episodes_per_s"] * loop for w, r in rows.items()}
                            for a, rows in out["pg"].items()}
    return out


def table_pg(r: dict):
    from cceea.bench.table import Table, verdict

    t = Table("8. Policy gradient (pg): episodes per second at the paper's size, uniform D++, pg's defaults")
    for algorithm, rows in r["pg"].items():
        for w, row in rows.items():
            ratio = r["vs_pettingzoo"][algorithm][w]
            t.value(f"pg {algorithm}, {w} worker{'s' if w > 1 else ''}", row["episodes_per_s"], "episodes/s",
                    f"{ratio:.0f}x the PettingZoo loop, >= {TARGET_VS_LOOP:.0f}x {verdict(ratio >= TARGET_VS_LOOP)}",
                    note=f"iteration {row['iteration_ms']:.1f} ms")
            if w == 1:
                share = row["update_share"]
                t.value(f"pg {algorithm}: update share", 100 * share, "%",
                        f"<= {100 * TARGET_UPDATE_SHARE:.0f}% {verdict(share <= TARGET_UPDATE_SHARE)}",
                        note=f"update {row['update_ms']:.2f} ms of an iteration")
    t.value("ga, 1 worker", r["ga"]["episodes_per_s"], "episodes/s", "",
            note=f"{r['ga']['episodes']} episodes a generation, {r['ga']['ms_per_generation']:.1f} ms")
    t.value("PettingZoo env, Python loop", r["pettingzoo"]["episodes_per_s"], "episodes/s", "",
            note=f"{r['pettingzoo']['ms_per_episode']:.1f} ms an episode")
    return t


def main(argv: list[str] | None = None) -> int:
    """Print section ``pg``."""
    from cceea.bench.settings import make_settings

    return run_with_count("python -m cceea.bench.pg", __doc__.splitlines()[0], "--reps", 10,
                          "timed iterations per configuration (default 10)", argv,
                          lambda reps: print(table_pg(bench_pg(make_settings(reps=reps))).render()))


if __name__ == "__main__":
    raise SystemExit(main())
