"""Algorithm 1 as a fitness shaper, with selectors injected from cfselectors."""

from __future__ import annotations

import numpy as np
import pytest

from cceea.shaping import algorithm1, partner_feedback, shape_team
from cfselectors import make_selector
from domains.rover import difference_reward, global_reward
from domains.world import World
from tests import reference as ref


def world(types, poi_xy, value, radius, need):
    n = len(types)
    return World(np.array(types), np.zeros((n, 2)), np.array(poi_xy, float), np.array(value, float),
                 np.array(radius, float), np.array(need, dtype=np.int64))


# A POI at the origin needing one rover of each of the types 0 and 1; rover 0 (type 0) sits beside it,
# rover 1 (type 1) is far away. K = 2, coupling 2.
LONELY = world([0, 1], [[0.0, 0.0]], [6.0], [3.0], [[1, 1]])
LONELY_XY = np.array([[[2.0, 0.0], [20.0, 20.0]]])


def test_returns_d_when_d_is_informative():
    w = world([0, 1], [[0.0, 0.0]], [6.0], [3.0], [[1, 1]])
    xy = np.array([[[2.0, 0.0], [0.0, 1.0]]])  # both types present: the POI pays, D is informative
    sel = make_selector("dmcs", w.rover_types, 2, alpha=[1.0, 50.0])
    rng = np.random.default_rng(0)
    reward, succ, tried = algorithm1(xy, w, 0, 2, sel, rng)
    assert reward == pytest.approx(difference_reward(xy, *w.reward_args(), 0)) and reward > 0
    assert succ.sum() == 0 and tried.sum() == 1


def test_stepping_stone_when_a_partner_of_the_missing_type_fills_the_poi():
    sel = make_selector("dmcs", LONELY.rover_types, 2, alpha=[1e-3, 1e3], estimate="mean")
    reward, succ, tried = algorithm1(LONELY_XY, LONELY, 0, 2, sel, np.random.default_rng(0))
    assert global_reward(LONELY_XY, *LONELY.reward_args()) == 0.0
    assert reward == pytest.approx(6.0 / 2.0)
    assert succ.tolist() == [0, 1] and tried.tolist() == [0, 1]


def test_standard_finds_no_stepping_stone_where_dmcs_does():
    rng = np.random.default_rng(1)
    standard = make_selector("standard", LONELY.rover_types, 2)
    r_std, succ_std, tried_std = algorithm1(LONELY_XY, LONELY, 0, 2, standard, rng)
    assert r_std == 0.0 and succ_std.sum() == 0 and tried_std.tolist() == [1, 0]
    dmcs = make_selector("dmcs", LONELY.rover_types, 2, alpha=[0.01, 100.0])
    hits = [algorithm1(LONELY_XY, LONELY, 0, 2, dmcs, rng)[0] > 0 for _ in range(200)]
    assert np.mean(hits) > 0.95


def test_returns_d_when_no_partner_helps():
    w = world([0, 1], [[0.0, 0.0]], [6.0], [3.0], [[0, 2]])  # needs two type-1 rovers
    xy = np.array([[[2.0, 0.0], [20.0, 20.0]]])
    sel = make_selector("standard", w.rover_types, 2)
    reward, succ, tried = algorithm1(xy, w, 0, 2, sel, np.random.default_rng(0))
    assert reward == 0.0 and succ.sum() == 0 and tried.sum() == 1


def test_team_shaper_matches_reference_and_single_rover_path():
    rng = np.random.default_rng(5)
    n, k, m = 7, 3, 3
    types = rng.integers(0, k, size=n)
    w = world(types, rng.uniform(0, 8, (6, 2)), rng.uniform(1, 5, 6), rng.uniform(2, 5, 6),
              rng.multinomial(m, np.full(k, 1 / k), size=6))
    xy = rng.uniform(0, 8, size=(5, n, 2))
    sel = make_selector("uniform", types, k)
    team = shape_team(xy, w, "dpp", m, sel, np.random.default_rng(11))
    # The team path draws all rovers' partners at once; replay that draw through the reference.
    partners = sel.sample_team(m - 1, np.random.default_rng(11))

    class Replay:  # proposes for rover i exactly the partners the team path drew for it
        def sample(self, rover, n, rng):
            return partners[rover][:n]

    stones = 0
    for i in range(n):
        r_ref, n_ref = ref.algorithm1(xy, *w.reward_args(), i, partners[i])
        assert team.rewards[i] == pytest.approx(r_ref, abs=1e-12)
        assert team.successes[i].sum() == n_ref and team.trials[i].sum() == m - 1
        # The single-rover path gives the same reward and feedback for the same draw.
        r_one, succ_one, tried_one = algorithm1(xy, w, i, m, Replay(), None)
        assert r_one == team.rewards[i]
        assert succ_one.tolist() == team.successes[i].tolist() and tried_one.tolist() == team.trials[i].tolist()
        stones += n_ref > 0
    # This world is built so that some rovers earn stepping stones and the feedback counts exactly them.
    assert stones > 0
    assert stones == np.count_nonzero(team.successes.sum(axis=1))
    assert team.g == pytest.approx(global_reward(xy, *w.reward_args()))
    for shaping, expect in (("global", [team.g] * n),
                            ("difference", [difference_reward(xy, *w.reward_args(), i) for i in range(n)])):
        np.testing.assert_allclose(shape_team(xy, w, shaping, m).rewards, expect)


def test_partner_feedback_counts_prefixes():
    partners = np.array([[2, 0, 2], [1, 1, 0]])
    succ, tried = partner_feedback(partners, np.array([2, 0]), 3)
    assert tried.tolist() == [[1, 0, 2], [1, 2, 0]]
    assert succ.tolist() == [[1, 0, 1], [0, 0, 0]]


def test_bad_shaping_name():
    with pytest.raises(ValueError, match="shaping"):
        shape_team(LONELY_XY, LONELY, "dpp+", 2)
