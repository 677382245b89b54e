"""Unit tests of the numba rover kernels: hand-computed cases, jitted vs .py_func, vs a plain reference."""

from __future__ import annotations

import numpy as np
import pytest

from domains.rover import (
    InputError,
    RoverDomain,
    difference_reward,
    dpp_reward,
    global_reward,
    rollout,
    rollout_arguments,
    sense,
    stepping_stone_reward,
)
from domains.rover import rewards as rover
from domains.rover.teams import team_difference_rewards, team_stepping_stone_rewards
from domains.rover.world import World, WorldSpec, assign_types, resolve_type_distribution, sample_world
from tests import reference as ref
from tests.reference import genome_length


def one_poi(value=4.0, radius=3.0, need=(1,), at=(0.0, 0.0)):
    return (np.array([at]), np.array([value]), np.array([radius]), np.array([need], dtype=np.int64))


def states(*rows):
    """A trajectory from per-state lists of (x, y) positions."""
    return np.array(rows, dtype=float)


# ---------------------------------------------------------------- G, hand-computed


def test_coupling_one_single_observer():
    xy = states([(2.0, 0.0)])
    assert global_reward(xy, [0], *one_poi(4.0, 3.0, (1,))) == pytest.approx(2.0)


def test_coupling_two_uses_the_two_closest():
    poi = one_poi(5.0, 4.0, (2,))
    assert global_reward(states([(2.0, 0.0), (0.0, 3.0)]), [0, 0], *poi) == pytest.approx(5.0 / 2.5)
    # A third, closer rover (clamped to distance 1) displaces the farthest.
    three = states([(2.0, 0.0), (0.0, 3.0), (0.3, 0.4)])
    assert global_reward(three, [0, 0, 0], *poi) == pytest.approx(5.0 / 1.5)
    # One observer is not enough.
    assert global_reward(states([(2.0, 0.0), (9.0, 9.0)]), [0, 0], *poi) == 0.0


def test_coupling_three_across_three_types():
    poi = one_poi(6.0, 4.0, (1, 1, 1))
    xy = states([(1.0, 0.0), (0.0, 2.0), (-3.0, 0.0)])
    assert global_reward(xy, [0, 1, 2], *poi) == pytest.approx(6.0 * 3 / 6.0)
    # The same rovers with a repeated type leave type 2 unmet.
    assert global_reward(xy, [0, 1, 1], *poi) == 0.0


def test_need_for_an_absent_type_gives_zero():
    poi = one_poi(5.0, 4.0, (0, 2))
    xy = states([(1.0, 0.0), (0.0, 1.0), (1.0, 1.0)])
    assert global_reward(xy, [0, 0, 1], *poi) == 0.0
    assert global_reward(xy, [0, 1, 1], *poi) == pytest.approx(5.0 / ((1.0 + np.sqrt(2.0)) / 2))


def test_observer_exactly_at_radius_counts_and_beyond_does_not():
    poi = one_poi(3.0, 3.0, (1,))
    assert global_reward(states([(3.0, 0.0)]), [0], *poi) == pytest.approx(1.0)
    assert global_reward(states([(3.0 + 1e-9, 0.0)]), [0], *poi) == 0.0


def test_the_radius_shortcuts_change_no_value_at_the_boundary():
    # The value table skips the square root of a rover beyond the radius and the observer sort of a state
    # with too few rovers in range. Rovers within a few ulp of the radius, and radii below the clamp of 1,
    # must give the very table the full computation gives (every distance, every state sorted). D and D++
    # are checked against the plain reference where no rover is within rounding of the radius (the
    # reference takes math.hypot, which may put such a rover on the other side).
    rng = np.random.default_rng(3)
    poi_xy, poi_value = np.array([[5.0, 5.0]]), np.array([3.0])
    need = np.array([[1, 1]], dtype=np.int64)
    types = np.array([0, 0, 1, 1])
    for radius in (3.0, 2.7, 0.6, 1.0):
        world = (poi_xy, poi_value, np.array([radius]), need)
        for case in range(40):
            angles = rng.uniform(0, 2 * np.pi, (3, 4))
            near = [-1e-9, -1e-15, -2.2e-16, 0.0, 2.2e-16, 1e-15, 1e-9, 0.5]  # within rounding of the radius
            clear = [-1e-6, 1e-6, -0.4, 0.5]
            jitter = rng.choice(near if case % 2 else clear, angles.shape)
            xy = np.stack([np.cos(angles), np.sin(angles)], axis=-1) * (radius * (1.0 + jitter))[..., None] + 5.0
            dx, dy = xy[..., 0] - 5.0, xy[..., 1] - 5.0
            full = np.maximum(np.sqrt(dx * dx + dy * dy), 1.0)  # (S, N) every rover's clamped distance
            observers = np.empty((2, 1))
            want = [rover._poi_step_value.py_func(full[t], types, 0, poi_value, world[2], need, -1, -1.0,
                                                  rover._NO_PARTNERS, observers) for t in range(3)]
            assert np.array_equal(rover.poi_value_table(xy, types, *world)[0], want)
            if case % 2:
                continue
            for agent in range(4):
                assert difference_reward(xy, types, *world, agent) == pytest.approx(
                    ref.difference_reward(xy, types, *world, agent), abs=1e-8)
                assert dpp_reward(xy, types, *world, agent, [1]) == pytest.approx(
                    ref.dpp_reward(xy, types, *world, agent, [1]), abs=1e-8)


def test_distances_below_one_clamp_to_one():
    poi = one_poi(4.0, 2.0, (1,))
    assert global_reward(states([(0.5, 0.0)]), [0], *poi) == pytest.approx(4.0)
    assert global_reward(states([(0.0, 0.0)]), [0], *poi) == pytest.approx(4.0)


def test_g_takes_the_best_state_of_each_poi():
    poi = one_poi(4.0, 5.0, (1,))
    xy = states([(4.0, 0.0)], [(2.0, 0.0)], [(9.0, 0.0)])
    assert global_reward(xy, [0], *poi) == pytest.approx(2.0)


def test_zero_need_row_pays_nothing():
    assert global_reward(states([(1.0, 0.0)]), [0], *one_poi(4.0, 5.0, (0,))) == 0.0


# ---------------------------------------------------------------- D and D++, hand-computed


def test_difference_of_an_agent_no_poi_needs_is_zero():
    poi = one_poi(5.0, 4.0, (2, 0))
    xy = states([(1.0, 0.0), (0.0, 1.0), (0.5, 0.5)])
    types = [0, 0, 1]
    assert global_reward(xy, types, *poi) > 0
    assert difference_reward(xy, types, *poi, 2) == 0.0
    assert difference_reward(xy, types, *poi, 0) == pytest.approx(5.0)


def test_difference_removes_the_agent_from_every_state():
    # The POI is met only in state 0; in the last state the agent has left. A kernel that looked only at
    # the final state would give D = 0.
    poi = one_poi(4.0, 3.0, (2,))
    xy = states([(1.0, 0.0), (0.0, 1.0)], [(9.0, 9.0), (0.0, 1.0)])
    assert global_reward(xy, [0, 0], *poi) == pytest.approx(4.0)
    assert difference_reward(xy, [0, 0], *poi, 0) == pytest.approx(4.0)


def test_dpp_places_partners_at_the_agent_in_every_state():
    poi = one_poi(4.0, 3.0, (2,))
    # Alone near the POI in state 0 only (distance 2), far in the final state.
    xy = states([(2.0, 0.0)], [(9.0, 9.0)])
    assert dpp_reward(xy, [0], *poi, 0, [0]) == pytest.approx(4.0 / 2.0)
    # Two partners: the gain is the same, divided by n = 2.
    assert dpp_reward(xy, [0], *poi, 0, [0, 0]) == pytest.approx(4.0 / 2.0 / 2)
    assert dpp_reward(xy, [0], *poi, 0, []) == 0.0


def test_partner_of_the_wrong_type_adds_nothing():
    poi = one_poi(6.0, 4.0, (1, 1))
    xy = states([(2.0, 0.0)])
    assert dpp_reward(xy, [0], *poi, 0, [0]) == 0.0
    assert dpp_reward(xy, [0], *poi, 0, [1]) == pytest.approx(6.0 / 2.0)


def test_algorithm1_prefers_informative_difference_and_finds_prefixes():
    poi = one_poi(6.0, 4.0, (2, 1))
    # Agent 0 (type 0) alone: D = 0; a draw [1, 0] fills the POI only with both partners.
    xy = states([(2.0, 0.0)])
    r, n = stepping_stone_reward(xy, [0], *poi, 0, [1, 0])
    assert (r, n) == (pytest.approx(6.0 / 2.0 / 2), 2)
    # The draw [0, 0] never supplies type 1: D is returned.
    assert stepping_stone_reward(xy, [0], *poi, 0, [0, 0]) == (0.0, 0)
    # With a real type-1 partner present, one type-0 partner suffices: the prefix of length 1 wins.
    xy2 = states([(2.0, 0.0), (0.0, 2.0)])
    r, n = stepping_stone_reward(xy2, [0, 1], *poi, 0, [0, 1])
    assert n == 1 and r == pytest.approx(6.0 / 2.0)
    # When the team already meets the POI, D is informative and beats D++.
    xy3 = states([(2.0, 0.0), (0.0, 2.0), (1.0, 0.0)])
    r, n = stepping_stone_reward(xy3, [0, 1, 0], *poi, 0, [0, 0])
    assert n == 0 and r == pytest.approx(difference_reward(xy3, [0, 1, 0], *poi, 0))


# ---------------------------------------------------------------- random worlds: jit vs py_func vs reference


def random_case(seed, n_rovers=6, n_pois=5, n_types=2, coupling=3, steps=4, size=8.0):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, size, size=(steps, n_rovers, 2))
    types = rng.integers(0, n_types, size=n_rovers)
    poi_xy = rng.uniform(0, size, size=(n_pois, 2))
    value = rng.uniform(1, 5, size=n_pois)
    radius = rng.uniform(2, 5, size=n_pois)
    need = rng.multinomial(coupling, np.full(n_types, 1 / n_types), size=n_pois)
    return rng, xy, types, poi_xy, value, radius, need


CASES = [dict(seed=s, n_types=k, coupling=m) for s in range(6) for k, m in ((1, 1), (1, 3), (2, 2), (3, 3))]


@pytest.mark.parametrize("case", CASES)
def test_kernels_match_reference_and_py_func(case):
    rng, xy, types, poi_xy, value, radius, need = random_case(**case)
    args = (xy, types, poi_xy, value, radius, need)
    targs = rover.validate_reward_inputs(*args)
    g = global_reward(*args)
    assert g == pytest.approx(ref.global_reward(*args), rel=1e-12, abs=1e-12)
    assert g == pytest.approx(global_reward.py_func(*targs), rel=1e-12, abs=1e-12)
    team_d = team_difference_rewards(*args)
    draws = rng.integers(0, case["n_types"], size=(len(types), max(case["coupling"] - 1, 0)))
    team_r, team_n = team_stepping_stone_rewards(*args, draws)
    for agent in range(len(types)):
        d = difference_reward(*args, agent)
        assert d == pytest.approx(ref.difference_reward(*args, agent), rel=1e-12, abs=1e-12)
        assert d == pytest.approx(difference_reward.py_func(*targs, agent), rel=1e-12, abs=1e-12)
        assert team_d[agent] == pytest.approx(d, rel=1e-12, abs=1e-12)
        partners = rng.integers(0, case["n_types"], size=rng.integers(0, 4))
        p = dpp_reward(*args, agent, partners)
        assert p == pytest.approx(ref.dpp_reward(*args, agent, partners), rel=1e-12, abs=1e-12)
        assert p == pytest.approx(dpp_reward.py_func(*targs, agent, partners), rel=1e-12, abs=1e-12)
        r, n = stepping_stone_reward(*args, agent, draws[agent])
        r_ref, n_ref = ref.algorithm1(*args, agent, draws[agent])
        assert n == n_ref and r == pytest.approx(r_ref, rel=1e-12, abs=1e-12)
        assert (team_r[agent], team_n[agent]) == (pytest.approx(r), n)
        assert stepping_stone_reward.py_func(*targs, agent, draws[agent]) == (pytest.approx(r), n)


@pytest.mark.parametrize("seed", range(4))
def test_rewards_are_positive_somewhere(seed):
    # Guard against a comparison that passes because everything is 0: dense worlds must pay.
    _, xy, types, poi_xy, value, radius, need = random_case(seed, n_rovers=8, n_types=1, coupling=2, size=5.0)
    assert global_reward(xy, types, poi_xy, value, radius, need) > 0


@pytest.mark.parametrize("seed", range(8))
def test_properties_monotone_and_nonnegative(seed):
    rng, xy, types, poi_xy, value, radius, need = random_case(seed, n_types=2, coupling=2)
    args = (types, poi_xy, value, radius, need)
    g = global_reward(xy, *args)
    # Adding a rover never lowers G.
    extra = np.concatenate([xy, rng.uniform(0, 8, size=(xy.shape[0], 1, 2))], axis=1)
    assert global_reward(extra, np.append(types, rng.integers(0, 2)), *args[1:]) >= g - 1e-12
    for agent in range(len(types)):
        assert difference_reward(xy, *args, agent) >= 0.0
        assert dpp_reward(xy, *args, agent, rng.integers(0, 2, size=2)) >= 0.0


def test_dpp_with_the_right_partner_fills_a_missing_observer():
    poi = one_poi(5.0, 4.0, (1, 1, 1))
    xy = states([(1.0, 0.0), (0.0, 2.0)])  # types 0 and 1 present; type 2 missing
    types = [0, 1]
    assert global_reward(xy, types, *poi) == 0.0
    filled = 5.0 * 3 / (1.0 + 2.0 + 1.0)
    assert dpp_reward(xy, types, *poi, 0, [2]) == pytest.approx(filled)
    assert dpp_reward(xy, types, *poi, 1, [2]) == pytest.approx(5.0 * 3 / (1.0 + 2.0 + 2.0))
    assert dpp_reward(xy, types, *poi, 0, [0]) == 0.0


# ---------------------------------------------------------------- sensor


def test_sensor_quadrant_boundaries():
    pos = np.zeros((1, 2))
    # Objects on the axes and diagonals: +x -> q0, +y -> q1, -x -> q2, -y -> q3.
    cases = {(2.0, 0.0): 0, (0.0, 2.0): 1, (-2.0, 0.0): 2, (0.0, -2.0): 3,
             (1.0, 1.0): 0, (-1.0, 1.0): 1, (-1.0, -1.0): 2, (1.0, -1.0): 3, (0.0, 0.0): 0}
    for (x, y), q in cases.items():
        s = sense(pos, [0], np.array([[x, y]]), np.array([2.0]), 1)[0]
        expected = np.zeros(8)
        expected[q] = 2.0 / max(np.hypot(x, y), 1.0)
        np.testing.assert_allclose(s, expected, err_msg=f"object at {(x, y)}")
        assert ref.quadrant(x, y) == q


def test_sensor_means_types_and_empty_quadrants():
    pos = np.array([[5.0, 5.0], [7.0, 5.0], [9.0, 5.0], [5.0, 8.0]])
    types = [0, 1, 1, 0]
    poi_xy = np.array([[8.0, 6.0], [6.0, 9.0]])
    value = np.array([3.0, 4.0])
    s = sense(pos, types, poi_xy, value, 2)
    # Rover 0: POI 0 in q0, POI 1 in q0 too (dx=1, dy=4).
    assert s[0, 0] == pytest.approx((3 / np.hypot(3, 1) + 4 / np.hypot(1, 4)) / 2)
    assert s[0, 1:4].tolist() == [0.0, 0.0, 0.0]
    # Type-1 rovers seen by rover 0 in q0 at distances 2 and 4: mean of 1/2 and 1/4.
    assert s[0, 4 + 4 * 1 + 0] == pytest.approx((0.5 + 0.25) / 2)
    # The type-0 rover at (5, 8) is straight up: q1; rover 0 never sees itself.
    assert s[0, 4 + 0 + 1] == pytest.approx(1 / 3)
    assert s[0, 4 + 0 + 0] == 0.0
    np.testing.assert_allclose(s, ref.sense(pos, types, poi_xy, value, 2))
    rows, scratch = np.empty_like(s), np.empty_like(s)
    sense.py_func(pos, np.array(types), poi_xy, value, np.zeros(len(value)), np.zeros((len(value), 2), np.int64),
                  rows, scratch)
    np.testing.assert_allclose(s, rows)


@pytest.mark.parametrize("seed", range(5))
def test_sensor_matches_reference_on_random_worlds(seed):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 30, size=(7, 2))
    types = rng.integers(0, 3, size=7)
    poi_xy = rng.uniform(0, 30, size=(9, 2))
    value = rng.uniform(1, 5, size=9)
    np.testing.assert_allclose(sense(pos, types, poi_xy, value, 3), ref.sense(pos, types, poi_xy, value, 3))


# ---------------------------------------------------------------- rollout


def test_rollout_matches_reference_and_stays_in_the_world():
    rng = np.random.default_rng(3)
    n, k, h, steps = 4, 2, 5, 12
    genomes = rng.normal(scale=2.0, size=(n, genome_length(k, h)))
    start = rng.uniform(0, 10, size=(n, 2))
    types = np.array([0, 1, 0, 1])
    poi_xy = rng.uniform(0, 10, size=(3, 2))
    value = rng.uniform(1, 5, size=3)
    world = World(types, start, poi_xy, value, np.full(3, 2.0), np.ones((3, k), dtype=np.int64), world_size=10.0,
                  steps=steps, dmax=1.0)
    xy = rollout(genomes, h, world)
    assert xy.shape == (steps, n, 2)
    np.testing.assert_allclose(xy, ref.rollout(genomes, h, start, types, poi_xy, value, k, steps, 1.0, 10.0),
                               rtol=1e-10, atol=1e-10)
    genomes_, layout, sensor, kw, fast, remaining = rollout_arguments(genomes, h, world)
    np.testing.assert_allclose(xy, rollout.py_func(genomes_, layout, sensor, kw, fast, remaining))
    np.testing.assert_array_equal(xy, rollout(genomes, h, world.kernel_world()))
    assert xy.min() >= 0.0 and xy.max() <= 10.0
    steps_taken = np.diff(np.concatenate([start[None], xy]), axis=0)
    assert np.abs(steps_taken).max() <= 1.0 + 1e-12


# ---------------------------------------------------------------- world sampling


def test_world_sampling_is_deterministic_and_well_formed():
    spec = WorldSpec(n_rovers=10, n_pois=18, n_types=3, coupling=3)

    def draw(seed):
        rng = np.random.default_rng(seed)
        types = assign_types(spec, rng)
        return sample_world(spec, types, resolve_type_distribution(spec, rng), rng)

    a, b, c = draw(7), draw(7), draw(8)
    for name in ("rover_types", "start", "poi_xy", "poi_value", "poi_radius", "poi_need"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.poi_xy, c.poi_xy)
    assert a.poi_need.shape == (18, 3) and np.all(a.poi_need.sum(axis=1) == 3)
    assert np.all((a.poi_radius >= 2) & (a.poi_radius <= 5))
    assert np.all((a.poi_value >= 1) & (a.poi_value <= 5))
    assert a.rover_types.tolist() == [0, 1, 2, 0, 1, 2, 0, 1, 2, 0]


def test_uniform_type_assignment_and_center_start():
    spec = WorldSpec(n_rovers=200, n_types=4, coupling=2, type_assignment="uniform", rover_start="center",
                     start_radius=3.0)
    rng = np.random.default_rng(1)
    types = assign_types(spec, rng)
    assert set(types.tolist()) == {0, 1, 2, 3}
    w = sample_world(spec, types, resolve_type_distribution(spec, rng), rng)
    assert np.all(np.hypot(*(w.start - 15.0).T) <= 3.0 + 1e-12)


def test_homogeneous_requirements_are_the_coupling():
    spec = WorldSpec(n_types=1, coupling=3)
    rng = np.random.default_rng(0)
    w = sample_world(spec, assign_types(spec, rng), resolve_type_distribution(spec, rng), rng)
    assert np.all(w.poi_need == 3)


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("mutate", "word"),
    [
        (lambda a: a.update(types=np.zeros(5, dtype=np.int64)), "types"),
        (lambda a: a.update(poi_value=np.ones(2)), "poi_value"),
        (lambda a: a.update(poi_radius=-np.ones(3)), "poi_radius"),
        (lambda a: a.update(xy=np.full((2, 4, 2), np.nan)), "xy"),
        (lambda a: a.update(xy=np.zeros((2, 4))), "xy"),
        (lambda a: a.update(poi_need=np.ones((3, 1), dtype=np.int64)), "types"),
        (lambda a: a.update(poi_need=np.ones((2, 2), dtype=np.int64)), "poi_need"),
    ],
)
def test_bad_arrays_name_the_argument(mutate, word):
    args = dict(xy=np.zeros((2, 4, 2)), types=np.array([0, 1, 0, 1]), poi_xy=np.zeros((3, 2)),
                poi_value=np.ones(3), poi_radius=np.full(3, 2.0), poi_need=np.ones((3, 2), dtype=np.int64))
    mutate(args)
    with pytest.raises(InputError, match=word):
        global_reward(**args)


def test_bad_agent_and_partners():
    args = (np.zeros((1, 2, 2)), [0, 1], np.zeros((1, 2)), [1.0], [2.0], [[1, 1]])
    with pytest.raises(InputError, match="agent"):
        difference_reward(*args, 2)
    with pytest.raises(InputError, match="partner_types"):
        dpp_reward(*args, 0, [2])
    with pytest.raises(InputError, match="pos"):
        sense(np.zeros((2, 3)), [0, 0], np.zeros((1, 2)), [1.0], 1)


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        (dict(coupling=11, n_rovers=10), "coupling"),
        (dict(n_types=0), "n_types"),
        (dict(type_distribution=[0.5, 0.6, -0.1]), "type_distribution"),
        (dict(type_distribution=[0.5, 0.5]), "type_distribution"),
        (dict(poi_radius=(5.0, 2.0)), "poi_radius"),
        (dict(type_assignment="random"), "type_assignment"),
    ],
)
def test_bad_world_spec(kwargs, word):
    with pytest.raises(InputError, match=word):
        WorldSpec(**kwargs)


def test_unsatisfiable_coupling_for_the_team():
    from domains.rover.world import check_satisfiable

    with pytest.raises(InputError, match="coupling"):
        check_satisfiable(np.array([0, 0, 1]), np.array([0.0, 0.5, 0.5]), 2)
    check_satisfiable(np.array([0, 1, 1]), np.array([0.0, 0.5, 0.5]), 2)


# ---------------------------------------------------------------- many teams in one call


@pytest.mark.parametrize("n_teams", [1, 7, 9])
def test_a_block_of_teams_scores_as_the_teams_one_by_one(n_teams):
    """play_teams (the generation's hot loop) gives, bit for bit, what rollout and the reward wrappers give
    each team on its own: G, D and Algorithm 1 with each rover's partner draw."""
    from domains.rover.teams import (
        MODE_DIFFERENCE,
        MODE_GLOBAL,
        MODE_STEPPING_STONE,
        RewardRule,
        new_outcomes,
    )

    spec = WorldSpec(n_rovers=6, n_pois=5, n_types=2, coupling=2, steps=15, world_size=12.0)
    rng = np.random.default_rng(11)
    types = assign_types(spec, rng)
    world = sample_world(spec, types, resolve_type_distribution(spec, rng), rng)
    genomes = rng.normal(scale=1.5, size=(n_teams, spec.n_rovers, genome_length(spec.n_types, 6)))
    partners = rng.integers(0, spec.n_types, size=(n_teams, spec.n_rovers, 1))
    args = world.reward_args()
    for mode in (MODE_GLOBAL, MODE_DIFFERENCE, MODE_STEPPING_STONE):
        team_partners = partners if mode == MODE_STEPPING_STONE else partners[:, :, :0]
        out = new_outcomes(n_teams, spec.n_rovers, 1, team_partners.shape[2])
        RoverDomain(spec, 6).play(world, genomes, RewardRule(mode, 0, False, False),
                                  np.ascontiguousarray(team_partners[:, :, None, :]), out)
        rewards, g, n_success = out.rewards, out.g, out.paid
        for t in range(n_teams):
            xy = rollout(genomes[t], 6, world)
            assert g[t] == global_reward(xy, *args)
            if mode == MODE_GLOBAL:
                expected, successes = np.full(spec.n_rovers, g[t]), np.zeros(spec.n_rovers)
            elif mode == MODE_DIFFERENCE:
                expected, successes = team_difference_rewards(xy, *args), np.zeros(spec.n_rovers)
            else:
                expected, successes = team_stepping_stone_rewards(xy, *args, partners[t])
            np.testing.assert_array_equal(rewards[t], expected)
            np.testing.assert_array_equal(n_success[t], successes)
    assert np.any(g > 0), "a world where some team scores, so the comparison is not of zeros"


def test_read_only_arrays_give_the_same_numbers():
    """Ray's object store hands out read-only arrays; numba types them apart from writable ones, and the
    sensor kernels take writable arrays: the wrappers and World.kernel_world copy them."""
    import dataclasses

    spec = WorldSpec(n_rovers=5, n_pois=4, n_types=2, coupling=2, steps=6)
    rng = np.random.default_rng(8)
    types = assign_types(spec, rng)
    world = sample_world(spec, types, resolve_type_distribution(spec, rng), rng)
    frozen = {f.name: getattr(world, f.name).copy() for f in dataclasses.fields(world)
              if isinstance(getattr(world, f.name), np.ndarray)}
    for a in frozen.values():
        a.flags.writeable = False
    locked = dataclasses.replace(world, **frozen)
    genomes = rng.normal(size=(5, genome_length(2, 4)))
    domain = RoverDomain(spec, 4)
    np.testing.assert_array_equal(domain.rollout(genomes, locked), domain.rollout(genomes, world))
    assert domain.score(genomes, [locked]) == domain.score(genomes, [world])
    pos = world.start.copy()
    pos.flags.writeable = False
    np.testing.assert_array_equal(sense(pos, frozen["rover_types"], frozen["poi_xy"], frozen["poi_value"], 2),
                                  sense(world.start, types, world.poi_xy, world.poi_value, 2))
