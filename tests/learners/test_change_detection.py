"""The change detectors against slow references written from ``learners.change_detection``'s
docstrings (the module's for ``PageHinkleyBank`` / ``PageHinkley``), on random error streams
with a jump, several detectors and restarts."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import event, given, settings
from hypothesis import strategies as st

from learners.change_detection import PageHinkley, PageHinkleyBank
from tests.conftest import examples


class ReferencePageHinkley:
    """One log-error Page-Hinkley detector, literally as the module docstring reads."""

    def __init__(self, delta, threshold, clip, memory, warmup, time):
        self.delta, self.threshold, self.clip = delta, threshold, clip
        self.memory, self.warmup = memory, warmup
        self.count, self.mean_error, self.mean_log = 0, 0.0, 0.0
        self.m, self.minimum, self.onset = 0.0, 0.0, time

    def update(self, error: float, time: int) -> bool:
        """Feed one error; True on an alarm."""
        # g = log(error + floor), floor = 1e-6 x the running mean error.
        g = math.log(error + 1e-6 * self.mean_error + 1e-300)
        alarm = False
        if self.count >= self.warmup:  # "warmup: samples a detector only averages"
            self.m += min(g - self.mean_log, self.clip) - self.delta
            if self.m <= self.minimum:  # the latest sample at the minimum is the onset
                self.minimum, self.onset = self.m, time
            else:
                alarm = self.m - self.minimum > self.threshold
        self.count += 1
        weight = 1 / min(self.count, self.memory)  # running means over ~memory samples
        step = g - self.mean_log
        if self.count > 1:  # the reference moves by g clipped to mean_g +- clip
            step = max(-self.clip, min(self.clip, step))
        self.mean_log += step * weight
        self.mean_error += (error - self.mean_error) * weight
        return alarm


options = st.fixed_dictionaries(
    {
        "delta": st.sampled_from([0.0, 0.5]),
        "threshold": st.sampled_from([1.0, 3.0, 25.0]),
        "clip": st.sampled_from([0.5, 5.0]),
        "memory": st.integers(1, 8),
        "warmup": st.integers(0, 6),
    }
)


@st.composite
def error_streams(draw):
    """Errors around a level that jumps (up or down) once; zeros (exact fits) too."""
    n = draw(st.integers(1, 80))
    jump = draw(st.integers(0, n))
    factor = draw(st.sampled_from([1.0, 10.0, 1000.0, 1e-3]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    errors = rng.lognormal(0.0, 1.0, n) * np.where(np.arange(n) < jump, 1.0, factor)
    errors[rng.random(n) < 0.05] = 0.0
    return errors.tolist()


@settings(max_examples=examples(100), deadline=None)
@given(options, error_streams(), st.integers(1, 3), st.data())
def test_page_hinkley_bank_equals_the_docstring_reference(parameters, errors, count, data):
    bank = PageHinkleyBank(**parameters)
    start = data.draw(st.integers(0, 5))
    references = [ReferencePageHinkley(**parameters, time=start) for _ in range(count)]
    for index in range(count):
        bank.reset(index, start)
    restart_at = data.draw(st.integers(0, len(errors)))
    for step, error in enumerate(errors):
        time = start + step + 1
        if step == restart_at:  # a restart mid-stream: a fresh detector from this time
            bank.reset(count - 1, time)
            references[-1] = ReferencePageHinkley(**parameters, time=time)
        values = [error * (1 + index) for index in range(count)]
        alarms = [ref.update(v, time) for ref, v in zip(references, values, strict=True)]
        first = bank.update(list(range(count)), values, time)
        assert first == (alarms.index(True) if True in alarms else -1)
        assert [bank.onset(index) for index in range(count)] == [r.onset for r in references]


@settings(max_examples=examples(60), deadline=None)
@given(options, error_streams())
def test_page_hinkley_restarts_after_an_alarm_as_river_does(parameters, errors):
    detector = PageHinkley(**parameters)
    assert detector.onset == 0 and not detector.drift_detected
    reference = ReferencePageHinkley(**parameters, time=0)
    alarms = 0
    for n_updates, error in enumerate(errors, start=1):
        alarm = reference.update(error, n_updates)
        detector.update(error)
        assert detector.drift_detected == alarm
        assert detector.onset == reference.onset
        if alarm:  # the next update starts afresh
            reference = ReferencePageHinkley(**parameters, time=n_updates)
            alarms += 1
    event(f"alarms: {min(alarms, 2)}")


def test_page_hinkley_defaults_are_the_banks_and_the_documented_ones():
    detector, bank = PageHinkley(), PageHinkleyBank()
    documented = {"delta": 0.5, "threshold": 25.0, "clip": 5.0, "memory": 500, "warmup": 30}
    for name, value in documented.items():
        assert getattr(detector, name) == value == getattr(bank, name), name
    bank.reset(2, 7)
    assert len(bank.state) == 3 and bank.onset(2) == 7
    assert bank.nbytes == 3 * (56 + 6 * 8 + 6 * 24)
