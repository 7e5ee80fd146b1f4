"""Statistics over seeds: censoring, bootstrap intervals, paired tests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reports.statistics import paired_comparison, quantile, summarize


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


def test_nan_values_are_dropped():
    summary = summarize([1.0, math.nan, 3.0])
    assert summary.n == 2
    assert summary.median == 2.0


def test_single_seed_has_no_interval_and_empty_has_nothing():
    one = summarize([4.0])
    assert one.median == 4.0 and math.isnan(one.ci_low)
    assert summarize([]).n == 0


def test_bootstrap_is_reproducible_with_its_seed():
    values = np.random.default_rng(3).normal(size=9)
    assert summarize(values, seed=1) == summarize(values, seed=1)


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


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0, 100, allow_nan=False), min_size=2, max_size=10))
def test_interval_brackets_the_median_and_lies_within_the_data(values):
    summary = summarize(values, n_resamples=200)
    assert min(values) <= summary.ci_low <= summary.median <= summary.ci_high <= max(values)
