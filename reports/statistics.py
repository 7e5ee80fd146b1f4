"""Statistics over seeds: median and IQR, distribution-free intervals, paired tests.

Right-censored values (a learner that did not recover, a missed detection) count as
+infinity: the median is then the median time to the event, "not reached" (infinite) when
half or more of the seeds are censored. This is exact for the median as long as every
censoring time exceeds every observed time, which holds here because all seeds of a
scenario share one horizon. Quantiles that touch a censored value are reported as
infinite rather than as an interpolated number that means nothing.

**Intervals.** The interval of a median is the distribution-free one from order
statistics: ``[X_(k), X_(n+1-k)]`` covers the true median with probability
``1 - 2 P(Binomial(n, 1/2) <= k - 1)`` for any continuous distribution (at least that with
ties), so its coverage is known exactly, for every n, with no resampling. ``k`` is the
largest order that still reaches ``CONFIDENCE``; below 6 seeds none does, and the interval
is the range over seeds, whose coverage is ``1 - 2^(1-n)`` (50 % for 2 seeds, 75 % for 3,
94 % for 5): ``Summary.coverage`` says which, and reports print it. A percentile bootstrap
of the median was used before and is not: with 2, 3 and 5 seeds it covers about 52 %,
73 % and 94 % while calling itself 95 % (``benchmarks/bench_coverage.py`` measures both).
Censored values need no stand-in: an order statistic that is censored is +inf.

**Paired tests.** ``paired_comparison`` runs scipy's exact Wilcoxon signed-rank test and
reports beside its p the smallest p attainable with that many non-zero pairs, ``2^(1-n)``:
with 5 pairs no difference, however consistent, can reach p < 0.05.

NaN values (a metric that is undefined for a seed) are dropped before anything else.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: Coverage the interval of a median aims for; reached from 6 seeds on.
CONFIDENCE = 0.95
#: Significance level the report uses to say whether a paired test *can* be significant.
ALPHA = 0.05


@dataclass(frozen=True)
class Summary:
    """A metric over seeds.

    Attributes:
        n: seeds with a defined value (censored ones included).
        n_censored: seeds whose value is right-censored.
        median, q1, q3: median and quartiles (inf where a censored value decides them).
        ci_low, ci_high: distribution-free interval of the median (order statistics; the
            range over seeds when too few seeds reach ``CONFIDENCE``); NaN for n < 2.
        coverage: probability that the interval covers the true median (continuous
            distributions; at least this with ties); NaN for n < 2.
    """

    n: int
    n_censored: int
    median: float
    q1: float
    q3: float
    ci_low: float
    ci_high: float
    coverage: float = math.nan

    @property
    def below_confidence(self) -> bool:
        """True when too few seeds for any interval to reach CONFIDENCE: the interval is
        then the range over seeds, with the smaller coverage ``coverage``."""
        return self.n >= 2 and self.coverage < CONFIDENCE


@dataclass(frozen=True)
class PairedComparison:
    """A paired Wilcoxon signed-rank test of learner a against learner b on shared seeds.

    Attributes:
        n_pairs: seeds where both have a value.
        median_difference: median of a - b over the pairs (inf/-inf if censoring decides it,
            NaN when censoring on both sides leaves it undefined: ``extended_median``).
        statistic: the Wilcoxon statistic; NaN when the test is undefined.
        p_value: two-sided p; NaN when undefined (fewer than 2 pairs or all ties).
        min_p: the smallest two-sided p attainable with this many non-zero differences,
            2^(1-n); 1 when there are none.
    """

    n_pairs: int
    median_difference: float
    statistic: float
    p_value: float
    min_p: float = 1.0

    @property
    def can_be_significant(self) -> bool:
        """Whether any outcome of this test could reach p < ALPHA."""
        return self.min_p < ALPHA


def smallest_wilcoxon_p(n_nonzero: int) -> float:
    """Smallest two-sided exact Wilcoxon signed-rank p with n non-zero differences: all
    of one sign, 2 / 2^n (1 for n = 0)."""
    return min(1.0, 2.0 / 2.0**n_nonzero) if n_nonzero > 0 else 1.0


def median_interval_order(n: int, confidence: float = CONFIDENCE) -> tuple[int, float]:
    """(k, coverage): the interval [X_(k), X_(n+1-k)] of the median of n values with the
    largest k whose coverage reaches ``confidence``, else k = 1 (the range); coverage is
    1 - 2 P(Binomial(n, 1/2) <= k - 1)."""
    if n < 2:
        return 1, math.nan
    k = 1
    while k + 1 <= (n + 1) // 2 and _order_coverage(n, k + 1) >= confidence:
        k += 1
    return k, _order_coverage(n, k)


def _order_coverage(n: int, k: int) -> float:
    return float(1.0 - 2.0 * stats.binom.cdf(k - 1, n, 0.5))


def _prepare(values, censored) -> tuple[np.ndarray, int]:
    values = np.asarray(values, dtype=float)
    censored = (
        np.zeros(values.shape, dtype=bool) if censored is None else np.asarray(censored, bool)
    )
    keep = ~np.isnan(values)
    values, censored = values[keep], censored[keep]
    return np.where(censored, math.inf, values), int(np.count_nonzero(censored))


def _sentinel(values: np.ndarray) -> float:
    """A finite stand-in for +inf, larger than every finite value, so that interpolation
    works; results above the largest finite value map back to +inf."""
    finite = values[np.isfinite(values)]
    top = float(np.max(np.abs(finite))) if finite.size else 0.0
    return 2.0 * top + 1.0


def quantile(values: np.ndarray, q: float) -> float:
    """Linear-interpolated quantile that treats +inf as larger than everything: +inf when
    the interpolation touches an infinite value, else numpy's quantile."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return math.nan
    if np.all(np.isfinite(values)):
        return float(np.quantile(values, q))
    finite = values[np.isfinite(values)]
    largest = float(finite.max()) if finite.size else -math.inf
    value = float(np.quantile(np.where(np.isfinite(values), values, _sentinel(values)), q))
    return math.inf if value > largest else value


def summarize(values, censored=None, *, confidence: float = CONFIDENCE) -> Summary:
    """Median, quartiles and the distribution-free interval of the median over seeds.

    Args:
        values: one value per seed; NaN = undefined for that seed (dropped).
        censored: per seed, True where the value is a right-censored lower bound (counted
            as +inf).
        confidence: coverage the interval aims for (see the module docstring).
    """
    data, n_censored = _prepare(values, censored)
    n = int(data.size)
    if n == 0:
        return Summary(0, 0, math.nan, math.nan, math.nan, math.nan, math.nan)
    median, q1, q3 = quantile(data, 0.5), quantile(data, 0.25), quantile(data, 0.75)
    if n < 2:
        return Summary(n, n_censored, median, q1, q3, math.nan, math.nan)
    k, coverage = median_interval_order(n, confidence)
    ordered = np.sort(data)
    return Summary(
        n, n_censored, median, q1, q3, float(ordered[k - 1]), float(ordered[n - k]), coverage
    )


def extended_differences(a, b, censored_a=None, censored_b=None) -> np.ndarray:
    """Per-pair a - b with censored values counted as +inf: +inf when only a is censored,
    -inf when only b is, 0 when both are (a tie)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ca = np.zeros(a.shape, bool) if censored_a is None else np.asarray(censored_a, bool)
    cb = np.zeros(b.shape, bool) if censored_b is None else np.asarray(censored_b, bool)
    differences = np.where(ca & ~cb, math.inf, a - b)
    differences = np.where(cb & ~ca, -math.inf, differences)
    return np.where(ca & cb, 0.0, differences)


def extended_median(values: np.ndarray) -> float:
    """The median of extended reals: infinite when censoring decides it, NaN when the two
    middle values are -inf and +inf (censoring on both sides leaves it undefined)."""
    with np.errstate(invalid="ignore"):  # inf - inf in the mean of the middle pair
        return float(np.median(values))


def paired_comparison(a, b, censored_a=None, censored_b=None) -> PairedComparison:
    """Wilcoxon signed-rank test of a - b over seeds where both are defined.

    ``a`` and ``b`` are aligned by seed (same index = same seed). Censored values count as
    larger than every observed value: in the test as a shared finite stand-in, so two
    censored seeds tie and drop out, as zero differences do; in the median difference as
    +inf (``extended_differences``).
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
    min_p = smallest_wilcoxon_p(int(np.count_nonzero(differences)))
    median_difference = extended_median(extended_differences(a, b, ca, cb))
    if n_pairs < 2 or np.all(differences == 0):
        return PairedComparison(n_pairs, median_difference, math.nan, math.nan, min_p)
    with warnings.catch_warnings():
        # Small samples with ties make scipy fall back from the exact distribution and say
        # so; the p-value is still the right one to report.
        warnings.simplefilter("ignore", UserWarning)
        result = stats.wilcoxon(a_s, b_s, zero_method="wilcox")
    return PairedComparison(
        n_pairs, median_difference, float(result.statistic), float(result.pvalue), min_p
    )
