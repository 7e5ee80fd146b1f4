"""The change detectors against slow references written from ``learners.change_detection``'s
docstrings (the module's for ``PageHinkleyBank`` / ``PageHinkley``), on random error streams
with a jump, several detectors and restarts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from learners.change_detection import (
    ALARMED,
    LATEST,
    ONSET,
    QUORUM_REACHED,
    RAISED,
    RUN_LAST,
    PageHinkley,
    PageHinkleyBank,
    RunDetectorBank,
    evidence_scale,
)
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
    assert detector.onset == 0 and detector.drift_detected is False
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


def test_a_stream_starting_with_an_exact_fit():
    """The first error's floor is 1e-6 x a mean error of 0 (no history): log(0 + 1e-300)."""
    parameters = {"delta": 0.5, "threshold": 3.0, "clip": 5.0, "memory": 4, "warmup": 0}
    bank, reference = PageHinkleyBank(**parameters), ReferencePageHinkley(**parameters, time=0)
    bank.reset(0, 0)
    for time, error in enumerate([0.0, 1.0, 1.0, 2.0], start=1):
        assert (bank.update([0], [error], time) == 0) == reference.update(error, time)
        assert bank.onset(0) == reference.onset
    assert bank.state[0][1] == reference.mean_log


def test_page_hinkley_bank_pairs_detectors_and_values_strictly():
    bank = PageHinkleyBank()
    bank.reset(1, 0)
    with pytest.raises(ValueError):
        bank.update([0, 1], [1.0], 1)


def test_page_hinkley_defaults_are_the_banks_and_the_documented_ones():
    detector, bank = PageHinkley(), PageHinkleyBank()
    documented = {"delta": 0.5, "threshold": 25.0, "clip": 5.0, "memory": 500, "warmup": 30}
    for name, value in documented.items():
        assert getattr(detector, name) == value == getattr(bank, name), name
    bank.reset(2, 7)
    assert len(bank.state) == 3 and bank.onset(2) == 7
    assert bank.nbytes == 3 * (56 + 6 * 8 + 6 * 24)


class ReferenceRunNode:
    """One node's run detector and its per-subspace references, from ``RunDetectorBank``'s
    docstring: runs of evidence samples, one Page-Hinkley step per run."""

    def __init__(self, n_subspaces, time):
        self.references = [0.0] * n_subspaces  # running mean log error per subspace
        self.seen = [0] * n_subspaces
        self.run: list[float] = []  # the current run's evidence
        self.run_last = None  # time of its last sample
        self.runs, self.m, self.minimum, self.onset = 0, 0.0, 0.0, time
        self.alarmed = False  # the statistic above the threshold at the latest run
        self.raised = None  # when the current alarm was raised (the end of its run)
        self.latest = 0.0  # the latest run's mean excess (clipped)


class ReferenceRunDetectors:
    def __init__(
        self,
        *,
        delta,
        threshold,
        clip,
        memory,
        warmup,
        gap,
        run_length,
        trained,
        quorum,
        alone,
        window,
        scale,
    ):
        self.delta, self.threshold, self.clip, self.memory = delta, threshold, clip, memory
        self.warmup, self.gap, self.run_length, self.trained = warmup, gap, run_length, trained
        self.quorum, self.alone, self.window, self.scale = quorum, alone, window, scale
        self.nodes: dict[int, ReferenceRunNode] = {}

    def _log_error(self, error, reference):
        # The error floor is 1e-6 x the subspace's typical (geometric mean) error.
        return math.log(error + 1e-6 * math.exp(reference) + 1e-300)

    def _close_run(self, node) -> bool:
        """One Page-Hinkley step on the run's mean excess (clipped); True on an alarm."""
        excess = min(sum(node.run) / len(node.run), self.clip)
        node.latest = excess
        alarm = False
        if node.runs >= self.warmup:
            node.m += excess - self.delta
            if node.m <= node.minimum:  # the onset: the end of the latest run at the minimum
                node.minimum, node.onset = node.m, node.run_last
            else:
                alarm = node.m - node.minimum > self.threshold
        if alarm and not node.alarmed:
            node.raised = node.run_last
        node.alarmed = alarm
        node.runs += 1
        node.run = []
        return alarm

    def _evidence(self, node, excess, time) -> bool:
        alarm = False
        if node.run and time - node.run_last > self.gap:  # too far from the run: a new one
            alarm = self._close_run(node)
        node.run.append(excess)
        node.run_last = time
        if len(node.run) >= self.run_length and not alarm:  # a full run
            alarm = self._close_run(node)
        return alarm

    def update(self, path, subspaces, errors, time) -> int:
        nodes = [self.nodes[node] for node in path]
        trained = [n.seen[i] >= self.trained for n, i in zip(nodes, subspaces, strict=True)]
        local = max((p for p, ok in enumerate(trained) if ok), default=-1)
        if local >= 0:
            reference = nodes[local].references[subspaces[local]]
            local_excess = self._log_error(errors[local], reference) - reference
        alarmed, alone = False, -1
        for position, (node, index) in enumerate(zip(nodes, subspaces, strict=True)):
            reference = node.references[index]
            excess = self._log_error(errors[position], reference) - reference
            if position <= local:  # confirmed by the local map; deeper nodes give none
                # in units of the calibrated noise (references stay in nats)
                if self._evidence(node, min(excess, local_excess) / self.scale, time):
                    alarmed = True
                    if alone < 0 and node.m - node.minimum > self.alone:
                        alone = position
            node.seen[index] += 1
            if node.seen[index] > 1:
                excess = max(-self.clip, min(self.clip, excess))
            node.references[index] = reference + excess / min(node.seen[index], self.memory)
        if alone >= 0:  # one detector far above the threshold: a change by itself
            return alone
        quorum = len(self.current_alarms(time)) >= self.quorum
        return QUORUM_REACHED if alarmed and quorum else -1

    def current_alarms(self, time) -> list[int]:
        """Alarmed nodes with evidence in the last ``window`` samples whose latest run's
        excess is above delta, raised at or after the onset estimate of the most recently
        raised alarm with recent evidence."""
        fresh = [
            (index, node)
            for index, node in sorted(self.nodes.items())
            if node.alarmed and time - node.run_last <= self.window
        ]
        newest = max(fresh, key=lambda pair: (pair[1].raised, -pair[0]))[1] if fresh else None
        fresh = [(i, node) for i, node in fresh if node.latest > self.delta]
        if not fresh:
            return []
        return [index for index, node in fresh if node.raised >= newest.onset]


def flags_of(reference, depth) -> list[int]:
    return [n for n in range(depth) if reference.nodes[n].alarmed]


run_options = st.fixed_dictionaries(
    {
        "delta": st.sampled_from([0.0, 0.5]),
        "threshold": st.sampled_from([0.5, 2.0, 12.0]),
        "clip": st.sampled_from([0.5, 4.0]),
        "memory": st.integers(1, 6),
        "warmup": st.integers(0, 3),
        "gap": st.integers(1, 3),
        "run_length": st.integers(1, 5),
        "trained": st.integers(0, 4),
        "quorum": st.integers(1, 3),
        "alone": st.sampled_from([1.0, 5.0, 1e9]),
        "window": st.sampled_from([0, 3, 10**9]),
        "scale": st.sampled_from([1.0, 2.3]),
    }
)


@settings(max_examples=examples(100), deadline=None)
@given(run_options, error_streams(), st.integers(1, 4), st.data())
def test_run_detector_bank_equals_the_docstring_reference(parameters, errors, depth, data):
    """Paths of 1..depth nodes (root first) over 2 subspaces each, gaps in time, restarts."""
    bank = RunDetectorBank(**parameters, n_subspaces=2)
    reference = ReferenceRunDetectors(**parameters)
    for node in range(depth):
        bank.reset(node, 0)
        reference.nodes[node] = ReferenceRunNode(2, 0)
    time, alarms = 0, 0
    for error in errors:
        time += data.draw(st.sampled_from([1, 1, 2, 4]))
        length = data.draw(st.integers(1, depth))
        path = list(range(length))
        subspaces = [data.draw(st.integers(0, 1)) for _ in path]
        scales = [1.0 + position for position in path]  # coarser nodes err more
        values = [error * scale for scale in scales]
        first = bank.update(path, subspaces, values, time)
        assert first == reference.update(path, subspaces, values, time)
        assert [bank.onset(n) for n in range(depth)] == [
            reference.nodes[n].onset for n in range(depth)
        ]
        assert bank.alarmed(time) == reference.current_alarms(time)
        for n in flags_of(reference, depth):
            assert bank.raised(n) == reference.nodes[n].raised
        flags = flags_of(reference, depth)
        assert bank.tally[0] == len(flags) == np.count_nonzero(bank.state[:depth, ALARMED])
        # The tree chops that node, or for a quorum all the alarmed ones (their ancestor):
        # their detectors restart.
        chopped = [path[first]] if first >= 0 else []
        if first == QUORUM_REACHED:
            chopped = bank.alarmed(time)
        for node in chopped:
            bank.reset(node, time)
            reference.nodes[node] = ReferenceRunNode(2, time)
        alarms += bool(chopped)
        event("quorum" if first == QUORUM_REACHED else "alone" if first >= 0 else "none")
    event(f"alarms: {min(alarms, 2)}")


def test_run_detector_bank_defaults_and_size():
    bank = RunDetectorBank(n_subspaces=4)
    # gap, run_length, delta, threshold, clip, memory, warmup, trained, quorum, alone, window,
    # scale
    documented = [5, 40, 0.5, 12.0, 4.0, 100, 5, 3, 1, 12.0, 400, 1.0]
    assert bank.parameters.tolist() == documented
    bank.reset(10, 3)
    assert bank.state.shape[1] == 10 and bank.reference.shape[1] == bank.seen.shape[1] == 4
    assert len(bank.state) >= 11 and bank.onset(10) == 3
    assert bank.nbytes(3) == 3 * 8 * (10 + 2 * 4)
    assert RunDetectorBank().nbytes(1) == 8 * (10 + 2)  # one subspace unless told


@pytest.mark.parametrize("n_outputs", [1, 2, 3, 5, 8])
def test_evidence_scale_is_the_spread_of_the_log_error_relative_to_three_outputs(n_outputs):
    """sd(log of a sum of k squared unit Gaussians) by simulation, against the trigamma
    formula, relative to k = 3 (the calibration); never below 1 (more outputs are not
    assumed independent)."""
    rng = np.random.default_rng(n_outputs)

    def spread(k):
        return np.log((rng.normal(size=(400_000, k)) ** 2).sum(axis=1)).std()

    ratio = spread(n_outputs) / spread(3)
    assert evidence_scale(n_outputs) == pytest.approx(max(1.0, ratio), rel=0.01)
    assert (ratio < 0.8) == (n_outputs > 3)  # so the floor matters there
    assert evidence_scale(3) == 1.0


def test_evidence_scale_rejects_no_outputs():
    with pytest.raises(ValueError, match="n_outputs must be >= 1, got 0"):
        evidence_scale(0)


def quorum_with_a_second_alarm(
    lag: int = 0, raised: int = 20, latest: float = 4.0, window: int = 50
) -> list[int]:
    """``update``'s answers from a jump of node 0's errors at sample 21 on (its onset
    estimate is 20; quorum 2), while node 1's alarm, not on this path, last had evidence
    ``lag`` samples before each sample, was raised at sample ``raised`` and its latest run's
    excess is ``latest``."""
    bank = RunDetectorBank(quorum=2, window=window, warmup=0, run_length=1, trained=1,
                           threshold=2.0, alone=1e9, n_subspaces=1)  # fmt: skip
    for node in (0, 1):
        bank.reset(node, 0)
    bank.state[1, ALARMED], bank.tally[0] = 1.0, 1.0
    bank.state[1, RAISED], bank.state[1, LATEST] = raised, latest
    answers = []
    for time in range(1, 41):
        bank.state[1, RUN_LAST] = time - lag
        error = 1.0 if time <= 20 else math.exp(4.0)
        answer = bank.update([0], [0], [error], time)
        if time > 20:
            answers.append(answer)
        if answer == QUORUM_REACHED:
            break
    assert bank.onset(0) == 20
    return answers


def three_alarms(raised, run_last, onset=(0, 0, 0)) -> RunDetectorBank:
    """A bank (window 50) whose nodes 0-2 are alarmed by hand, their latest runs in excess."""
    bank = RunDetectorBank(window=50, n_subspaces=1)
    for node in (0, 1, 2):
        bank.reset(node, 0)
    bank.state[:3, ALARMED], bank.state[:3, LATEST] = 1.0, 4.0
    bank.state[:3, RAISED], bank.state[:3, RUN_LAST] = raised, run_last
    bank.state[:3, ONSET] = onset
    return bank


def test_an_alarm_without_recent_evidence_does_not_count_towards_the_quorum():
    """An alarm is re-decided only at its node's runs; one with no evidence in the last
    ``window`` samples may be long stale, and completes no quorum."""
    assert quorum_with_a_second_alarm(lag=50)[-1] == QUORUM_REACHED  # within the window
    stale = quorum_with_a_second_alarm(lag=51)
    assert len(stale) == 20 and set(stale) == {-1}  # node 0 alarmed alone: no quorum
    bank = three_alarms(raised=[100, 150, 151], run_last=[100, 150, 151])
    assert bank.alarmed(200) == [1, 2]  # node 0 last had evidence 100 samples ago


def test_an_alarm_raised_before_the_change_does_not_count_towards_the_quorum():
    """An alarm raised before the onset of the change that the newest alarm saw is evidence
    of an older change (or of none), not of this one: in a forearm step two of a quorum's
    three alarms were raised 3,520 and 329 samples before the drift."""
    assert quorum_with_a_second_alarm(raised=20)[-1] == QUORUM_REACHED  # at the onset: counts
    stale = quorum_with_a_second_alarm(raised=19)
    assert len(stale) == 20 and set(stale) == {-1}
    # The newest alarm (node 2) saw a change after sample 150.
    bank = three_alarms(raised=[149, 150, 180], run_last=[199] * 3, onset=[100, 120, 150])
    assert bank.alarmed(200) == [1, 2]


def test_an_alarm_whose_latest_run_shows_no_rise_does_not_count_towards_the_quorum():
    """An alarm outlives its change by the runs its statistic takes to fall back: one whose
    latest run's excess is at or below delta (0.5 here) no longer says the change is there,
    and a quorum of such alarms would restart a network that has already recovered."""
    assert quorum_with_a_second_alarm(latest=0.51)[-1] == QUORUM_REACHED
    stale = quorum_with_a_second_alarm(latest=0.5)
    assert len(stale) == 20 and set(stale) == {-1}
