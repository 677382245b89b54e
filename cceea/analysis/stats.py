"""Statistics over seeds, shared by :mod:`cceea.analysis.plot` and :mod:`cceea.analysis.summary`
(docs/design.md#measuring).

- :func:`final_value`: the one definition of a seed's "final" score, the mean of a progress column over the
  last 20% of the seed's scored generations (at least one); :func:`seed_summary` is a seed's entry of
  ``summary.json`` (final, last and best champion G).
- :func:`mean_ci`: the mean with a Student-t interval.
- :func:`bootstrap_mean_ci`, :func:`iqm`: the mean with a seeded 95% bootstrap interval, and the
  interquartile mean, for a group of seeds; :func:`bootstrap_mean_columns` is the same interval for every
  column of a (seeds, generations) matrix at once (the bands of learning curves).
- :func:`ratio_of_means_ci`, :func:`probability_of_improvement`, :func:`permutation_p_value`,
  :func:`welch_t_test`: a group against its baseline.
- :func:`paired_ratio_of_means_ci`, :func:`sign_flip_p_value`: the same seeds measured twice (a run at two
  horizons), each seed paired with itself.

Bootstrap intervals are percentile intervals (as rliable reports them) from :func:`scipy.stats.bootstrap`
with a fixed seed, so a report made twice prints the same digits.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

__all__ = [
    "FINAL_FRACTION",
    "BOOTSTRAP_RESAMPLES",
    "BOOTSTRAP_SEED",
    "EXACT_PERMUTATION_LIMIT",
    "Interval",
    "final_window",
    "final_value",
    "seed_summary",
    "t_critical",
    "mean_ci",
    "bootstrap_mean_ci",
    "bootstrap_mean_columns",
    "iqm",
    "ratio_of_means_ci",
    "probability_of_improvement",
    "permutation_p_value",
    "welch_t_test",
    "paired_ratio_of_means_ci",
    "sign_flip_p_value",
    "EXACT_SIGN_FLIP_LIMIT",
]

#: "Final" is the mean over this last fraction of a seed's scored generations (docs/design.md#measuring).
FINAL_FRACTION = 0.2
BOOTSTRAP_RESAMPLES = 10_000
BOOTSTRAP_SEED = 0
#: :func:`bootstrap_mean_columns` resamples at most this many values at once (columns x resamples x seeds).
_BOOTSTRAP_CHUNK = 4_000_000
#: Permutation tests enumerate every split of the pooled values when there are at most this many.
EXACT_PERMUTATION_LIMIT = 100_000
#: Sign-flip tests enumerate all 2**n sign patterns up to this many pairs.
EXACT_SIGN_FLIP_LIMIT = 16


@dataclass(frozen=True)
class Interval:
    """An estimate with its confidence interval, and the number of values it came from."""

    estimate: float
    low: float
    high: float
    n: int


def _finite(values: Sequence[float] | np.ndarray) -> np.ndarray:
    v = np.asarray(values, dtype=float).ravel()
    return v[np.isfinite(v)]


# ---------------------------------------------------------------------------------------------- final value


def final_window(champion_g: Sequence[float] | np.ndarray, last: int | None = None) -> slice:
    """The generations that make a seed's final value: from the first of its last scored generations to the end.

    ``champion_g`` is the seed's ``champion_g`` column (NaN where the champion was not scored). The window
    starts at the first of the last ``ceil(FINAL_FRACTION * scored)`` scored generations (at least one), or
    of the last ``last`` scored ones when given. A seed with no scored generation gives an empty slice.
    """
    scored = np.flatnonzero(np.isfinite(np.asarray(champion_g, dtype=float)))
    if scored.size == 0:
        return slice(0, 0)
    if last is None:
        # round() first: 0.2 * 15 is 3.0000000000000004 in floating point, which ceil would make 4
        count = max(1, math.ceil(round(FINAL_FRACTION * scored.size, 9)))
    else:
        if last < 1:
            raise ValueError(f"last: expected an integer >= 1, got {last}")
        count = last
    return slice(int(scored[-min(count, scored.size)]), None)


def final_value(progress: dict[str, np.ndarray], metric: str = "champion_g", last: int | None = None) -> float:
    """A seed's final value of a progress column: the mean of its filled cells inside :func:`final_window`.

    For ``champion_g`` and ``champion_g_norm`` that is the mean over the last 20% of scored generations;
    a column filled every generation (``stepping_stone_rate``) is averaged over every generation of the
    window. NaN when the seed has no scored generation or the column is empty there.
    """
    if metric not in progress:
        raise KeyError(f"metric {metric!r}: not a progress column; choose one of {', '.join(progress)}")
    window = final_window(progress["champion_g"], last)
    v = _finite(np.asarray(progress[metric], dtype=float)[window])
    return float(v.mean()) if v.size else math.nan


def seed_summary(progress: dict[str, np.ndarray], seed: int) -> dict[str, Any]:
    """One seed's entry of ``summary.json``, from its progress columns.

    ``final_champion_g`` and ``final_champion_g_norm`` are :func:`final_value` (the mean over the last 20% of
    scored generations), as in index.csv, ``summary`` and the plots; ``last_champion_g`` and
    ``last_champion_g_norm`` are the last scored generation's, ``best_champion_g`` the highest. None where
    the seed has no score.
    """
    g = np.asarray(progress["champion_g"], dtype=float)
    scored = np.flatnonzero(np.isfinite(g))

    def number(v: float) -> float | None:
        return None if math.isnan(v) else float(v)

    last = int(scored[-1]) if scored.size else None
    return {
        "seed": int(seed),
        "generations": int(g.size),
        "final_champion_g": number(final_value(progress, "champion_g")),
        "final_champion_g_norm": number(final_value(progress, "champion_g_norm")),
        "last_champion_g": None if last is None else float(g[last]),
        "last_champion_g_norm": None if last is None else number(float(progress["champion_g_norm"][last])),
        "best_champion_g": float(g[scored].max()) if scored.size else None,
        "seconds": float(sum(float(s) for s in progress["seconds"])),  # in order, as the run adds them
    }


# ---------------------------------------------------------------------------------------------- t interval


def _t_two_sided_cdf(t: float, df: int) -> float:
    """P(|T| <= t) for Student's t with integer ``df`` (Abramowitz & Stegun 26.7.3-4, a finite sum)."""
    theta = math.atan(t / math.sqrt(df))
    s, c = math.sin(theta), math.cos(theta)
    c2 = c * c
    term = acc = 1.0
    if df % 2 == 1:
        if df == 1:
            return 2.0 * theta / math.pi
        for k in range(1, (df - 3) // 2 + 1):
            term *= (2 * k) / (2 * k + 1) * c2
            acc += term
        return 2.0 / math.pi * (theta + s * c * acc)
    for k in range(1, (df - 2) // 2 + 1):
        term *= (2 * k - 1) / (2 * k) * c2
        acc += term
    return s * acc


@lru_cache(maxsize=256)
def t_critical(df: int, level: float = 0.95) -> float:
    """The two-sided Student-t critical value: ``t`` with ``P(|T| <= t) = level`` for ``df`` degrees of freedom.

    Exact for every integer ``df >= 1``: bisection on the closed-form t CDF for integer degrees of freedom
    (no table). ``t_critical(1) = 12.706``, ``t_critical(30) = 2.042``, tending to 1.960.
    """
    df = int(df)
    if df < 1:
        raise ValueError(f"df: expected an integer >= 1, got {df}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level: expected a probability in (0, 1), got {level}")
    lo, hi = 0.0, 1.0
    while _t_two_sided_cdf(hi, df) < level:
        lo, hi = hi, 2.0 * hi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if _t_two_sided_cdf(mid, df) < level:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def mean_ci(values: Sequence[float] | np.ndarray, level: float = 0.95) -> tuple[float, float, float, int]:
    """Mean of the finite ``values`` and its t-interval: ``(mean, low, high, n)``.

    ``mean +- t(level, n - 1) * sd / sqrt(n)`` with the sample standard deviation. NaNs are dropped first.
    One value gives ``low == high == mean``; none gives NaNs and ``n = 0``.
    """
    v = _finite(values)
    n = int(v.size)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    m = float(v.mean())
    if n == 1:
        return m, m, m, 1
    half = t_critical(n - 1, level) * float(v.std(ddof=1)) / math.sqrt(n)
    return m, m - half, m + half, n


# ---------------------------------------------------------------------------------------------- one group


def _bootstrap_arrays(samples: tuple[np.ndarray, ...], statistic: Callable[..., np.ndarray], level: float,
                      resamples: int, seed: int, axis: int = 0, paired: bool = False) -> tuple[np.ndarray, np.ndarray]:
    from scipy.stats import bootstrap

    res = bootstrap(samples, statistic, n_resamples=resamples, confidence_level=level, method="percentile",
                    vectorized=True, paired=paired, axis=axis, rng=np.random.default_rng(seed))
    return np.asarray(res.confidence_interval.low), np.asarray(res.confidence_interval.high)


def _bootstrap(samples: tuple[np.ndarray, ...], statistic: Callable[..., np.ndarray], level: float, resamples: int,
               seed: int, paired: bool = False) -> tuple[float, float]:
    low, high = _bootstrap_arrays(samples, statistic, level, resamples, seed, paired=paired)
    return float(low), float(high)


def _mean(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis)


def bootstrap_mean_ci(values: Sequence[float] | np.ndarray, level: float = 0.95,
                      resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED) -> Interval:
    """The mean of the finite ``values`` with a percentile bootstrap interval (seeded: the same every time).

    One value, or values all equal, give an interval collapsed onto the mean; none gives NaNs and ``n = 0``.
    """
    v = _finite(values)
    if v.size == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    m = float(v.mean())
    if v.size == 1 or np.all(v == v[0]):
        return Interval(m, m, m, int(v.size))
    low, high = _bootstrap((v,), _mean, level, resamples, seed)
    return Interval(m, low, high, int(v.size))


def bootstrap_mean_columns(values: np.ndarray, level: float = 0.95, resamples: int = BOOTSTRAP_RESAMPLES,
                           seed: int = BOOTSTRAP_SEED) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`bootstrap_mean_ci` of every column of ``values`` (seeds, columns): ``(mean, low, high, n)`` arrays.

    Each column uses its finite values. Columns with the same seeds present are resampled together, with the
    seed's generator started afresh for each batch, so every column draws the resamples that
    :func:`bootstrap_mean_ci` of that column alone draws (its bounds agree up to the rounding of a mean taken
    along another axis). One value, or equal values, collapse onto the mean; no value gives NaNs and ``n = 0``.
    """
    v = np.asarray(values, dtype=float)
    if v.ndim != 2:
        raise ValueError(f"values: expected a (seeds, columns) matrix, got shape {v.shape}")
    finite = np.isfinite(v)
    n = finite.sum(axis=0)
    columns = [v[finite[:, j], j] for j in range(v.shape[1])]
    mean = np.array([float(c.mean()) if c.size else math.nan for c in columns])  # as bootstrap_mean_ci takes it
    low, high = mean.copy(), mean.copy()
    patterns: dict[bytes, list[int]] = {}  # the columns to resample, by the seeds they have
    for j, c in enumerate(columns):
        if c.size > 1 and np.any(c != c[0]):
            patterns.setdefault(finite[:, j].tobytes(), []).append(j)
    for same in patterns.values():
        rows = finite[:, same[0]]
        step = max(1, _BOOTSTRAP_CHUNK // (resamples * int(rows.sum())))
        for start in range(0, len(same), step):
            cols = same[start:start + step]
            lo, hi = _bootstrap_arrays((v[np.ix_(rows, cols)],), _mean, level, resamples, seed, axis=0)
            low[cols], high[cols] = lo, hi
    return mean, low, high, n.astype(int)


def iqm(values: Sequence[float] | np.ndarray) -> float:
    """The interquartile mean: the mean of the middle 50% of the finite values.

    ``floor(n / 4)`` values are cut from each end (scipy's ``trim_mean(values, 0.25)``, as rliable uses), so
    fewer than four values give the plain mean. NaN when there is no value.
    """
    from scipy.stats import trim_mean

    v = _finite(values)
    return float(trim_mean(v, 0.25)) if v.size else math.nan


# ---------------------------------------------------------------------------------------------- two groups


def _ratio_of_means(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.mean(x, axis=axis) / np.mean(y, axis=axis)


def ratio_of_means_ci(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray, level: float = 0.95,
                      resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED) -> Interval:
    """``mean(x) / mean(y)`` with a percentile bootstrap interval, ``x`` and ``y`` resampled independently.

    NaN when either group is empty or ``mean(y)`` is 0; the bounds are NaN when some resample of ``y`` has
    mean 0 (the ratio is then undefined). A group of one value resamples to itself, so only the other group
    is resampled then. ``n`` is ``len(x)``.
    """
    a, b = _finite(x), _finite(y)
    if a.size == 0 or b.size == 0 or b.mean() == 0:
        return Interval(math.nan, math.nan, math.nan, int(a.size))
    r = float(a.mean() / b.mean())
    if (a.size == 1 or np.all(a == a[0])) and (b.size == 1 or np.all(b == b[0])):
        return Interval(r, r, r, int(a.size))
    if a.size == 1:  # scipy's bootstrap needs two values in every sample it resamples
        low, high = _bootstrap((b,), lambda y, axis=-1: a[0] / np.mean(y, axis=axis), level, resamples, seed)
        low, high = min(low, high), max(low, high)
    elif b.size == 1:
        low, high = _bootstrap((a,), lambda x, axis=-1: np.mean(x, axis=axis) / b[0], level, resamples, seed)
    else:
        low, high = _bootstrap((a, b), _ratio_of_means, level, resamples, seed)
    if not (math.isfinite(low) and math.isfinite(high)):
        low = high = math.nan
    return Interval(r, low, high, int(a.size))


def probability_of_improvement(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> float:
    """``P(X > Y) + 0.5 P(X = Y)`` over all pairs of a value of ``x`` and a value of ``y`` (NaN if one is empty)."""
    a, b = _finite(x), _finite(y)
    if a.size == 0 or b.size == 0:
        return math.nan
    greater = (a[:, None] > b[None, :]).sum()
    equal = (a[:, None] == b[None, :]).sum()
    return float((greater + 0.5 * equal) / (a.size * b.size))


def permutation_p_value(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray,
                        resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED,
                        exact_limit: int = EXACT_PERMUTATION_LIMIT) -> float:
    """Two-sided permutation test of equal means: the share of relabelings with ``|mean(x') - mean(y')|`` at
    least the observed one.

    Every split of the pooled values into groups of the sizes of ``x`` and ``y`` is enumerated when there
    are at most ``exact_limit`` of them (the exact p-value, the observed split included); otherwise
    :func:`scipy.stats.permutation_test` draws ``resamples`` seeded relabelings. NaN when a group is empty.
    """
    a, b = _finite(x), _finite(y)
    if a.size == 0 or b.size == 0:
        return math.nan
    observed = abs(a.mean() - b.mean())
    pooled = np.concatenate([a, b])
    # relative tolerance: a split with the same |difference| up to rounding counts as at least as extreme
    threshold = observed - 1e-12 * max(1.0, float(np.abs(pooled).max()))
    if math.comb(pooled.size, a.size) <= exact_limit:
        splits = np.fromiter(itertools.chain.from_iterable(itertools.combinations(range(pooled.size), a.size)),
                             dtype=np.intp).reshape(-1, a.size)
        sum_a = pooled[splits].sum(axis=1)
        diffs = np.abs(sum_a / a.size - (pooled.sum() - sum_a) / b.size)
        return float(np.count_nonzero(diffs >= threshold) / diffs.size)
    from scipy.stats import permutation_test

    def abs_difference(u: np.ndarray, v: np.ndarray, axis: int = -1) -> np.ndarray:
        return np.abs(np.mean(u, axis=axis) - np.mean(v, axis=axis))

    res = permutation_test((a, b), abs_difference, permutation_type="independent", alternative="greater",
                           n_resamples=resamples, vectorized=True, rng=np.random.default_rng(seed))
    return float(res.pvalue)


def welch_t_test(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> tuple[float, float]:
    """Welch's unequal-variance t-test of equal means: ``(t, two-sided p)``; NaNs with fewer than two values
    in a group or no variance in either."""
    from scipy.stats import ttest_ind

    a, b = _finite(x), _finite(y)
    if a.size < 2 or b.size < 2 or (a.var() == 0 and b.var() == 0):
        return math.nan, math.nan
    res = ttest_ind(a, b, equal_var=False)
    return float(res.statistic), float(res.pvalue)


# ---------------------------------------------------------------------------------------------- paired


def _pairs(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pairs ``(x[i], y[i])`` where both are finite; ValueError unless ``x`` and ``y`` have one length."""
    a, b = np.asarray(x, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
    if a.size != b.size:
        raise ValueError(f"paired values: x has {a.size} values and y {b.size}; pair each x with one y")
    keep = np.isfinite(a) & np.isfinite(b)
    return a[keep], b[keep]


def paired_ratio_of_means_ci(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray, level: float = 0.95,
                             resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED) -> Interval:
    """``mean(x) / mean(y)`` over pairs ``(x[i], y[i])`` (seed i measured twice), with a percentile bootstrap
    interval that resamples whole pairs.

    Pairs with a NaN are dropped. NaN when no pair is left or ``mean(y)`` is 0; the bounds are NaN when some
    resample's ``mean(y)`` is 0. One pair, or pairs that are all alike, give an interval collapsed onto the
    estimate. ``n`` is the number of pairs.
    """
    a, b = _pairs(x, y)
    if a.size == 0 or b.mean() == 0:
        return Interval(math.nan, math.nan, math.nan, int(a.size))
    r = float(a.mean() / b.mean())
    if a.size == 1 or (np.all(a == a[0]) and np.all(b == b[0])):
        return Interval(r, r, r, int(a.size))
    low, high = _bootstrap((a, b), _ratio_of_means, level, resamples, seed, paired=True)
    if not (math.isfinite(low) and math.isfinite(high)):
        low = high = math.nan
    return Interval(r, low, high, int(a.size))


def sign_flip_p_value(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray,
                      resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED,
                      exact_limit: int = EXACT_SIGN_FLIP_LIMIT) -> float:
    """Two-sided paired permutation test of equal means: under the null each pair's difference ``x[i] - y[i]``
    is as likely negative as positive, and p is the share of sign patterns whose ``|mean|`` of the signed
    differences is at least the observed one.

    All ``2**n`` patterns are enumerated for up to ``exact_limit`` pairs (the exact p-value, the observed
    pattern included: with 5 pairs the smallest p is 2/32 = 0.0625); otherwise
    :func:`scipy.stats.permutation_test` draws ``resamples`` seeded patterns. Pairs with a NaN are dropped;
    NaN when none is left.
    """
    a, b = _pairs(x, y)
    if a.size == 0:
        return math.nan
    d = a - b
    observed = abs(d.mean())
    threshold = observed - 1e-12 * max(1.0, float(np.abs(d).max()))
    if d.size <= exact_limit:
        signs = 1.0 - 2.0 * ((np.arange(2 ** d.size)[:, None] >> np.arange(d.size)[None, :]) & 1)
        means = np.abs((signs * d).sum(axis=1) / d.size)
        return float(np.count_nonzero(means >= threshold) / means.size)
    from scipy.stats import permutation_test

    def abs_mean_difference(u: np.ndarray, v: np.ndarray, axis: int = -1) -> np.ndarray:
        return np.abs(np.mean(u - v, axis=axis))

    res = permutation_test((a, b), abs_mean_difference, permutation_type="samples", alternative="greater",
                           n_resamples=resamples, vectorized=True, rng=np.random.default_rng(seed))
    return float(res.pvalue)
