"""The study tool's statistics on data whose answer is known: Wilson intervals against
published values, degenerate and reproducible bootstrap intervals, and the Wilcoxon
signed-rank and sign tests against hand-computed and published p-values."""

import dataclasses
import doctest

import numpy as np
import pytest

import evohum.analysis.stats
from evohum.analysis.stats import bootstrap_band, bootstrap_ci, paired_comparison, sign_test, wilcoxon_signed_rank, wilson_interval

# Newcombe (1998), "Two-sided confidence intervals for the single proportion", Stat. Med. 17,
# Table I, method 3 (score interval without continuity correction); and the 0/10, 5/10 cases.
PUBLISHED_WILSON = [
    (81, 263, 0.2553, 0.3662),
    (15, 148, 0.0624, 0.1605),
    (0, 20, 0.0, 0.1611),
    (1, 29, 0.0061, 0.1718),
    (0, 10, 0.0, 0.2775),
    (5, 10, 0.2366, 0.7634),
]


@pytest.mark.parametrize("k, n, lo, hi", PUBLISHED_WILSON)
def test_wilson_interval_matches_published_values(k, n, lo, hi):
    got = wilson_interval(k, n)
    assert got[0] == pytest.approx(lo, abs=5e-5)
    assert got[1] == pytest.approx(hi, abs=5e-5)


def test_wilson_interval_edges_and_confidence():
    assert wilson_interval(0, 10)[0] == 0.0
    assert wilson_interval(10, 10)[1] == 1.0
    lo, hi = wilson_interval(10, 10)
    assert (lo, hi) == pytest.approx((1 - 0.2775, 1.0), abs=5e-5)  # symmetric to 0/10
    assert wilson_interval(0, 0) == (0.0, 1.0)  # no seeds: no information
    narrow, wide = wilson_interval(3, 10, 0.9), wilson_interval(3, 10, 0.99)
    assert wide[0] < narrow[0] < 0.3 < narrow[1] < wide[1]
    for bad in [(-1, 10), (11, 10), (1, -1)]:
        with pytest.raises(ValueError):
            wilson_interval(*bad)
    with pytest.raises(TypeError):
        wilson_interval(1.5, 10)
    with pytest.raises(ValueError, match="confidence"):
        wilson_interval(1, 10, confidence=95)


def test_bootstrap_ci_of_a_constant_is_degenerate():
    for x in ([2.5] * 7, [0.1] * 5, [4.0]):
        lo, hi = bootstrap_ci(x)
        assert lo == hi == pytest.approx(x[0])
        lo, hi = bootstrap_ci(x, statistic=np.median)
        assert lo == hi == x[0]


def test_bootstrap_ci_is_reproducible_and_covers_the_estimate():
    rng = np.random.default_rng(3)
    x = rng.normal(10.0, 2.0, size=30)
    a = bootstrap_ci(x, seed=0)
    assert a == bootstrap_ci(x, seed=0)
    assert a != bootstrap_ci(x, seed=1)
    assert a[0] < x.mean() < a[1]
    # the percentile interval of the mean is about mean +- 1.96 s / sqrt(n)
    se = x.std(ddof=1) / np.sqrt(len(x))
    assert a[1] - a[0] == pytest.approx(2 * 1.96 * se, rel=0.15)
    # a statistic without an axis argument is applied per resample, with the same draws
    assert bootstrap_ci(x, statistic=lambda v: float(np.mean(v)), n_boot=500) == pytest.approx(
        bootstrap_ci(x, n_boot=500), abs=1e-12)
    assert bootstrap_ci(x, "median", n_boot=500) == bootstrap_ci(x, np.median, n_boot=500)
    with pytest.raises(ValueError, match="empty"):
        bootstrap_ci([])
    with pytest.raises(ValueError, match="NaN"):
        bootstrap_ci([1.0, float("nan")])


def test_bootstrap_band_per_column():
    m = np.array([[1.0, 2.0, 5.0], [1.0, 4.0, 5.0], [1.0, 6.0, 5.0]])
    band = bootstrap_band(m, n_boot=4000)
    assert band.center.tolist() == [1.0, 4.0, 5.0]
    assert band.low[0] == band.high[0] == 1.0 and band.low[2] == band.high[2] == 5.0  # constant columns
    assert 2.0 <= band.low[1] < 4.0 < band.high[1] <= 6.0
    assert band.center.shape == band.low.shape == band.high.shape == (3,)
    again = bootstrap_band(m, n_boot=4000)
    assert np.array_equal(again.low, band.low) and np.array_equal(again.high, band.high)
    # each column's band equals the one-sample interval with the same draws
    assert (band.low[1], band.high[1]) == pytest.approx(bootstrap_ci(m[:, 1], n_boot=4000))
    with pytest.raises(ValueError, match="two-dimensional"):
        bootstrap_band([1.0, 2.0])


def test_wilcoxon_hand_computed_small_examples():
    # n = 5 non-zero differences: T+ is uniform over the 2^5 = 32 sign patterns of ranks 1..5.
    # All positive: T+ = 15, P(T+ >= 15) = 1/32, two-sided 2/32.
    assert wilcoxon_signed_rank([1, 2, 3, 4, 5], [0, 0, 0, 0, 0]) == 0.0625
    # One negative of rank 1: T+ = 14, P(T+ >= 14) = P({1..5}) + P({2..5}) = 2/32, two-sided 4/32.
    assert wilcoxon_signed_rank([-1, 2, 3, 4, 5]) == 0.125
    # Ties: |d| = 1, 1, 2, 3 -> mid-ranks 1.5, 1.5, 3, 4; T+ = 1.5 + 1.5 + 3 = 6. Of the 16 sign
    # patterns, 6 give T+ >= 6 (6, 6, 7, 7, 8.5, 10) and 11 give T+ <= 6: p = 2 * 6/16.
    assert wilcoxon_signed_rank([1, 1, 2, -3]) == 0.75
    # zero differences are dropped, and a and b swapped give the same two-sided p
    assert wilcoxon_signed_rank([3, 4, 5, 6, 7, 1], [2, 2, 2, 2, 2, 1]) == 0.0625
    assert wilcoxon_signed_rank([0, 0, 0, 0, 0], [1, 2, 3, 4, 5]) == 0.0625
    assert wilcoxon_signed_rank([1.0, 2.0], [1.0, 2.0]) == 1.0  # no non-zero difference


def test_wilcoxon_darwins_maize_as_published():
    # Fisher's Design of Experiments: Darwin's cross- minus self-fertilised heights (eighths
    # of an inch). The negative differences have ranks 10 and 14: T- = 24, T+ = 96 of 120; the
    # exact two-sided p is 2 P(T+ >= 96) = 1352 / 2^15
    # (scipy.stats.wilcoxon gives statistic 24, p = 0.041259765625 for these data).
    d = [6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75]
    assert wilcoxon_signed_rank(d) == 1352 / 2 ** 15
    assert wilcoxon_signed_rank(d, method="normal") == pytest.approx(0.044, abs=0.005)


def test_wilcoxon_normal_approximation_is_close_to_exact_for_many_pairs():
    rng = np.random.default_rng(0)
    d = rng.normal(0.3, 1.0, size=40)
    exact, normal = wilcoxon_signed_rank(d, method="exact"), wilcoxon_signed_rank(d, method="normal")
    assert normal == pytest.approx(exact, abs=0.01)
    many = rng.normal(size=80)  # beyond EXACT_WILCOXON_MAX_N "auto" takes the normal approximation
    assert wilcoxon_signed_rank(many) == wilcoxon_signed_rank(many, method="normal")
    with pytest.raises(ValueError, match="method"):
        wilcoxon_signed_rank(d, method="magic")


def test_sign_test_hand_computed():
    assert sign_test([1, 1, 1, 1, 1], [0, 0, 0, 0, 0]) == 2 / 32
    # 1 positive, 7 negative of 8: P(X <= 1) = (1 + 8) / 256, two-sided 18 / 256
    assert sign_test([1, 0, 0, 0, 0, 0, 0, 0, 1, 1], [0, 1, 1, 1, 1, 1, 1, 1, 1, 1]) == 18 / 256
    assert sign_test([1, 0, 1, 0], [0, 1, 0, 1]) == 1.0
    assert sign_test([1, 1], [1, 1]) == 1.0


def test_paired_comparison_is_a_small_frozen_result():
    ga = [40.0, 42.0, 39.0, 45.0, 41.0]
    hc = [38.0, 38.5, 39.5, 40.0, 37.0]
    c = paired_comparison(ga, hc)
    assert c.effect == 3.5 and c.statistic == "median" and c.n == 5
    assert c.test == "Wilcoxon signed-rank (exact)"
    assert c.p_value == wilcoxon_signed_rank(ga, hc) == 0.125  # one negative difference, the smallest
    assert c.ci == bootstrap_ci(np.subtract(ga, hc), np.median)
    assert c.ci[0] <= c.effect <= c.ci[1]
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.effect = 0.0
    s = paired_comparison([1, 1, 1, 0, 1], [0, 0, 1, 0, 0], statistic="mean", test="sign")
    assert s.effect == pytest.approx(0.6) and s.test == "exact sign test" and s.p_value == 0.25
    empty = paired_comparison([], [])
    assert empty.n == 0 and np.isnan(empty.effect)
    assert empty.to_dict()["effect"] is None and empty.to_dict()["ci"] == [None, None]
    with pytest.raises(ValueError, match="paired"):
        paired_comparison([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="unknown test"):
        paired_comparison([1.0], [2.0], test="t")


def test_docstring_examples():
    result = doctest.testmod(evohum.analysis.stats, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 0
