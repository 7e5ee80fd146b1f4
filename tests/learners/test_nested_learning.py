"""The nested network learns, chops on a real change (and rarely otherwise), rejects bad input.

Fixed seeds; the assertions are orderings and bounds, not golden numbers.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from learners import REQUIRED_STATS, make_learner, registered
from learners.change_detection import PageHinkley
from learners.nested import NestedFeedForward, NestedNetwork

LOW = -np.ones(5)
HIGH = np.ones(5)

#: Stated bound: at most this many chops on a stationary stream of 20k samples.
STATIONARY_CHOP_BOUND = 1


def smooth(x: np.ndarray) -> np.ndarray:
    """A smooth 5-D -> 3-D function (mixed curvature in every input)."""
    return np.stack(
        [
            np.sin(2 * x[:, 0]) * x[:, 1] + x[:, 2] ** 2,
            np.cos(x[:, 3] + x[:, 4]) * x[:, 0],
            x[:, 1] * x[:, 2] - 0.5 * x[:, 4] ** 2,
        ],
        axis=1,
    )


def prequential_errors(net, x, y) -> np.ndarray:
    """Squared error of each prediction made before learning the sample."""
    errors = np.empty(len(x))
    for i, (xi, yi) in enumerate(zip(x, y, strict=True)):
        errors[i] = np.sum((net.predict_one(xi) - yi) ** 2)
        net.learn_one(xi, yi)
    return errors


def test_nested_beats_a_global_linear_fit_tenfold():
    rng = np.random.default_rng(0)
    x = rng.uniform(LOW, HIGH, (20_000, 5))
    y = smooth(x)
    net = NestedNetwork(low=LOW, high=HIGH, n_outputs=3, seed=0)
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    test_x = rng.uniform(LOW, HIGH, (2000, 5))
    test_y = smooth(test_x)
    nested_mse = np.mean(np.sum((np.array([net.predict_one(p) for p in test_x]) - test_y) ** 2, 1))
    design = np.hstack([x, np.ones((len(x), 1))])
    weights = np.linalg.lstsq(design, y, rcond=None)[0]
    linear = np.hstack([test_x, np.ones((len(test_x), 1))]) @ weights
    linear_mse = np.mean(np.sum((linear - test_y) ** 2, 1))
    assert nested_mse * 10 <= linear_mse
    assert net.stats()["n_chops"] == 0


def drift_stream(seed: int, n_before: int, n_after: int):
    rng = np.random.default_rng(seed)
    x = rng.uniform(LOW, HIGH, (n_before + n_after, 5))
    y = smooth(x)
    # Abrupt change of equal difficulty: outputs permuted, negated and shifted.
    y[n_before:] = 0.3 - y[n_before:, [1, 2, 0]]
    return x, y + 0.01 * rng.normal(size=y.shape)


def test_nested_chops_on_a_change_and_recovers_faster_than_without_chop():
    n_before, n_after, window = 10_000, 12_000, 500
    x, y = drift_stream(1, n_before, n_after)
    curves, nets = {}, {}
    for chop in (True, False):
        nets[chop] = NestedNetwork(low=LOW, high=HIGH, n_outputs=3, seed=0, chop=chop)
        errors = prequential_errors(nets[chop], x, y)
        curves[chop] = errors.reshape(-1, window).mean(axis=1)
    before = curves[True][n_before // window - 1]
    assert before == curves[False][n_before // window - 1]  # identical until the change
    events = nets[True].events
    assert events and all(event["sample"] > n_before for event in events)
    # Detected within a few hundred samples per depth-1 region (32 of them share the
    # stream): the root's own (global linear) error rises only ~e-fold here, below what
    # its detector must tolerate on the reach task, so the change is found region by
    # region by the nodes whose error rises ~50-fold.
    assert events[0]["sample"] <= n_before + 2000
    assert len({event["sample"] for event in events if event["depth"] <= 1}) >= 8

    def recovery_window(curve):
        recovered = np.flatnonzero(curve[n_before // window :] <= 1.25 * before)
        return recovered[0] if len(recovered) else np.inf

    assert recovery_window(curves[True]) < recovery_window(curves[False])
    assert np.isfinite(recovery_window(curves[True]))


def test_nested_after_a_root_chop_keeps_its_map_splits_again_and_recovers():
    """Regression: a root chop used to restart the root from the zero map; on the reach
    task the trials after it taught only "no move at the goal" (one point), so the map
    stayed zero, the arm stopped and the tree never split again."""
    rng = np.random.default_rng(7)

    def function(x):  # a strong linear part, so the old global map is worth keeping
        return smooth(x) + 2 * x[:, :3]

    x = rng.uniform(LOW, HIGH, (6000, 5))
    y = function(x)
    test_x = rng.uniform(LOW, HIGH, (500, 5))
    test_y = function(test_x)
    design = np.hstack([x, np.ones((len(x), 1))])
    linear = np.hstack([test_x, np.ones((len(test_x), 1))]) @ np.linalg.lstsq(design, y)[0]
    linear_mse = np.mean(np.sum((linear - test_y) ** 2, 1))

    def test_mse(net):
        predictions = np.array([net.predict_one(p) for p in test_x])
        return np.mean(np.sum((predictions - test_y) ** 2, 1))

    net = NestedNetwork(low=LOW, high=HIGH, n_outputs=3, seed=0)
    for xi, yi in zip(x[:3000], y[:3000], strict=True):
        net.learn_one(xi, yi)
    before = test_mse(net)
    event = net.chop(x[0], depth=0)  # every sample dropped, every node removed
    assert event["nodes_removed"] > 0 and net.stats()["n_nodes"] == 1
    # Samples at a single point excite only the intercept: elsewhere the root must keep
    # its old (global linear) map, not fall back to zero.
    point = np.full(5, 0.5)
    for _ in range(100):
        net.learn_one(point, function(point[None])[0])
    assert test_mse(net) <= 2 * linear_mse
    assert test_mse(net) * 3 <= np.mean(np.sum(test_y**2, 1))  # far from the zero map
    splits = net.stats()["n_splits"]
    for xi, yi in zip(x[3000:], y[3000:], strict=True):
        net.learn_one(xi, yi)
    stats = net.stats()
    assert stats["n_splits"] > splits and stats["n_nodes"] > 1  # it grows again
    assert test_mse(net) <= 1.5 * before


@pytest.mark.parametrize("noise", ["gaussian", "heavy-tailed"])
def test_nested_chops_rarely_on_a_stationary_stream(noise):
    rng = np.random.default_rng(2)
    x = rng.uniform(LOW, HIGH, (20_000, 5))
    y = smooth(x)
    if noise == "gaussian":
        y += 0.05 * rng.normal(size=y.shape)
    else:
        y += 0.02 * rng.standard_t(2, size=y.shape)
    net = NestedNetwork(low=LOW, high=HIGH, n_outputs=3, seed=0)
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    assert len(net.events) <= STATIONARY_CHOP_BOUND
    assert net.stats()["n_splits"] > 0  # it did grow: the bound is not vacuous


@pytest.mark.parametrize(
    ("x", "y", "message"),
    [
        (np.zeros(4), np.zeros(3), "shape"),
        (np.zeros((5, 1)), np.zeros(3), "shape"),
        (np.zeros(5), np.zeros(2), "shape"),
        (np.array([0, 0, np.nan, 0, 0]), np.zeros(3), "NaN"),
        (np.array([0, 0, np.inf, 0, 0]), np.zeros(3), "inf"),
        (np.zeros(5), np.array([0, -np.inf, 0]), "inf"),
        (np.zeros(5), np.array([np.nan, 0, 0]), "NaN"),
    ],
)
def test_nested_rejects_bad_input_and_stays_unchanged(x, y, message):
    rng = np.random.default_rng(3)
    net = NestedNetwork(low=LOW, high=HIGH, n_outputs=3, min_samples_split=2)
    for xi in rng.uniform(LOW, HIGH, (300, 5)):
        net.learn_one(xi, smooth(xi[None])[0])
    before = pickle.dumps(net)
    name = "x" if x.shape != (5,) or not np.all(np.isfinite(x)) else "y"
    with pytest.raises(ValueError, match=message) as error:
        net.learn_one(x, y)
    assert str(error.value).startswith(name)
    if name == "x":
        with pytest.raises(ValueError, match=message):
            net.predict_one(x)
    assert pickle.dumps(net) == before


def test_nested_predicts_zeros_before_learning_and_reports_float_stats():
    net = NestedNetwork(low=[0.0, -3.0], high=[1.0, 300.0], n_outputs=4)
    assert np.array_equal(net.predict_one(np.array([0.5, 0.0])), np.zeros(4))
    net.learn_one(np.array([2.0, 0.0]), np.ones(4))  # outside the box: clipped
    stats = net.stats()
    assert set(REQUIRED_STATS) <= set(stats)
    assert all(type(value) is float for value in stats.values())
    assert stats["n_clipped"] == 1.0 and stats["n_samples"] == 1.0
    assert stats["memory_bytes"] > 0 and stats["nodes_depth_0"] == 1.0


def test_nested_sample_cap_evicts_oldest_first():
    net = NestedNetwork(low=LOW, high=HIGH, n_outputs=3, max_samples=100, chop=False)
    rng = np.random.default_rng(4)
    x = rng.uniform(LOW, HIGH, (250, 5))
    for xi, yi in zip(x, smooth(x), strict=True):
        net.learn_one(xi, yi)
    tree = net.tree
    assert net.stats()["n_samples"] == 100
    kept = sorted(int(tree.sample_time[s]) for slots in tree.bins.values() for s in slots)
    assert kept == list(range(151, 251))


def test_nested_registered_and_ff_variant_learns():
    assert {"nested", "nested-ff"} <= set(registered())
    net = make_learner("nested-ff", low=LOW, high=HIGH, n_outputs=3, seed=1, ff_maxiter=20)
    assert isinstance(net, NestedFeedForward) and net.tree.model.hidden == 5
    rng = np.random.default_rng(5)
    x = rng.uniform(LOW, HIGH, (1500, 5))
    errors = prequential_errors(net, x, smooth(x))
    assert np.mean(errors[-300:]) < 0.5 * np.mean(errors[:100])


def test_page_hinkley_river_interface():
    detector = PageHinkley()
    rng = np.random.default_rng(6)
    stationary = rng.chisquare(3, 2000)
    alarms = []
    for value in stationary:
        detector.update(value)
        alarms.append(detector.drift_detected)
    assert not any(alarms)
    updates = 0
    while not detector.drift_detected and updates < 200:
        detector.update(20 * rng.chisquare(3))
        updates += 1
    assert detector.drift_detected and updates <= 30
    assert 1995 <= detector.onset <= 2001  # the change point, in updates
    with pytest.raises(AttributeError):
        detector.drift_detected = False  # read-only
