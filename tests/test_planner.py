"""The planner reference (domains/planner.py, python -m cceea.plan): hand-computed worlds, feasibility,
a true upper bound, exhaustive search over the planner's plan space on tiny worlds, bad input."""

from __future__ import annotations

import itertools
import json
import math
import re

import numpy as np
import pytest

from cceea.analysis.planner_reference import PLANNER_FILE, main, run_planner, seed_planner
from cceea.loop.coevolution import Coevolution, seed_worlds
from cceea.running.config import resolve_config
from cceea.running.results import worlds_fingerprint
from domains.rover import InputError, global_reward
from domains.rover.planner import _plan_core, plan, plan_score, plan_trajectories, planner_reward
from domains.rover.world import (
    World,
    WorldSpec,
    assign_types,
    max_global_reward,
    resolve_type_distribution,
    sample_world,
)
from tests.configs import TINY


def world(start, types, poi_xy, value, radius, need, size=20.0, steps=10, dmax=1.0) -> World:
    return World(np.array(types, dtype=np.int64), np.array(start, dtype=float), np.array(poi_xy, dtype=float),
                 np.array(value, dtype=float), np.array(radius, dtype=float), np.array(need, dtype=np.int64),
                 size, steps, dmax)


def random_world(seed, rovers=6, pois=4, types=2, coupling=2, size=15.0, steps=12, start="uniform", q="uniform"):
    spec = WorldSpec(world_size=size, n_rovers=rovers, n_pois=pois, n_types=types, coupling=coupling, steps=steps,
                     rover_start=start, type_distribution=q)
    rng = np.random.default_rng(seed)
    rover_types = assign_types(spec, rng)
    return sample_world(spec, rover_types, resolve_type_distribution(spec, rng), rng)


def g_of(w: World, xy) -> float:
    return global_reward(xy, *w.reward_args())


# ---------------------------------------------------------------- hand-computed worlds


def test_one_poi_reachable_by_its_coalition_pays_its_full_value_when_the_slowest_arrives():
    # Rover 0 is 6 from the POI along x (5 moves bring it within 1), rover 1 is 3 away (2 moves).
    w = world([(4.0, 10.0), (10.0, 13.0)], [0, 1], [(10.0, 10.0)], [3.0], [4.0], [(1, 1)])
    p = plan(w)
    assert p.meet.tolist() == [5] and p.order.tolist() == [0]
    assert p.value == pytest.approx(3.0) and g_of(w, p.xy) == pytest.approx(3.0)  # the optimum: V, d clamped to 1
    assert np.array_equal(p.xy[4], [(9.0, 10.0), (10.0, 11.0)])  # both within distance 1 at step 5 (xy[4])
    assert np.array_equal(p.xy[1:5, 1], [(10.0, 11.0)] * 4)  # rover 1 arrives at step 2 and waits


def test_a_poi_out_of_reach_in_time_is_served_at_the_last_step_by_the_closest_rovers():
    # 3 steps: rover 0 can only get from 7 to 4 away, rover 1 from 5 to 2: value V * 2 / (4 + 2), the optimum.
    w = world([(3.0, 10.0), (10.0, 15.0)], [0, 0], [(10.0, 10.0)], [6.0], [4.5], [(2,)], steps=3)
    p = plan(w)
    assert p.meet.tolist() == [3]
    assert g_of(w, p.xy) == pytest.approx(6.0 * 2 / 6.0) == pytest.approx(p.value)
    # Beyond the radius at the last step: nothing can be paid.
    w = world([(3.0, 10.0), (10.0, 15.0)], [0, 0], [(10.0, 10.0)], [6.0], [3.5], [(2,)], steps=3)
    assert plan(w).meet.tolist() == [0] and g_of(w, plan(w).xy) == 0.0


def test_a_rover_is_reused_in_sequence():
    # One rover, two POIs of coupling 1 in a line: it serves the near one at step 2, then the far one at step 8.
    w = world([(2.0, 5.0)], [0], [(5.0, 5.0), (11.0, 5.0)], [1.0, 2.0], [3.0, 3.0], [(1,), (1,)])
    p = plan(w)
    assert p.order.tolist() == [0, 1] and p.meet.tolist() == [2, 8]
    assert g_of(w, p.xy) == pytest.approx(3.0) == pytest.approx(p.value)


def test_pois_no_coalition_can_serve_are_left_alone():
    # POI 0 needs two type-1 rovers (there is one); POI 1 has radius below 1 (clamped distances never reach it);
    # POI 2 needs nobody; POI 3 is worth 0.
    w = world([(5.0, 5.0), (6.0, 5.0)], [0, 1], [(5.0, 6.0)] * 4, [2.0, 2.0, 2.0, 0.0], [3.0, 0.5, 3.0, 3.0],
              [(0, 2), (1, 0), (0, 0), (1, 1)])
    p = plan(w)
    assert p.meet.tolist() == [0, 0, 0, 0] and p.value == 0.0 and p.order.size == 0
    assert np.all(p.xy == w.start[None])  # nobody has anywhere to go
    assert g_of(w, p.xy) == 0.0


# ---------------------------------------------------------------- feasibility, determinism, the kernel's G


FEASIBILITY_WORLDS = [dict(seed=s, rovers=r, pois=p, types=k, coupling=m, start=st)
                      for s, (r, p, k, m, st) in enumerate([(6, 4, 2, 2, "uniform"), (9, 8, 3, 3, "center"),
                                                            (4, 6, 1, 1, "uniform"), (12, 10, 4, 3, "uniform"),
                                                            (3, 2, 3, 3, "center"), (8, 5, 2, 4, "uniform")])]


@pytest.mark.parametrize("case", FEASIBILITY_WORLDS)
def test_trajectories_obey_the_dynamics_and_g_is_the_kernels(case):
    w = random_world(**case)
    p = plan(w)
    n = w.start.shape[0]
    assert p.xy.shape == (w.steps, n, 2) and p.xy.dtype == np.float64
    path = np.concatenate([w.start[None], p.xy])  # from the start, every move within dmax per axis
    assert np.all(np.abs(np.diff(path, axis=0)) <= w.dmax)
    assert np.all((p.xy >= 0.0) & (p.xy <= w.world_size))
    g = g_of(w, p.xy)
    assert g == planner_reward(w)
    assert g >= p.value - 1e-9  # the kernel can find more (a rover near another POI), never less
    assert g <= max_global_reward(w) + 1e-9
    served = np.flatnonzero(p.meet)
    assert sorted(p.order.tolist()) == served.tolist() and np.all(p.meet[served] <= w.steps)
    # Each POI the plan serves pays at its meeting step what the plan counted, by the G kernel's table.
    from domains.rover import poi_value_table

    table = poi_value_table(p.xy, *w.reward_args())
    assert table[served, p.meet[served] - 1].sum() == pytest.approx(p.value, rel=1e-12)


def test_the_same_world_and_options_give_the_same_plan():
    w = random_world(3, rovers=9, pois=8, types=3, coupling=3)
    a, b = plan(w), plan(w)
    assert np.array_equal(a.xy, b.xy) and a.value == b.value and np.array_equal(a.order, b.order)
    c = plan(w, seed=5)
    assert np.all(np.abs(np.diff(np.concatenate([w.start[None], c.xy]), axis=0)) <= w.dmax)


def test_jitted_core_matches_its_python_function():
    w = random_world(1, rovers=5, pois=4, types=2, coupling=2, steps=8)
    rng = np.random.default_rng(0)
    jitters = np.exp(0.3 * rng.standard_normal((2, 4, 4)))
    moves = np.column_stack([rng.integers(0, 2, 30), rng.integers(0, 4, (30, 2))]).astype(np.int64)
    kw = w.kernel_world()
    args = (kw.start, kw.types, kw.poi_xy, kw.poi_value, kw.poi_radius, kw.poi_need, kw.world_size, kw.steps,
            kw.dmax, jitters, moves)
    jit, py = _plan_core(*args), _plan_core.py_func(*args)
    assert np.array_equal(jit[0], py[0]) and jit[1] == py[1]
    assert np.array_equal(jit[2], py[2]) and np.array_equal(jit[3], py[3])


def test_more_search_never_plans_worse():
    w = random_world(7, rovers=12, pois=10, types=3, coupling=3)
    greedy = plan(w, restarts=0, iterations=0).value
    assert plan(w, restarts=8, iterations=0).value >= greedy  # the deterministic passes come first
    assert plan(w).value >= greedy


# ---------------------------------------------------------------- a true upper bound on the optimum


def relaxation_bound(w: World) -> float:
    """Sum over POIs of the most each could pay were the rovers free to serve every POI at once: at step t a
    rover stands somewhere in the box of half-side t*dmax around its start (clipped to the world), so its
    clamped distance to a POI is at least that of the box's nearest point."""
    total = 0.0
    for i in range(w.poi_xy.shape[0]):
        need, m = w.poi_need[i], int(w.poi_need[i].sum())
        if m == 0:
            continue
        best = 0.0
        for t in range(1, w.steps + 1):
            lo = np.clip(w.start - t * w.dmax, 0.0, w.world_size)
            hi = np.clip(w.start + t * w.dmax, 0.0, w.world_size)
            d = np.maximum(np.hypot(*(np.clip(w.poi_xy[i], lo, hi) - w.poi_xy[i]).T), 1.0)
            picked = []
            for k in np.flatnonzero(need):
                dk = np.sort(d[(w.rover_types == k) & (d <= w.poi_radius[i])])
                if dk.size < need[k]:
                    break
                picked.extend(dk[:need[k]])
            else:
                best = max(best, w.poi_value[i] * m / sum(picked))
        total += best
    return total


@pytest.mark.parametrize("seed", range(12))
def test_planner_never_beats_a_true_upper_bound_on_the_optimum(seed):
    w = random_world(seed, rovers=6 + seed % 4, pois=3 + seed % 5, types=1 + seed % 3, coupling=1 + seed % 3,
                     steps=6 + seed, start="center" if seed % 2 else "uniform")
    assert g_of(w, plan(w).xy) <= relaxation_bound(w) + 1e-9


def test_a_world_without_conflicts_is_planned_to_its_upper_bound():
    # Three POIs, each with its own pair of rovers close by: the optimum is the bound, the sum of the values.
    start = [(3.0, 3.0), (4.0, 5.0), (15.0, 4.0), (16.0, 2.0), (9.0, 15.0), (11.0, 16.0)]
    w = world(start, [0, 1, 0, 1, 0, 1], [(4.0, 4.0), (15.0, 3.0), (10.0, 15.0)], [2.0, 3.0, 4.0],
              [3.0, 3.0, 3.0], [(1, 1)] * 3)
    assert g_of(w, plan(w).xy) == pytest.approx(relaxation_bound(w)) == pytest.approx(9.0)


# ---------------------------------------------------------------- exhaustive search of the plan space


def _move(x, target, dmax, size):
    return min(max(x + min(max(target - x, -dmax), dmax), 0.0), size)


def reference_trajectory(w: World, legs) -> np.ndarray | None:
    """The trajectory of ``legs`` [(poi, members), ...] served in order, each coalition heading straight for
    its POI from where its rovers were free, meeting when the last is within distance 1 (or, when one cannot
    get there in time, at the last step if all are then within the radius); None when a coalition can do
    neither. A plain re-implementation of the planner's rules, to enumerate its plan space."""
    n = w.start.shape[0]
    pos, free = w.start.copy(), np.zeros(n, dtype=int)
    plan_legs = [[] for _ in range(n)]
    for poi, members in legs:
        c = w.poi_xy[poi]
        arrive, stop = {}, {}
        for r in members:
            x, y, t = pos[r, 0], pos[r, 1], free[r]
            while math.hypot(c[0] - x, c[1] - y) > 1.0 and t < w.steps:
                x, y, t = _move(x, c[0], w.dmax, w.world_size), _move(y, c[1], w.dmax, w.world_size), t + 1
            stop[r] = (x, y, math.hypot(c[0] - x, c[1] - y))
            arrive[r] = t if stop[r][2] <= 1.0 else None
        if all(a is not None for a in arrive.values()):
            meet = max(1, *arrive.values())
        elif all(max(stop[r][2], 1.0) <= w.poi_radius[poi] for r in members):
            meet = w.steps
        else:
            return None
        for r in members:
            plan_legs[r].append((poi, meet))
            pos[r], free[r] = stop[r][:2], meet
    xy = np.empty((w.steps, n, 2))
    for r in range(n):
        x, y = w.start[r]
        for t in range(1, w.steps + 1):
            current = next(((p, m) for p, m in plan_legs[r] if m >= t), None)
            if current is not None:
                c = w.poi_xy[current[0]]
                if math.hypot(c[0] - x, c[1] - y) > 1.0:
                    x, y = _move(x, c[0], w.dmax, w.world_size), _move(y, c[1], w.dmax, w.world_size)
            xy[t - 1, r] = x, y
    return xy


def coalitions(w: World, poi: int):
    by_type = [itertools.combinations(np.flatnonzero(w.rover_types == k).tolist(), int(w.poi_need[poi, k]))
               for k in range(w.poi_need.shape[1])]
    for parts in itertools.product(*by_type):
        yield [r for part in parts for r in part]


def exhaustive_plan_search(w: World) -> float:
    """Best G (by the kernel) over every order of every subset of POIs and every coalition for each."""
    best = g_of(w, np.repeat(w.start[None], w.steps, axis=0))
    pois = [i for i in range(w.poi_xy.shape[0]) if w.poi_need[i].sum() > 0]
    for size in range(1, len(pois) + 1):
        for order in itertools.permutations(pois, size):
            for teams in itertools.product(*(list(coalitions(w, i)) for i in order)):
                xy = reference_trajectory(w, list(zip(order, teams, strict=True)))
                if xy is not None:
                    best = max(best, g_of(w, xy))
    return best


@pytest.mark.parametrize("seed", range(16))
def test_planner_reaches_the_best_plan_of_its_space_when_every_coalition_has_time(seed):
    # 2-4 rovers of 1-2 types, 1-3 POIs, enough steps to cross the world: small enough to enumerate every plan.
    rovers, pois, types = 2 + seed % 3, 1 + seed % 3, 1 + (seed // 3) % 2
    w = random_world(200 + seed, rovers=rovers, pois=pois, types=types, coupling=min(2, rovers), size=8.0,
                     steps=9 + seed % 4)
    best = exhaustive_plan_search(w)
    assert g_of(w, plan(w).xy) == pytest.approx(best, rel=1e-9, abs=1e-12)
    assert best <= relaxation_bound(w) + 1e-9


@pytest.mark.parametrize("seed", range(16))
def test_planner_never_beats_the_best_plan_of_its_space_on_short_horizons(seed):
    # Too few steps for some coalitions: partial values, where which rovers pass by which POI on the way matters
    # and the planner's fixed rule for filling a coalition can fall short of the best plan (seed 11: 0.86 of it).
    rovers, pois, types = 2 + seed % 3, 1 + seed % 3, 1 + (seed // 3) % 2
    w = random_world(100 + seed, rovers=rovers, pois=pois, types=types, coupling=min(2, rovers), size=10.0,
                     steps=4 + seed % 5)
    best = exhaustive_plan_search(w)
    assert g_of(w, plan(w).xy) <= best + 1e-9  # its plan is one of those enumerated
    assert best <= relaxation_bound(w) + 1e-9


# ---------------------------------------------------------------- scoring test worlds like a run's champion


def test_plan_score_is_mean_g_and_g_over_total_g_max():
    worlds = [random_world(s) for s in range(3)]
    g, norm = plan_score(worlds)
    gs = [planner_reward(w) for w in worlds]
    assert g == pytest.approx(np.mean(gs)) and norm == pytest.approx(sum(gs) / sum(map(max_global_reward, worlds)))


def test_the_command_plans_the_worlds_a_run_of_the_same_seed_scores():
    cfg = resolve_config(TINY, ["seed=3"])
    for k in range(2):
        run_worlds = Coevolution(cfg, 3 + k).test_worlds
        assert worlds_fingerprint(run_worlds) == worlds_fingerprint(seed_worlds(cfg, 3 + k)[2])
        assert seed_planner(cfg, 3 + k)[:2] == plan_score(run_worlds)


def test_the_command_prints_every_seed_and_the_mean(tmp_path, capsys):
    import yaml

    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    assert main([str(path), "--seeds", "3", "--set", "seed=3"]) == 0
    out = capsys.readouterr().out.splitlines()
    cfg = resolve_config(TINY, ["seed=3"])
    scores = [seed_planner(cfg, s) for s in (3, 4, 5)]
    assert out[1:3] == ["| seed | planner G | normalised G |", "| --- | --- | --- |"]
    assert out[3:6] == [f"| {seed} | {s.g:.3f} | {s.g_norm:.3f} |" for seed, s in zip((3, 4, 5), scores, strict=True)]
    assert out[6] == f"| mean | {np.mean([s.g for s in scores]):.3f} | {np.mean([s.g_norm for s in scores]):.3f} |"


@pytest.mark.parametrize("argv, message", [
    (["--seeds", "0"], "--seeds: expected a positive integer"),
    (["--set", "domain.nope=1"], "unknown key 'domain.nope'"),
    (["--set", "domain.types=7"], "types"),
    (["--restarts", "-1"], "--restarts: expected a non-negative integer"),
])
def test_the_command_answers_bad_input_with_one_line_and_status_2(tmp_path, capsys, argv, message):
    import yaml

    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    assert main([str(path), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and message in err


def test_run_planner_caches_per_seed_in_the_run_folder(tmp_path, monkeypatch):
    cfg = resolve_config(TINY)
    first = run_planner(tmp_path, cfg, [0, 1])
    data = json.loads((tmp_path / PLANNER_FILE).read_text())
    assert sorted(data["seeds"]) == ["0", "1"] and first[0] == seed_planner(cfg, 0)

    def refuse(*args, **kwargs):
        raise AssertionError("planned again")

    monkeypatch.setattr("domains.rover.plan_score", refuse)
    assert run_planner(tmp_path, cfg, [0, 1]) == first  # read back, not replanned
    with pytest.raises(AssertionError, match="planned again"):  # other worlds: the cached entry is not theirs
        run_planner(tmp_path, resolve_config(TINY, ["domain.steps=9"]), [0])


# ---------------------------------------------------------------- bad input


GOOD = dict(start=[(1.0, 1.0)], types=[0], poi_xy=[(2.0, 2.0)], poi_value=[1.0], poi_radius=[3.0],
            poi_need=[(1,)], world_size=10.0, steps=5, dmax=1.0)


@pytest.mark.parametrize("change, message", [
    (dict(start=[(1.0, 1.0, 1.0)]), "start: expected a 2-d with last axis 2 array"),
    (dict(start=[(11.0, 1.0)]), "start: rover starts must lie in the world"),
    (dict(types=[0, 0]), "types: length 2 differs from the 1 rovers"),
    (dict(types=[1]), "types: rover types must lie in 0..0"),
    (dict(poi_value=[1.0, 2.0]), "poi_value: length 2 differs from the 1 POIs"),
    (dict(poi_need=[(-1,)]), "poi_need: requirements must be non-negative"),
    (dict(world_size=0.0), "world_size: expected a positive number"),
    (dict(steps=0), "steps: expected an integer >= 1"),
    (dict(steps=2.5), "steps: expected an integer >= 1"),
    (dict(dmax=float("nan")), "dmax: expected a positive number"),
    (dict(restarts=-1), "restarts: expected an integer >= 0"),
    (dict(jitter=-0.1), "jitter: expected a number >= 0"),
])
def test_bad_input_is_one_clear_line(change, message):
    args = {**GOOD, **change}
    options = {k: args.pop(k) for k in ("restarts", "jitter") if k in args}
    with pytest.raises(InputError, match=re.escape(message)) as exc:
        plan_trajectories(*args.values(), **options)
    assert "\n" not in str(exc.value)


def test_plan_takes_a_world_and_plan_score_at_least_one():
    with pytest.raises(InputError, match="world: expected a domains.rover.world.World"):
        plan({"start": []})
    with pytest.raises(InputError, match="worlds: expected at least one world"):
        plan_score([])
