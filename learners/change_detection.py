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

from math import exp, log

import numpy as np
from scipy.special import polygamma

from learners.jit import register_jitable  # (the cache directory first: learners.jit)

# Keeps log(0) finite when a perfect fit stays perfect (then g is constant: no change).
_TINY = 1e-300
# The error floor inside the log, as a fraction of the running mean error.
_FLOOR = 1e-6
# Estimated size of one detector's state (a list of six Python floats), bytes.
_DETECTOR_BYTES = 56 + 6 * 8 + 6 * 24


# -- the nested network's detector: matched evidence in runs ----------------------------

#: Columns of a ``RunDetectorBank`` row (per node).
RUNS, CUMSUM, MINIMUM, ONSET, RUN_SUM, RUN_COUNT, RUN_LAST, ALARMED, RAISED, LATEST = range(10)
ROW = 10
#: Indices into the parameter vector of ``path_update``.
GAP, RUN_LENGTH, DELTA, THRESHOLD, CLIP, MEMORY = range(6)
WARMUP, TRAINED, QUORUM, ALONE, WINDOW, SCALE = range(6, 12)
N_PARAMETERS = 12
#: The output count the detector's nats are calibrated at (the reach task's three joints).
CALIBRATED_OUTPUTS = 3
#: ``path_update``'s answer when a quorum of alarms confirms a change (chop their ancestor).
QUORUM_REACHED = -2


@register_jitable
def reset_row(row, reference, seen, time, tally) -> None:
    """Restart one node's detector (its row and its per-subspace references) at ``time``;
    ``tally[0]`` counts the alarmed rows (plain Python: numba compiles this same function
    for the compiled core)."""
    if row[ALARMED] != 0.0:
        tally[0] -= 1.0
    for column in range(ROW):
        row[column] = 0.0
    row[ONSET] = time
    for index in range(reference.shape[0]):
        reference[index] = 0.0
        seen[index] = 0.0


@register_jitable
def path_update(rows, reference, seen, tally, path, subspaces, errors, length, time, parameters):
    """Feed one sample's errors to the detectors of the nodes on its path.

    ``path[:length]``: node ids root -> deepest; ``subspaces[i]``: the sample's child
    index in node ``path[i]``; ``errors[i]``: that node's squared error on the sample
    before learning it; ``tally[0]``: the number of alarmed rows (kept up to date).
    Returns the position of the shallowest node on the path whose statistic passed the
    ``alone`` level with this sample (chop it), else ``QUORUM_REACHED`` when an alarm
    of this sample made a quorum of alarmed detectors, else -1. See ``RunDetectorBank``.
    """
    clip, memory, trained = parameters[CLIP], parameters[MEMORY], parameters[TRAINED]
    # The local map: the deepest node on the path whose subspace here is trained.
    local = length - 1
    while local >= 0 and seen[path[local], subspaces[local]] < trained:
        local -= 1
    local_excess = 0.0
    if local >= 0:
        node, index = path[local], subspaces[local]
        local_excess = _log_error(errors[local], reference[node, index]) - reference[node, index]
    alarmed, alone = False, -1
    for position in range(length):
        node, index = path[position], subspaces[position]
        count, mean = seen[node, index], reference[node, index]
        value_log = _log_error(errors[position], mean)
        excess = value_log - mean
        if position <= local:
            # Evidence only as strong as the local map's: a coarse node's error that rises
            # where the local map's does not is covariate shift, not change. In units of
            # the log error's noise at the calibrated output count (``evidence_scale``).
            row = rows[node]
            evidence = min(excess, local_excess) / parameters[SCALE]
            if _run_step(row, evidence, time, parameters, tally) == 1:
                alarmed = True
                if alone < 0 and row[CUMSUM] - row[MINIMUM] > parameters[ALONE]:
                    alone = position
        count += 1.0
        if count > 1.0:
            excess = min(max(excess, -clip), clip)
        reference[node, index] = mean + excess / min(count, memory)
        seen[node, index] = count
    if alone >= 0:
        return alone
    # One alarm alone is not a change (a sparse node's map bent by samples elsewhere in
    # its box errs more where it was fitted): a change raises several detectors at once.
    quorum = parameters[QUORUM]
    if alarmed and tally[0] >= quorum and current_alarms(rows, time, parameters) >= quorum:
        return QUORUM_REACHED
    return -1


@register_jitable
def current_alarms(rows, time, parameters):
    """Alarmed detectors that count towards a quorum now (``_counted``)."""
    since = _change_onset(rows, time, parameters)
    count = 0
    for row in range(rows.shape[0]):
        if _counted(rows[row], time, parameters, since):
            count += 1
    return count


@register_jitable
def _change_onset(rows, time, parameters):
    """The change the alarms are counted for: the onset estimate of the most recently
    raised alarm with recent evidence (-inf when there is none)."""
    latest, since = -np.inf, -np.inf
    for row in range(rows.shape[0]):
        state = rows[row]
        fresh = time - state[RUN_LAST] <= parameters[WINDOW]
        if state[ALARMED] != 0.0 and fresh and state[RAISED] > latest:
            latest, since = state[RAISED], state[ONSET]
    return since


@register_jitable
def _counted(state, time, parameters, since):
    """An alarm counts when its node had evidence in the last ``window`` samples (an alarm
    is re-decided only at its node's runs, so one not visited since may be long stale),
    its latest run still showed the rise (a mean excess above ``delta``: an alarm outlives
    the change by the runs its statistic takes to fall back below the threshold, and a
    quorum of such alarms would restart a network that has already recovered) and it was
    raised at or after the onset of the change the quorum is counted for (one raised
    before is evidence of an older change, or of none: a sparse node's bent map)."""
    return (
        state[ALARMED] != 0.0
        and time - state[RUN_LAST] <= parameters[WINDOW]
        and state[LATEST] > parameters[DELTA]
        and state[RAISED] >= since
    )


def evidence_scale(n_outputs: int) -> float:
    """How much noisier the log squared error of ``n_outputs`` outputs is than that of the
    calibrated count (``CALIBRATED_OUTPUTS``), for independent Gaussian residuals of equal
    variance: sd(log chi2_o) / sd(log chi2_3), where sd(log chi2_k) = sqrt(trigamma(k / 2)),
    and never below 1.

    The detector's evidence is divided by it, so its nats mean what they were calibrated
    to: one output's log error is 2.3x as spread (a single sample's excess above
    ``delta`` is then ordinary noise), and unscaled, one-output stationary streams raised
    chance quorums (measured: docs/development/decisions.md). More outputs would make the
    log error less spread only if their errors were independent, which nothing
    guarantees (joint rotations that move one hand may well err together), so the scale
    stays 1 there.
    """
    if n_outputs < 1:
        raise ValueError(f"n_outputs must be >= 1, got {n_outputs}")
    ratio = np.sqrt(polygamma(1, n_outputs / 2) / polygamma(1, CALIBRATED_OUTPUTS / 2))
    return max(1.0, float(ratio))


@register_jitable
def _log_error(value, reference):
    # The floor (1e-6 x the typical error) keeps an exact fit from being a singularity.
    return log(value + _FLOOR * exp(reference) + _TINY)


@register_jitable
def _run_step(row, excess, time, parameters, tally):
    """Add one evidence sample to the node's current run; close the run when the sample
    starts a new one or fills it. Returns 1 on an alarm."""
    alarm = 0
    if row[RUN_COUNT] > 0.0 and time - row[RUN_LAST] > parameters[GAP]:
        alarm = _close_run(row, parameters, tally)
    row[RUN_SUM] += excess
    row[RUN_COUNT] += 1.0
    row[RUN_LAST] = time
    if row[RUN_COUNT] >= parameters[RUN_LENGTH] and alarm == 0:
        alarm = _close_run(row, parameters, tally)
    return alarm


@register_jitable
def _close_run(row, parameters, tally):
    """One Page-Hinkley step on the run's mean excess; the row's alarm state (counted in
    ``tally``) is whether its statistic is above the threshold now. Returns 1 on an alarm."""
    excess = min(row[RUN_SUM] / row[RUN_COUNT], parameters[CLIP])
    row[LATEST] = excess
    alarm = 0
    if row[RUNS] >= parameters[WARMUP]:
        cumsum = row[CUMSUM] + excess - parameters[DELTA]
        row[CUMSUM] = cumsum
        # '<=' so the onset estimate is the end of the latest run at the minimum.
        if cumsum <= row[MINIMUM]:
            row[MINIMUM] = cumsum
            row[ONSET] = row[RUN_LAST]
        elif cumsum - row[MINIMUM] > parameters[THRESHOLD]:
            alarm = 1
    if alarm == 1 and row[ALARMED] == 0.0:
        row[RAISED] = row[RUN_LAST]
    tally[0] += alarm - row[ALARMED]
    row[ALARMED] = alarm
    row[RUNS] += 1.0
    row[RUN_SUM] = 0.0
    row[RUN_COUNT] = 0.0
    return alarm


class RunDetectorBank:
    """The nested network's change detectors: a row per tree node plus, per node and
    child subspace, a reference log error (arrays, so numba runs the same code).

    Designed for correlated streams: the reach task gives bursts of up to 40 samples from
    one pose sequence, and its inputs wander (covariate shift) while the function stays.
    Every node on a sample's path is tested, with three rules against false alarms:

    1. *Matched reference*: a sample's log error ``g`` is compared with the node's own
       running mean log error *in the same child subspace* (memory ``memory`` samples),
       not with its average over the whole box: a coarse map errs more in some parts of
       its box than in others, and samples moving there is no change. A subspace counts
       only once it has seen ``trained`` samples (before that the map extrapolates there).
    2. *Confirmed by the local map*: the evidence of node k is ``min(excess_k,
       excess_local)``, where the local node is the deepest on the path whose subspace
       there is trained; its map is fitted locally, so where its error stays typical a
       coarse node's rise is covariate shift, not change. Nodes deeper than the local
       one (not trained there) give no evidence.
    3. *A run, not a sample, is one observation*: consecutive evidence samples of a node
       (each at most ``gap`` samples after the previous, at most ``run_length``) are
       averaged into one Page-Hinkley step, so forty samples of one burst erring alike
       are one piece of evidence. ``m = sum(min(run excess, clip) - delta)`` over runs,
       alarm when ``m - min(m) > threshold`` after ``warmup`` runs: a change that
       multiplies the typical error by k is found after about ``threshold / (log k -
       delta)`` runs. The estimated onset is the end of the run at the minimum of ``m``.

    4. *A quorum of alarms*: a detector is *alarmed* while ``m - min(m) > threshold``
       (re-decided at each of its runs); a change is confirmed when ``quorum`` detectors
       are alarmed at once, one of them raised by the current sample, each of them with
       evidence in the last ``window`` samples (an alarm is re-decided only when its node
       is visited: in the ``quick`` suite's forearm step a depth-3 alarm last visited 538
       samples earlier, with an onset before the drift, completed a quorum that chopped the
       root after the arm had recovered), and each raised at or after the onset estimate
       of the most recently raised of them (an alarm raised before the change that alarm
       saw is evidence of an older change, or of none: in a forearm step of the ``paper``
       suite two of a quorum's three alarms were raised 3,520 and 329 samples before the
       drift, and the root was chopped for them). One alarm alone is not a change: in the reach
       task a sparsely sampled node whose map was bent by a few samples in another part
       of its box errs persistently more where it was fitted
       (compound suite, noise only, a depth-2 node of ~50 samples), while a change of
       the function raises the detectors of several nodes (in the camera refocus of the
       ``quick`` suite, three to five within a few trials).

       A detector whose statistic passes ``alone`` (far above ``threshold``) confirms
       a change by itself: a strong local change (a bump in one region) raises one
       node's statistic by ~3 nats a run, a bent sparse map's by a fraction of that.

    5. *Calibrated units*: the evidence is divided by ``scale`` (``evidence_scale``: 2.3
       for one output), so delta, threshold, alone and clip mean, for any output count,
       what they were measured to mean with the reach task's three.

    Missed by design: a change that raises the typical error by less than about
    ``delta`` (the tolerance that keeps stationary streams unchopped), and on bursty
    inputs one whose rise the references (``memory``) absorb before the runs' evidence
    reaches ``threshold``; the measured limits are in ``NestedNetwork``'s docstring.

    ``NestedTree`` then responds at that node, or for a quorum at the lowest common
    ancestor of the alarmed nodes, back to the first time one of their alarms was raised
    (``NestedTree.chop_confirmed`` says why): a node below the root is chopped (a local
    change regrows its region); the root, when the alarms lie in different first-level
    boxes (a change of the whole map), keeps the partition and every node refits on its
    parent's new map (``NestedTree.refresh``).

    Args:
        delta: tolerated rise of a run's mean log error, nats.
        threshold: alarm level of the cumulative excess, nats.
        quorum: alarmed detectors that confirm a change.
        alone: level of the cumulative excess at which one detector confirms a change
            (nats).
        window: samples since its node's last evidence for which an alarm still counts
            towards the quorum.
        scale: the evidence is divided by it (``evidence_scale(n_outputs)``; 1 = the
            calibrated three outputs).
        clip: largest excess one run (and one sample, in the reference) contributes, nats.
        memory: samples in a subspace's reference (older ones fade).
        warmup: runs a detector only counts before it may raise an alarm.
        gap: largest spacing (samples) between consecutive samples of one run.
        run_length: most samples in one run.
        trained: samples a subspace must have seen before its errors are evidence.
        n_subspaces: child subspaces per node (2^n).
    """

    def __init__(
        self,
        *,
        delta: float = 0.5,
        threshold: float = 12.0,
        clip: float = 4.0,
        memory: int = 100,
        warmup: int = 5,
        gap: int = 5,
        run_length: int = 40,
        trained: int = 3,
        quorum: int = 1,
        alone: float = 12.0,
        window: int = 400,
        scale: float = 1.0,
        n_subspaces: int = 1,
    ):
        self.parameters = np.array(
            [
                gap,
                run_length,
                delta,
                threshold,
                clip,
                memory,
                warmup,
                trained,
                quorum,
                alone,
                window,
                scale,
            ],
            dtype=float,
        )
        self.tally = np.zeros(1)
        self.state = np.zeros((0, ROW))
        self.reference = np.zeros((0, int(n_subspaces)))
        self.seen = np.zeros((0, int(n_subspaces)))

    def reset(self, index: int, time: int) -> None:
        """Restart detector ``index`` as if created at sample ``time``."""
        if index >= len(self.state):
            size = max(index + 1, 2 * len(self.state), 8)
            for name in ("state", "reference", "seen"):
                old = getattr(self, name)
                new = np.zeros((size, old.shape[1]))
                new[: len(old)] = old
                setattr(self, name, new)
        reset_row(
            self.state[index], self.reference[index], self.seen[index], float(time), self.tally
        )

    def update(self, path, subspaces, errors, time: int) -> int:
        """``path_update`` on lists: a path position to chop, ``QUORUM_REACHED`` or -1."""
        return path_update(
            self.state,
            self.reference,
            self.seen,
            self.tally,
            path,
            subspaces,
            errors,
            len(path),
            float(time),
            self.parameters,
        )

    def onset(self, index: int) -> int:
        """Estimated change onset of detector ``index``: the last sample time before it."""
        return int(self.state[index, ONSET])

    def raised(self, index: int) -> int:
        """Sample time at which detector ``index``'s current alarm was raised (the end of
        the run whose step passed the threshold)."""
        return int(self.state[index, RAISED])

    def alarmed(self, time: int) -> list[int]:
        """Indices of the detectors whose alarms count at ``time`` (``current_alarms``),
        ascending."""
        since = _change_onset(self.state, time, self.parameters)
        return [
            i for i, row in enumerate(self.state) if _counted(row, time, self.parameters, since)
        ]

    def nbytes(self, n_rows: int) -> int:
        """Bytes of ``n_rows`` detectors' state."""
        return n_rows * 8 * (ROW + 2 * self.reference.shape[1])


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
