"""Statistics over seeds: median and IQR, bootstrap confidence intervals, paired tests.

Right-censored values (a learner that did not recover, a missed detection) count as
+infinity: the median is then the median time to the event, "not reached" (infinite) when
half or more of the seeds are censored. This is exact for the median as long as every
censoring time exceeds every observed time, which holds here because all seeds of a
scenario share one horizon. Quantiles and bootstrap bounds that touch a censored value are
reported as infinite rather than as an interpolated number that means nothing.

NaN values (a metric that is undefined for a seed) are dropped before anything else.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: Bootstrap resamples per confidence interval; 2000 keeps a 95 % percentile interval's
#: Monte-Carlo error well below the spread between seeds.
N_RESAMPLES = 2000


@dataclass(frozen=True)
class Summary:
    """A metric over seeds.

    Attributes:
        n: seeds with a defined value (censored ones included).
        n_censored: seeds whose value is right-censored.
        median, q1, q3: median and quartiles (inf where a censored value decides them).
        ci_low, ci_high: bootstrap 95 % percentile interval of the median; NaN for n < 2.
    """

    n: int
    n_censored: int
    median: float
    q1: float
    q3: float
    ci_low: float
    ci_high: float


@dataclass(frozen=True)
class PairedComparison:
    """A paired Wilcoxon signed-rank test of learner a against learner b on shared seeds.

    Attributes:
        n_pairs: seeds where both have a value.
        median_difference: median of a - b over the pairs (inf/-inf if censoring decides it).
        statistic: the Wilcoxon statistic; NaN when the test is undefined.
        p_value: two-sided p; NaN when undefined (fewer than 2 pairs or all ties).
    """

    n_pairs: int
    median_difference: float
    statistic: float
    p_value: float


def _prepare(values, censored) -> tuple[np.ndarray, int]:
    values = np.asarray(values, dtype=float)
    censored = (
        np.zeros(values.shape, dtype=bool) if censored is None else np.asarray(censored, bool)
    )
    keep = ~np.isnan(values)
    values, censored = values[keep], censored[keep]
    return np.where(censored, math.inf, values), int(np.count_nonzero(censored))


def _sentinel(values: np.ndarray) -> float:
    """A finite stand-in for +inf, larger than every finite value, so that order statistics
    and resampling work; results above the largest finite value map back to +inf."""
    finite = values[np.isfinite(values)]
    top = float(np.max(np.abs(finite))) if finite.size else 0.0
    return 2.0 * top + 1.0


def _unsentinel(value: float, largest_finite: float) -> float:
    return math.inf if value > largest_finite else float(value)


def quantile(values: np.ndarray, q: float) -> float:
    """Linear-interpolated quantile that treats +inf as larger than everything."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return math.nan
    if np.all(np.isfinite(values)):
        return float(np.quantile(values, q))
    finite = values[np.isfinite(values)]
    largest = float(finite.max()) if finite.size else -math.inf
    substituted = np.where(np.isfinite(values), values, _sentinel(values))
    return _unsentinel(float(np.quantile(substituted, q)), largest)


def summarize(
    values,
    censored=None,
    *,
    confidence: float = 0.95,
    n_resamples: int = N_RESAMPLES,
    seed: int = 0,
) -> Summary:
    """Median, quartiles and bootstrap CI of the median of ``values`` over seeds.

    Args:
        values: one value per seed; NaN = undefined for that seed (dropped).
        censored: per seed, True where the value is a right-censored lower bound (counted
            as +inf).
        confidence: CI level.
        n_resamples: bootstrap resamples.
        seed: seed of the bootstrap's generator (the report is reproducible).
    """
    data, n_censored = _prepare(values, censored)
    n = int(data.size)
    if n == 0:
        return Summary(0, 0, math.nan, math.nan, math.nan, math.nan, math.nan)
    median, q1, q3 = quantile(data, 0.5), quantile(data, 0.25), quantile(data, 0.75)
    ci_low = ci_high = math.nan
    if n >= 2:
        ci_low, ci_high = bootstrap_median_ci(data, confidence, n_resamples, seed)
    return Summary(n, n_censored, median, q1, q3, ci_low, ci_high)


def bootstrap_median_ci(
    data: np.ndarray, confidence: float, n_resamples: int, seed: int
) -> tuple[float, float]:
    """Percentile bootstrap interval of the median (``scipy.stats.bootstrap``).

    The percentile method, not BCa: with a handful of seeds and tied values (T_rec = 0 for
    most seeds is common) BCa's acceleration estimate degenerates and returns NaN.
    """
    finite = data[np.isfinite(data)]
    largest = float(finite.max()) if finite.size else -math.inf
    substituted = np.where(np.isfinite(data), data, _sentinel(data))
    if np.all(substituted == substituted[0]):
        return float(data[0]), float(data[0])
    result = stats.bootstrap(
        (substituted,),
        np.median,
        confidence_level=confidence,
        n_resamples=n_resamples,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    low, high = result.confidence_interval
    return _unsentinel(float(low), largest), _unsentinel(float(high), largest)


def paired_comparison(a, b, censored_a=None, censored_b=None) -> PairedComparison:
    """Wilcoxon signed-rank test of a - b over seeds where both are defined.

    ``a`` and ``b`` are aligned by seed (same index = same seed). Censored values count as
    larger than every observed value (a shared finite stand-in, so two censored seeds tie
    and drop out, as zero differences do).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ca = np.zeros(a.shape, bool) if censored_a is None else np.asarray(censored_a, bool)
    cb = np.zeros(b.shape, bool) if censored_b is None else np.asarray(censored_b, bool)
    keep = ~np.isnan(a) & ~np.isnan(b)
    a, b, ca, cb = a[keep], b[keep], ca[keep], cb[keep]
    n_pairs = int(a.size)
    if n_pairs == 0:
        return PairedComparison(0, math.nan, math.nan, math.nan)
    both = np.concatenate([np.where(ca, math.inf, a), np.where(cb, math.inf, b)])
    sentinel = _sentinel(both)
    a_s, b_s = np.where(ca, sentinel, a), np.where(cb, sentinel, b)
    differences = a_s - b_s
    median_difference = float(np.median(differences))
    if ca.any() or cb.any():
        finite_diffs = (a - b)[~ca & ~cb]
        scale = float(np.max(np.abs(finite_diffs))) if finite_diffs.size else 0.0
        if abs(median_difference) > scale:
            median_difference = math.copysign(math.inf, median_difference)
    if n_pairs < 2 or np.all(differences == 0):
        return PairedComparison(n_pairs, median_difference, math.nan, math.nan)
    with warnings.catch_warnings():
        # Small samples with ties make scipy fall back from the exact distribution and say
        # so; the p-value is still the right one to report.
        warnings.simplefilter("ignore", UserWarning)
        result = stats.wilcoxon(a_s, b_s, zero_method="wilcox")
    return PairedComparison(
        n_pairs, median_difference, float(result.statistic), float(result.pvalue)
    )
