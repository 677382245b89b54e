"""The team kernel's options: the `best` search, `reward.samples`, `reward.credit`, the stepping-stone gate,
with `dmcs_joint` and the `hall_of_fame` team formation, against plain-Python references and hand-built cases."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cceea import train
from cceea.loop.coevolution import Coevolution
from cceea.loop.evaluation import GenerationContext, evaluate_chunk
from cceea.loop.operators import hall_of_fame_teams, random_teams
from cceea.loop.workers import Evaluator
from cceea.running.config import ConfigError, resolve_config
from cfselectors import PartnerDraws, make_selector
from domains.rover import InputError, RoverDomain
from domains.rover.shapers import RewardOptions
from domains.rover.teams import (
    best_stepping_stone_rewards,
    sampled_stepping_stone_rewards,
    team_stepping_stone_rewards,
)
from domains.rover.world import WorldSpec, assign_types, resolve_type_distribution, sample_world
from tests import reference as ref
from tests.test_ccea import SMALL, progress_without_seconds

# SMALL with three types and coupling 3, so draws have two partners and prefixes and credit rules differ.
TRIPLE = [f"domain.{k}={v}" for k, v in (("types", 3), ("coupling", 3), ("rovers", 6), ("pois", 8))]


def random_world(rng: np.random.Generator, n_types: int, n_rovers: int, n_pois: int, coupling: int, steps: int = 3):
    """A small random trajectory and POI set, dense enough that many rovers observe POIs."""
    types = rng.integers(0, n_types, n_rovers)
    xy = rng.uniform(0, 8, (steps, n_rovers, 2))
    pois = (rng.uniform(0, 8, (n_pois, 2)), rng.uniform(1, 5, n_pois), rng.uniform(2, 5, n_pois),
            rng.multinomial(coupling, np.ones(n_types) / n_types, size=n_pois))
    return xy, types, pois


# --------------------------------------------------------------------------------------------- best


@pytest.mark.parametrize("seed", range(6))
def test_best_equals_an_exhaustive_plain_python_search(seed):
    rng = np.random.default_rng(seed)
    stones = 0
    for _ in range(6):
        k, m = int(rng.integers(1, 5)), int(rng.integers(2, 5))
        xy, types, pois = random_world(rng, k, int(rng.integers(2, 7)), int(rng.integers(1, 6)), m)
        rewards, draws, n_success = best_stepping_stone_rewards(xy, types, *pois, m)
        for a in range(len(types)):
            r, draw, n = ref.best_algorithm1(xy, types, *pois, a, m)
            assert rewards[a] == pytest.approx(r, rel=1e-12, abs=1e-12)
            assert draws[a].tolist() == draw and n_success[a] == n  # the first best in lexicographic order
            stones += n > 0
    assert stones > 0  # the worlds exercise the stepping-stone branch


def test_best_is_never_below_any_single_draw():
    rng = np.random.default_rng(7)
    for _ in range(10):
        xy, types, pois = random_world(rng, 3, 5, 4, 3)
        best, _, _ = best_stepping_stone_rewards(xy, types, *pois, 3)
        present = np.unique(types)
        for _ in range(5):
            draw = rng.choice(present, size=(len(types), 2))
            single, _ = team_stepping_stone_rewards(xy, types, *pois, draw)
            assert np.all(best >= single)


def test_best_uses_the_stand_in_for_types_no_observed_poi_needs():
    # one POI at the origin needs one rover of type 2; rover 0 (type 0) observes it alone; types 0, 1 and 3
    # are useless, so type 0 stands for them: (2, 0) and (2, 2) both pay 4 first, and (2, 0) comes first
    types = np.array([0, 1, 2, 3])
    xy = np.array([[[0.5, 0.0], [20.0, 20.0], [25.0, 25.0], [20.0, 25.0]]])
    pois = (np.zeros((1, 2)), np.array([4.0]), np.array([3.0]), np.array([[0, 0, 1, 0]]))
    rewards, draws, n = best_stepping_stone_rewards(xy, types, *pois, 3)
    assert draws[0].tolist() == [2, 0] and n[0] == 1 and rewards[0] == pytest.approx(4.0)
    assert ref.best_algorithm1(xy, types, *pois, 0, 3)[1] == [2, 0]


def test_best_refuses_more_than_ten_thousand_draws():
    with pytest.raises(ConfigError, match=r"^reward.selector: best: 22 types and coupling 4 make 22\^3 = 10648"):
        resolve_config(SMALL, ["reward.selector=best", "domain.types=22", "domain.rovers=22", "domain.coupling=4"])
    resolve_config(SMALL, ["reward.selector=best", "domain.types=15", "domain.rovers=27", "domain.coupling=3"])
    resolve_config(SMALL, ["reward.selector=best", "domain.types=22", "domain.rovers=22", "domain.coupling=4",
                           "reward.shaping=difference"])  # no partners: nothing to search
    rng = np.random.default_rng(0)
    xy, types, pois = random_world(rng, 12, 24, 3, 5)
    types[:12] = np.arange(12)
    with pytest.raises(InputError, match="12\\^4 = 20736 ordered draws"):
        best_stepping_stone_rewards(xy, types, *pois, 5)


# --------------------------------------------------------------------------------------------- k draws, credit


def test_k_draws_keep_the_largest_reward_and_report_every_draw():
    rng = np.random.default_rng(3)
    for _ in range(8):
        xy, types, pois = random_world(rng, 3, 5, 4, 3)
        draws = rng.integers(0, 3, (len(types), 4, 2))
        rewards, kept, n_success, credited = sampled_stepping_stone_rewards(xy, types, *pois, draws, "marginal")
        for a in range(len(types)):
            each = [ref.algorithm1(xy, types, *pois, a, list(draws[a, s])) for s in range(4)]
            first_best = int(np.argmax([r for r, _ in each]))
            assert rewards[a] == pytest.approx(each[first_best][0], rel=1e-12, abs=1e-12)
            assert kept[a] == each[first_best][1]
            assert n_success[a].tolist() == [n for _, n in each]
            for s in range(4):
                assert credited[a, s].tolist() == ref.marginal_credit(xy, types, *pois, a, list(draws[a, s]),
                                                                      each[s][1])


def test_one_draw_with_prefix_credit_is_algorithm1_bit_for_bit():
    rng = np.random.default_rng(4)
    for _ in range(10):
        xy, types, pois = random_world(rng, 3, 6, 5, 3)
        draw = rng.integers(0, 3, (len(types), 2))
        rewards, kept, n_success, credited = sampled_stepping_stone_rewards(xy, types, *pois, draw[:, None, :])
        old_rewards, old_n = team_stepping_stone_rewards(xy, types, *pois, draw)
        assert np.array_equal(rewards, old_rewards) and np.array_equal(kept, old_n)
        assert np.array_equal(credited[:, 0], np.arange(2) < old_n[:, None])


# A POI at the origin needs one rover of each of the types 0, 1 and 2; rover 0 (type 0) stands beside it,
# the others far away. K = 3, coupling 3.
NEEDS_ALL = (np.zeros((1, 2)), np.array([6.0]), np.array([3.0]), np.array([[1, 1, 1]]))
# The same POI needing one rover of type 0 and one of type 2: a type-1 partner adds nothing.
NEEDS_0_2 = (np.zeros((1, 2)), np.array([6.0]), np.array([3.0]), np.array([[1, 0, 1]]))
# Two rovers of type 0 and one of type 2.
NEEDS_0_0_2 = (np.zeros((1, 2)), np.array([6.0]), np.array([3.0]), np.array([[2, 0, 1]]))
TYPES = np.array([0, 1, 2])
XY = np.array([[[1.0, 0.0], [20.0, 20.0], [25.0, 20.0]]])


@pytest.mark.parametrize(("pois", "draw", "prefix", "marginal"), [
    (NEEDS_0_2, [1, 2], [True, True], [False, True]),  # partner 1 added nothing: only 2 is credited
    (NEEDS_0_2, [2, 0], [True, False], [True, False]),  # 2 alone pays: the prefix is one partner
    (NEEDS_0_0_2, [0, 2], [True, True], [True, True]),  # both needed
    (NEEDS_ALL, [1, 2], [True, True], [True, True]),  # both needed
    (NEEDS_ALL, [1, 1], [False, False], [False, False]),  # no stepping stone: nothing credited
])
def test_marginal_credit_on_hand_built_cases(pois, draw, prefix, marginal):
    d = np.array([[draw], [[1, 1]], [[2, 2]]])
    for rule, want in (("prefix", prefix), ("marginal", marginal)):
        _, _, _, credited = sampled_stepping_stone_rewards(XY, TYPES, *pois, d, rule)
        assert credited[0, 0].tolist() == want, rule


def test_marginal_credit_counts_a_partner_needed_by_a_second_poi():
    # two POIs beside rover 0: A needs types 0 and 2 (partner 2 alone completes it), B needs 0, 1 and 2
    pois = (np.zeros((2, 2)), np.array([6.0, 1.0]), np.array([3.0, 3.0]), np.array([[1, 0, 1], [1, 1, 1]]))
    draws = np.array([[[1, 2]], [[1, 1]], [[2, 2]]])
    _, _, n, credited = sampled_stepping_stone_rewards(XY, TYPES, *pois, draws, "marginal")
    assert n[0, 0] == 2 and credited[0, 0].tolist() == [True, True]  # without type 1, B is lost
    pois = (np.zeros((1, 2)), np.array([6.0]), np.array([3.0]), np.array([[1, 0, 2]]))
    _, _, n, credited = sampled_stepping_stone_rewards(XY, TYPES, *pois, np.array([[[1, 2]], [[1, 1]], [[2, 2]]]),
                                                       "marginal")
    assert n[0, 0] == 0  # the POI needs two of type 2: the draw never pays, nothing is credited
    assert not credited.any()


def generation_context(cfg_overrides: list[str], generation: int = 3):
    cfg = resolve_config(SMALL, TRIPLE + cfg_overrides)
    run = Coevolution(cfg, seed=0)
    ctx = run.context(run.world_of(generation), generation)
    candidates = run.learner.ask(np.random.default_rng(0))
    genomes = np.ascontiguousarray(candidates[:, :8].transpose(1, 0, 2))
    return run, ctx, genomes


def test_samples_report_every_draw_and_the_first_is_the_single_draw():
    _, ctx, genomes = generation_context(["reward.selector=uniform", "reward.samples=3"])
    ids = np.arange(genomes.shape[0])
    ctx.record_draws = True
    three = evaluate_chunk((ctx, ids, genomes))
    ctx.options = dataclasses.replace(ctx.options, samples=1)
    one = evaluate_chunk((ctx, ids, genomes))
    assert three.draws.partners.shape == (3 * len(ids), 6, 2)
    assert np.array_equal(three.draws.partners[::3], one.draws.partners)  # draw 0 of each team is the single draw
    assert three.trials.sum() == 3 * one.trials.sum()
    assert np.all(three.rewards >= one.rewards)
    s, t = three.draws.counts(3)
    assert np.array_equal(s, three.successes) and np.array_equal(t, three.trials)


def test_best_reports_no_evidence_and_beats_uniform_in_the_engine():
    _, ctx, genomes = generation_context(["reward.selector=best"])
    ids = np.arange(genomes.shape[0])
    best = evaluate_chunk((ctx, ids, genomes))
    assert best.successes.sum() == 0 and best.trials.sum() == 0
    _, ctx_u, _ = generation_context(["reward.selector=uniform"])
    uniform = evaluate_chunk((ctx_u, ids, genomes))
    assert np.all(best.rewards >= uniform.rewards) and np.array_equal(best.g, uniform.g)


def test_credit_and_samples_are_validated():
    with pytest.raises(ConfigError, match=r"^reward.credit: 'marginl' is not one of prefix, marginal"):
        resolve_config(SMALL, ["reward.credit=marginl"])
    with pytest.raises(ConfigError, match=r"^reward.samples: must be >= 1, got 0$"):
        resolve_config(SMALL, ["reward.samples=0"])


# --------------------------------------------------------------------------------------------- dmcs_joint


def joint_draws(rows: list[tuple[list[int], list[bool]]]) -> PartnerDraws:
    """Draws for a one-rover team: each row a (partners, credited) evaluation."""
    return PartnerDraws(np.array([[p] for p, _ in rows], dtype=np.int64), np.array([[c] for _, c in rows]))


@pytest.mark.parametrize(("evidence", "expected"), [
    # multisets of 2 over 2 types: {0,0}, {0,1}, {1,1}; three draws of {0,1} with both partners credited,
    # one of {1,0} with only its first, one of {0,0} with none
    ("rate", [1.0 + 0.0, 1.0 + (3 * 1.0 + 0.5) / 4, 1.0 + 0.0]),
    ("count", [1.0 + 0.0, 1.0 + 3.5, 1.0 + 0.0]),
])
def test_dmcs_joint_posterior_means_on_count_and_rate_evidence(evidence, expected):
    sel = make_selector("dmcs_joint", [0], 2, evidence=evidence)
    draws = joint_draws([([0, 1], [True, True])] * 3 + [([1, 0], [True, False]), ([0, 0], [False, False])])
    sel.update(*draws.counts(2), draws=draws)
    conc = np.array(expected)
    np.testing.assert_allclose(sel.multiset_means()[0], conc / conc.sum())
    # each type's share of a proposal's partners: {0,0} counts twice for type 0, {0,1} once each
    share = np.array([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]])
    np.testing.assert_allclose(sel.posterior_means()[0], conc / conc.sum() @ share)


def test_dmcs_joint_discount_and_a_type_prior():
    sel = make_selector("dmcs_joint", [0], 2, alpha=[3.0, 1.0], discount=0.5, weight=2.0)
    # the type prior [3, 1] becomes 4 * Multinomial(M | 2, [0.75, 0.25]) = [2.25, 1.5, 0.25]
    np.testing.assert_allclose(sel.concentration[0], [2.25, 1.5, 0.25])
    draws = joint_draws([([1, 1], [True, True])])
    for _ in range(2):
        sel.update(*draws.counts(2), draws=draws)
    np.testing.assert_allclose(sel.concentration[0], [2.25, 1.5, 0.25 + 0.5 * 2.0 + 2.0])


def test_dmcs_joint_refuses_feedback_without_draws_and_other_sizes():
    sel = make_selector("dmcs_joint", [0, 1], 2)
    with pytest.raises(ValueError, match="learns from whole draws"):
        sel.update(np.zeros((2, 2)), np.zeros((2, 2)))
    draws = PartnerDraws(np.zeros((1, 2, 2), dtype=np.int64), np.zeros((1, 2, 2), dtype=bool))
    sel.update(*draws.counts(2), draws=draws)
    wider = PartnerDraws(np.zeros((1, 2, 3), dtype=np.int64), np.zeros((1, 2, 3), dtype=bool))
    with pytest.raises(ValueError, match="draws of 3 partners, but this dmcs_joint learnt multisets of 2"):
        sel.update(*wider.counts(2), draws=wider)


def test_dmcs_joint_learns_a_pair_in_training(tmp_path):
    res = train(SMALL, overrides=TRIPLE + ["reward.selector=dmcs_joint", "reward.credit=marginal",
                                           "reward.samples=2"], out=tmp_path / "joint", progress=False)
    assert res.seeds[0].posterior.shape == (SMALL["generations"], 6, 3)


# --------------------------------------------------------------------------------------------- hall_of_fame


def test_hall_of_fame_teams_put_each_individual_with_the_champions():
    rng_a, rng_b = np.random.default_rng(0), np.random.default_rng(0)
    members = hall_of_fame_teams(3, 4, 2, rng_a, champion_slot=4)
    assert np.array_equal(members[:8], random_teams(3, 4, 2, rng_b))  # the same random rounds, same draws
    hall = members[8:]
    assert hall.shape == (12, 3)
    for r in range(3):
        for j in range(4):
            row = hall[r * 4 + j]
            assert row[r] == j and all(row[o] == 4 for o in range(3) if o != r)
    assert np.array_equal(hall_of_fame_teams(3, 4, 2, np.random.default_rng(0)), members[:8])  # generation 0


def test_hall_of_fame_teams_contain_the_previous_champions(monkeypatch):
    import cceea.loop.evaluation
    import cceea.loop.workers

    cfg = resolve_config(SMALL, TRIPLE + ["ccea.team_formation=hall_of_fame"])
    run = Coevolution(cfg, seed=0)
    seen = []
    original = cceea.loop.evaluation.team_genomes

    def spy(roster, members, team_ids):  # what the evaluation map plays: the genomes roster and the teams
        seen.append((roster.copy(), members.copy()))
        return original(roster, members, team_ids)

    monkeypatch.setattr(cceea.loop.workers, "team_genomes", spy)
    with Evaluator() as ev:
        run.step(ev)
        champions = run.champions.copy()
        run.step(ev)
    (pool0, members0), (pool1, members1) = seen
    size = 2 * cfg["learner"]["ga"]["pop_size"]
    assert members0.shape[0] == size and pool0.shape[1] == size  # generation 0: random teams only
    assert members1.shape[0] == size + 6 * size
    np.testing.assert_array_equal(pool1[:, size], champions)
    for t in range(size, members1.shape[0]):
        r = (t - size) // size
        genomes = pool1[np.arange(6), members1[t]]
        others = [o for o in range(6) if o != r]
        np.testing.assert_array_equal(genomes[others], champions[others])


def test_hall_of_fame_is_deterministic_across_backends(tmp_path):
    over = TRIPLE + ["ccea.team_formation=hall_of_fame", "reward.selector=dmcs_joint", "reward.samples=2"]
    serial = train(SMALL, overrides=over, out=tmp_path / "serial", progress=False)
    pooled = train(SMALL, overrides=over, out=tmp_path / "pool", workers=2, progress=False)
    assert pooled.config["parallel"]["backend"] == "multiprocess"
    assert progress_without_seconds(serial.out) == progress_without_seconds(pooled.out)


def test_best_runs_identically_on_one_and_two_workers(tmp_path):
    over = TRIPLE + ["reward.selector=best", "generations=3"]
    a = train(SMALL, overrides=over, out=tmp_path / "a", progress=False)
    b = train(SMALL, overrides=over, out=tmp_path / "b", workers=2, progress=False)
    assert progress_without_seconds(a.out) == progress_without_seconds(b.out)
    rates = [float(line.split(",")[-1]) for line in progress_without_seconds(a.out)[1:]]
    assert min(rates) > 0  # the search finds stepping stones


def test_world_helpers_used_here_are_consistent():
    spec = WorldSpec(n_rovers=6, n_pois=4, n_types=3, coupling=3)
    rng = np.random.default_rng(0)
    types = assign_types(spec, rng)
    w = sample_world(spec, types, resolve_type_distribution(spec, rng), rng)
    assert w.n_types == 3
    ctx = GenerationContext(seed=0, generation=0, domain=RoverDomain(spec, 4), world=w, options=RewardOptions())
    assert (ctx.options.credit, ctx.options.samples, ctx.record_draws) == ("prefix", 1, False)


# ----------------------------------------------------------------- reward.stepping_stones: while_g_zero


def test_while_g_zero_pays_d_in_teams_that_score_and_algorithm1_in_teams_that_do_not():
    from domains.rover import global_reward
    from domains.rover.teams import team_difference_rewards

    rng = np.random.default_rng(11)
    scored = unscored = 0
    for _ in range(40):
        xy, types, pois = random_world(rng, 3, 5, int(rng.integers(1, 5)), 3)
        draws = rng.integers(0, 3, (len(types), 2))
        gated, gated_n = team_stepping_stone_rewards(xy, types, *pois, draws, while_g_zero=True)
        always, always_n = team_stepping_stone_rewards(xy, types, *pois, draws)
        k_gated = sampled_stepping_stone_rewards(xy, types, *pois, draws[:, None, :], while_g_zero=True)
        best_gated = best_stepping_stone_rewards(xy, types, *pois, 3, while_g_zero=True)
        if global_reward(xy, types, *pois) > 0:
            scored += 1
            d = team_difference_rewards(xy, types, *pois)
            for rewards in (gated, k_gated[0], best_gated[0]):
                np.testing.assert_array_equal(rewards, d)
            assert not gated_n.any() and not k_gated[2].any() and not k_gated[3].any() and not best_gated[2].any()
        else:
            unscored += 1
            np.testing.assert_array_equal(gated, always)
            np.testing.assert_array_equal(gated_n, always_n)
            np.testing.assert_array_equal(k_gated[0], always)
            np.testing.assert_array_equal(best_gated[0], best_stepping_stone_rewards(xy, types, *pois, 3)[0])
    assert scored and unscored  # both branches exercised


@pytest.mark.parametrize("exhaustive", [False, True])
@pytest.mark.parametrize("credit", ["prefix", "marginal"])
def test_the_team_kernel_matches_its_python_function(exhaustive, credit):
    """The jitted team kernel and its .py_func agree bit for bit, gate on and off, k = 1 and 3 draws."""
    from domains.rover.rewards import reward_world
    from domains.rover.teams import (
        CREDIT_RULES,
        MODE_STEPPING_STONE,
        RewardRule,
        new_outcomes,
        score_trajectory,
    )

    rng = np.random.default_rng(12)
    for _ in range(8):
        xy, types, pois = random_world(rng, 3, 5, 3, 3)
        world = reward_world(xy, types, *pois)
        for k in ((1,) if exhaustive else (1, 3)):
            for gate in (False, True):
                rule = RewardRule(MODE_STEPPING_STONE, CREDIT_RULES[credit].code, exhaustive, gate)
                draws = rng.integers(0, 3, (len(types), k, 2))
                jit_draws, py_draws = draws.copy(), draws.copy()
                jitted = score_trajectory(xy, world, rule, jit_draws)
                py = new_outcomes(1, len(types), k, 2)
                score_trajectory.py_func(xy, world, rule, py_draws, py)
                for a, b in zip(jitted, py, strict=True):
                    np.testing.assert_array_equal(a, b)
                np.testing.assert_array_equal(jit_draws, py_draws)


def test_while_g_zero_in_the_engine_reports_no_evidence_from_teams_that_scored():
    for extra in ([], ["reward.samples=2"]):
        # a small crowded world, so that some random teams score
        _, ctx, genomes = generation_context(["reward.selector=dmcs", "reward.stepping_stones=while_g_zero",
                                           "domain.pois=20", "domain.world_size=10"] + extra)
        ids = np.arange(genomes.shape[0])
        ctx.record_draws = True
        gated = evaluate_chunk((ctx, ids, genomes))
        ctx.options = dataclasses.replace(ctx.options, stepping_stones="always")
        always = evaluate_chunk((ctx, ids, genomes))
        np.testing.assert_array_equal(gated.g, always.g)
        zero = gated.g == 0
        assert zero.any() and not zero.all()  # the chunk has teams that scored and teams that did not
        np.testing.assert_array_equal(gated.rewards[zero], always.rewards[zero])
        k = 2 if extra else 1
        assert gated.trials.sum() == always.trials.sum() * zero.sum() // len(ids)  # one draw per rover per try
        assert gated.draws.partners.shape[0] == k * zero.sum()
        s, t = gated.draws.counts(3)
        assert np.array_equal(s, gated.successes) and np.array_equal(t, gated.trials)


def test_stepping_stones_is_validated_and_reported_unused_without_partners():
    from cceea.running.config import inactive_keys

    with pytest.raises(ConfigError, match="reward.stepping_stones: 'sometimes' is not one of always, while_g_zero"):
        resolve_config(SMALL, ["reward.stepping_stones=sometimes"])
    cfg = resolve_config(SMALL, ["reward.shaping=difference", "reward.stepping_stones=while_g_zero"])
    assert any(k.startswith("reward.stepping_stones") for k in inactive_keys(cfg, changed_only=True))


def test_a_run_saved_before_a_key_existed_resumes_when_the_key_is_at_its_default():
    from cceea.running.config import run_difference

    cfg = resolve_config(SMALL)
    saved = {**cfg, "reward": {k: v for k, v in cfg["reward"].items() if k != "stepping_stones"}}
    assert run_difference(saved, cfg) is None
    gated = resolve_config(SMALL, ["reward.stepping_stones=while_g_zero"])
    assert run_difference(saved, gated) == ("reward.stepping_stones", "(missing)", "while_g_zero")


def test_while_g_zero_trains_identically_on_one_and_two_workers(tmp_path):
    crowded = TRIPLE + ["domain.pois=20", "domain.world_size=10", "reward.selector=uniform", "generations=4"]
    over = crowded + ["reward.stepping_stones=while_g_zero"]
    a = train(SMALL, overrides=over, out=tmp_path / "a", progress=False)
    b = train(SMALL, overrides=over, out=tmp_path / "b", workers=2, progress=False)
    assert progress_without_seconds(a.out) == progress_without_seconds(b.out)
    c = train(SMALL, overrides=crowded, out=tmp_path / "c", progress=False)
    assert any(float(line.split(",")[3]) > 0 for line in progress_without_seconds(c.out)[1:])  # teams score
    assert progress_without_seconds(a.out) != progress_without_seconds(c.out)
