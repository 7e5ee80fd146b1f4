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

# Keeps log(0) finite when a perfect fit stays perfect (then g is constant: no change).
_TINY = 1e-300
# The error floor inside the log, as a fraction of the running mean error.
_FLOOR = 1e-6
# Estimated size of one detector's state (a list of six Python floats), bytes.
_DETECTOR_BYTES = 56 + 6 * 8 + 6 * 24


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
