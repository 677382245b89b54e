"""cceea.analysis.stats against hand-computed cases (docs/design.md#measuring)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cceea.analysis.stats import (
    bootstrap_mean_ci,
    final_value,
    final_window,
    iqm,
    paired_ratio_of_means_ci,
    permutation_p_value,
    probability_of_improvement,
    ratio_of_means_ci,
    sign_flip_p_value,
    welch_t_test,
)

NAN = math.nan


def test_final_value_is_the_mean_over_the_last_fifth_of_scored_generations():
    # 10 scored generations (every other one of 20): the last 20% are the last 2, generations 16 and 18
    g = np.full(20, NAN)
    g[::2] = np.arange(10.0)
    stones = np.linspace(0.0, 1.0, 20)
    progress = {"champion_g": g, "champion_g_norm": g / 10, "stepping_stone_rate": stones}
    assert final_window(g) == slice(16, None)
    assert final_value(progress) == (8 + 9) / 2
    assert final_value(progress, "champion_g_norm") == pytest.approx(0.85)
    assert final_value(progress, "stepping_stone_rate") == pytest.approx(stones[16:].mean())  # every generation
    # 15 scored: 20% is 3 (0.2 * 15 rounds to 3, not 4); fewer than 5 scored: the last one
    assert final_window(np.arange(15.0)) == slice(12, None)
    assert final_value({"champion_g": np.array([NAN, 2.0, NAN, 5.0, NAN])}) == 5.0
    assert final_value({"champion_g": np.array([1.0, 2.0, 3.0])}, last=2) == 2.5
    assert math.isnan(final_value({"champion_g": np.array([NAN, NAN])}))


def test_permutation_p_value_exact_by_hand():
    # x = {1, 2}, y = {3, 4, 6}: the C(5, 2) = 10 ways to pick x' from the pool {1, 2, 3, 4, 6} (sum 16) give
    # |mean(x') - mean(y')| = |s/2 - (16 - s)/3| for s = sum(x'):
    #   {1,2} 3 -> 2.83   {1,3} 4 -> 2.00   {1,4} 5 -> 1.17   {1,6} 7 -> 0.50   {2,3} 5 -> 1.17
    #   {2,4} 6 -> 0.33   {2,6} 8 -> 1.33   {3,4} 7 -> 0.50   {3,6} 9 -> 2.17   {4,6} 10 -> 3.00
    # observed (s = 3) 2.83; as or more extreme: s = 3 and s = 10 -> p = 2/10
    assert permutation_p_value([1, 2], [3, 4, 6]) == pytest.approx(0.2)
    # x = {1, 4}: s = 5, observed 1.17; as or more extreme: s = 3, 4, 5 (twice), 8, 9, 10 -> 7/10
    assert permutation_p_value([1, 4], [2, 3, 6]) == pytest.approx(0.7)
    # symmetric: the two extreme splits of {1..6} into halves out of C(6, 3) = 20
    assert permutation_p_value([1, 2, 3], [4, 5, 6]) == pytest.approx(2 / 20)
    assert permutation_p_value([5, 5], [5, 5]) == 1.0


def test_permutation_p_value_sampled_agrees_with_exact():
    rng = np.random.default_rng(3)
    x, y = rng.normal(0.0, 1.0, 8), rng.normal(0.8, 1.0, 8)  # C(16, 8) = 12870 splits
    exact = permutation_p_value(x, y)
    sampled = permutation_p_value(x, y, resamples=20_000, exact_limit=0)
    assert 0.0 < exact < 1.0
    assert sampled == pytest.approx(exact, abs=0.01)
    assert permutation_p_value(x, y, resamples=20_000, exact_limit=0) == sampled  # seeded


def test_bootstrap_interval_matches_the_normal_approximation_on_a_large_sample():
    v = np.random.default_rng(7).normal(10.0, 2.0, 2000)
    ci = bootstrap_mean_ci(v)
    half = 1.959964 * v.std(ddof=1) / math.sqrt(v.size)
    assert ci.estimate == v.mean() and ci.n == 2000
    assert ci.low == pytest.approx(v.mean() - half, abs=0.1 * half)
    assert ci.high == pytest.approx(v.mean() + half, abs=0.1 * half)
    assert bootstrap_mean_ci(v) == ci  # seeded: the same digits every time


def test_bootstrap_interval_matches_a_plain_loop_percentile_bootstrap():
    v = np.array([1.0, 2.0, 2.5, 4.0, 7.0, 8.5, 9.0, 12.0])
    rng = np.random.default_rng(123)
    means = np.sort([rng.choice(v, v.size).mean() for _ in range(20_000)])
    ci = bootstrap_mean_ci(v)
    assert ci.low == pytest.approx(np.quantile(means, 0.025), abs=0.15)
    assert ci.high == pytest.approx(np.quantile(means, 0.975), abs=0.15)
    assert (bootstrap_mean_ci([4.0]).low, bootstrap_mean_ci([4.0]).high) == (4.0, 4.0)
    assert bootstrap_mean_ci([]).n == 0


def test_ratio_of_means_interval_matches_a_plain_loop():
    x = np.array([6.0, 7.0, 8.0, 9.0, 10.0, 12.0])
    y = np.array([4.0, 5.0, 5.0, 6.0, 7.0, 9.0])
    rng = np.random.default_rng(5)
    ratios = [rng.choice(x, x.size).mean() / rng.choice(y, y.size).mean() for _ in range(20_000)]
    ci = ratio_of_means_ci(x, y)
    assert ci.estimate == pytest.approx(x.mean() / y.mean())
    assert ci.low == pytest.approx(np.quantile(ratios, 0.025), abs=0.03)
    assert ci.high == pytest.approx(np.quantile(ratios, 0.975), abs=0.03)
    assert math.isnan(ratio_of_means_ci(x, [0.0, 0.0]).estimate)


def test_iqm_by_hand():
    # 8 values, sorted -50 1 2 3 4 5 6 100: floor(8 / 4) = 2 cut from each end, the mean of 2, 3, 4, 5
    assert iqm([100, 1, 2, 3, 4, 5, 6, -50]) == 3.5
    assert iqm([1.0, 2.0, 6.0]) == 3.0  # fewer than four values: the plain mean
    assert iqm([2.0, NAN, 4.0]) == 3.0


def test_probability_of_improvement_by_hand():
    # pairs (3,1) (3,3) (3,4) (5,1) (5,3) (5,4): 1 + 0.5 + 0 + 1 + 1 + 1 = 4.5 of 6
    assert probability_of_improvement([3, 5], [1, 3, 4]) == 0.75
    assert probability_of_improvement([1, 3, 4], [3, 5]) == 0.25
    assert probability_of_improvement([2, 2], [2]) == 0.5


def test_welch_t_test_by_hand():
    x, y = [1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0, 9.0]
    # t = (2.5 - 5.25) / sqrt(var_x / 4 + var_y / 4), var_x = 5/3, var_y = 8.9167
    t, p = welch_t_test(x, y)
    assert t == pytest.approx(-2.75 / math.sqrt((5 / 3 + 107 / 12) / 4))
    assert 0.1 < p < 0.2
    assert all(math.isnan(v) for v in welch_t_test([1.0], y))


def test_a_ratio_with_one_seed_in_a_group_resamples_the_other():
    from cceea.analysis.stats import ratio_of_means_ci

    one_top = ratio_of_means_ci([3.0], [1.0, 2.0, 1.5])
    assert one_top.estimate == pytest.approx(2.0) and 3.0 / 2.0 <= one_top.low <= 2.0 <= one_top.high <= 3.0
    one_bottom = ratio_of_means_ci([1.0, 2.0, 1.5], [3.0])
    assert one_bottom.estimate == pytest.approx(0.5) and 1 / 3 <= one_bottom.low <= 0.5 <= one_bottom.high <= 2 / 3


# ---------------------------------------------------------------------------------------------- paired


def test_sign_flip_p_value_exact_by_hand():
    # differences 0.1, 0.2, 0.05, 0.3, -0.02 (mean 0.126): of the 32 sign patterns, |mean| >= 0.126 for the
    # observed one, the one that flips only -0.02 (mean 0.134), and the negations of both -> 4/32
    x = [1.1, 1.2, 1.05, 1.3, 1.0]
    y = [1.0, 1.0, 1.0, 1.0, 1.02]
    assert sign_flip_p_value(x, y) == pytest.approx(4 / 32)
    assert sign_flip_p_value(y, x) == pytest.approx(4 / 32)  # two-sided
    assert sign_flip_p_value([2.0, 3.0, 4.0], [1.0, 1.0, 1.0]) == pytest.approx(2 / 8)  # all up: the extremes only
    assert sign_flip_p_value([1.0, 2.0], [1.0, 2.0]) == 1.0  # no difference: every pattern is as extreme
    # a pair with a NaN is dropped: the same as the four complete pairs
    assert sign_flip_p_value([1.1, NAN, 1.2, 1.05, 1.3], [1.0, 5.0, 1.0, 1.0, 1.0]) == pytest.approx(2 / 16)
    assert math.isnan(sign_flip_p_value([NAN], [1.0]))
    with pytest.raises(ValueError, match="x has 2 values and y 3"):
        sign_flip_p_value([1.0, 2.0], [1.0, 2.0, 3.0])


def test_sign_flip_p_value_sampled_agrees_with_exact():
    rng = np.random.default_rng(11)
    y = rng.normal(5.0, 1.0, 12)
    x = y + rng.normal(0.3, 0.6, 12)  # 4096 patterns
    exact = sign_flip_p_value(x, y)
    sampled = sign_flip_p_value(x, y, resamples=20_000, exact_limit=0)
    assert 0.0 < exact < 1.0
    assert sampled == pytest.approx(exact, abs=0.01)


def test_paired_ratio_of_means_interval_matches_a_plain_loop_over_pairs():
    # each seed is measured twice: x[i] and y[i] are resampled together, so the interval is narrow when every
    # seed moves alike although the seeds differ widely
    y = np.array([2.0, 4.0, 6.0, 8.0, 10.0, 12.0])
    x = y * np.array([1.08, 1.12, 1.1, 1.09, 1.11, 1.1])
    rng = np.random.default_rng(9)
    ratios = []
    for _ in range(20_000):
        i = rng.integers(0, y.size, y.size)
        ratios.append(x[i].mean() / y[i].mean())
    ci = paired_ratio_of_means_ci(x, y)
    assert ci.estimate == pytest.approx(x.mean() / y.mean()) and ci.n == 6
    assert ci.low == pytest.approx(np.quantile(ratios, 0.025), abs=0.005)
    assert ci.high == pytest.approx(np.quantile(ratios, 0.975), abs=0.005)
    assert 1.0 < ci.low < ci.high < 1.13
    unpaired = ratio_of_means_ci(x, y)  # the same values as two independent groups: far wider
    assert unpaired.low < 1.0 < unpaired.high
    one = paired_ratio_of_means_ci([3.0, NAN], [2.0, 1.0])  # one complete pair: no resampling
    assert (one.estimate, one.low, one.high, one.n) == (1.5, 1.5, 1.5, 1)
    assert math.isnan(paired_ratio_of_means_ci([1.0, 2.0], [0.0, 0.0]).estimate)
