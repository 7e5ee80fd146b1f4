"""Page-Hinkley change detection on a node's prequential error, one detector or a bank.

The nested network keeps one detector per tree node, fed the squared error of the node's
prediction on each sample *before* learning it (prequential error). The test works on the
log of the error, ``g = log(error + floor)`` (``floor`` = 1e-6 x the running mean error,
so an exact fit is no singularity). Two reasons. The log makes the test relative (the
same defaults work whatever the output units) with a reference, the running mean of ``g``
(a geometric mean of the errors), that a few large errors barely move. And a coarse node's
errors are heavy-tailed and grow with the output's magnitude: when samples start arriving
in another part of its region (larger moves, say) its *mean* error rises many-fold
without any change of the input -> output function, while its typical (log) error hardly
moves; a change of the function raises the typical error. With
``r = min(g - mean_g, clip)`` the cumulative sum

    m_t = sum_i (r_i - delta),      M_t = min_{s <= t} m_s

raises an alarm when ``m_t - M_t > threshold``; the time of ``M_t`` is the estimated
change onset (the last sample before the errors rose). ``delta``, ``clip`` and
``threshold`` are in nats (log units: 0.7 = a factor of 2). Clipping bounds what one
outlier can add (``clip - delta``); the running mean of ``g`` is updated with ``g``
clipped to ``mean_g +- clip`` for the same reason. A change that multiplies the typical
error by ``k`` is found after about ``threshold / (log k - delta)`` samples.

``PageHinkley`` is the River-style single detector (``update(value)``, read-only
``drift_detected``); ``PageHinkleyBank`` runs the same arithmetic for many detectors in
one call, so a whole root-to-leaf path is updated at once.

Example:
    >>> detector = PageHinkley(warmup=5, threshold=5.0)
    >>> for _ in range(50):
    ...     detector.update(1.0)
    >>> detector.drift_detected
    False
    >>> alarms = [detector.update(100.0) or detector.drift_detected for _ in range(5)]
    >>> any(alarms)
    True
"""

from __future__ import annotations

from math import log

import numpy as np
from numba.extending import register_jitable

# Keeps log(0) finite when a perfect fit stays perfect (then g is constant: no change).
_TINY = 1e-300
# The error floor inside the log, as a fraction of the running mean error.
_FLOOR = 1e-6
# Estimated size of one detector's state (a list of six Python floats), bytes.
_DETECTOR_BYTES = 56 + 6 * 8 + 6 * 24


# -- the nested network's detector: runs of evidence ------------------------------------

#: Columns of a ``RunDetectorBank`` row.
RUNS, REFERENCE, CUMSUM, MINIMUM, ONSET, MEAN_ERROR = 0, 1, 2, 3, 4, 5
RUN_SUM, RUN_COUNT, RUN_LAST, ALARM_TIME, ALARM_INDEX, ALARM_ONSET = 6, 7, 8, 9, 10, 11
ROW = 12
#: "No alarm yet" in ``ALARM_TIME``: far enough in the past for any window.
NEVER = -1e18


@register_jitable
def reset_row(row, time: float) -> None:
    """Restart a detector row as if created at sample ``time`` (plain Python: numba
    compiles this same function for the compiled core)."""
    for column in range(ROW):
        row[column] = 0.0
    row[ONSET] = time
    row[RUN_LAST] = NEVER
    row[ALARM_TIME] = NEVER
    row[ALARM_INDEX] = -1.0


@register_jitable
def run_update(row, value, time, gap, run_length, delta, threshold, clip, memory, warmup):
    """Feed one error ``value`` (>= 0) of the node's map, learned at sample ``time``, to the
    detector ``row``; return 1 when the run it closes raises an alarm, else 0.

    A *run* is the node's evidence samples each at most ``gap`` samples after the previous
    one, at most ``run_length`` of them: one burst, one trial. The run's mean log-error
    excess over the reference is one Page-Hinkley step (see ``RunDetectorBank``). Plain
    Python on a float row so that numba compiles the very same code.
    """
    mean = row[MEAN_ERROR]
    value_log = log(value + _FLOOR * mean + _TINY)
    row[MEAN_ERROR] = mean + (value - mean) / min(row[RUNS] + row[RUN_COUNT] + 1.0, memory)
    alarm = 0
    if row[RUN_COUNT] > 0.0 and time - row[RUN_LAST] > gap:
        alarm = _close_run(row, delta, threshold, clip, memory, warmup)
    row[RUN_SUM] += value_log - row[REFERENCE]
    row[RUN_COUNT] += 1.0
    row[RUN_LAST] = time
    if row[RUN_COUNT] >= run_length and alarm == 0:
        alarm = _close_run(row, delta, threshold, clip, memory, warmup)
    return alarm


@register_jitable
def _close_run(row, delta, threshold, clip, memory, warmup):
    excess = row[RUN_SUM] / row[RUN_COUNT]
    runs = row[RUNS]
    alarm = 0
    if runs >= warmup:
        cumsum = row[CUMSUM] + min(excess, clip) - delta
        row[CUMSUM] = cumsum
        # '<=' so the onset estimate is the end of the latest run at the minimum.
        if cumsum <= row[MINIMUM]:
            row[MINIMUM] = cumsum
            row[ONSET] = row[RUN_LAST]
        elif cumsum - row[MINIMUM] > threshold:
            alarm = 1
    runs += 1.0
    if runs > 1.0:
        excess = min(max(excess, -clip), clip)
    row[REFERENCE] += excess / min(runs, memory)
    row[RUNS] = runs
    row[RUN_SUM] = 0.0
    row[RUN_COUNT] = 0.0
    return alarm


class RunDetectorBank:
    """The nested network's change detectors, one row per tree node (a float array).

    Designed for correlated streams: the reach task gives bursts of up to 40 samples from
    one pose sequence, and its inputs wander (covariate shift) while the function stays.
    Three rules keep such streams from looking like change:

    1. *Only the deepest node on a sample's path is tested* (the map that predicts there),
       and only when the sample's subspace of that node already holds stored samples
       (``NestedTree`` checks this, ``detector_trained`` of them): the map has been
       trained there, so a large error is not extrapolation into new territory. Coarse
       nodes' errors depend on where in their box the samples fall, not only on change.
    2. *A run, not a sample, is one observation* (``run_update``): the mean log error
       excess of a burst of consecutive evidence samples (each at most ``gap`` samples
       after the previous, at most ``run_length``). Forty samples erring alike are one
       piece of evidence, not forty. The reference is the running mean over runs (memory
       ``memory`` runs), so one long burst at a hard spot hardly moves it either.
    3. *Persistence*: Page-Hinkley on the runs, ``m = sum(min(excess, clip) - delta)``,
       alarm when ``m - min(m) > threshold`` (nats: a change that multiplies the typical
       error by k is found after about ``threshold / (log k - delta)`` runs), after
       ``warmup`` runs. ``NestedTree`` turns an alarm into a chop of the node, or of an
       ancestor when another of its child regions raised an alarm within ``window``
       samples (a change seen in two separate regions is a change of the larger map).

    The estimated onset is the end of the run at the minimum of ``m``.

    Args:
        delta: tolerated rise of a run's mean log error, nats.
        threshold: alarm level of the cumulative excess, nats.
        clip: largest excess one run can contribute, nats.
        memory: runs in the reference's running mean (older ones fade).
        warmup: runs a detector only averages before it may raise an alarm.
        gap: largest spacing (samples) between consecutive samples of one run.
        run_length: most samples in one run.
        window: samples within which a second alarm in a node's region escalates.
    """

    def __init__(
        self,
        *,
        delta: float = 0.5,
        threshold: float = 12.0,
        clip: float = 4.0,
        memory: int = 100,
        warmup: int = 10,
        gap: int = 5,
        run_length: int = 40,
        window: int = 2000,
    ):
        self.delta = float(delta)
        self.threshold = float(threshold)
        self.clip = float(clip)
        self.memory = float(memory)
        self.warmup = float(warmup)
        self.gap = float(gap)
        self.run_length = float(run_length)
        self.window = float(window)
        self.state = np.zeros((0, ROW))

    def parameters(self) -> tuple[float, ...]:
        """Arguments of ``run_update`` after ``time``, in order."""
        return (
            self.gap,
            self.run_length,
            self.delta,
            self.threshold,
            self.clip,
            self.memory,
            self.warmup,
        )

    def reset(self, index: int, time: int) -> None:
        """Restart detector ``index`` as if created at sample ``time``."""
        if index >= len(self.state):
            grown = np.zeros((max(index + 1, 2 * len(self.state), 8), ROW))
            grown[: len(self.state)] = self.state
            self.state = grown
        reset_row(self.state[index], float(time))

    def update(self, index: int, value: float, time: int) -> bool:
        """Feed one error of node ``index``'s map; True when it raised an alarm."""
        return run_update(self.state[index], value, float(time), *self.parameters()) == 1

    def onset(self, index: int) -> int:
        """Estimated change onset of detector ``index``: the last sample time before it."""
        return int(self.state[index, ONSET])

    def nbytes(self, n_rows: int) -> int:
        """Bytes of ``n_rows`` detectors' state."""
        return n_rows * ROW * 8


class PageHinkleyBank:
    """Many log-error Page-Hinkley detectors (see the module docstring), indexed by int.

    The state is one short list per detector, updated in plain Python: a path has at
    most ``max_depth + 1`` detectors, too few for numpy's per-call overhead to pay off.

    Args:
        delta: tolerated rise of the log error, nats (0.5 = typical errors up to 1.65x
            the reference count as no change).
        threshold: alarm level of the cumulative excess, nats.
        clip: largest excess ``g - mean_g`` a single sample can contribute, nats.
        memory: effective window (samples) of the running means; older history fades so
            a node's early learning transient does not mask later changes.
        warmup: samples a detector only averages before it may raise an alarm.
    """

    def __init__(
        self,
        *,
        delta: float = 0.5,
        threshold: float = 25.0,
        clip: float = 5.0,
        memory: int = 500,
        warmup: int = 30,
    ):
        self.delta = float(delta)
        self.threshold = float(threshold)
        self.clip = float(clip)
        self.memory = int(memory)
        self.warmup = int(warmup)
        # Per detector: [count, mean log error, cumulative sum, its minimum, onset time,
        # mean error].
        self.state: list[list[float]] = []

    def reset(self, index: int, time: int) -> None:
        """Restart detector ``index`` as if created at sample ``time``."""
        while len(self.state) <= index:
            self.state.append([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        self.state[index] = [0.0, 0.0, 0.0, 0.0, float(time), 0.0]

    def update(self, indices, values, time: int) -> int:
        """Feed ``values[i]`` (a non-negative error) to detector ``indices[i]`` at ``time``.

        Returns:
            The position in ``indices`` of the first detector that raised an alarm on this
            value, or -1 when none did. Every detector is updated either way.
        """
        first = -1
        delta, clip, warmup, memory = self.delta, self.clip, self.warmup, self.memory
        for position, (index, value) in enumerate(zip(indices, values, strict=True)):
            row = self.state[index]
            count, mean_log, mean = row[0], row[1], row[5]
            value_log = log(value + _FLOOR * mean + _TINY)
            excess = value_log - mean_log
            if count >= warmup:
                cumsum = row[2] + min(excess, clip) - delta
                row[2] = cumsum
                # '<=' so the onset estimate is the latest sample at the minimum.
                if cumsum <= row[3]:
                    row[3], row[4] = cumsum, float(time)
                elif first < 0 and cumsum - row[3] > self.threshold:
                    first = position
            count += 1.0
            weight = 1.0 / min(count, memory)
            if count > 1.0:
                excess = min(max(excess, -clip), clip)
            row[0], row[1], row[5] = (
                count,
                mean_log + excess * weight,
                mean + (value - mean) * weight,
            )
        return first

    def onset(self, index: int) -> int:
        """Estimated change onset of detector ``index``: the last sample time before it."""
        return int(self.state[index][4])

    @property
    def nbytes(self) -> int:
        """Estimated memory of the detectors' state, bytes."""
        return _DETECTOR_BYTES * len(self.state)


class PageHinkley:
    """One log-error Page-Hinkley detector with River's interface.

    ``update(value)`` feeds one non-negative error; ``drift_detected`` tells whether that
    value raised an alarm. After an alarm the next ``update`` starts afresh (River's
    convention). ``onset`` is the estimated change point, in updates since the start.
    Hyperparameters as in ``PageHinkleyBank``.
    """

    def __init__(
        self,
        *,
        delta: float = 0.5,
        threshold: float = 25.0,
        clip: float = 5.0,
        memory: int = 500,
        warmup: int = 30,
    ):
        self.delta = delta
        self.threshold = threshold
        self.clip = clip
        self.memory = memory
        self.warmup = warmup
        self._bank: PageHinkleyBank | None = None
        self._n_updates = 0
        self._drift = False

    def update(self, value: float) -> None:
        """Feed one error value (>= 0)."""
        if self._bank is None or self._drift:
            self._bank = PageHinkleyBank(
                delta=self.delta,
                threshold=self.threshold,
                clip=self.clip,
                memory=self.memory,
                warmup=self.warmup,
            )
            self._bank.reset(0, self._n_updates)
        self._n_updates += 1
        self._drift = self._bank.update([0], [float(value)], self._n_updates) == 0

    @property
    def drift_detected(self) -> bool:
        """Whether the last value raised an alarm."""
        return self._drift

    @property
    def onset(self) -> int:
        """Update count of the estimated change onset (0 before any update)."""
        return 0 if self._bank is None else self._bank.onset(0)
