"""What the policy gradient costs: episodes per second at the paper's size, against the GA and a Python loop.

Section ``pg`` of ``python -m cceea.bench`` (also ``python -m cceea.bench.pg``). At the paper's size (18
rovers, 10 POIs, 3 types, 30 steps, uniform D++, 192 genes), ``pg`` with its defaults (10 episodes an
update), measured three ways:

- **as a ``cceea run`` counts it**: REINFORCE trained through :func:`cceea.running.api.train` (what
  ``python -m cceea.run`` calls; serial, 1 worker), episodes per second from ``progress.csv``'s
  ``episodes`` and ``seconds``, the median over the timed generations; between two of its generations
  (outside its ``seconds``) the bench steps a GA run of the same size, timed, so that the GA's episodes per
  second share each stretch of background load. Once under ``kernel.precision: exact`` and once under
  ``fast`` (whose episodes play the fast team pass, :mod:`cceea.learners.pg`). Target: at least 4 500.
- **paired in one process**: REINFORCE, PPO, REINFORCE with ``credit: step``, REINFORCE and PPO under
  ``kernel.precision: fast``, and the GA stepped in turn, one iteration each (the order reversed every
  round), each iteration and each update (``tell``) timed. Targets: PPO's update at most 35% of its
  iteration; ``credit: step`` at most 1.5x ``credit: episode``, the median of the per-round ratios. PPO's
  update is set beside its arithmetic floor at this CPU's operation costs, under each precision.
- REINFORCE and PPO with 2 workers, and the same Gaussian policy stepped through the project's PettingZoo
  env (:class:`domains.rover.pettingzoo.RoverParallelEnv`, ``reward="dpp"`` with the uniform selector) in a
  Python loop, one ``policy_forward`` per rover per step, the way a MARL library would drive it. Target:
  ``pg`` at least 20x that loop.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from cceea.cli_args import run_with_count

__all__ = ["bench_pg", "table_pg", "pettingzoo_episode_seconds", "paired_iterations", "ppo_update_floor", "TimedRun",
           "run_counted_reinforce", "step_in_turn", "main",
           "TARGET_RUN_EPISODES_PER_S", "TARGET_UPDATE_SHARE", "TARGET_STEP_OVER_EPISODE", "TARGET_VS_LOOP"]

TARGET_VS_LOOP = 20.0
TARGET_RUN_EPISODES_PER_S = 4500.0  # REINFORCE as a cceea run counts it
TARGET_UPDATE_SHARE = 0.35  # PPO's update, of its iteration
TARGET_STEP_OVER_EPISODE = 1.5  # credit: step against credit: episode, per iteration

#: The configurations the paired measurement steps in turn: name -> overrides of the paper-size config.
PAIRED = {"reinforce": ["learner.name=pg"], "ppo": ["learner.name=pg", "learner.pg.algorithm=ppo"],
          "reinforce_step": ["learner.name=pg", "learner.pg.credit=step"],
          "reinforce_fast": ["learner.name=pg", "kernel.precision=fast"],
          "ppo_fast": ["learner.name=pg", "learner.pg.algorithm=ppo", "kernel.precision=fast"], "ga": []}

#: The table's label of each paired configuration.
PAIRED_LABELS = {"reinforce": "pg reinforce", "ppo": "pg ppo", "reinforce_step": "pg reinforce, credit: step",
                 "reinforce_fast": "pg reinforce, fast", "ppo_fast": "pg ppo, fast", "ga": "ga"}


def _pg_config(algorithm: str, *extra: str) -> dict[str, Any]:
    from cceea.bench.configs import paper_config
    from cceea.running.config import resolve_config

    return resolve_config(paper_config("uniform"), ["learner.name=pg", f"learner.pg.algorithm={algorithm}", *extra])


def _timed(fn, seconds: list[float]):
    """``fn``, appending the seconds of every call to ``seconds``."""
    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        seconds.append(time.perf_counter() - t0)
        return out

    return timed


class TimedRun:
    """A :class:`~cceea.loop.coevolution.Coevolution` whose iterations, its learner's ``ask`` and ``tell`` and
    (``time_play``) its domain's ``play`` are timed."""

    def __init__(self, cfg: dict, seed: int, time_play: bool = True):
        from cceea.loop.coevolution import Coevolution

        self.run = Coevolution(cfg, seed)
        self.run.warm_up()
        self.iterations: list[float] = []
        self.asks: list[float] = []
        self.tells: list[float] = []
        self.run.learner.ask = _timed(self.run.learner.ask, self.asks)
        self.run.learner.tell = _timed(self.run.learner.tell, self.tells)
        # the rollouts and their scoring (the domain's one kernel call per chunk of teams), per iteration; in
        # this process only (``time_play`` off when workers get the domain: the wrapper does not pickle)
        self.plays: list[float] = []
        self._play_s = 0.0
        if not time_play:
            return
        play = self.run.domain.play

        def timed_play(*args: Any, **kwargs: Any) -> None:
            t0 = time.perf_counter()
            play(*args, **kwargs)
            self._play_s += time.perf_counter() - t0

        object.__setattr__(self.run.domain, "play", timed_play)  # the domain is a frozen dataclass; this one's only

    def step(self, evaluator) -> float:
        self._play_s = 0.0
        t0 = time.perf_counter()
        self.run.step(evaluator)
        seconds = time.perf_counter() - t0
        self.iterations.append(seconds)
        if self._play_s:
            self.plays.append(self._play_s)
        return seconds

    @property
    def episodes(self) -> int:
        return self.run.n_teams(False) if self.run.learner.name != "pg" else self.run.learner.n_candidates

    def summary(self, warmup: int) -> dict[str, Any]:
        from cceea.bench.measure import sample_stats

        times, tells = self.iterations[warmup:], self.tells[warmup:]
        iteration = statistics.median(times)
        plays = self.plays[warmup:]
        out = {"iteration_ms": iteration * 1e3, "iteration": sample_stats(times, "ms"), "episodes": self.episodes,
               "episodes_per_s": self.episodes / iteration}
        if len(plays) == len(times):
            out["play_ms"] = statistics.median(plays) * 1e3
        asks = self.asks[warmup:]
        if len(asks) == len(tells) == len(times):
            out["ask_ms"] = statistics.median(asks) * 1e3
            out["ask_tell_ms"] = statistics.median([a + u for a, u in zip(asks, tells, strict=True)]) * 1e3
        if len(tells) == len(times):  # one update an iteration
            update = statistics.median(tells)
            shares = [u / t for u, t in zip(tells, times, strict=True)]
            out.update(update_ms=update * 1e3, update_share=statistics.median(shares),
                       update_share_range=[min(shares), max(shares)])
            # what is neither the rollouts' kernel nor the update: the loop's own work (noise, draws, selector,
            # bookkeeping), per iteration
            if "play_ms" in out:
                rest = [t - u - p for t, u, p in zip(times, tells, plays, strict=True)]
                out["rest_ms"] = statistics.median(rest) * 1e3
        return out


def step_in_turn(runs: dict[str, TimedRun], rounds: int) -> None:
    """Step ``runs`` serially, one iteration each per round, the order reversed every round (so that each
    round's background load falls on all of them alike)."""
    from cceea.loop.workers import Evaluator

    order = list(runs)
    with Evaluator("serial") as ev:
        for g in range(rounds):
            for name in (order if g % 2 == 0 else order[::-1]):
                runs[name].step(ev)


def paired_iterations(configs: dict[str, dict], seed: int, warmup: int, timed: int) -> dict[str, Any]:
    """The runs of ``configs`` stepped in turn, one iteration each per round (the order reversed every
    round), serial: per config its :meth:`TimedRun.summary`, and the per-round ratios of every config's
    iteration to the first one's (``ratios``)."""
    from cceea.bench.measure import sample_stats

    runs = {name: TimedRun(cfg, seed) for name, cfg in configs.items()}
    order = list(runs)
    step_in_turn(runs, warmup + timed)
    out: dict[str, Any] = {name: r.summary(warmup) for name, r in runs.items()}
    first = runs[order[0]].iterations[warmup:]
    out["ratios"] = {name: sample_stats([a / b for a, b in zip(r.iterations[warmup:], first, strict=True)], "s")
                     for name, r in runs.items() if name != order[0]}
    return out


def _time_iterations(cfg: dict, seed: int, workers: int, warmup: int, timed: int) -> dict[str, Any]:
    """Median seconds per iteration, and of its update (``tell``), over ``timed`` iterations on ``workers``."""
    from cceea.loop.workers import Evaluator

    run = TimedRun(cfg, seed, time_play=workers == 1)
    with Evaluator("serial" if workers == 1 else "multiprocess", workers) as ev:
        for _ in range(warmup + timed):
            run.step(ev)
    return run.summary(warmup)


def ppo_update_floor(cfg: dict, cost_ns: dict[str, float]) -> dict[str, Any]:
    """The arithmetic of one PPO update at ``cfg``'s size at the measured per-operation costs: the ``exp`` of
    ``cfg``'s precision (exact: the library's, scalar; fast: ``exp_fast``, vectorised) and vectorised
    multiply-adds. Per sample and pass:
    the ratio's ``exp``; after the first minibatch the forward pass again (H + 2 ``exp``, W H + 2 H
    multiply-adds); the backward pass (W H + 4 H multiply-adds). A lower bound: no division, branch, memory
    traffic or Python."""
    o, d = cfg["learner"]["pg"], cfg["domain"]
    hidden, width = cfg["policy"]["hidden"], 4 + 4 * d["types"]  # the sensor's width (cceea.bench.floor)
    n = o["episodes_per_update"] * d["steps"]  # samples per rover
    first = -(-n // o["minibatches"])  # np.array_split's first minibatch, from the recorded forward pass
    passes = d["rovers"] * o["epochs"] * n
    fresh = passes - d["rovers"] * first
    exps = passes + fresh * (hidden + 2)
    madds = fresh * (width * hidden + 2 * hidden) + passes * (width * hidden + 4 * hidden)
    exp_ns = cost_ns["exp_fast" if cfg["kernel"]["precision"] == "fast" else "exp"]
    ms = (exps * exp_ns + madds * cost_ns["multiply_add"]) / 1e6
    return {"ms": ms, "exp": exps, "multiply_add": madds, "exp_ns": exp_ns,
            "multiply_add_ns": cost_ns["multiply_add"], "precision": cfg["kernel"]["precision"]}


def run_counted_reinforce(s, precision: str = "exact") -> dict[str, Any]:
    """REINFORCE's episodes per second under ``kernel.precision`` ``precision`` as a ``cceea run`` counts
    them, with a GA run of the same size stepped (and timed) between its generations."""
    from cceea.bench.configs import paper_config
    from cceea.bench.measure import run_counted_generations, sample_stats
    from cceea.loop.workers import Evaluator

    cfg = _pg_config("reinforce", f"kernel.precision={precision}")
    warmup, timed = max(1, s.warmup_generations), max(5, s.reps)
    ga = TimedRun(paper_config("uniform", precision=precision), s.seed)
    with Evaluator("serial") as ev:
        ga.step(ev)  # compiles what the GA alone uses
        counted = run_counted_generations(cfg, s.seed, warmup, timed, between=lambda: ga.step(ev))
    episodes = cfg["learner"]["pg"]["episodes_per_update"]
    seconds = counted["times"]
    rates = [episodes / t for t in seconds]
    ga_times = ga.iterations[1 + warmup:1 + warmup + timed]
    return {"episodes_per_s": statistics.median(rates), "episodes_per_s_range": [min(rates), max(rates)],
            "ms_per_iteration": sample_stats(seconds, "ms"), "episodes": episodes, "generations": counted["range"],
            "precision": precision,
            "ga": {"episodes_per_s": ga.episodes / statistics.median(ga_times),
                   "ms_per_generation": sample_stats(ga_times, "ms"), "episodes": ga.episodes},
            "meets_target": statistics.median(rates) >= TARGET_RUN_EPISODES_PER_S}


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
    """Section ``pg``: REINFORCE as a run counts it beside the GA; REINFORCE, PPO, ``credit: step`` and the GA
    paired; 2 workers; the PettingZoo loop."""
    from cceea.bench.configs import paper_config
    from cceea.running.config import resolve_config

    warmup, timed = max(1, s.warmup_generations), max(5, s.reps)
    out: dict[str, Any] = {"run_counted": run_counted_reinforce(s),
                           "run_counted_fast": run_counted_reinforce(s, "fast")}
    base = paper_config("uniform")
    paired = paired_iterations({name: resolve_config(base, over) for name, over in PAIRED.items()}, s.seed, warmup,
                               timed)
    out["paired"] = paired
    step = paired["ratios"]["reinforce_step"]
    out["targets"] = {"run_episodes_per_s": out["run_counted"]["meets_target"],
                      "run_episodes_per_s_fast": out["run_counted_fast"]["meets_target"],
                      "ppo_update_share": paired["ppo"]["update_share"] <= TARGET_UPDATE_SHARE,
                      "ppo_fast_update_share": paired["ppo_fast"]["update_share"] <= TARGET_UPDATE_SHARE,
                      "step_over_episode": step["median"] <= TARGET_STEP_OVER_EPISODE}
    from cceea.bench.floor import op_costs_ns

    costs = op_costs_ns(s)
    for key, precision in (("ppo_floor", "exact"), ("ppo_fast_floor", "fast")):
        row = paired["ppo" if precision == "exact" else "ppo_fast"]
        floor = out[key] = ppo_update_floor(_pg_config("ppo", f"kernel.precision={precision}"), costs)
        floor["share"] = floor["ms"] / (floor["ms"] + row["iteration_ms"] - row["update_ms"])
    out["two_workers"] = {a: _time_iterations(_pg_config(a), s.seed, 2, warmup, max(3, s.reps))
                          for a in ("reinforce", "ppo")}
    loop = pettingzoo_episode_seconds(_pg_config("reinforce"), max(3, min(s.reps, 10)), s.seed)
    out["pettingzoo"] = {"episodes_per_s": 1.0 / loop, "ms_per_episode": loop * 1e3}
    out["vs_pettingzoo"] = {a: paired[a]["episodes_per_s"] * loop for a in ("reinforce", "ppo")}
    return out


def table_pg(r: dict):
    from cceea.bench.table import Table, verdict

    t = Table("8. Policy gradient (pg): episodes per second at the paper's size, uniform D++, pg's defaults")
    for key, label in (("run_counted", "pg reinforce as a cceea run counts it"),
                       ("run_counted_fast", "pg reinforce, fast, as a cceea run counts it")):
        if key not in r:  # a bench.json written before pg's fast pass
            continue
        rc = r[key]
        lo, hi = rc["episodes_per_s_range"]
        t.value(label, rc["episodes_per_s"], "episodes/s",
                f">= {TARGET_RUN_EPISODES_PER_S:.0f} {verdict(rc['meets_target'])}",
                note=f"{lo:.0f}..{hi:.0f}; iteration {rc['ms_per_iteration']['median']:.2f} ms; GA stepped between: "
                     f"{rc['ga']['episodes_per_s']:.0f} episodes/s ({rc['ga']['ms_per_generation']['median']:.1f} ms, "
                     f"{rc['ga']['episodes']} episodes)")
    p = r["paired"]
    for name in (n for n in PAIRED if n in p):
        row = p[name]
        label = PAIRED_LABELS[name]
        target, note = "", f"iteration {row['iteration_ms']:.2f} ms ({row['iteration']['min']:.2f}.." \
                           f"{row['iteration']['max']:.2f})"
        if name in r["vs_pettingzoo"]:
            ratio = r["vs_pettingzoo"][name]
            target = f"{ratio:.0f}x the PettingZoo loop, >= {TARGET_VS_LOOP:.0f}x {verdict(ratio >= TARGET_VS_LOOP)}"
        t.value(f"{label}, 1 worker (paired)", row["episodes_per_s"], "episodes/s", target, note=note)
        if "update_share" in row:
            share = row["update_share"]
            lo, hi = row["update_share_range"]
            target = f"<= {100 * TARGET_UPDATE_SHARE:.0f}% {verdict(share <= TARGET_UPDATE_SHARE)}" \
                if name in ("ppo", "ppo_fast") else ""
            t.value(f"{label}: update share", 100 * share, "%", target,
                    note=f"{100 * lo:.0f}..{100 * hi:.0f}%; update {row['update_ms']:.2f} ms")
    for name in (n for n in ("reinforce", "ppo", "reinforce_fast", "ppo_fast") if n in p):
        row = p[name]
        t.value(f"{PAIRED_LABELS[name]}: rollouts and scoring (play)", row["play_ms"], "ms", "",
                note=f"the loop's own rest {row['rest_ms']:.2f} ms; with no update and no rest "
                     f"{1e3 * row['episodes'] / row['play_ms']:.0f} episodes/s")
    for key, label in (("ppo_floor", "pg ppo"), ("ppo_fast_floor", "pg ppo, fast")):
        if key not in r:
            continue
        f = r[key]
        t.value(f"{label}: the update's arithmetic floor", f["ms"], "ms", f"share at the floor {100 * f['share']:.0f}%",
                note=f"{f['exp'] / 1e3:.0f}k exp at {f['exp_ns']:.2f} ns, {f['multiply_add'] / 1e6:.1f}M "
                     f"multiply-adds at {f['multiply_add_ns']:.2f} ns")
    step = p["ratios"]["reinforce_step"]
    t.value("credit: step over credit: episode", step["median"], "x",
            f"<= {TARGET_STEP_OVER_EPISODE:.1f}x {verdict(r['targets']['step_over_episode'])}",
            note=f"{step['min']:.2f}..{step['max']:.2f}, per paired iteration")
    for name, row in r["two_workers"].items():
        t.value(f"pg {name}, 2 workers", row["episodes_per_s"], "episodes/s", "",
                note=f"iteration {row['iteration_ms']:.1f} ms")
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
