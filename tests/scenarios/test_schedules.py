"""Schedules are pure functions of (definition, seed, trial), bounded, and exact at their ends."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scenarios import NEVER, Constant, Cycle, Ramp, RandomWalk, Step
from tests.scenarios.scenario_strategies import MAX_TRIAL, schedules

N = MAX_TRIAL + 20


def values(schedule, n_trials=N, seed=0):
    return schedule.values(n_trials, np.random.default_rng(seed))


@settings(max_examples=150, deadline=None)
@given(schedule=schedules, seed=st.integers(0, 2**32 - 1), n_trials=st.integers(1, N))
def test_schedule_is_a_pure_function_of_definition_seed_and_trial(schedule, seed, n_trials):
    full = values(schedule, N, seed)
    assert np.array_equal(values(schedule, N, seed), full)  # same seed, same sequence
    # A prefix does not depend on how many trials are asked for.
    assert np.array_equal(values(schedule, n_trials, seed), full[:n_trials])
    assert full.dtype == np.float64 and full.shape == (N,)


@settings(max_examples=150, deadline=None)
@given(schedule=schedules, seed=st.integers(0, 2**32 - 1))
def test_schedule_stays_within_its_bounds(schedule, seed):
    low, high = schedule.bounds()
    sequence = values(schedule, N, seed)
    assert np.all(np.isfinite(sequence))
    assert np.all(sequence >= low) and np.all(sequence <= high)


@settings(max_examples=150, deadline=None)
@given(schedule=schedules, seed=st.integers(0, 2**32 - 1))
def test_schedule_equals_its_definition_at_onsets_and_ends(schedule, seed):
    v = values(schedule, N, seed)
    if isinstance(schedule, Constant):
        assert np.all(v == schedule.value)
    elif isinstance(schedule, Step):
        assert v[schedule.at - 1] == schedule.before and v[schedule.at] == schedule.after
        assert np.all(v[: schedule.at] == schedule.before) and np.all(
            v[schedule.at :] == schedule.after
        )
    elif isinstance(schedule, Ramp):
        assert np.all(v[: schedule.start + 1] == schedule.initial)
        assert np.all(v[schedule.end :] == schedule.final)
        inside = v[schedule.start : schedule.end + 1]
        assert np.all(np.diff(inside) * np.sign(schedule.final - schedule.initial) >= -1e-12)
    elif isinstance(schedule, Cycle):
        assert np.all(v[: schedule.start] == schedule.b)
        for t in range(schedule.start, N, schedule.period):
            assert v[t] == schedule.a
            if t + schedule.a_trials < N:
                assert v[t + schedule.a_trials] == schedule.b
                assert v[t + schedule.a_trials - 1] == schedule.a
    elif isinstance(schedule, RandomWalk):
        assert np.all(v[: schedule.start + 1] == schedule.initial)
    for drift in schedule.drifts(N):
        assert 0 <= drift.onset <= drift.end
        # Magnitude changes across every abrupt drift.
        if drift.onset == drift.end and drift.kind in ("step", "cycle"):
            assert v[drift.onset] != v[drift.onset - 1]


@settings(max_examples=150, deadline=None)
@given(schedule=schedules, seed=st.integers(0, 2**32 - 1))
def test_first_nonzero_is_the_first_trial_that_may_be_nonzero(schedule, seed):
    v = values(schedule, N, seed)
    first = schedule.first_nonzero()
    nonzero = np.flatnonzero(v != 0)
    if isinstance(schedule, RandomWalk):
        # The walk may sit clipped at 0 a little longer; it can never move earlier.
        assert nonzero.size == 0 or nonzero[0] >= first
    elif nonzero.size == 0:
        assert first == NEVER or first >= N
    else:
        assert nonzero[0] == first


def test_random_walk_seeds_differ_and_steps_have_the_given_size():
    walk = RandomWalk(std=0.01, low=-100.0, high=100.0)
    a, b = values(walk, 2000, seed=1), values(walk, 2000, seed=2)
    assert not np.array_equal(a, b)
    assert np.std(np.diff(a)) == pytest.approx(0.01, rel=0.1)


def test_cycle_drifts_are_one_per_switch():
    cycle = Cycle(start=10, period=20, duty=0.25)
    onsets = [drift.onset for drift in cycle.drifts(60)]
    assert onsets == [10, 15, 30, 35, 50, 55]
    v = values(cycle, 60)
    switches = [t for t in range(1, 60) if v[t] != v[t - 1]]
    assert switches == onsets


def test_ramp_is_linear_between_its_ends():
    v = values(Ramp(start=10, end=20, initial=0.0, final=2.0), 30)
    assert v[15] == pytest.approx(1.0) and v[10] == 0.0 and v[20] == 2.0
