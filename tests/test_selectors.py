"""Tests of cfselectors: the posteriors, the predictive distributions, snapshots and checkpoints, the
oracle, option errors and (marked slow) the pymc NUTS path.

The NUTS tests need pymc's compiled models: with a warm pytensor compile cache the whole file runs in
~20 s, with a cold one (first run on a machine) in ~60 s.
"""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from cfselectors import (
    SELECTOR_NAMES,
    SELECTORS,
    Option,
    OptionError,
    Selector,
    inactive_options,
    load_posterior,
    make_selector,
    register_selector,
    resolve_options,
    selector_options,
    unregister_selector,
)
from cfselectors import _nuts as nuts_module
from cfselectors.dmcs import refresh_seed
from cfselectors.simple import StandardSelector

REPO = Path(__file__).resolve().parents[1]
TEAM = np.array([0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2])  # N = 18, K = 3


def exact_mean(conc: np.ndarray) -> np.ndarray:
    return conc / conc.sum(axis=-1, keepdims=True)


def frequencies(draws: np.ndarray, k: int) -> np.ndarray:
    return np.bincount(np.asarray(draws).ravel(), minlength=k) / np.asarray(draws).size


def row_frequencies(draws: np.ndarray, k: int) -> np.ndarray:
    """draws (N, M) -> (N, K) per-row type frequencies."""
    return np.stack([frequencies(row, k) for row in draws])


def random_feedback(rng: np.random.Generator, n: int, k: int, rate=None):
    trials = rng.integers(0, 12, size=(n, k))
    rate = rng.random((n, k)) if rate is None else np.broadcast_to(rate, (n, k))
    return rng.binomial(trials, rate), trials


# ---------------------------------------------------------------------------------------------------
# exact posterior


def test_count_evidence_posterior_mean_is_conjugate():
    rng = np.random.default_rng(1)
    alpha = rng.uniform(0.5, 3.0, size=(18, 3))
    sel = make_selector("dmcs", TEAM, 3, alpha=alpha, evidence="count")
    total = np.zeros((18, 3))
    for _ in range(3):
        s, t = random_feedback(rng, 18, 3)
        sel.update(s, t)
        total += s
    expected = (alpha + total) / (alpha.sum(1, keepdims=True) + total.sum(1, keepdims=True))
    np.testing.assert_allclose(sel.posterior_means(), expected, rtol=1e-12)
    np.testing.assert_allclose(sel.posterior_mean(4), expected[4], rtol=1e-12)
    assert sel.generation == 3


def test_rate_evidence_posterior_mean_uses_rates_and_max_t_1():
    alpha = np.array([1.0, 2.0, 0.5])
    sel = make_selector("dmcs", [0, 1], 3, alpha=alpha)  # evidence rate is the default
    s = np.array([[3.0, 0.0, 0.25], [0.0, 5.0, 1.0]])
    t = np.array([[4.0, 0.0, 0.5], [2.0, 5.0, 8.0]])  # t = 0 and t < 1 both use max(t, 1)
    sel.update(s, t)
    rate = s / np.maximum(t, 1.0)
    assert rate[0, 2] == 0.25  # not 0.5: the fractional trial count is clamped to 1
    expected = (alpha + rate) / (alpha.sum() + rate.sum(1, keepdims=True))
    np.testing.assert_allclose(sel.posterior_means(), expected, rtol=1e-12)
    np.testing.assert_allclose(sel.concentration, alpha + rate)


def test_weight_scales_evidence():
    sel = make_selector("dmcs", [0], 2, evidence="count", weight=2.5)
    sel.update([[2, 1]], [[3, 3]])
    np.testing.assert_allclose(sel.concentration, [[1 + 5.0, 1 + 2.5]])


# ---------------------------------------------------------------------------------------------------
# predictive distributions


@pytest.mark.parametrize(
    "options",
    [{}, {"estimate": "mean"}, {"alpha": 0.05}],  # alpha 0.05 exercises the log-space Dirichlet draw
    ids=["sample", "mean", "tiny-alpha"],
)
def test_predictive_frequencies_match_posterior_mean(options):
    rng = np.random.default_rng(2)
    team = np.array([0, 1, 2, 2])
    sel = make_selector("dmcs", team, 3, evidence="count", **options)
    sel.update([[6, 1, 0], [0, 3, 9], [2, 2, 2], [0, 0, 1]], [[8, 4, 1], [1, 5, 9], [4, 4, 4], [0, 0, 1]])
    means = sel.posterior_means()
    assert np.abs(means - 1 / 3).max() > 0.1  # the evidence must make the test able to fail

    team_draws = np.concatenate([sel.sample_team(1, rng) for _ in range(20000)], axis=1)
    np.testing.assert_allclose(row_frequencies(team_draws, 3), means, atol=0.015)
    for rover in (0, 1):
        draws = np.concatenate([sel.sample(rover, 1, rng) for _ in range(20000)])
        np.testing.assert_allclose(frequencies(draws, 3), means[rover], atol=0.015)


def test_sample_team_row_matches_sample_jointly():
    """Within one call all partners share one p, so two partners agree with probability
    sum_k a_k (a_k + 1) / (a0 (a0 + 1)), not sum_k mean_k^2; both entry points must show it."""
    rng = np.random.default_rng(3)
    alpha = np.array([[0.5, 0.5, 0.5], [4.0, 1.0, 1.0]])
    sel = make_selector("dmcs", [0, 1], 3, alpha=alpha)
    a0 = alpha.sum(1)
    p_same = (alpha * (alpha + 1)).sum(1) / (a0 * (a0 + 1))
    p_same_independent = (exact_mean(alpha) ** 2).sum(1)
    assert np.all(np.abs(p_same - p_same_independent) > 0.05)

    team = np.stack([sel.sample_team(2, rng) for _ in range(20000)])  # (M, N, 2)
    np.testing.assert_allclose((team[:, :, 0] == team[:, :, 1]).mean(0), p_same, atol=0.015)
    for rover in (0, 1):
        single = np.stack([sel.sample(rover, 2, rng) for _ in range(20000)])
        assert abs((single[:, 0] == single[:, 1]).mean() - p_same[rover]) < 0.015
        # first-partner marginals of both entry points agree with the posterior mean
        np.testing.assert_allclose(frequencies(single[:, 0], 3), exact_mean(alpha[rover]), atol=0.015)
        np.testing.assert_allclose(frequencies(team[:, rover, 0], 3), exact_mean(alpha[rover]), atol=0.015)


def test_trace_proposer_draws_p_per_call_from_the_trace():
    from cfselectors.base import TraceProposer

    rng = np.random.default_rng(4)
    # a two-sample trace: p is either one-hot type 0 or one-hot type 2, so partners in a call agree
    trace = np.zeros((3, 2, 3))
    trace[:, 0, 0] = 1.0
    trace[:, 1, 2] = 1.0
    prop = TraceProposer(trace)
    team = np.stack([prop.sample_team(3, rng) for _ in range(4000)])
    assert set(np.unique(team)) == {0, 2}
    assert np.all(team.min(axis=2) == team.max(axis=2))
    assert abs((team[:, :, 0] == 0).mean() - 0.5) < 0.03
    single = np.stack([prop.sample(1, 3, rng) for _ in range(4000)])
    assert np.all(single.min(1) == single.max(1)) and abs((single[:, 0] == 0).mean() - 0.5) < 0.03


# ---------------------------------------------------------------------------------------------------
# snapshots and checkpoints


def _selectors_for_snapshot():
    rng = np.random.default_rng(5)
    out = []
    for name, opts in [
        ("standard", {}),
        ("uniform", {}),
        ("oracle", {}),
        ("dmcs", {}),
        ("dmcs", {"estimate": "mean"}),
        ("dmcs", {"alpha": [0.1, 0.2, 0.3]}),
    ]:
        sel = make_selector(name, TEAM, 3, **opts)
        sel.begin_generation(rng.multinomial(3, [0.2, 0.3, 0.5], size=6))
        sel.update(*random_feedback(rng, 18, 3))
        out.append(sel)
    return out


@pytest.mark.parametrize("sel", _selectors_for_snapshot(), ids=lambda s: repr(s)[:40])
def test_snapshot_gives_identical_draws_and_pickles(sel):
    snap = sel.snapshot()
    clone = pickle.loads(pickle.dumps(snap))
    streams = [np.random.default_rng(99) for _ in range(3)]
    for _ in range(5):
        a = sel.sample_team(2, streams[0])
        b = snap.sample_team(2, streams[1])
        c = clone.sample_team(2, streams[2])
        assert a.dtype == np.int64 and a.shape == (18, 2)
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
        x = [s.sample(7, 4, r) for s, r in zip((sel, snap, clone), streams, strict=True)]
        np.testing.assert_array_equal(x[0], x[1])
        np.testing.assert_array_equal(x[0], x[2])
    assert snap.sample_team(0, streams[0]).shape == (18, 0)
    assert snap.sample(3, 0, streams[0]).shape == (0,)


def test_snapshot_is_read_only_and_independent_of_later_updates():
    sel = make_selector("dmcs", TEAM, 3, evidence="count")
    snap = sel.snapshot()
    with pytest.raises(ValueError):
        snap.concentration[0, 0] = 5.0
    sel.update(np.full((18, 3), 50), np.full((18, 3), 50))
    np.testing.assert_array_equal(snap.concentration, np.ones((18, 3)))
    assert sel.snapshot() is not snap


@pytest.mark.parametrize("name", ["dmcs", "oracle", "uniform"])
def test_state_dict_round_trip_continues_identically(name):
    opts = {"discount": 0.8} if name == "dmcs" else {}
    rng = np.random.default_rng(6)
    first = make_selector(name, TEAM, 3, **opts)
    for _ in range(3):
        first.begin_generation(rng.multinomial(3, [0.5, 0.3, 0.2], size=5))
        first.update(*random_feedback(rng, 18, 3))
    state = pickle.loads(pickle.dumps(first.state_dict()))
    resumed = make_selector(name, TEAM, 3, **opts)
    resumed.load_state_dict(state)
    assert resumed.generation == 3
    np.testing.assert_array_equal(resumed.posterior_means(), first.posterior_means())
    draw_a, draw_b = np.random.default_rng(7), np.random.default_rng(7)
    for _ in range(3):
        need = rng.multinomial(3, [0.5, 0.3, 0.2], size=5)
        feedback = random_feedback(rng, 18, 3)
        for sel in (first, resumed):
            sel.begin_generation(need)
            sel.update(*feedback)
        np.testing.assert_array_equal(first.sample_team(2, draw_a), resumed.sample_team(2, draw_b))
        np.testing.assert_array_equal(resumed.posterior_means(), first.posterior_means())


def test_load_state_dict_rejects_other_selector_or_shape():
    state = make_selector("dmcs", TEAM, 3).state_dict()
    with pytest.raises(ValueError, match="selector 'dmcs'"):
        make_selector("uniform", TEAM, 3).load_state_dict(state)
    with pytest.raises(ValueError, match="18 rovers x 3 types"):
        make_selector("dmcs", TEAM[:6], 3).load_state_dict(state)


def test_selector_itself_pickles_and_state_has_plain_values():
    sel = make_selector("dmcs", TEAM, 3)
    sel.update(*random_feedback(np.random.default_rng(8), 18, 3))
    clone = pickle.loads(pickle.dumps(sel))
    np.testing.assert_array_equal(clone.posterior_means(), sel.posterior_means())
    for value in sel.state_dict().values():
        assert value is None or isinstance(value, int | float | str | np.ndarray)


# ---------------------------------------------------------------------------------------------------
# learning behaviour


def test_strong_wrong_prior_resists_evidence_weak_prior_follows_it():
    rng = np.random.default_rng(9)
    strong = make_selector("dmcs", TEAM, 3, alpha=[100.0, 1.0, 1.0])
    weak = make_selector("dmcs", TEAM, 3, alpha=1.0)
    prior_strong = strong.posterior_means()
    for _ in range(5):  # type 2 partners succeed 90% of the time, the others 10%
        feedback = random_feedback(rng, 18, 3, rate=[0.1, 0.1, 0.9])
        strong.update(*feedback)
        weak.update(*feedback)
    s, w = strong.posterior_means(), weak.posterior_means()
    assert np.abs(s - prior_strong).max() < 0.08
    assert np.all(s[:, 0] > 0.88) and np.all(s.argmax(1) == 0)
    assert np.all(w.argmax(1) == 2) and w[:, 2].mean() > 0.5
    assert np.all(w[:, 2] > s[:, 2] + 0.3)


def test_discount_forgets_old_evidence():
    plain = make_selector("dmcs", [0], 3)
    faded = make_selector("dmcs", [0], 3, discount=0.5)
    trials = np.full((1, 3), 10)
    for gen in range(13):  # 10 generations where type 0 always works, then 3 where only type 2 does
        good = 0 if gen < 10 else 2
        s = np.zeros((1, 3))
        s[0, good] = 10
        plain.update(s, trials)
        faded.update(s, trials)
    e0 = sum(0.5**k for k in range(10)) * 0.5**3
    np.testing.assert_allclose(faded.concentration, [[1 + e0, 1.0, 1 + 1.75]])
    np.testing.assert_allclose(plain.concentration, [[11.0, 1.0, 4.0]])
    assert plain.posterior_mean(0).argmax() == 0
    assert faded.posterior_mean(0).argmax() == 2
    assert faded.posterior_mean(0)[2] > plain.posterior_mean(0)[2] + 0.25


# ---------------------------------------------------------------------------------------------------
# oracle, standard, uniform


def test_oracle_matches_hand_computed_remaining_need_with_fallback():
    need = np.array(
        [
            [1, 2, 0, 0],  # needs types 0 and 1
            [0, 1, 2, 0],  # needs types 1 and 2
            [3, 0, 0, 0],  # needs type 0 only
            [0, 0, 0, 0],
        ]
    )
    q = np.array([1.0, 2.0, 3.0, 4.0])
    sel = make_selector("oracle", [0, 1, 2, 3], 4, type_distribution=q)
    np.testing.assert_allclose(sel.posterior_means(), np.tile(q / 10, (4, 1)))  # before any world
    sel.begin_generation(need)
    # type 0: (1,2,0,0)-e0 + (3,0,0,0)-e0 = (2,2,0,0); type 1: (1,1,0,0) + (0,0,2,0) = (1,1,2,0);
    # type 2: (0,1,1,0); type 3: no POI needs it -> q
    expected = np.array([[0.5, 0.5, 0, 0], [0.25, 0.25, 0.5, 0], [0, 0.5, 0.5, 0], [0.1, 0.2, 0.3, 0.4]])
    np.testing.assert_allclose(sel.posterior_means(), expected)
    draws = sel.sample_team(4000, np.random.default_rng(10))
    assert set(np.unique(draws[0])) == {0, 1} and set(np.unique(draws[2])) == {1, 2}
    np.testing.assert_allclose(row_frequencies(draws, 4), expected, atol=0.03)

    # coupling 1: the only POI needing type 1 needs nothing else, so the sum is 0 -> q
    sel.begin_generation(np.array([[0, 1, 0, 0], [2, 0, 0, 1]]))
    np.testing.assert_allclose(sel.posterior_mean(1), q / 10)
    np.testing.assert_allclose(sel.posterior_mean(0), [0.5, 0, 0, 0.5])
    np.testing.assert_allclose(sel.posterior_mean(3), [1.0, 0, 0, 0])


def test_oracle_target_under_uniform_q_matches_design_numbers():
    """docs/design.md#selectors: a type-0 rover under uniform q over 3 types (coupling 3) has remaining need ~
    [0.21, 0.39, 0.39]; exactly [8, 15, 15] / 38."""
    need = np.random.default_rng(11).multinomial(3, [1 / 3] * 3, size=200_000)
    sel = make_selector("oracle", [0, 1, 2], 3)
    sel.begin_generation(need)
    np.testing.assert_allclose(sel.posterior_mean(0), np.array([8, 15, 15]) / 38, atol=0.005)
    np.testing.assert_allclose(sel.posterior_mean(2), np.array([15, 15, 8]) / 38, atol=0.005)


def test_standard_returns_own_types():
    team = np.array([2, 0, 1, 1, 3])
    sel = make_selector("standard", team, 4)
    rng = np.random.default_rng(12)
    np.testing.assert_array_equal(sel.sample_team(3, rng), np.repeat(team[:, None], 3, axis=1))
    np.testing.assert_array_equal(sel.sample(0, 2, rng), [2, 2])
    np.testing.assert_array_equal(sel.posterior_means(), np.eye(4)[team])


def test_uniform_only_proposes_types_present_in_team():
    sel = make_selector("uniform", [0, 2, 2, 0, 2], 4)
    rng = np.random.default_rng(13)
    draws = sel.sample_team(20000, rng)
    assert set(np.unique(draws)) == {0, 2}
    np.testing.assert_allclose(row_frequencies(draws, 4), np.tile([0.5, 0, 0.5, 0], (5, 1)), atol=0.015)
    single = sel.sample(1, 20000, rng)
    assert set(np.unique(single)) == {0, 2}
    np.testing.assert_allclose(sel.posterior_mean(3), [0.5, 0, 0.5, 0])


@settings(max_examples=60, deadline=None)
@given(
    name=st.sampled_from(("standard", "uniform", "dmcs", "oracle")),
    team=st.lists(st.integers(0, 5), min_size=1, max_size=12),
    extra_types=st.integers(0, 3),
    n=st.integers(0, 5),
    seed=st.integers(0, 2**32 - 1),
)
def test_draws_have_right_shape_dtype_and_range(name, team, extra_types, n, seed):
    k = max(team) + 1 + extra_types
    sel = make_selector(name, team, k)
    assert isinstance(sel, Selector) and sel.name == name and sel.has_posterior == (name == "dmcs")
    sel.begin_generation(np.ones((2, k), dtype=np.int64))  # as the loop does before every generation's draws
    rng = np.random.default_rng(seed)
    draws = sel.sample_team(n, rng)
    assert draws.shape == (len(team), n) and draws.dtype == np.int64
    assert draws.size == 0 or (draws.min() >= 0 and draws.max() < k)
    if name == "uniform" and draws.size:
        assert set(np.unique(draws)) <= set(team)
    one = sel.sample(len(team) - 1, n, rng)
    assert one.shape == (n,) and one.dtype == np.int64
    np.testing.assert_allclose(sel.posterior_means().sum(1), 1.0)


# ---------------------------------------------------------------------------------------------------
# options and errors

BAD_OPTIONS = [
    ("dmc", {}, "selector", "'dmc'"),
    ("dmcs", {"alpha": [1.0, 2.0]}, "alpha", "(2,)"),
    ("dmcs", {"alpha": np.ones((5, 3))}, "alpha", "(5, 3)"),
    ("dmcs", {"alpha": -1.0}, "alpha", "-1.0"),
    ("dmcs", {"alpha": [1.0, 0.0, 1.0]}, "alpha", "0.0"),
    ("dmcs", {"alpha": float("nan")}, "alpha", "nan"),
    ("dmcs", {"alpha": "no/such/posterior.npy"}, "alpha", "no/such/posterior.npy"),
    ("dmcs", {"evidence": "counts"}, "evidence", "'counts'"),
    ("dmcs", {"inference": "mcmc"}, "inference", "'mcmc'"),
    ("dmcs", {"estimate": "mode"}, "estimate", "'mode'"),
    ("dmcs", {"discount": 0.0}, "discount", "0.0"),
    ("dmcs", {"discount": 1.5}, "discount", "1.5"),
    ("dmcs", {"weight": 0}, "weight", "0"),
    ("dmcs", {"weight": -2.0}, "weight", "-2.0"),
    ("dmcs", {"inference": "nuts", "draws": 0}, "draws", "0"),
    ("dmcs", {"inference": "nuts", "chains": 2.5}, "chains", "2.5"),
    ("dmcs", {"inference": "nuts", "tune": -1}, "tune", "-1"),
    ("dmcs", {"inference": "nuts", "refresh_every": "2"}, "refresh_every", "'2'"),
    ("uniform", {"alpha": 2.0}, "alpha", "'dmcs'"),
    ("standard", {"evidence": "rate"}, "evidence", "'dmcs'"),
    ("oracle", {"discount": 0.5}, "discount", "'oracle'"),
    ("dmcs", {"alhpa": 1.0}, "alhpa", "(did you mean 'alpha'?); allowed: alpha, evidence"),
    ("dmcs", {"inference": "exact", "draws": 0}, "draws", "0"),  # inactive options are still checked
    ("dmcs", {"seed": -1}, "seed", "-1"),
    ("dmcs", {"seed": 1.5}, "seed", "1.5"),
    ("oracle", {"type_distribution": [1.0, 2.0]}, "type_distribution", "(2,)"),
    ("oracle", {"type_distribution": [0.0, 0.0, 0.0]}, "type_distribution", "[0.0, 0.0, 0.0]"),
    ("oracle", {"type_distribution": "zipf"}, "type_distribution", "'zipf'"),
]


@pytest.mark.parametrize(("name", "options", "option", "shown"), BAD_OPTIONS)
def test_bad_options_raise_one_line_option_error(name, options, option, shown):
    with pytest.raises(OptionError) as info:
        make_selector(name, TEAM, 3, **options)
    message = str(info.value)
    assert message.startswith(f"{option}:"), message
    assert shown in message, message
    assert "\n" not in message and not message.startswith("reward.")
    assert isinstance(info.value, ValueError)


def test_unknown_selector_message_lists_allowed():
    expected = r"^selector: unknown selector 'dmc'; allowed: standard, uniform, dmcs, dmcs_joint, best, oracle$"
    with pytest.raises(OptionError, match=expected):
        make_selector("dmc", TEAM, 3)


def test_none_options_mean_default():
    full = {k: None for k in ("alpha", "evidence", "discount", "weight", "inference", "estimate", "draws",
                              "chains", "tune", "refresh_every", "type_distribution")}
    for name in SELECTOR_NAMES:
        sel = make_selector(name, TEAM, 3, **full)
        assert sel.name == name
    dmcs = make_selector("dmcs", TEAM, 3, **full)
    assert (dmcs.evidence_mode, dmcs.inference, dmcs.estimate, dmcs.discount, dmcs.weight) == (
        "rate", "exact", "sample", 1.0, 1.0)
    np.testing.assert_array_equal(dmcs.alpha, np.ones((18, 3)))


def test_bad_team_and_feedback_are_rejected():
    with pytest.raises(ValueError, match="rover_types"):
        make_selector("uniform", [0, 3], 3)
    sel = make_selector("uniform", TEAM, 3)
    with pytest.raises(ValueError, match=r"successes must have shape \(18, 3\)"):
        sel.update(np.zeros((18, 2)), np.zeros((18, 3)))
    with pytest.raises(ValueError, match="must not exceed trials; rover 2, type 1"):
        bad = np.zeros((18, 3))
        bad[2, 1] = 1
        sel.update(bad, np.zeros((18, 3)))
    with pytest.raises(ValueError, match="non-negative"):
        sel.update(-np.ones((18, 3)), np.ones((18, 3)))
    with pytest.raises(ValueError, match=r"poi_need must have shape \(P, 3\)"):
        sel.begin_generation(np.ones((4, 2), dtype=int))
    with pytest.raises(IndexError):
        sel.sample(18, 2, np.random.default_rng(0))


def test_nuts_only_options_with_exact_inference_are_accepted_and_inactive():
    sel = make_selector("dmcs", TEAM, 3, draws=500, tune=100, refresh_every=3)
    assert sel.inference == "exact" and (sel.draws, sel.tune, sel.refresh_every) == (500, 100, 3)
    assert inactive_options("dmcs", sel.options) == ["draws", "chains", "tune", "refresh_every"]
    nuts = resolve_options("dmcs", {"inference": "nuts"}, n_rovers=18, n_types=3)
    assert inactive_options("dmcs", nuts) == []
    # they change nothing: the same draws as without them
    plain = make_selector("dmcs", TEAM, 3)
    np.testing.assert_array_equal(sel.sample_team(2, np.random.default_rng(1)),
                                  plain.sample_team(2, np.random.default_rng(1)))


def test_every_selector_accepts_type_distribution_and_only_the_oracle_uses_it():
    q = [0.7, 0.2, 0.1]
    for name in ("standard", "uniform", "dmcs"):
        with_q = make_selector(name, TEAM, 3, type_distribution=q)
        without = make_selector(name, TEAM, 3)
        np.testing.assert_array_equal(with_q.sample_team(2, np.random.default_rng(2)),
                                      without.sample_team(2, np.random.default_rng(2)))
    np.testing.assert_allclose(make_selector("oracle", TEAM, 3, type_distribution=q).posterior_means(),
                               np.tile(q, (18, 1)))


# ---------------------------------------------------------------------------------------------------
# registry and declared options


def test_names_are_derived_from_the_registry():
    assert tuple(SELECTOR_NAMES) == tuple(SELECTORS) == ("standard", "uniform", "dmcs", "dmcs_joint", "best", "oracle")
    for name, cls in SELECTORS.items():
        assert cls.name == name and issubclass(cls, Selector)
        assert isinstance(make_selector(name, TEAM, 3), cls)


def test_declared_options_have_docs_defaults_and_checks():
    assert dict(selector_options("standard")) == {} and dict(selector_options("oracle")) == {}
    dmcs = selector_options("dmcs")
    assert list(dmcs) == ["alpha", "evidence", "discount", "weight", "inference", "estimate", "draws", "chains",
                          "tune", "refresh_every"]
    for name, opt in dmcs.items():
        assert isinstance(opt, Option) and opt.name == name and opt.doc and "\n" not in opt.doc
        assert opt.check(name, opt.default, 18, 3) == opt.default
    with pytest.raises(TypeError):
        dmcs["alpha"] = None  # read-only


def test_resolve_options_fills_defaults_with_plain_yaml_values(tmp_path):
    resolved = resolve_options("dmcs", {"alpha": np.array([1, 2, 3]), "discount": 1, "evidence": None},
                               n_rovers=18, n_types=3)
    assert resolved == {"alpha": [1.0, 2.0, 3.0], "evidence": "rate", "discount": 1.0, "weight": 1.0,
                        "inference": "exact", "estimate": "sample", "draws": 1000, "chains": 3, "tune": 1000,
                        "refresh_every": 1}
    assert yaml.safe_load(yaml.safe_dump(resolved)) == resolved
    assert resolve_options("dmcs", resolved, n_rovers=18, n_types=3) == resolved  # idempotent
    assert resolve_options("dmcs", {"alpha": np.full((2, 3), 0.5)}, n_rovers=2, n_types=3)["alpha"] == [
        [0.5] * 3] * 2
    np.save(tmp_path / "prior.npy", np.ones((18, 3)))
    assert resolve_options("dmcs", {"alpha": tmp_path / "prior.npy"}, n_rovers=18, n_types=3)["alpha"] == str(
        tmp_path / "prior.npy")
    assert resolve_options("uniform", {}, n_rovers=18, n_types=3) == {}
    with pytest.raises(OptionError,
                       match=r"^alpha: unknown option for selector 'standard' "
                             r"\(it is an option of 'dmcs' and 'dmcs_joint'\)"):
        resolve_options("standard", {"alpha": 1.0}, n_rovers=18, n_types=3)
    with pytest.raises(OptionError, match=r"^evidnce: unknown option .*did you mean 'evidence'"):
        resolve_options("dmcs", {"evidnce": "rate"}, n_rovers=18, n_types=3)
    with pytest.raises(OptionError, match=r"^alpha: .*shape \(2,\)"):
        resolve_options("dmcs", {"alpha": [1, 2]}, n_rovers=18, n_types=3)
    with pytest.raises(OptionError, match=r"^selector: unknown selector 'dmc'"):
        resolve_options("dmc", {}, n_rovers=18, n_types=3)


class EveryOther(Selector):
    """A toy selector from outside the packages: always proposes type (own + 1) % K."""

    name = "every_other"

    def _build_proposer(self):
        return StandardSelector((self.rover_types + 1) % self.n_types, self.n_types).snapshot()

    def posterior_means(self):
        return np.eye(self.n_types)[(self.rover_types + 1) % self.n_types]


def test_register_selector_adds_a_user_selector_and_refuses_bad_ones():
    register_selector("every_other", EveryOther)
    try:
        assert "every_other" in SELECTOR_NAMES and SELECTOR_NAMES[-1] == "every_other"
        sel = make_selector("every_other", [0, 1, 2], 3, seed=3, type_distribution=[1, 1, 1])
        np.testing.assert_array_equal(sel.sample_team(2, None), [[1, 1], [2, 2], [0, 0]])
        with pytest.raises(ValueError, match="^register_selector: a selector named 'every_other' is already"):
            register_selector("every_other", EveryOther)
        with pytest.raises(OptionError, match="^alpha: unknown option for selector 'every_other'"):
            make_selector("every_other", [0, 1], 3, alpha=2.0)
    finally:
        unregister_selector("every_other")
    assert "every_other" not in SELECTOR_NAMES
    with pytest.raises(ValueError, match="^register_selector: a selector named 'dmcs' is already registered"):
        register_selector("dmcs", EveryOther)
    with pytest.raises(TypeError, match="^register_selector: 'x' must be a subclass of cfselectors.Selector"):
        register_selector("x", dict)

    class Half(Selector):
        name = "half"

        def _build_proposer(self):
            raise AssertionError

    with pytest.raises(TypeError, match="^register_selector: .*Half does not implement posterior_means$"):
        register_selector("half", Half)
    with pytest.raises(ValueError, match=r"^register_selector: EveryOther.name is 'every_other'; set it to 'odd'"):
        register_selector("odd", EveryOther)
    with pytest.raises(ValueError, match="^unregister_selector: 'uniform' is built in"):
        unregister_selector("uniform")
    with pytest.raises(TypeError, match="abstract"):
        Half(TEAM, 3)


# ---------------------------------------------------------------------------------------------------
# saved posteriors


def test_save_and_load_posterior_round_trip_and_use_as_prior(tmp_path):
    rng = np.random.default_rng(14)
    sel = make_selector("dmcs", TEAM, 3, evidence="count")
    sel.update(*random_feedback(rng, 18, 3))
    written = sel.save_posterior(tmp_path / "posterior")
    assert written == tmp_path / "posterior.npy" and written.exists()
    loaded = load_posterior(written)
    np.testing.assert_array_equal(loaded, sel.concentration)
    assert loaded.dtype == np.float64 and loaded.shape == (18, 3)

    reused = make_selector("dmcs", TEAM, 3, alpha=str(written))
    np.testing.assert_array_equal(reused.alpha, sel.concentration)
    np.testing.assert_allclose(reused.posterior_means(), sel.posterior_means())
    reused.update(np.full((18, 3), 1), np.full((18, 3), 2))  # rate 0.5 on top of the saved prior
    np.testing.assert_allclose(reused.concentration, sel.concentration + 0.5)

    np.save(tmp_path / "vector.npy", np.array([5.0, 1.0, 1.0]))
    from_vector = make_selector("dmcs", TEAM, 3, alpha=tmp_path / "vector.npy")
    np.testing.assert_allclose(from_vector.posterior_means(), np.tile([5 / 7, 1 / 7, 1 / 7], (18, 1)))

    np.save(tmp_path / "wrong.npy", np.ones((4, 3)))
    with pytest.raises(OptionError, match=r"^alpha: saved posterior .*wrong\.npy.* shape \(4, 3\)"):
        make_selector("dmcs", TEAM, 3, alpha=tmp_path / "wrong.npy")


def test_only_dmcs_has_a_posterior_to_save(tmp_path):
    for name in ("standard", "uniform", "oracle"):
        sel = make_selector(name, TEAM, 3)
        assert not sel.has_posterior
        with pytest.raises(TypeError, match=f"selector '{name}' has no posterior"):
            sel.save_posterior(tmp_path / "x.npy")
    assert make_selector("dmcs", TEAM, 3).has_posterior


# ---------------------------------------------------------------------------------------------------
# import hygiene: workers never import pymc, cfselectors never imports the other packages


def test_package_and_trace_snapshot_do_not_import_pymc(tmp_path):
    sel = make_selector("dmcs", TEAM, 3, inference="nuts", draws=10, chains=1, tune=10)
    state = sel.state_dict()
    state.update(trace=np.random.default_rng(15).dirichlet(np.ones(3), size=(18, 10)), trace_epoch=0)
    sel.load_state_dict(state)  # a stored trace: no refresh, so pymc is never needed here
    blob = tmp_path / "snap.pkl"
    blob.write_bytes(pickle.dumps(sel.snapshot()))
    code = textwrap.dedent(
        f"""
        import pickle, sys
        import numpy as np
        import cfselectors
        snap = pickle.loads(open({str(blob)!r}, "rb").read())
        draws = snap.sample_team(2, np.random.default_rng(0))
        assert draws.shape == (18, 2), draws.shape
        bad = [m for m in ("pymc", "pytensor", "cceea", "domains") if m in sys.modules]
        assert not bad, bad
        """
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


# ---------------------------------------------------------------------------------------------------
# NUTS


class FakeSampler:
    """Stands in for NutsPosterior: exact Dirichlet draws, recording each refresh's seed."""

    seeds: list[int] = []

    def __init__(self, alpha, *, draws, chains, tune, empty):
        self.alpha, self.size, self.empty = alpha, draws * chains, empty

    def sample(self, evidence, random_seed):
        FakeSampler.seeds.append(random_seed)
        rng = np.random.default_rng(random_seed)
        conc = self.alpha + evidence
        g = rng.standard_gamma(conc[:, None, :], size=(conc.shape[0], self.size, conc.shape[1]))
        return g / g.sum(-1, keepdims=True), nuts_module.evidence_kind(evidence, self.empty)


def test_evidence_kind_picks_the_likelihood():
    assert nuts_module.evidence_kind(np.array([[3.0, 0.0], [1.0, 2.0]])) == "multinomial"
    assert nuts_module.evidence_kind(np.array([[0.5, 0.0], [1.0, 2.0]])) == "potential"
    assert nuts_module.evidence_kind(np.zeros((2, 2)), "potential") == "potential"
    assert nuts_module.evidence_kind(np.zeros((2, 2)), "multinomial") == "multinomial"


def test_nuts_refresh_schedule_and_seeds(monkeypatch):
    monkeypatch.setattr(nuts_module, "NutsPosterior", FakeSampler)
    FakeSampler.seeds = []
    rng = np.random.default_rng(16)
    sel = make_selector("dmcs", TEAM, 3, inference="nuts", draws=50, chains=2, refresh_every=2, seed=21)
    assert FakeSampler.seeds == []  # lazy: nothing runs until a proposal is needed
    snap0 = sel.snapshot()
    assert len(FakeSampler.seeds) == 1 and sel.state_dict()["trace"].shape == (18, 100, 3)
    sel.update(*random_feedback(rng, 18, 3))  # generation 1: trace still current
    assert sel.snapshot() is snap0 and len(FakeSampler.seeds) == 1
    sel.update(*random_feedback(rng, 18, 3))  # generation 2: refresh due
    sel.sample_team(2, rng)
    assert len(FakeSampler.seeds) == 2
    sel.update(*random_feedback(rng, 18, 3))
    sel.posterior_means()
    assert len(FakeSampler.seeds) == 2
    sel.update(*random_feedback(rng, 18, 3))
    means = sel.posterior_means()  # generation 4: refresh due
    assert len(FakeSampler.seeds) == 3 and sel.n_refreshes == 3
    expected = [int(np.random.SeedSequence(21, spawn_key=(r,)).generate_state(1, dtype=np.uint32)[0])
                for r in range(3)]
    assert FakeSampler.seeds == expected
    np.testing.assert_allclose(means, sel.state_dict()["trace"].mean(1))
    np.testing.assert_allclose(means, exact_mean(sel.concentration), atol=0.1)


def test_nuts_refresh_seeds_from_a_seed_sequence(monkeypatch):
    monkeypatch.setattr(nuts_module, "NutsPosterior", FakeSampler)
    FakeSampler.seeds = []
    parent = np.random.SeedSequence(21, spawn_key=(7, 2))
    sel = make_selector("dmcs", TEAM, 3, inference="nuts", draws=20, chains=1, seed=parent)
    rng = np.random.default_rng(19)
    sel.posterior_means()
    sel.update(*random_feedback(rng, 18, 3))
    sel.posterior_means()
    expected = [int(np.random.SeedSequence(21, spawn_key=(7, 2, r)).generate_state(1, dtype=np.uint32)[0])
                for r in range(2)]
    assert FakeSampler.seeds == expected == [refresh_seed(parent, r) for r in range(2)]
    # an int seed keeps the original scheme, and differs from the stream above
    assert refresh_seed(21, 0) == int(np.random.SeedSequence(21, spawn_key=(0,)).generate_state(1, np.uint32)[0])
    assert refresh_seed(21, 0) != expected[0]
    # the selector (and its seed) survives pickling, as checkpoints need
    again = pickle.loads(pickle.dumps(sel))
    assert refresh_seed(again.seed, 5) == refresh_seed(parent, 5)


@pytest.mark.slow
@pytest.mark.parametrize("evidence", ["rate", "count"])
def test_nuts_posterior_mean_matches_exact(evidence, monkeypatch):
    import pymc

    calls = []
    real_sample = pymc.sample

    def spy(*args, **kwargs):
        calls.append(kwargs)
        return real_sample(*args, **kwargs)

    monkeypatch.setattr(pymc, "sample", spy)
    rng = np.random.default_rng(17)
    team = np.array([0, 1, 2, 0, 1, 2])
    sel = make_selector("dmcs", team, 3, evidence=evidence, inference="nuts", draws=500, chains=2, tune=500,
                        alpha=[2.0, 1.0, 0.5], seed=4)
    for _ in range(3):
        sel.update(*random_feedback(rng, 6, 3))
    exact = exact_mean(sel.concentration)
    means = sel.posterior_means()
    state = sel.state_dict()
    assert len(calls) == 1 and calls[0]["draws"] == 500 and calls[0]["chains"] == 2
    assert state["trace_kind"] == ("potential" if evidence == "rate" else "multinomial")
    trace = state["trace"]
    assert trace.shape == (6, 1000, 3) and trace.dtype == np.float64
    np.testing.assert_allclose(trace.sum(-1), 1.0, atol=1e-9)
    np.testing.assert_allclose(means, exact, atol=0.03)
    # a real posterior sample, not a point mass: the spread matches the Dirichlet's
    conc = sel.concentration
    a0 = conc.sum(1, keepdims=True)
    exact_sd = np.sqrt(conc * (a0 - conc) / (a0**2 * (a0 + 1)))
    np.testing.assert_allclose(trace.std(axis=1), exact_sd, atol=0.03)
    assert exact_sd.min() > 0.05
    # proposals come from the trace and match its mean
    draws = np.concatenate([sel.sample_team(1, rng) for _ in range(6000)], axis=1)
    np.testing.assert_allclose(row_frequencies(draws, 3), means, atol=0.03)
    assert len(calls) == 1  # no update since: no new refresh


@pytest.mark.slow
def test_nuts_resume_is_bit_identical_across_refreshes():
    rng = np.random.default_rng(18)
    opts = {"inference": "nuts", "draws": 60, "chains": 1, "tune": 60, "seed": 5}
    first = make_selector("dmcs", TEAM[:4], 3, **opts)
    first.update(*random_feedback(rng, 4, 3))
    saved = pickle.loads(pickle.dumps(first.state_dict()))  # taken before any refresh
    resumed = make_selector("dmcs", TEAM[:4], 3, **opts)
    resumed.load_state_dict(saved)
    feedback = random_feedback(rng, 4, 3)
    traces = []
    for sel in (first, resumed):
        t0 = sel.state_dict()
        sel.posterior_means()  # refresh 0
        trace0 = sel.state_dict()["trace"]
        sel.update(*feedback)
        sel.posterior_means()  # refresh 1, on the new evidence with the next seed
        traces.append((trace0, sel.state_dict()["trace"]))
        assert t0["trace"] is None and sel.n_refreshes == 2
    np.testing.assert_array_equal(traces[0][0], traces[1][0])
    np.testing.assert_array_equal(traces[0][1], traces[1][1])
    assert not np.array_equal(traces[0][0], traces[0][1])
    # a state with a stored trace resumes without running pymc and draws identically
    again = make_selector("dmcs", TEAM[:4], 3, **opts)
    again.load_state_dict(first.state_dict())
    np.testing.assert_array_equal(again.sample_team(2, np.random.default_rng(3)),
                                  first.sample_team(2, np.random.default_rng(3)))
    assert again.n_refreshes == 2


@pytest.mark.parametrize("bad", ["abc", 1.5, -1, None, True])
def test_load_state_dict_names_a_bad_generation_in_one_line(bad):
    sel = make_selector("dmcs", [0, 1, 0], 2)
    state = {**sel.state_dict(), "generation": bad}
    with pytest.raises(ValueError, match=r"^load_state_dict: generation must be a non-negative integer"):
        sel.load_state_dict(state)
    assert sel.generation == 0
