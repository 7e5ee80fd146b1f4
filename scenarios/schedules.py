"""Schedules: when, and how much, a perturbation applies, as a magnitude per trial.

A magnitude of 0 is the nominal plant and 1 is the perturbation exactly as written in the
suite (2 would be twice as much). Every schedule is a pure function of its definition,
the seed and the trial: ``values(n_trials, rng)`` is the whole sequence, and a prefix does
not depend on ``n_trials``. Trials are 0-based and counted after motor babbling.

Each schedule also states its drifts (what the metrics measure recovery from) and the
earliest trial at which its magnitude may be non-zero.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from scenarios.schema import NON_NEGATIVE, POSITIVE, FieldError, Range, param

#: "Never": returned as a trial index when something never happens.
NEVER = sys.maxsize

TRIAL = NON_NEGATIVE


@dataclass(frozen=True)
class Drift:
    """One change the metrics measure recovery from: trials ``onset`` to ``end`` (inclusive).

    ``end == onset`` for an abrupt change.
    """

    kind: str
    onset: int
    end: int


class Schedule:
    """Base of all schedules (see the module docstring)."""

    kind: ClassVar[str]

    def values(self, n_trials: int, rng: np.random.Generator) -> np.ndarray:
        """Magnitude of every trial 0 .. n_trials - 1 (float64)."""
        raise NotImplementedError

    def drifts(self, n_trials: int) -> list[Drift]:
        """The drifts that begin before ``n_trials``."""
        raise NotImplementedError

    def first_nonzero(self) -> int:
        """Earliest trial at which the magnitude may be non-zero (``NEVER`` if none)."""
        raise NotImplementedError

    def bounds(self) -> tuple[float, float]:
        """Smallest and largest magnitude the schedule can give."""
        raise NotImplementedError

    def last_defined_trial(self) -> int:
        """The latest trial named in the definition (must lie within the suite's trials)."""
        return 0


@dataclass(frozen=True)
class Constant(Schedule):
    """The same magnitude on every trial (a fixed, non-drifting change of the plant)."""

    kind: ClassVar[str] = "constant"
    value: float = param(1.0, doc="magnitude on every trial", unit="magnitude")

    def values(self, n_trials, rng):
        return np.full(n_trials, self.value)

    def drifts(self, n_trials):
        return []

    def first_nonzero(self):
        return 0 if self.value != 0 else NEVER

    def bounds(self):
        return (self.value, self.value)


@dataclass(frozen=True)
class Step(Schedule):
    """An abrupt change at trial `at`, from magnitude `before` to `after`."""

    kind: ClassVar[str] = "step"
    at: int = param(doc="first trial with the new magnitude", unit="trial", allowed=Range(1))
    before: float = param(0.0, doc="magnitude before trial `at`", unit="magnitude")
    after: float = param(1.0, doc="magnitude from trial `at` on", unit="magnitude")

    def values(self, n_trials, rng):
        trials = np.arange(n_trials)
        return np.where(trials < self.at, self.before, self.after).astype(np.float64)

    def drifts(self, n_trials):
        if self.at >= n_trials or self.before == self.after:
            return []
        return [Drift(self.kind, self.at, self.at)]

    def first_nonzero(self):
        if self.before != 0:
            return 0
        return self.at if self.after != 0 else NEVER

    def bounds(self):
        return (min(self.before, self.after), max(self.before, self.after))

    def last_defined_trial(self):
        return self.at


@dataclass(frozen=True)
class Ramp(Schedule):
    """A gradual change, linear from `initial` at trial `start` to `final` at trial `end`."""

    kind: ClassVar[str] = "ramp"
    start: int = param(doc="last trial at the initial magnitude", unit="trial", allowed=TRIAL)
    end: int = param(doc="first trial at the final magnitude (> start)", unit="trial")
    initial: float = param(0.0, doc="magnitude up to trial `start`", unit="magnitude")
    final: float = param(1.0, doc="magnitude from trial `end` on", unit="magnitude")

    def check(self):
        if self.end <= self.start:
            raise FieldError("end", f"expected a trial > start ({self.start}), got {self.end}")

    def values(self, n_trials, rng):
        trials = np.arange(n_trials, dtype=np.float64)
        fraction = (trials - self.start) / (self.end - self.start)
        out = self.initial + (self.final - self.initial) * fraction
        # Exact at and outside the ends (no rounding from the interpolation).
        out[trials <= self.start] = self.initial
        out[trials >= self.end] = self.final
        return out

    def drifts(self, n_trials):
        if self.start >= n_trials or self.initial == self.final:
            return []
        return [Drift(self.kind, self.start, self.end)]

    def first_nonzero(self):
        if self.initial != 0:
            return 0
        return self.start + 1 if self.final != 0 else NEVER

    def bounds(self):
        return (min(self.initial, self.final), max(self.initial, self.final))

    def last_defined_trial(self):
        return self.end


@dataclass(frozen=True)
class Cycle(Schedule):
    """Recurring A/B from trial `start`: `a` for duty x period trials, then `b`, repeating.

    Before `start` the magnitude is `b`.
    """

    kind: ClassVar[str] = "cycle"
    period: int = param(doc="length of one A+B cycle", unit="trials", allowed=Range(2))
    start: int = param(0, doc="first trial of the first A phase", unit="trial", allowed=TRIAL)
    duty: float = param(
        0.5,
        doc="fraction of each period spent at `a`",
        unit="fraction",
        allowed=Range(0.0, 1.0, low_open=True, high_open=True),
    )
    a: float = param(1.0, doc="magnitude in the A phase", unit="magnitude")
    b: float = param(0.0, doc="magnitude in the B phase (and before start)", unit="magnitude")

    @property
    def a_trials(self) -> int:
        """Trials per period spent at ``a`` (duty x period, rounded)."""
        return round(self.duty * self.period)

    def check(self):
        if not 1 <= self.a_trials <= self.period - 1:
            raise FieldError(
                "duty",
                f"duty x period must round to 1 .. {self.period - 1} trials, got "
                f"{self.duty} x {self.period} = {self.a_trials}",
            )

    def values(self, n_trials, rng):
        trials = np.arange(n_trials)
        phase = np.mod(trials - self.start, self.period)
        in_a = (trials >= self.start) & (phase < self.a_trials)
        return np.where(in_a, self.a, self.b).astype(np.float64)

    def drifts(self, n_trials):
        if self.a == self.b:
            return []
        switches = []
        for t in range(self.start, n_trials, self.period):
            if t > 0:
                switches.append(Drift(self.kind, t, t))
            if t + self.a_trials < n_trials:
                switches.append(Drift(self.kind, t + self.a_trials, t + self.a_trials))
        return switches

    def first_nonzero(self):
        if self.b != 0 and self.start > 0:
            return 0  # b holds before the cycling starts
        if self.a != 0:
            return self.start
        return self.start + self.a_trials if self.b != 0 else NEVER

    def bounds(self):
        return (min(self.a, self.b), max(self.a, self.b))

    def last_defined_trial(self):
        return self.start


@dataclass(frozen=True)
class RandomWalk(Schedule):
    """A seeded random walk from trial `start`: Gaussian steps of `std`, clipped to [low, high].

    The magnitude is `initial` up to and including trial `start`.
    """

    kind: ClassVar[str] = "random_walk"
    std: float = param(
        doc="standard deviation of one trial's step", unit="magnitude/trial", allowed=POSITIVE
    )
    start: int = param(0, doc="last trial at the initial magnitude", unit="trial", allowed=TRIAL)
    initial: float = param(0.0, doc="magnitude up to trial `start`", unit="magnitude")
    low: float = param(0.0, doc="lower bound of the walk", unit="magnitude")
    high: float = param(1.0, doc="upper bound of the walk", unit="magnitude")

    def check(self):
        if not self.low < self.high:
            raise FieldError("high", f"expected high > low ({self.low}), got {self.high}")
        if not self.low <= self.initial <= self.high:
            raise FieldError(
                "initial",
                f"expected initial within [low, high] = [{self.low}, {self.high}], "
                f"got {self.initial}",
            )

    def values(self, n_trials, rng):
        # Steps are drawn for every trial (also before start) so the walk of a prefix does
        # not depend on n_trials, and clipping happens each trial, as for a bounded drift.
        steps = rng.standard_normal(n_trials) * self.std
        out = np.empty(n_trials)
        value = self.initial
        for t in range(n_trials):
            if t > self.start:
                value = min(max(value + steps[t], self.low), self.high)
            out[t] = value
        return out

    def drifts(self, n_trials):
        if self.start >= n_trials - 1:
            return []
        return [Drift(self.kind, self.start, n_trials - 1)]

    def first_nonzero(self):
        if self.initial != 0:
            return 0
        return self.start + 1

    def bounds(self):
        return (self.low, self.high)

    def last_defined_trial(self):
        return self.start


#: Schedule classes by the ``kind`` used in suite files.
SCHEDULES: dict[str, type[Schedule]] = {
    cls.kind: cls for cls in (Constant, Step, Ramp, Cycle, RandomWalk)
}
