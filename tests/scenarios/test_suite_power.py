"""Shipped suites can support their own claims: enough seeds for a paired test between
two learners to reach p < 0.05 where the effect is real, and an interval of the median
with at least 95 % coverage (the demo suite aside, whose report says it has too few)."""

from __future__ import annotations

import pytest

from reports.statistics import ALPHA, CONFIDENCE, median_interval_order, smallest_wilcoxon_p
from scenarios.suite import load_suite, shipped_suites

DEMO = "quick"


@pytest.mark.parametrize("name", [n for n in shipped_suites() if n != DEMO])
def test_a_shipped_suite_has_seeds_enough_for_significance(name):
    suite = load_suite(name)
    assert smallest_wilcoxon_p(suite.seeds) < ALPHA, (name, suite.seeds)
    assert median_interval_order(suite.seeds)[1] >= CONFIDENCE
