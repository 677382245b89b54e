"""Algorithm 1 as a fitness shaper, with selectors injected from cfselectors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cceea.loop.evaluation import GenerationContext, evaluate_chunk, team_rng
from cceea.loop.team_fitness import algorithm1, shape_team
from cfselectors import SELECTORS, PartnerDraws, make_selector
from domains.rover import RoverDomain, difference_reward, global_reward, rollout
from domains.rover.shapers import SHAPERS, RewardOptions, Shaper
from domains.rover.teams import MODE_DIFFERENCE, best_stepping_stone_rewards
from domains.rover.world import World, WorldSpec, assign_types, resolve_type_distribution, sample_world
from tests import reference as ref
from tests.reference import genome_length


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
    stones = 0
    for i in range(n):
        r_ref, n_ref = ref.algorithm1(xy, *w.reward_args(), i, partners[i])
        assert team.rewards[i] == pytest.approx(r_ref, abs=1e-12)
        assert team.successes[i].sum() == n_ref and team.trials[i].sum() == m - 1
        # The single-rover path is the team path's row i: the same draw, reward and feedback.
        r_one, succ_one, tried_one = algorithm1(xy, w, i, m, sel, np.random.default_rng(11))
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


def test_feedback_counts_prefixes():
    draws = PartnerDraws(np.array([[[2, 0, 2], [1, 1, 0]]]), np.array([[[True, True, False], [False] * 3]]))
    succ, tried = draws.counts(3)
    assert tried.tolist() == [[1, 0, 2], [1, 2, 0]]
    assert succ.tolist() == [[1, 0, 1], [0, 0, 0]]


def test_bad_shaping_name():
    with pytest.raises(ValueError, match="shaping"):
        shape_team(LONELY_XY, LONELY, "dpp+", 2)


# ------------------------------------------------------------------ one way to a shaped reward

CROWDED = WorldSpec(n_rovers=6, n_pois=8, n_types=3, coupling=3, steps=8, world_size=10.0)
OPTIONS = [dict(samples=k, credit=c, stepping_stones=g) for k in (1, 3) for c in ("prefix", "marginal")
           for g in ("always", "while_g_zero")]


def crowded_teams(n_teams: int = 6, seed: int = 3):
    rng = np.random.default_rng(seed)
    types = assign_types(CROWDED, rng)
    q = resolve_type_distribution(CROWDED, rng)
    world = sample_world(CROWDED, types, q, rng)
    genomes = rng.normal(0.0, 2.0, (n_teams, CROWDED.n_rovers, genome_length(CROWDED.n_types, 4)))
    return world, q, genomes


@pytest.mark.parametrize("shaping", sorted(SHAPERS))
@pytest.mark.parametrize("selector", sorted(SELECTORS))
def test_shape_team_gives_the_evaluation_maps_rewards_and_feedback(selector, shaping):
    """For every registered selector, shaper and Algorithm 1 option: the same team with the same generator
    gets the same rewards, feedback and draws from shape_team as from the training map."""
    world, q, genomes = crowded_teams()
    ids = np.arange(genomes.shape[0])
    paid = 0
    for opts in OPTIONS:
        sel = make_selector(selector, world.rover_types, CROWDED.n_types, type_distribution=q)
        sel.begin_generation(world.poi_need)
        ctx = GenerationContext(seed=5, generation=2, domain=RoverDomain(CROWDED, 4), world=world,
                                options=RewardOptions(shaping, **opts), proposer=sel.snapshot(), record_draws=True)
        chunk = evaluate_chunk((ctx, ids, genomes))
        successes, trials, drawn = 0, 0, []
        for j in ids:
            xy = rollout(genomes[j], 4, world)
            team = shape_team(xy, world, shaping, CROWDED.coupling, sel, team_rng(5, 2, int(j)), **opts)
            np.testing.assert_array_equal(team.rewards, chunk.rewards[j])
            assert team.g == chunk.g[j]
            successes, trials = successes + team.successes, trials + team.trials
            drawn.append(team.draws)
            paid += int(np.count_nonzero(team.paid))
        np.testing.assert_array_equal(successes, chunk.successes)
        np.testing.assert_array_equal(trials, chunk.trials)
        both = PartnerDraws.concatenate(drawn)
        np.testing.assert_array_equal(both.partners, chunk.draws.partners)
        np.testing.assert_array_equal(both.credited, chunk.draws.credited)
    if shaping == "dpp" and selector != "standard":
        assert paid > 0, "the world pays stepping stones, so the comparison is not of D alone"


def test_a_shapers_own_mode_is_never_replaced_by_algorithm1(monkeypatch):
    """A shaper that draws partners but scores them by its own mode keeps that mode under every option."""
    monkeypatch.setitem(SHAPERS, "toy", Shaper("toy", MODE_DIFFERENCE, "toy", True, "D, with partners drawn"))
    world, q, genomes = crowded_teams()
    ids = np.arange(genomes.shape[0])
    for selector in ("uniform", "best", "dmcs"):
        for opts in OPTIONS:
            sel = make_selector(selector, world.rover_types, CROWDED.n_types, type_distribution=q)
            ctx = GenerationContext(seed=5, generation=2, domain=RoverDomain(CROWDED, 4), world=world,
                                    options=RewardOptions("toy", **opts), proposer=sel.snapshot())
            chunk = evaluate_chunk((ctx, ids, genomes))
            for j in ids:
                xy = rollout(genomes[j], 4, world)
                d = [difference_reward(xy, *world.reward_args(), r) for r in range(CROWDED.n_rovers)]
                np.testing.assert_allclose(chunk.rewards[j], d, rtol=0, atol=1e-12)
                team = shape_team(xy, world, "toy", 3, sel, team_rng(5, 2, int(j)), **opts)
                np.testing.assert_array_equal(team.rewards, chunk.rewards[j])
            assert chunk.successes.sum() == 0 and chunk.stepping_stones == 0


def test_best_in_shape_team_is_the_exhaustive_search():
    world, q, genomes = crowded_teams()
    sel = make_selector("best", world.rover_types, 3)
    differ = 0
    for j in range(genomes.shape[0]):
        xy = rollout(genomes[j], 4, world)
        team = shape_team(xy, world, "dpp", 3, sel, np.random.default_rng(j))
        rewards, _, _ = best_stepping_stone_rewards(xy, *world.reward_args(), 3)
        np.testing.assert_array_equal(team.rewards, rewards)
        assert team.trials.sum() == 0 and team.successes.sum() == 0  # best reports no evidence
        uniform = shape_team(xy, world, "dpp", 3, make_selector("uniform", world.rover_types, 3),
                             np.random.default_rng(j))
        assert np.all(team.rewards >= uniform.rewards)
        differ += not np.array_equal(team.rewards, uniform.rewards)
        assert algorithm1(xy, world, 0, 3, sel, None)[0] == team.rewards[0]
    assert differ > 0


def test_foreign_selector_sizes_are_refused_in_one_line():
    world, q, genomes = crowded_teams()
    xy = rollout(genomes[0], 4, world)
    rng = np.random.default_rng(0)
    for rovers, types, what in ((3, 3, "3 rovers x 3 types"), (6, 2, "6 rovers x 2 types")):
        sel = make_selector("uniform", np.arange(rovers) % types, types)
        with pytest.raises(ValueError, match=f"selector: proposes for {what}, but the team has 6 rovers x 3 types"):
            shape_team(xy, world, "dpp", 3, sel, rng)


def test_shape_team_refuses_a_coupling_the_world_does_not_have():
    world, q, genomes = crowded_teams()
    xy = rollout(genomes[0], 4, world)
    sel = make_selector("uniform", world.rover_types, 3)
    for bad in (0, 2, 50):
        with pytest.raises(ValueError, match="coupling"):
            shape_team(xy, world, "dpp", bad, sel, np.random.default_rng(0))
    default = shape_team(xy, world, "dpp", None, sel, np.random.default_rng(0))
    given = shape_team(xy, world, "dpp", 3, sel, np.random.default_rng(0))
    np.testing.assert_array_equal(default.rewards, given.rewards)


def test_oracle_proposes_from_the_world_shape_team_shows_it():
    world, q, genomes = crowded_teams()
    xy = rollout(genomes[0], 4, world)
    oracle = make_selector("oracle", world.rover_types, 3, type_distribution=q)
    with pytest.raises(ValueError, match="oracle: call begin_generation"):
        oracle.sample_team(2, np.random.default_rng(0))
    team = shape_team(xy, world, "dpp", 3, oracle, np.random.default_rng(0))  # shows it the world first
    shown = make_selector("oracle", world.rover_types, 3, type_distribution=q)
    shown.begin_generation(world.poi_need)
    assert np.array_equal(oracle.posterior_means(), shown.posterior_means()) and team.trials.sum() > 0


def test_dmcs_joint_learns_through_the_documented_shape_team_flow():
    world, q, genomes = crowded_teams()
    joint = make_selector("dmcs_joint", world.rover_types, 3)
    before = joint.posterior_means().copy()
    for j in range(genomes.shape[0]):
        team = shape_team(rollout(genomes[j], 4, world), world, "dpp", 3, joint, np.random.default_rng(j))
        joint.update(team.successes, team.trials, draws=team.draws)
    assert joint.generation == genomes.shape[0] and not np.array_equal(before, joint.posterior_means())


@pytest.mark.parametrize(("kwargs", "match"), [
    (dict(samples=0), "samples: expected a positive integer"),
    (dict(credit="all"), "credit: 'all' is not one of prefix, marginal"),
    (dict(stepping_stones="never"), "stepping_stones: 'never' is not one of always, while_g_zero"),
])
def test_shape_team_refuses_bad_options_in_one_line(kwargs, match):
    sel = make_selector("uniform", LONELY.rover_types, 2)
    with pytest.raises(ValueError, match=match):
        shape_team(LONELY_XY, LONELY, "dpp", 2, sel, np.random.default_rng(0), **kwargs)


def test_reward_options_are_plain_values():
    opts = RewardOptions("dpp", 2, "marginal", "while_g_zero")
    assert dataclasses.replace(opts, samples=1).samples == 1 and opts.n_partners(3) == 2
    assert RewardOptions("difference").n_partners(3) == 0
