"""Recovery metrics on synthetic error curves with known answers, and their properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reports import metrics, tables
from reports.metrics import RecoveryCriterion
from reports.statistics import summarize
from testbed.records import CellResult, TrialRecord

W = 25
# Binary fractions so sums are exact and "exactly the known regret" means ==.
GOOD = 1 / 1024  # ~0.98 mm
BAD = 8 / 1024  # ~7.8 mm


def step_curve() -> np.ndarray:
    """Good until 100, bad for trials 100..119, good again from 120; 300 trials."""
    e3 = np.full(300, GOOD)
    e3[100:120] = BAD
    return e3


def test_step_drift_recovers_at_known_trial():
    # Window [100 + t, 125 + t) holds 20 - t bad trials; the median turns good once the
    # 13 good ones are the majority: t = 8.
    samples = np.full(300, 5.0)
    cpu = np.full(300, 0.25)
    result = metrics.recovery(
        step_curve(), onset=100, tau=100, horizon=300, samples_learned=samples, cpu_s=cpu
    )
    assert result.baseline == GOOD
    assert result.trials == 8
    assert not result.censored
    assert result.samples == 40.0
    assert result.cpu_s == 2.0
    # The recovery window [100, 100 + 8 + 25) holds all 20 bad trials.
    assert result.regret == 20 * (BAD - GOOD)
    assert result.peak_excess == BAD - GOOD
    assert math.isnan(result.ramp_mean_excess)


def test_never_recovering_run_is_censored_with_regret_to_the_horizon():
    e3 = np.full(300, GOOD)
    e3[100:] = BAD
    result = metrics.recovery(e3, onset=100, tau=100, horizon=300)
    assert result.censored
    # Windows t = 0 .. 300 - 100 - 25 were evaluated; the lower bound is the next one.
    assert result.trials == 300 - 100 - W + 1
    assert result.regret == 200 * (BAD - GOOD)


def test_ramp_has_known_recovery_regret_and_mean_excess():
    slope = 1 / 1024 / 64
    e3 = np.full(300, GOOD)
    e3[100:150] = GOOD + slope * np.arange(50)
    e3[150:180] = BAD
    result = metrics.recovery(e3, onset=100, tau=150, horizon=300, ramp=True)
    # Window [150 + t, 175 + t) holds 30 - t bad trials: good majority from t = 18.
    assert result.trials == 18
    assert not result.censored
    assert result.ramp_mean_excess == pytest.approx(24.5 * slope, rel=1e-12)
    # Recovery window [100, 150 + 18 + 25) = the ramp plus the 30 bad trials.
    assert result.regret == pytest.approx(slope * 1225 + 30 * (BAD - GOOD), rel=1e-12)


def test_next_drift_censors_an_unfinished_recovery():
    e3 = step_curve()
    e3[100:200] = BAD  # still bad when the next drift starts at 130
    result = metrics.recovery(e3, onset=100, tau=100, horizon=130)
    assert result.censored
    assert result.trials == 130 - 100 - W + 1
    assert result.regret == 30 * (BAD - GOOD)


def test_recovery_is_undefined_without_a_baseline():
    assert metrics.recovery(step_curve(), onset=0, tau=0, horizon=300) is None


def test_nan_trials_are_ignored_in_medians():
    e3 = step_curve()
    e3[90:95] = math.nan
    e3[140:150] = math.nan
    result = metrics.recovery(e3, onset=100, tau=100, horizon=300)
    assert result.baseline == GOOD
    assert result.trials == 8 - 0  # the NaNs lie after the bad trials in every window
    assert result.regret == 20 * (BAD - GOOD)


def test_random_walk_tracking_excess():
    e3 = np.full(200, GOOD)
    e3[50:101] = BAD
    assert metrics.tracking_excess(e3, onset=50, end=100) == BAD - GOOD


def test_horizons_end_at_the_next_onset():
    drifts = [
        {"label": "a", "kind": "step", "onset": 100, "end": 100},
        {"label": "b", "kind": "ramp", "onset": 150, "end": 180},
        {"label": "c", "kind": "step", "onset": 250, "end": 250},
    ]
    assert metrics.horizons(drifts, 300) == [150, 250, 300]


def test_detection_delay_and_false_chops():
    chops = np.zeros(400, int)
    chops[[10, 104, 300]] = 1
    assert metrics.detection_delay(chops, onset=100, horizon=400) == (4, False)
    assert metrics.detection_delay(chops, onset=310, horizon=400) == (90, True)
    drifts = [{"label": "a", "kind": "step", "onset": 100, "end": 100}]
    stationary = metrics.stationary_mask(drifts, 400, W)
    assert stationary.sum() == 400 - W
    # Chops at 10 and 300 are false; 104 lies inside [100, 125).
    assert metrics.false_chops_per_1000(chops, stationary) == 1000 * 2 / 375


def test_is_chop_reads_the_nested_network_event():
    assert metrics.is_chop({"sample": 3, "depth": 1, "nodes_removed": 4, "samples_dropped": 9})
    assert not metrics.is_chop({"kind": "split", "depth": 2})
    assert metrics.is_chop({"kind": "chop", "depth": 0})


def _cell(e3: np.ndarray, drifts: list[dict], chop_trials=()) -> CellResult:
    trials = []
    for index, value in enumerate(e3):
        errors = [] if math.isnan(value) else [4 * value, 2 * value, float(value)]
        events = [{"sample": index, "depth": 0, "nodes_removed": 1, "samples_dropped": 2}]
        trials.append(
            TrialRecord(
                trial=index,
                errors=errors,
                moves_to_precision=3 if errors and value <= 1e-3 else None,
                sensed_success=True,
                lost_steps=0,
                failure=None if errors else "no move",
                samples_learned=5,
                total_samples=5 * (index + 1),
                learner_cpu_s=0.25,
                stats={"n_nodes": 1.0, "n_samples": 5.0 * index, "memory_bytes": 2048.0},
                events=events if index in chop_trials else [],
            )
        )
    return CellResult("s", "scenario", "nested", 0, "h", {}, 0, drifts, trials)


def test_cell_observations_in_display_units():
    drifts = [{"label": "wear", "kind": "step", "onset": 100, "end": 100}]
    e3 = step_curve()
    e3[5] = math.nan
    rows = tables.cell_observations(_cell(e3, drifts, chop_trials={103, 200}))
    got = {(r.drift, r.metric): (r.value, r.censored) for r in rows}
    assert got[("wear", "t_rec_trials")] == (8.0, False)
    assert got[("wear", "t_rec_samples")] == (40.0, False)
    assert got[("wear", "recovery_regret")][0] == pytest.approx(1000 * 20 * (BAD - GOOD))
    assert got[("wear", "detection_delay")] == (3.0, False)
    assert got[("", "failed_trials")] == (1.0, False)
    assert got[("", "false_chops_per_1000")][0] == pytest.approx(1000 / 275)
    assert got[("", "final_memory")] == (2.0, False)
    # Trial 5 made no move and the bad ones missed 1 mm: 279 of 300 trials succeeded.
    assert got[("", "success_rate")][0] == pytest.approx(100 * 279 / 300)


def test_no_drift_cell_has_no_recovery_rows():
    rows = tables.cell_observations(_cell(np.full(120, GOOD), [], chop_trials={7}))
    assert not any(r.drift for r in rows)
    got = {r.metric: r.value for r in rows}
    assert got["false_chops_per_1000"] == pytest.approx(1000 / 120)
    assert got["mean_e3"] == pytest.approx(1000 * GOOD)


def brute_force_t_rec(e3, onset, tau, horizon, criterion):
    before = [v for v in e3[max(0, onset - criterion.window) : onset] if not math.isnan(v)]
    threshold = criterion.threshold(float(np.median(before)))
    for t in range(0, horizon - tau - criterion.window + 1):
        window = [v for v in e3[tau + t : tau + t + criterion.window] if not math.isnan(v)]
        if window and float(np.median(window)) <= threshold:
            return t, False
    return max(0, horizon - tau - criterion.window + 1), True


errors = st.floats(min_value=1e-4, max_value=0.05, allow_nan=False)


@st.composite
def drifted_curves(draw):
    n = draw(st.integers(60, 160))
    e3 = np.array(draw(st.lists(errors, min_size=n, max_size=n)))
    onset = draw(st.integers(W, n - 1))
    tau = draw(st.integers(onset, min(n - 1, onset + 15)))
    return e3, onset, tau


@settings(max_examples=60, deadline=None)
@given(drifted_curves())
def test_t_rec_matches_brute_force(case):
    e3, onset, tau = case
    criterion = RecoveryCriterion()
    result = metrics.recovery(e3, onset=onset, tau=tau, horizon=e3.size, criterion=criterion)
    assert (result.trials, result.censored) == brute_force_t_rec(e3, onset, tau, e3.size, criterion)


@settings(max_examples=60, deadline=None)
@given(drifted_curves(), st.lists(errors, max_size=40))
def test_t_rec_is_invariant_to_shifting_trial_indices(case, prefix):
    e3, onset, tau = case
    shift = len(prefix)
    shifted = np.concatenate([np.array(prefix, dtype=float), e3])
    a = metrics.recovery(e3, onset=onset, tau=tau, horizon=e3.size)
    b = metrics.recovery(shifted, onset=onset + shift, tau=tau + shift, horizon=shifted.size)
    assert (a.trials, a.censored, a.regret, a.peak_excess, a.baseline) == (
        b.trials,
        b.censored,
        b.regret,
        b.peak_excess,
        b.baseline,
    )


@settings(max_examples=60, deadline=None)
@given(drifted_curves(), st.integers(-6, 6))
def test_scaling_errors_scales_regret(case, exponent):
    # A change of unit (errors and the absolute tolerance delta scaled alike) must scale
    # regret and peak and leave T_rec alone; powers of two keep the arithmetic exact.
    e3, onset, tau = case
    scale = 2.0**exponent
    base = RecoveryCriterion()
    scaled_criterion = RecoveryCriterion(base.window, base.rho, base.delta * scale)
    a = metrics.recovery(e3, onset=onset, tau=tau, horizon=e3.size, criterion=base)
    b = metrics.recovery(
        e3 * scale, onset=onset, tau=tau, horizon=e3.size, criterion=scaled_criterion
    )
    assert (b.trials, b.censored) == (a.trials, a.censored)
    assert b.regret == a.regret * scale
    assert b.peak_excess == a.peak_excess * scale


@settings(max_examples=80, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 200), st.booleans()),
        min_size=1,
        max_size=12,
    ),
    st.data(),
)
def test_adding_an_early_recovered_seed_never_increases_the_median(seeds, data):
    values = [float(v) for v, _ in seeds]
    censored = [c for _, c in seeds]
    before = summarize(values, censored).median
    ceiling = 200 if math.isinf(before) else int(before)
    early = data.draw(st.integers(0, ceiling))
    after = summarize([*values, float(early)], [*censored, False]).median
    assert after <= before
