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
    # The change is everywhere: the nodes whose error rises ~50-fold raise a quorum of
    # alarms in different first-level boxes, so their common ancestor, the root, is chopped
    # (the root's own global linear error rises only ~e-fold, below what its detector must
    # tolerate on the reach task).
    assert events[0]["sample"] <= n_before + 2000
    assert events[0]["depth"] == 0
    # Chopped back to the first raise among the quorum: after the change (no sample from
    # before it kept), before the chop.
    assert n_before <= events[0]["onset"] < events[0]["sample"]

    def recovery_window(curve):
        recovered = np.flatnonzero(curve[n_before // window :] <= 1.25 * before)
        return recovered[0] if len(recovered) else np.inf

    assert recovery_window(curves[True]) < recovery_window(curves[False])
    assert np.isfinite(recovery_window(curves[True]))


def global_shift_stream(seed: int, n_before: int, n_after: int):
    """A change of the whole map that keeps its shape: every output tilted and offset."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(LOW, HIGH, (n_before + n_after, 5))
    y = smooth(x)
    y[n_before:] += 0.4 + 0.3 * x[n_before:, :3]
    return x, y + 0.01 * rng.normal(size=y.shape)


def test_a_global_change_keeps_the_partition_and_recovers_faster_than_regrowing():
    """A change everywhere is answered by ``NestedTree.refresh``: no node removed, every
    sample before the change dropped, each node's refinement kept on its parent's new map.
    Regrowing the tree from its root (the former response, ``chop``) throws the partition
    away and is much slower to recover."""
    n_before, n_after = 8_000, 4_000
    x, y = global_shift_stream(3, n_before, n_after)
    errors, nets = {}, {}
    for response in ("refresh", "regrow"):
        net = nets[response] = NestedNetwork(low=LOW, high=HIGH, n_outputs=3, seed=0)
        if response == "regrow":
            net.tree.respond = net.tree.chop
        errors[response] = prequential_errors(net, x, y)
    event = nets["refresh"].events[0]
    regrown = nets["regrow"].events[0]
    assert event["sample"] == regrown["sample"] and event["depth"] == 0  # the same alarm
    assert event["nodes_removed"] == 0 and event["nodes_kept"] == regrown["nodes_removed"] + 1
    assert n_before <= event["onset"] < event["sample"]
    assert event["samples_dropped"] == regrown["samples_dropped"] >= n_before - 100
    tree = nets["refresh"].tree
    assert all(tree.sample_time[s] > event["onset"] for slots in tree.bins.values() for s in slots)
    after = slice(event["sample"], event["sample"] + 1000)  # measured: 0.051 against 0.117
    assert errors["refresh"][after].mean() * 2 < errors["regrow"][after].mean()
    assert errors["refresh"][-1000:].mean() <= errors["regrow"][-1000:].mean()


def test_a_refresh_restarts_every_node_on_its_carried_map_and_refits_it():
    """After a refresh each node's confidence is the prior's plus its region's samples
    since the change (P = inv(I / v + sum phi phi')), exactly; a node without samples since
    keeps its own refinement, its function moved exactly as its parent's did."""
    rng = np.random.default_rng(5)
    x = rng.uniform(LOW, HIGH, (6000, 5))
    # The seed's settings: no forgetting, a fixed prior (the fit's formula below).
    net = NestedNetwork(low=LOW, high=HIGH, n_outputs=3, seed=0, chop=False, regime="seed")
    for xi, yi in zip(x, smooth(x), strict=True):
        net.learn_one(xi, yi)
    tree = net.tree
    nodes = [0, *tree.subtree(0)]
    probe = {n: np.mean(tree.box(n), axis=0)[None] for n in nodes}

    def functions():  # each node's and its parent's prediction at the node's centre
        return {
            n: (
                tree.model.predict_many(n, probe[n]),
                tree.model.predict_many(tree.parent[n], probe[n]),
            )
            for n in nodes[1:]
        }

    before = functions()
    event = tree.refresh(tree.time - 30)
    assert event["nodes_removed"] == 0 and event["nodes_kept"] == len(nodes)
    assert event["samples_dropped"] == 6000 - 30
    after, kinds = functions(), set()
    for node in nodes:
        samples = tree._region_samples(node)[0]
        phi = np.hstack([tree.model._local(node, samples), np.ones((len(samples), 1))])
        expected = np.eye(6) / tree.model.prior_variance + phi.T @ phi
        np.testing.assert_allclose(
            np.linalg.inv(tree.model.covariance(node)), expected, rtol=1e-6, atol=1e-9
        )
        if node and not len(samples):
            (own_before, parent_before), (own_after, parent_after) = before[node], after[node]
            np.testing.assert_allclose(own_after - own_before, parent_after - parent_before,
                                       atol=1e-9)  # fmt: skip
        kinds.add(len(samples) > 0)
    assert kinds == {True, False}  # nodes with and without samples since the change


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


# -- the detector on correlated streams (issue 13) ---------------------------------------


def correlated_inputs(kind: str, count: int, rng) -> np.ndarray:
    """i.i.d. uniform; bursts of 40 around one uniform point (spread 0.05: the shape of
    the reach task's trials); or bursts whose centre wanders (covariate shift)."""
    if kind == "iid":
        return rng.uniform(LOW, HIGH, (count, 5))
    bursts = count // 40 + 1
    if kind == "bursts":
        centres = rng.uniform(LOW, HIGH, (bursts, 5))
    else:  # a reflected random walk of the burst centre, 0.13 per burst
        centres = np.empty((bursts, 5))
        point = rng.uniform(LOW, HIGH)
        for i, step in enumerate(0.13 * rng.normal(size=(bursts, 5))):
            point = point + step
            point = np.where(point > 1, 2 - point, point)
            point = np.where(point < -1, -2 - point, point)
            centres[i] = point
    points = np.repeat(centres, 40, axis=0)[:count]
    return np.clip(points + 0.05 * rng.normal(size=(count, 5)), LOW, HIGH)


@pytest.mark.parametrize("kind", ["iid", "bursts", "wander"])
def test_nested_stationary_correlated_streams_do_not_chop(kind):
    """50k samples of a fixed function: at most one chop and never the root, whether the
    inputs are i.i.d., bursty or wandering (before issue 13: 15-16 chops on bursts, 2-4
    at the root; root chops on wandering inputs)."""
    rng = np.random.default_rng(11)
    x = correlated_inputs(kind, 50_000, rng)
    y = smooth(x) + 0.01 * rng.normal(size=(len(x), 3))
    net = NestedNetwork(low=LOW, high=HIGH, n_outputs=3, seed=0)
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    assert len(net.events) <= 1
    assert all(event["depth"] > 0 for event in net.events)
    assert net.stats()["n_splits"] > 100  # it grew: the stream is not trivial


def one_output(x: np.ndarray) -> np.ndarray:
    """A smooth one-output function (its error is one squared residual, not three)."""
    return (np.sin(2 * x[:, 0]) * x[:, 1] + 0.5 * x[:, 2] ** 2 + 0.2 * x[:, 3])[:, None]


@pytest.mark.parametrize("seed", [2, 7, 12, 16])
def test_nested_one_output_stationary_stream_does_not_chop(seed):
    """The detector's nats are calibrated at three outputs; one output's log squared error
    is 2.3x as spread (``evidence_scale``). Unscaled, each of these i.i.d. streams (noise
    0.1, 50k samples) chopped the root by chance between samples 3,801 and 5,503: 4 of 20
    seeds, against 0 of 20 with three outputs."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(LOW, HIGH, (50_000, 5))
    y = one_output(x) + 0.1 * rng.normal(size=(len(x), 1))
    net = NestedNetwork(low=LOW, high=HIGH, n_outputs=1)
    for xi, yi in zip(x[:6000], y[:6000], strict=True):
        net.learn_one(xi, yi)
    assert net.events == []
    assert net.stats()["n_splits"] > 10  # the detector had nodes to watch


def test_nested_one_output_two_input_stream_does_not_chop():
    """Two inputs, one output: unscaled, all 20 such streams (noise 0.1, 50k samples)
    chopped, 107 root chops in all, this one first at sample 9,213."""
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, (50_000, 2))
    y = (np.sin(2 * x[:, 0]) * x[:, 1] + 0.5 * x[:, 1] ** 2)[:, None]
    y = y + 0.1 * rng.normal(size=(len(x), 1))
    net = NestedNetwork(low=-np.ones(2), high=np.ones(2), n_outputs=1)
    for xi, yi in zip(x[:12_000], y[:12_000], strict=True):
        net.learn_one(xi, yi)
    assert net.events == []
    assert net.stats()["max_depth_reached"] >= 4  # deep nodes, visited often: long runs


def test_nested_one_output_change_is_still_found():
    """The scaled detector still finds a real one-output change: a shift of 5 noise
    standard deviations after 10k samples chops the root within 1,000 samples (418-535
    over 6 seeds; 80-103 unscaled, the price of the calibrated false-alarm rate)."""
    rng = np.random.default_rng(0)
    x = rng.uniform(LOW, HIGH, (11_000, 5))
    y = one_output(x) + 0.1 * rng.normal(size=(len(x), 1))
    y[10_000:] += 0.5
    net = NestedNetwork(low=LOW, high=HIGH, n_outputs=1)
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    assert [event["depth"] for event in net.events] == [0]
    assert 10_000 < net.events[0]["sample"] <= 11_000


BUMP_CENTRE = np.full(5, 0.5)


def bump(x: np.ndarray) -> np.ndarray:
    """The local change: a Gaussian bump (height 1.5, width 0.35) on every output."""
    return (
        1.5
        * np.exp(-np.sum((x - BUMP_CENTRE) ** 2, axis=1) / (2 * 0.35**2))[:, None]
        * (np.ones(3))
    )


@pytest.mark.parametrize("regime", ["seed", "auto"])
def test_nested_local_change_chops_only_there_and_recovers(regime):
    """The bump is chopped only where it is and recovered faster than without chop. Far
    regions: untouched bit for bit with the seed's settings; with the default ("auto",
    which takes the coarse settings on this i.i.d. stream at sample 2,000) their only
    change is the shrinkage lambda chosen over the whole input box, so far predictions
    differ slightly and are as accurate (0.002865 vs 0.002863 with and without chop)."""
    n_before, n_after, window = 20_000, 20_000, 1000
    rng = np.random.default_rng(0)
    x = rng.uniform(LOW, HIGH, (n_before + n_after, 5))
    y = smooth(x) + 0.01 * rng.normal(size=(len(x), 3))
    y[n_before:] += bump(x[n_before:])
    near = np.clip(BUMP_CENTRE + rng.uniform(-0.3, 0.3, (300, 5)), LOW, HIGH)
    far = rng.uniform(-1, -0.2, (300, 5))  # >= 1.5 from the bump's centre

    def near_mse(net):
        prediction = np.array([net.predict_one(p) for p in near])
        return np.mean(np.sum((prediction - smooth(near) - bump(near)) ** 2, 1))

    # The yardstick: a network that only ever saw the new function (20k samples).
    fresh = NestedNetwork(low=LOW, high=HIGH, n_outputs=3, seed=0, regime=regime)
    for xi in rng.uniform(LOW, HIGH, (n_before, 5)):
        fresh.learn_one(xi, smooth(xi[None])[0] + bump(xi[None])[0])
    target = 2 * near_mse(fresh)
    nets = {
        chop: NestedNetwork(low=LOW, high=HIGH, n_outputs=3, seed=0, chop=chop, regime=regime)
        for chop in (True, False)
    }
    chopped_boxes = []
    tree = nets[True].tree
    original_chop = tree.chop

    def recording_chop(node, onset):
        chopped_boxes.append(tree.box(node))
        return original_chop(node, onset)

    tree.chop = recording_chop
    recovered = {}
    for start in range(0, n_before + n_after, window):
        for chop, net in nets.items():
            for xi, yi in zip(x[start : start + window], y[start : start + window], strict=True):
                net.learn_one(xi, yi)
            if start >= n_before and chop not in recovered and near_mse(net) <= target:
                recovered[chop] = start + window - n_before
    assert chopped_boxes and all(event["sample"] > n_before for event in nets[True].events)
    for low, high in chopped_boxes:  # where the bump is above a tenth of its height
        distance = np.linalg.norm(np.maximum(0, np.maximum(low - BUMP_CENTRE, BUMP_CENTRE - high)))
        assert distance <= 0.75
    far_predictions = [np.array([net.predict_one(p) for p in far]) for net in nets.values()]
    if regime == "seed":
        assert np.array_equal(*far_predictions)  # far regions untouched, bit for bit
    else:
        assert nets[True].regime_in_use == "coarse"
        far_mse = [np.mean(np.sum((p - smooth(far)) ** 2, 1)) for p in far_predictions]
        assert far_mse[0] <= 1.01 * far_mse[1]
    assert True in recovered
    assert recovered[True] < recovered.get(False, np.inf)


def test_nested_chop_event_onset_and_dropped_samples():
    """An automatic chop's ``onset`` is the estimated change point, and ``samples_dropped``
    counts exactly the chopped region's stored samples learned at or before it."""
    rng = np.random.default_rng(12)
    low, high = -np.ones(2), np.ones(2)
    x = rng.uniform(low, high, (4000, 2))
    y = np.sin(3 * x[:, :1]) * x[:, 1:]
    y[2000:] = 1.0 - y[2000:]
    net = NestedNetwork(low=low, high=high, n_outputs=1, seed=0)
    for xi, yi in zip(x[:2000], y[:2000], strict=True):
        net.learn_one(xi, yi)
    assert net.events == []  # no chop before the change (nothing for the loop below to skip)
    checked = 0
    for xi, yi in zip(x[2000:], y[2000:], strict=True):
        before = pickle.loads(pickle.dumps(net))  # the tree as the chop found it
        net.learn_one(xi, yi)
        if len(net.events) > len(before.events):
            event = net.events[-1]
            # (The onset estimate can be early: 536 here for the change at 2000.)
            assert event["sample"] == net.tree.time and 0 <= event["onset"] < event["sample"]
            tree = before.tree
            node = tree.path(tree.bin_key(xi.tolist()))[event["depth"]]
            region = [*tree.subtree(node), node]
            times = [
                tree.sample_time[s]
                for n in region
                for group in tree.groups[n].values()
                for b in group
                for s in tree.bins[b]
            ]
            assert event["samples_dropped"] == sum(t <= event["onset"] for t in times)
            checked += 1
    assert checked >= 1
