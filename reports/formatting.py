"""How numbers read in the report: values, intervals, p-values, and what they mean."""

from __future__ import annotations

import math

from reports.statistics import (
    ALPHA,
    CONFIDENCE,
    PairedComparison,
    Summary,
    median_interval_order,
    smallest_wilcoxon_p,
)


def number(value: float, digits: int = 3) -> str:
    """A value for a table: 3 significant digits, "n.r." (not reached) for +inf."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if math.isinf(value):
        return "n.r." if value > 0 else "-inf"
    if abs(value) >= 10**digits:
        return f"{value:.0f}"
    return f"{value:.{digits}g}"


#: Errors below this many millimetres are numerical noise (the oracle's): shown as a bound.
RESOLUTION_MM = 1e-3


def millimetres(value: float, digits: int = 3) -> str:
    """An error in mm: like ``number``, but "< 0.001" below RESOLUTION_MM (not noise)."""
    if value is not None and math.isfinite(value) and 0 < abs(value) < RESOLUTION_MM:
        return f"< {RESOLUTION_MM:g}" if value >= 0 else f"> -{RESOLUTION_MM:g}"
    return number(value, digits)


def with_ci(summary: Summary | None, digits: int = 3, mm: bool = False) -> str:
    """ "median [low, high]", or "median (range low-high)" when too few seeds for a 95 %
    interval (``Summary.below_confidence``), and the censored seeds."""
    if summary is None or summary.n == 0:
        return "-"
    show = millimetres if mm else number
    text = show(summary.median, digits)
    if not math.isnan(summary.ci_low) and not math.isinf(summary.ci_low):
        low, high = show(summary.ci_low, digits), show(summary.ci_high, digits)
        if (low, high) == (text, text):
            pass  # every seed has the same value: nothing to add
        elif summary.below_confidence:
            text += f" (range {low} to {high})"
        else:
            text += f" [{low}, {high}]"
    if summary.n_censored:
        text += f" ({summary.n_censored}/{summary.n} n.r.)"
    return text


def p_value(comparison: PairedComparison | None) -> str:
    """ "p (n=pairs)", with the smallest attainable p when no outcome could be below 0.05."""
    if comparison is None:
        return "(best)"
    floor = "" if comparison.can_be_significant else f", smallest possible {comparison.min_p:.2g}"
    if math.isnan(comparison.p_value):  # no test: too few pairs, or no pair differs
        if comparison.n_pairs < 2:
            return f"- (n={comparison.n_pairs}: too few pairs for a test)"
        return f"- (all {comparison.n_pairs} pairs tied: no test)"
    return f"{comparison.p_value:.2g} (n={comparison.n_pairs}{floor})"


def interval_note(n_seeds: int) -> str:
    """What the intervals and tests of a table with n seeds mean."""
    k, coverage = median_interval_order(n_seeds)
    if n_seeds < 2:
        return "One seed: no interval and no test."
    if coverage < CONFIDENCE:
        return (
            f"With {n_seeds} seeds no interval of a median reaches 95 %: the range over seeds "
            f"is shown, which covers the median with probability {100 * coverage:.0f} %; no "
            f"paired test can reach p < {ALPHA:g} (smallest attainable p "
            f"{smallest_wilcoxon_p(n_seeds):.2g})."
        )
    return (
        f"Intervals: distribution-free {100 * coverage:.1f} % interval of the median "
        f"(order statistics {k} and {n_seeds + 1 - k} of {n_seeds} seeds)."
    )
