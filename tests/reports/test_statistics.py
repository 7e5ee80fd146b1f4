"""Statistics over seeds: censoring, distribution-free intervals, paired tests."""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reports.statistics import (
    CONFIDENCE,
    median_interval_order,
    paired_comparison,
    quantile,
    smallest_wilcoxon_p,
    summarize,
)


def test_summary_of_uncensored_values():
    summary = summarize([3.0, 1.0, 2.0, 5.0, 4.0])
    assert (summary.n, summary.n_censored) == (5, 0)
    assert (summary.median, summary.q1, summary.q3) == (3.0, 2.0, 4.0)
    assert summary.ci_low <= 3.0 <= summary.ci_high
    assert 1.0 <= summary.ci_low and summary.ci_high <= 5.0


def test_censored_values_count_as_not_reached():
    few = summarize([1.0, 2.0, 3.0, 99.0], [False, False, False, True])
    assert few.median == 2.5
    assert few.n_censored == 1
    assert math.isinf(few.q3)
    most = summarize([1.0, 50.0, 60.0], [False, True, True])
    assert math.isinf(most.median)
    # A quantile that lands exactly on the largest observed value is that value.
    edge = summarize([1.0, 2.0, 3.0], [False, False, True])
    assert (edge.q1, edge.median, edge.q3) == (1.5, 2.0, math.inf)
    assert quantile(np.array([1.0, math.inf]), 0.0) == 1.0
    # Every seed censored: not reached, however the finite stand-in is chosen.
    none = summarize([5.0, 7.0], [True, True])
    assert (none.n, none.n_censored, none.median, none.q1) == (2, 2, math.inf, math.inf)


def test_nan_values_are_dropped():
    summary = summarize([1.0, math.nan, 3.0])
    assert summary.n == 2
    assert summary.median == 2.0


def test_single_seed_has_no_interval_and_empty_has_nothing():
    one = summarize([4.0])
    assert (one.n, one.n_censored, one.median, one.q1, one.q3) == (1, 0, 4.0, 4.0, 4.0)
    assert math.isnan(one.ci_low) and math.isnan(one.ci_high) and math.isnan(one.coverage)
    lost = summarize([4.0], [True])
    assert (lost.n, lost.n_censored, lost.median) == (1, 1, math.inf)
    assert median_interval_order(1)[0] == 1 and math.isnan(median_interval_order(1)[1])
    for empty in (summarize([]), summarize([math.nan], [True])):
        assert (empty.n, empty.n_censored) == (0, 0)
        fields = (empty.median, empty.q1, empty.q3, empty.ci_low, empty.ci_high, empty.coverage)
        assert all(math.isnan(v) for v in fields)


def test_the_confidence_argument_sets_the_interval():
    values = np.arange(15.0)
    k, coverage = median_interval_order(15, 0.5)
    narrow = summarize(values, confidence=0.5)
    assert (narrow.ci_low, narrow.ci_high, narrow.coverage) == (k - 1, 15 - k, coverage)
    assert narrow.ci_high - narrow.ci_low < summarize(values).ci_high - summarize(values).ci_low


def test_smallest_attainable_p_without_differences_is_one():
    assert [smallest_wilcoxon_p(n) for n in range(4)] == [1.0, 1.0, 0.5, 0.25]


def test_interval_is_deterministic():
    values = np.random.default_rng(3).normal(size=9)
    assert summarize(values) == summarize(values)


def test_paired_comparison_finds_a_consistent_difference():
    b = np.arange(8, dtype=float)
    result = paired_comparison(b + 1.0 + 0.01 * b, b)
    assert result.n_pairs == 8
    assert result.median_difference == pytest.approx(1.035)
    assert result.p_value == pytest.approx(2 / 2**8)


def test_paired_comparison_with_censoring_and_undefined_cases():
    # Censored a: larger than every observed value, so a is worse on every pair.
    result = paired_comparison([5, 6, 7, 8, 9, 10], [1, 2, 3, 4, 5, 6], [True] * 6, None)
    assert math.isinf(result.median_difference) and result.median_difference > 0
    assert result.p_value < 0.05
    assert math.isnan(paired_comparison([1.0], [2.0]).p_value)
    assert math.isnan(paired_comparison([1.0, 2.0], [1.0, 2.0]).p_value)
    assert paired_comparison([1.0, math.nan, 3.0], [0.0, 1.0, 2.0]).n_pairs == 2


@settings(max_examples=80, deadline=None)
@given(
    st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=20),
    st.floats(0, 1),
)
def test_quantile_equals_numpy_without_censoring(values, q):
    assert quantile(np.array(values), q) == pytest.approx(float(np.quantile(values, q)))


@settings(max_examples=80, deadline=None)
@given(st.lists(st.floats(0, 100, allow_nan=False), min_size=2, max_size=30))
def test_interval_is_a_pair_of_order_statistics_around_the_median(values):
    summary = summarize(values)
    ordered = sorted(values)
    k, coverage = median_interval_order(len(values))
    assert (summary.ci_low, summary.ci_high) == (ordered[k - 1], ordered[len(values) - k])
    assert summary.ci_low <= summary.median <= summary.ci_high
    assert summary.coverage == coverage


def test_all_recovered_seeds_never_give_an_infinite_bound():
    # The percentile bootstrap returned an upper bound one ulp above the largest value,
    # which was then read as "not recovered" (+inf).
    summary = summarize([0.0, 20.320478624454662])
    assert (summary.ci_low, summary.ci_high) == (0.0, 20.320478624454662)
    assert summarize([0.0, 20.3], [False, True]).ci_high == math.inf


def _brute_force_coverage(n: int, k: int) -> float:
    """P(X_(k) <= median <= X_(n+1-k)) by counting the 2^n above/below patterns."""
    covered = 0
    for pattern in itertools.product((0, 1), repeat=n):
        below = sum(pattern)  # values below the true median
        covered += k <= below <= n - k
    return covered / 2**n


@pytest.mark.parametrize("n", range(2, 16))
def test_interval_order_is_the_tightest_that_reaches_the_confidence(n):
    k, coverage = median_interval_order(n)
    assert coverage == pytest.approx(_brute_force_coverage(n, k))
    if k == 1:
        assert coverage == pytest.approx(1 - 2.0 ** (1 - n))
    else:
        assert coverage >= CONFIDENCE
    if k + 1 <= (n + 1) // 2:
        assert _brute_force_coverage(n, k + 1) < CONFIDENCE
    assert summarize(np.arange(float(n))).below_confidence == (coverage < CONFIDENCE)


def _binomial_coverage(n: int, k: int) -> float:
    """The same probability from exact binomial counts (integers: no rounding)."""
    return 1 - 2 * sum(math.comb(n, i) for i in range(k)) / 2**n


@pytest.mark.parametrize("n", [20, 41, 60, 101])
def test_interval_order_for_many_seeds(n):
    # Large n puts the order far from both ends (about n/2 - sqrt(n)), where a wrong bound
    # on the search shows.
    k, coverage = median_interval_order(n)
    assert coverage == pytest.approx(_binomial_coverage(n, k)) and coverage >= CONFIDENCE
    assert _binomial_coverage(n, k + 1) < CONFIDENCE


def test_a_coverage_equal_to_the_confidence_reaches_it():
    # 1 - 2 P(Binomial(5, 1/2) <= 1) = 1 - 12/32 = 0.625 exactly.
    assert median_interval_order(5, 0.625) == (2, 0.625)


@pytest.mark.parametrize("n", [2, 3, 5, 6, 9, 15])
def test_measured_coverage_matches_the_stated_coverage(n):
    """Simulated coverage of the true median by the summary's interval over 20000 draws of
    n seeds, from a normal, a skewed and a tied (discrete) distribution: within 4 standard
    errors of the stated coverage (at least it for the tied one, whose median is a tie)."""
    rng = np.random.default_rng(n)
    draws = 20000
    k, stated = median_interval_order(n)
    error = 4 * math.sqrt(stated * (1 - stated) / draws)
    for sample, median, tied in (
        (rng.normal(size=(draws, n)), 0.0, False),
        (rng.exponential(size=(draws, n)), math.log(2), False),
        (rng.poisson(3.0, size=(draws, n)).astype(float), 3.0, True),
    ):
        # summarize() takes order statistics k and n + 1 - k (checked above); vectorised
        # here so 20000 draws stay cheap.
        ordered = np.sort(sample, axis=1)
        measured = np.mean((ordered[:, k - 1] <= median) & (median <= ordered[:, n - k]))
        assert measured >= stated - error
        if not tied:
            assert measured <= stated + error
    first = summarize(sample[0])
    assert (first.ci_low, first.ci_high) == (ordered[0, k - 1], ordered[0, n - k])


@pytest.mark.parametrize("n", range(2, 10))
def test_smallest_attainable_p_is_reached_by_a_consistent_difference(n):
    b = np.arange(float(n))
    result = paired_comparison(b + 1.0 + 0.01 * b, b)
    assert result.min_p == smallest_wilcoxon_p(n) == pytest.approx(2.0 ** (1 - n))
    assert result.p_value == pytest.approx(result.min_p)
    assert result.can_be_significant == (n >= 6)


def test_zero_differences_do_not_count_towards_the_smallest_p():
    result = paired_comparison([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [1.0, 2.0, 2.0, 3.0, 4.0, 5.0])
    assert result.min_p == smallest_wilcoxon_p(4)
    # Zero differences drop out of the test itself too (not split between the signs).
    b = np.arange(8.0)
    differences = np.array([0, 0, 1, 2, 3, -4, 5, 6], dtype=float)
    assert paired_comparison(b + differences, b).p_value == pytest.approx(
        _exact_wilcoxon(differences[2:])[1]
    )


# ------------------------------------------- the paired test against slow references
def _reference_median_difference(a, b, ca, cb) -> float:
    """From the docstrings: a censored value is +inf, two censored values tie (0); the
    median of an even count is the middle pair's mean, undefined for -inf and +inf."""
    differences = []
    for x, y, cx, cy in zip(a, b, ca, cb, strict=True):
        if math.isnan(x) or math.isnan(y):
            continue
        differences.append(0.0 if cx and cy else math.inf if cx else -math.inf if cy else x - y)
    differences.sort()
    n = len(differences)
    if n == 0:
        return math.nan
    low, high = differences[(n - 1) // 2], differences[n // 2]
    if low == -math.inf and high == math.inf:
        return math.nan
    return low if low == high else (low + high) / 2


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.one_of(st.just(math.nan), st.integers(0, 20).map(float)),
            st.integers(0, 20).map(float),
            st.booleans(),
            st.booleans(),
        ),
        min_size=1,
        max_size=9,
    )
)
def test_median_difference_is_the_median_with_censored_values_infinite(pairs):
    a, b, ca, cb = (list(column) for column in zip(*pairs, strict=True))
    result = paired_comparison(a, b, ca, cb)
    expected = _reference_median_difference(a, b, ca, cb)
    assert result.median_difference == pytest.approx(expected, nan_ok=True)


def test_opposite_censoring_at_the_median_leaves_the_difference_undefined():
    # a never recovered on seed 0, b never on seed 1: neither is ahead, by infinity or
    # by anything (the finite stand-in once made this -inf, "a far faster").
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # undefined, and said so without a RuntimeWarning
        result = paired_comparison([300.0, 1.0], [2.0, 300.0], [True, False], [False, True])
    assert math.isnan(result.median_difference)
    # Censoring on one side alone decides the sign, whichever argument carries it.
    assert (
        paired_comparison(
            [1.0, 2.0, 3.0], [0.0, 0.0, 9.0], None, [False, True, True]
        ).median_difference
        == -math.inf
    )
    assert (
        paired_comparison([1.0, 2.0, 3.0], [0.0, 0.0, 9.0], [False, True, True]).median_difference
        == math.inf
    )


def _exact_wilcoxon(differences) -> tuple[float, float]:
    """(min(T+, T-), two-sided p) by enumerating all 2^n sign patterns of the ranks
    (distinct non-zero magnitudes: ranks 1..n)."""
    ranks = np.argsort(np.argsort(np.abs(differences))) + 1
    t_plus = float(ranks[np.asarray(differences) > 0].sum())
    totals = [sum(r for r, s in zip(ranks, signs, strict=True) if s) for signs in
              itertools.product((False, True), repeat=len(ranks))]  # fmt: skip
    lower = np.mean([t <= t_plus for t in totals])
    upper = np.mean([t >= t_plus for t in totals])
    return min(t_plus, ranks.sum() - t_plus), min(1.0, 2 * min(lower, upper))


@settings(max_examples=150, deadline=None)
@given(
    st.lists(st.integers(-40, 40).filter(bool), min_size=2, max_size=10, unique_by=abs),
    st.lists(st.integers(0, 100), min_size=10, max_size=10),
)
def test_paired_test_equals_an_exact_enumeration_of_the_differences(differences, levels):
    # b carries arbitrary levels, so a test of a alone (not of a - b) would differ.
    b = np.array(levels[: len(differences)], dtype=float)
    a = b + np.array(differences, dtype=float)
    result = paired_comparison(a, b)
    statistic, p = _exact_wilcoxon(differences)
    assert (result.n_pairs, result.statistic) == (len(differences), statistic)
    assert result.p_value == pytest.approx(p)
    assert result.min_p == smallest_wilcoxon_p(len(differences))


def test_no_pairs_and_one_pair_give_no_test():
    nothing = paired_comparison([math.nan, 1.0], [2.0, math.nan])
    assert (nothing.n_pairs, nothing.min_p) == (0, 1.0)
    assert all(
        math.isnan(v) for v in (nothing.median_difference, nothing.statistic, nothing.p_value)
    )
    one = paired_comparison([1.0], [3.0])
    assert (one.n_pairs, one.median_difference, one.min_p) == (1, -2.0, 1.0)
    assert math.isnan(one.statistic) and math.isnan(one.p_value)
