"""Small, dependency-free statistics for multi-seed studies (``python -m evohum.study``).

Everything here is deterministic: the bootstrap draws from ``numpy.random.default_rng(seed)``,
so the same data and seed give the same interval on any machine.

- :func:`wilson_interval`: a binomial success rate's interval (k successes in n seeds).
- :func:`bootstrap_ci`: a percentile bootstrap interval of any statistic of one sample.
- :func:`bootstrap_band`: the same per column of a (replicates, columns) matrix, the
  replicates resampled jointly (a band around a mean curve, e.g. best-so-far per generation).
- :func:`wilcoxon_signed_rank`, :func:`sign_test`: two-sided paired tests.
- :func:`fisher_exact_greater`: one-sided Fisher exact test of two proportions.
- :func:`paired_comparison`: effect of paired differences, its bootstrap interval and a test.

>>> [round(v, 4) for v in wilson_interval(5, 10)]
[0.2366, 0.7634]
>>> bootstrap_ci([3.0, 3.0, 3.0])
(3.0, 3.0)
>>> wilcoxon_signed_rank([1.0, 2.0, 3.0, 4.0, 5.0], [0, 0, 0, 0, 0])  # all 5 differences positive: 2 / 2**5
0.0625
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist
from typing import Any, Callable, NamedTuple

import numpy as np

__all__ = ["fisher_exact_greater", "wilson_interval", "success_rate", "format_success", "bootstrap_ci", "bootstrap_band", "Band", "wilcoxon_signed_rank", "sign_test",
           "paired_comparison", "PairedComparison", "EXACT_WILCOXON_MAX_N"]

#: up to this many non-zero differences the Wilcoxon p-value is exact (else normal approximation)
EXACT_WILCOXON_MAX_N = 50


def _z(confidence: float) -> float:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence should be in (0, 1), got {confidence!r}")
    return NormalDist().inv_cdf(0.5 + confidence / 2.0)


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a success rate: ``k`` successes in ``n`` trials.

    Unlike the normal ("Wald") interval it stays inside [0, 1] and is not empty at
    k = 0 or k = n, which is where small studies live (0 of 10 seeds succeed: the rate
    is below 28 % with 95 % confidence, not "exactly 0").  ``n == 0`` gives (0, 1).

    >>> [round(v, 4) for v in wilson_interval(0, 10)]
    [0.0, 0.2775]
    >>> [round(v, 4) for v in wilson_interval(10, 10)]
    [0.7225, 1.0]
    """
    if isinstance(k, bool) or isinstance(n, bool) or int(k) != k or int(n) != n:
        raise TypeError(f"k and n should be whole numbers, got k={k!r}, n={n!r}")
    k, n = int(k), int(n)
    if n < 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return (0.0, 1.0)
    z = _z(confidence)
    z2 = z * z
    p = k / n
    denom = 1.0 + z2 / n
    center = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    lo, hi = max(0.0, center - half), min(1.0, center + half)
    if k == 0:
        lo = 0.0
    if k == n:
        hi = 1.0
    return (lo, hi)


def success_rate(flags) -> dict:
    """Successes among ``flags`` (bools): ``{"k", "n", "rate" (None when n = 0),
    "wilson95": [lo, hi]}``, the 95 % Wilson interval."""
    flags = list(flags)
    k, n = int(sum(flags)), len(flags)
    lo, hi = wilson_interval(k, n)
    return {"k": k, "n": n, "rate": k / n if n else None, "wilson95": [lo, hi]}


def format_success(s: dict) -> str:
    """A :func:`success_rate` as the summaries print it: ``k/n [lo, hi] %``."""
    if not s["n"]:
        return "–"
    lo, hi = s["wilson95"]
    return f"{s['k']}/{s['n']} [{100 * lo:.0f}, {100 * hi:.0f}] %"


def _statistic_name(statistic: Callable | str) -> str:
    if isinstance(statistic, str):
        return statistic
    return getattr(statistic, "__name__", "statistic")


def _resolve_statistic(statistic: Callable | str) -> Callable:
    if isinstance(statistic, str):
        table = {"mean": np.mean, "median": np.median}
        if statistic not in table:
            raise ValueError(f"unknown statistic {statistic!r}; use 'mean', 'median' or a callable")
        return table[statistic]
    if not callable(statistic):
        raise TypeError(f"statistic should be a callable or 'mean'/'median', got {statistic!r}")
    return statistic


def _along(statistic: Callable, data: np.ndarray, axis: int) -> np.ndarray:
    """``statistic`` over ``axis`` of ``data``: with an ``axis=`` argument when it takes
    one (numpy reductions), else one call per slice."""
    try:
        out = np.asarray(statistic(data, axis=axis), dtype=float)
        expected = data.shape[:axis % data.ndim] + data.shape[axis % data.ndim + 1:]
        if out.shape == expected:
            return out
    except TypeError:
        pass
    return np.asarray(np.apply_along_axis(lambda v: float(statistic(v)), axis, data), dtype=float)


def _check_boot(n_boot: int, confidence: float) -> float:
    if isinstance(n_boot, bool) or int(n_boot) != n_boot or n_boot < 1:
        raise ValueError(f"n_boot should be a whole number >= 1, got {n_boot!r}")
    _z(confidence)
    return (1.0 - confidence) / 2.0


def bootstrap_ci(x, statistic: Callable | str = np.mean, n_boot: int = 10_000, confidence: float = 0.95,
                 seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic(x)``.

    x: shape (n,), finite. Draws ``n_boot`` resamples of size n with replacement
    (``default_rng(seed)``, so the interval is reproducible) and returns the
    (1 - confidence) / 2 and (1 + confidence) / 2 quantiles of the statistic over them.
    A constant sample (or n = 1) gives a degenerate interval (c, c).

    With few replicates (5-10 seeds) a percentile interval is too narrow (it cannot
    extend past the sample's range); read it as a description of the spread, and the
    paired test's p-value as the evidence.

    >>> lo, hi = bootstrap_ci([1.0, 2.0, 3.0, 4.0, 5.0])
    >>> 1.0 <= lo < 3.0 < hi <= 5.0
    True
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"x should be one-dimensional, got shape {x.shape}")
    if len(x) == 0:
        raise ValueError("x is empty: no bootstrap interval")
    if not np.all(np.isfinite(x)):
        raise ValueError("x holds NaN or infinite values")
    alpha = _check_boot(n_boot, confidence)
    stat = _resolve_statistic(statistic)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(x), size=(int(n_boot), len(x)))
    values = _along(stat, x[idx], axis=1)
    lo, hi = np.quantile(values, [alpha, 1.0 - alpha])
    return (float(lo), float(hi))


class Band(NamedTuple):
    """A statistic per column and its bootstrap interval: three arrays of shape (columns,)."""

    center: np.ndarray
    low: np.ndarray
    high: np.ndarray


def bootstrap_band(matrix, statistic: Callable | str = np.mean, n_boot: int = 2_000, confidence: float = 0.95,
                   seed: int = 0) -> Band:
    """Per-column statistic of ``matrix`` (replicates, columns) with a percentile bootstrap band.

    Rows (e.g. seeds) are resampled jointly, the same rows for every column, so the band
    is that of the whole curve's statistic (e.g. the mean best-so-far per generation).
    Returns :class:`Band` (center, low, high), each of shape (columns,).

    >>> band = bootstrap_band([[1.0, 2.0], [1.0, 4.0]])
    >>> band.center.tolist(), band.low.tolist(), band.high.tolist()
    ([1.0, 3.0], [1.0, 2.0], [1.0, 4.0])
    """
    m = np.asarray(matrix, dtype=float)
    if m.ndim != 2:
        raise ValueError(f"matrix should be two-dimensional (replicates, columns), got shape {m.shape}")
    if m.shape[0] == 0:
        raise ValueError("matrix has no rows: no bootstrap band")
    if not np.all(np.isfinite(m)):
        raise ValueError("matrix holds NaN or infinite values")
    alpha = _check_boot(n_boot, confidence)
    stat = _resolve_statistic(statistic)
    center = _along(stat, m, axis=0)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, m.shape[0], size=(int(n_boot), m.shape[0]))
    values = _along(stat, m[idx], axis=1)  # (n_boot, columns)
    lo, hi = np.quantile(values, [alpha, 1.0 - alpha], axis=0)
    return Band(center, lo, hi)


def _differences(a, b) -> np.ndarray:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.ndim != 1 or a.shape != b.shape:
        raise ValueError(f"a and b should be paired one-dimensional samples of one length, got shapes {a.shape} and {b.shape}")
    d = a - b
    if not np.all(np.isfinite(d)):
        raise ValueError("the paired samples hold NaN or infinite values")
    return d


def _midranks(v: np.ndarray) -> np.ndarray:
    """Ranks 1..n of v, ties given the mean of their ranks."""
    order = np.argsort(v, kind="mergesort")
    sorted_v = v[order]
    ranks = np.empty(len(v))
    i = 0
    while i < len(v):
        j = i
        while j + 1 < len(v) and sorted_v[j + 1] == sorted_v[i]:
            j += 1
        ranks[order[i:j + 1]] = 0.5 * (i + j) + 1.0
        i = j + 1
    return ranks


def wilcoxon_signed_rank(a, b=None, *, method: str = "auto") -> float:
    """Two-sided p-value of the Wilcoxon signed-rank test of paired samples.

    a, b: shape (n,) each (or ``a`` alone: the differences). Zero differences are
    dropped (Wilcoxon's convention); tied absolute differences get mid-ranks. The
    statistic is T+, the rank sum of the positive differences. ``method``: "exact"
    (the permutation distribution of T+ over the 2^n sign assignments of the observed
    ranks, by dynamic programming, exact also with ties), "normal" (normal
    approximation with tie and continuity correction), or "auto" (exact up to
    :data:`EXACT_WILCOXON_MAX_N` non-zero differences). No non-zero difference gives 1.

    >>> d = [6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75]  # Darwin's maize, via Fisher
    >>> round(wilcoxon_signed_rank(d), 6)
    0.04126
    """
    d = _differences(a, np.zeros_like(np.asarray(a, dtype=float)) if b is None else b)
    if method not in ("auto", "exact", "normal"):
        raise ValueError(f"method should be 'auto', 'exact' or 'normal', got {method!r}")
    d = d[d != 0]
    n = len(d)
    if n == 0:
        return 1.0
    ranks = _midranks(np.abs(d))
    t_plus = float(ranks[d > 0].sum())
    if method == "exact" or (method == "auto" and n <= EXACT_WILCOXON_MAX_N):
        doubled = np.rint(2 * ranks).astype(np.int64)  # mid-ranks are multiples of 1/2
        dist = np.zeros(int(doubled.sum()) + 1)
        dist[0] = 1.0
        for r in doubled:  # each rank joins T+ or not, with probability 1/2
            shifted = np.zeros_like(dist)
            shifted[r:] = dist[:len(dist) - r]
            dist = 0.5 * (dist + shifted)
        t2 = int(round(2 * t_plus))
        p = 2.0 * min(float(dist[:t2 + 1].sum()), float(dist[t2:].sum()))
        return min(1.0, p)
    mean = n * (n + 1) / 4.0
    _, counts = np.unique(np.abs(d), return_counts=True)
    var = n * (n + 1) * (2 * n + 1) / 24.0 - float(np.sum(counts ** 3 - counts)) / 48.0
    if var <= 0:
        return 1.0
    z = max(0.0, abs(t_plus - mean) - 0.5) / math.sqrt(var)
    return min(1.0, 2.0 * (1.0 - NormalDist().cdf(z)))


def sign_test(a, b=None) -> float:
    """Two-sided exact sign test of paired samples: of the non-zero differences, is the
    share of positive ones 1/2? On 0/1 success data this is the exact McNemar test (only
    the seeds where one algorithm succeeds and the other does not carry evidence).

    >>> sign_test([1, 1, 1, 1, 1], [0, 0, 0, 0, 0])  # 5 of 5 discordant pairs favour a
    0.0625
    >>> sign_test([1, 0], [1, 0])  # no discordant pair
    1.0
    """
    d = _differences(a, np.zeros_like(np.asarray(a, dtype=float)) if b is None else b)
    pos, neg = int(np.sum(d > 0)), int(np.sum(d < 0))
    m = pos + neg
    if m == 0:
        return 1.0
    tail = sum(math.comb(m, i) for i in range(min(pos, neg) + 1)) / 2.0 ** m
    return min(1.0, 2.0 * tail)


def fisher_exact_greater(k_a: int, n_a: int, k_b: int, n_b: int) -> float:
    """One-sided Fisher exact test: is the proportion ``k_a / n_a`` greater than
    ``k_b / n_b``? The probability, with both margins fixed, of at least ``k_a`` of the
    ``k_a + k_b`` events falling in the first sample (the hypergeometric tail).

    >>> round(fisher_exact_greater(6, 158, 2, 158), 3)  # the lever's fall flips against the noise floor's
    0.141
    >>> fisher_exact_greater(0, 10, 0, 10)
    1.0
    """
    if not (0 <= k_a <= n_a and 0 <= k_b <= n_b and n_a + n_b > 0):
        raise ValueError(f"need 0 <= k <= n for both samples, got {k_a}/{n_a} and {k_b}/{n_b}")
    k, n = k_a + k_b, n_a + n_b
    total = math.comb(n, k)
    return min(1.0, sum(math.comb(n_a, i) * math.comb(n_b, k - i) for i in range(k_a, min(k, n_a) + 1)) / total)


_TESTS = {"wilcoxon": "Wilcoxon signed-rank", "sign": "exact sign test"}


@dataclass(frozen=True)
class PairedComparison:
    """The comparison of paired samples a and b (e.g. GA and hill climbing on the same seeds).

    effect: ``statistic`` of the differences a - b; ci: its percentile bootstrap
    interval (low, high) at ``confidence``; test: the test's name; p_value: its two-sided
    p-value; n: the number of pairs."""

    effect: float
    ci: tuple[float, float]
    test: str
    p_value: float
    n: int
    statistic: str = "median"
    confidence: float = 0.95

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN becomes None)."""
        def clean(v):
            return None if isinstance(v, float) and not math.isfinite(v) else v

        return {"effect": clean(self.effect), "ci": [clean(self.ci[0]), clean(self.ci[1])], "test": self.test,
                "p_value": clean(self.p_value), "n": self.n, "statistic": self.statistic,
                "confidence": self.confidence}


def paired_comparison(a, b, *, statistic: Callable | str = "median", test: str = "wilcoxon", n_boot: int = 10_000,
                      confidence: float = 0.95, seed: int = 0) -> PairedComparison:
    """Compare paired samples a and b, shape (n,) each (pair i: the same seed).

    effect = statistic(a - b) ("median", "mean" or a callable taking an array and
    ``axis``), with its bootstrap interval (:func:`bootstrap_ci`, resampling pairs);
    test "wilcoxon" (:func:`wilcoxon_signed_rank`, for continuous scores) or "sign"
    (:func:`sign_test`, for 0/1 successes: effect "mean" is then the difference of the
    success rates). No pairs give NaN effect, interval and p-value.

    >>> c = paired_comparison([3.0, 4.0, 5.0, 6.0, 7.0], [1.0, 1.0, 1.0, 1.0, 1.0])
    >>> c.effect, c.test, c.p_value, c.n
    (4.0, 'Wilcoxon signed-rank (exact)', 0.0625, 5)
    """
    d = _differences(a, b)
    if test not in _TESTS:
        raise ValueError(f"unknown test {test!r}; use one of {', '.join(_TESTS)}")
    stat = _resolve_statistic(statistic)
    name = _statistic_name(statistic)
    if len(d) == 0:
        nan = float("nan")
        return PairedComparison(nan, (nan, nan), _TESTS[test], nan, 0, name, confidence)
    effect = float(stat(d))
    ci = bootstrap_ci(d, stat, n_boot=n_boot, confidence=confidence, seed=seed)
    if test == "wilcoxon":
        n_nonzero = int(np.sum(d != 0))
        label = "exact" if n_nonzero <= EXACT_WILCOXON_MAX_N else "normal approximation"
        return PairedComparison(effect, ci, f"{_TESTS[test]} ({label})", wilcoxon_signed_rank(d), len(d), name,
                                confidence)
    return PairedComparison(effect, ci, _TESTS[test], sign_test(d), len(d), name, confidence)
