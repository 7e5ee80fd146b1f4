"""Property tests of the nested network's tree: geometry, bins, lookup, RLS, chop, save/load.

Run on their own with ``pytest tests/learners -k tree``. The invariant checker below is
independent of the tree's fast paths: it recomputes boxes from the cell edges and finds
nodes by brute-force scans over all nodes.
"""

from __future__ import annotations

import copy
import itertools
import pickle

import numpy as np
import pytest
from hypothesis import currently_in_test_context, event, given, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

from learners.change_detection import ALARMED, LATEST, ONSET, RAISED, RUN_LAST
from learners.nested import NestedFeedForward, NestedNetwork
from tests.conftest import examples

# -- brute-force views of the tree, with their own geometry ------------------------------
#
# Nothing here calls the tree's geometry (box, prefix_cells, edges, bin_key): boxes come
# from the input box, the documented edge formula ``low + (high - low) * c / 2^D`` (the
# last edge is ``high``) and each node's index path, decoded from its interleaved prefix
# (the depth-1 index in the most significant n bits, bit k of an index = upper half of
# dimension k).


def index_path(code: int, depth: int, n_inputs: int) -> list[int]:
    mask = (1 << n_inputs) - 1
    return [(code >> (n_inputs * (depth - 1 - j))) & mask for j in range(depth)]


def own_box(tree, path) -> tuple[np.ndarray, np.ndarray]:
    """The box of an index path: halve the input box along every dimension per index."""
    cells = 1 << tree.max_depth
    start, size = np.zeros(tree.n_inputs, dtype=np.int64), cells
    for index in path:
        size //= 2
        start += size * np.array([(index >> k) & 1 for k in range(tree.n_inputs)])

    def edge(c):
        return np.where(c == cells, tree.high, tree.low + (tree.high - tree.low) * (c / cells))

    return edge(start), edge(start + size)


def node_boxes(tree) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    return {
        node: own_box(tree, index_path(tree.prefix[node], tree.depth[node], tree.n_inputs))
        for node in tree.live_nodes()
    }


def contains(low, high, x, top) -> bool:
    """Half-open box [low, high), closed where the box touches the top of the input box."""
    inside_upper = (x < high) | ((x == high) & (high == top))
    return bool(np.all(x >= low) and np.all(inside_upper))


def brute_force_deepest(tree, x) -> int:
    """The deepest live node whose box contains ``x``, by scanning every node."""
    boxes = node_boxes(tree)
    found = [n for n, (low, high) in boxes.items() if contains(low, high, x, tree.high)]
    return max(found, key=lambda n: tree.depth[n])


def bin_cell(tree, bin_key) -> tuple[np.ndarray, np.ndarray]:
    return own_box(tree, index_path(bin_key, tree.max_depth, tree.n_inputs))


def own_threshold(net, outputs) -> float:
    """The split level from every output learned so far (``NestedTree`` docstring: the
    relative level x the total output variance; floored for constant outputs)."""
    if net.split_threshold is not None:
        return net.split_threshold
    outputs = np.array(outputs)
    variance = np.var(outputs, axis=0).sum()
    mean_square = np.mean(np.sum(outputs**2, axis=1))
    return net.split_threshold_relative * max(variance, 1e-9 * mean_square, 1e-300)


def check_invariants(net) -> None:
    """Every structural invariant of the tree (see the issue's list)."""
    tree = net.tree
    n, depth = tree.n_inputs, tree.max_depth
    live = tree.live_nodes()
    boxes = node_boxes(tree)
    assert tree.depth[0] == 0 and tree.parent[0] == -1 and 0 in live
    for node in live:
        assert tree.node_of_key[tree.key(node)] == node
        assert 0 <= tree.depth[node] <= depth
        for child in tree.children[node]:
            assert child in live and tree.parent[child] == node
    for node in live:
        if node == 0:
            continue
        parent = tree.parent[node]
        assert parent in live and node in tree.children[parent]
        assert tree.depth[node] == tree.depth[parent] + 1 <= depth
        index = tree.prefix[node] & (tree.n_children - 1)
        assert tree.prefix[node] >> n == tree.prefix[parent]
        # The child's box is exactly the parent's index-th half-product, and the tree
        # agrees with the brute-force box (so its predictions use the right coordinates).
        low, high = boxes[parent]
        middle = own_box(tree, [*index_path(tree.prefix[parent], tree.depth[parent], n), 0])[1]
        np.testing.assert_allclose(middle, 0.5 * (low + high), rtol=1e-12, atol=1e-12)
        upper = np.array([(index >> k) & 1 for k in range(n)], dtype=bool)
        assert np.array_equal(boxes[node][0], np.where(upper, middle, low))
        assert np.array_equal(boxes[node][1], np.where(upper, high, middle))
    for node in live:
        assert all(np.array_equal(a, b) for a, b in zip(tree.box(node), boxes[node], strict=True))
    # Samples: each live one in exactly one bin whose cell contains its (clipped) input.
    live_slots = [s for s, b in enumerate(tree.slot_bin) if b is not None]
    binned = [s for slots in tree.bins.values() for s in slots]
    assert sorted(binned) == live_slots
    assert tree.n_live == len(live_slots) <= tree.max_samples
    assert len(tree.bins) <= tree.n_live
    group_members = [b for node in live for g in tree.groups[node].values() for b in g]
    assert sorted(group_members) == sorted(tree.bins)
    for bin_key, slots in tree.bins.items():
        assert slots, "empty bin"
        times = tree.sample_time[slots]
        assert np.all(np.diff(times) > 0)
        cell_low, cell_high = bin_cell(tree, bin_key)
        for slot in slots:
            assert tree.slot_bin[slot] == bin_key
            x = tree.sample_x[slot]
            assert np.all((x >= tree.low) & (x <= tree.high))
            assert contains(cell_low, cell_high, x, tree.high)
        # Linked to exactly one node: the deepest existing node containing the bin.
        node = tree.bin_node[bin_key]
        containing = [m for m in live if bin_key >> (n * (depth - tree.depth[m])) == tree.prefix[m]]
        assert node == max(containing, key=lambda m: tree.depth[m])
        assert bin_key in tree.groups[node][tree.child_index(node, bin_key)]
    # Each subspace's count of stored samples: its bins' samples (zero once it has split).
    for node in live:
        stored = [0] * tree.n_children
        for bin_key in (b for group in tree.groups[node].values() for b in group):
            if tree.depth[node] < depth:
                index = index_path(bin_key, depth, n)[tree.depth[node]]
            else:
                index = 0
            stored[index] += len(tree.bins[bin_key])
        assert [tree._group_size(node, i) for i in range(tree.n_children)] == stored
    stats = net.stats()
    assert stats["n_nodes"] == len(live) and stats["n_samples"] == tree.n_live
    assert stats["n_bins"] == len(tree.bins)
    if not currently_in_test_context():  # called from a plain test
        return
    # Coverage report (pytest --hypothesis-show-statistics): what the examples exercised.
    event(f"nodes: {'1' if len(live) == 1 else '2-9' if len(live) < 10 else '10+'}")
    event(f"depth reached: {max(tree.depth[m] for m in live)}")
    event(f"automatic or manual chops: {min(len(net.events), 5)}")
    event(f"sample cap reached: {tree.time > tree.max_samples}")


def check_refresh(net, chop, stored, xc, subtree_size) -> None:
    """A refresh (``NestedTree.refresh``): no node removed, every sample up to the event's
    onset dropped and no other, every detector fresh, every node's confidence restarted
    and refitted on its region's samples since (the exact formula: seed settings only)."""
    tree, time, onset = net.tree, net.tree.time, chop["onset"]
    assert chop["depth"] == 0 and chop["nodes_removed"] == 0
    assert len(tree.subtree(0)) == subtree_size == chop["nodes_kept"] - 1
    stored = dict(stored)
    stored[time] = xc
    stored = {t: v for t, v in stored.items() if t > time - tree.max_samples}
    assert chop["samples_dropped"] == sum(t <= onset for t in stored)
    now = {int(tree.sample_time[s]) for b in tree.bins.values() for s in b}
    assert now == {t for t in stored if t > onset}
    for node in [0, *tree.subtree(0)]:
        fresh = copy.deepcopy(tree.detectors)
        fresh.reset(node, time)
        for name in ("state", "reference", "seen"):
            assert np.array_equal(getattr(tree.detectors, name)[node], getattr(fresh, name)[node])
        if net.forgetting == 1.0:
            samples = tree._region_samples(node)[0]
            phi = np.hstack([tree.model._local(node, samples), np.ones((len(samples), 1))])
            expected = np.eye(tree.n_inputs + 1) / tree.model.prior_variance + phi.T @ phi
            np.testing.assert_allclose(
                np.linalg.inv(tree.model.covariance(node)), expected, rtol=1e-6, atol=1e-9
            )
    if currently_in_test_context():
        event("automatic refresh of the whole tree")


def learn_checking_automatic_chops(net, x, y) -> None:
    """Learn one sample; when it set off a chop, check what was cut and kept: the chop
    event's node is on the sample's path at the event's depth, it has no subtree left,
    ``samples_dropped`` counts exactly its region's samples up to the event's ``onset``
    (those and no others are gone), its detector is fresh and it was refitted on the kept
    samples from its map at the chop."""
    tree, n_events = net.tree, len(net.events)
    # The stored samples before: array copies, read into a dict only after a chop (a dict
    # of every sample on every call made the tests using this quadratic in their length).
    times, inputs, live = tree.sample_time.copy(), tree.sample_x.copy(), list(tree.slot_bin)
    xc = np.clip(x, tree.low, tree.high)
    path = tree.path(tree.bin_key(xc.tolist()))
    maps = {m: (tree.model.weights(m).copy(), tree.model.covariance(m).copy()) for m in path}
    subtree_sizes = {m: len(tree.subtree(m)) for m in path}
    net.learn_one(x, y)
    if len(net.events) == n_events:
        return
    (chop,) = net.events[n_events:]
    stored = {int(times[s]): inputs[s] for s, key in enumerate(live) if key is not None}
    time, onset = tree.time, chop["onset"]
    assert chop["sample"] == time and 0 <= onset < time
    node = path[chop["depth"]]
    if "nodes_kept" in chop:  # a change of the whole map: the tree kept, refreshed
        check_refresh(net, chop, stored, xc, subtree_sizes[0])
        return
    assert tree.depth[node] == chop["depth"] and tree.subtree(node) == []
    assert chop["nodes_removed"] == subtree_sizes[node]
    stored[time] = xc
    stored = {t: v for t, v in stored.items() if t > time - tree.max_samples}
    box = own_box(tree, index_path(tree.prefix[node], tree.depth[node], tree.n_inputs))
    region = {t for t, v in stored.items() if contains(*box, v, tree.high)}
    assert chop["samples_dropped"] == sum(t <= onset for t in region)
    now = {int(tree.sample_time[s]) for b in tree.bins.values() for s in b}
    assert now == set(stored) - {t for t in region if t <= onset}
    fresh = copy.deepcopy(tree.detectors)
    fresh.reset(node, time)
    for name in ("state", "reference", "seen"):
        assert np.array_equal(getattr(tree.detectors, name)[node], getattr(fresh, name)[node])
    # The map at the chop: the one before this sample plus its RLS step.
    weights, covariance = maps[node]
    lam = net.forgetting
    phi = np.append((xc - 0.5 * (box[0] + box[1])) / (0.5 * (box[1] - box[0])), 1.0)
    precision = lam * np.linalg.inv(covariance) + np.outer(phi, phi)
    at_chop = weights + np.outer(y - weights @ phi, np.linalg.solve(precision, phi))
    kept = sorted(t for t in region if t > onset)
    slots = {int(tree.sample_time[s]): s for b in tree.bins.values() for s in b}
    inputs = np.array([tree.sample_x[slots[t]] for t in kept]).reshape(-1, tree.n_inputs)
    outputs = np.array([tree.sample_y[slots[t]] for t in kept]).reshape(-1, tree.n_outputs)
    features = np.hstack(
        [(inputs - 0.5 * (box[0] + box[1])) / (0.5 * (box[1] - box[0])), np.ones((len(kept), 1))]
    )
    ages = lam ** np.arange(len(kept) - 1, -1, -1)
    weighted = features * ages[:, None]
    m = tree.n_inputs + 1
    prec = lam ** len(kept) * np.eye(m) / net.prior_variance + weighted.T @ features
    expected = at_chop + np.linalg.solve(prec, weighted.T @ (outputs - features @ at_chop.T)).T
    np.testing.assert_allclose(
        tree.model.weights(node), expected, rtol=1e-7, atol=1e-7 * (1 + np.abs(expected).max())
    )
    if currently_in_test_context():
        event(f"automatic chop at depth {chop['depth']}")


# -- strategies -------------------------------------------------------------------------


@st.composite
def configurations(draw):
    """A small network (few dims, shallow) whose box has an arbitrary scale and offset."""
    n_inputs = draw(st.integers(1, 3))
    offset = draw(st.floats(-1e3, 1e3))
    widths = draw(st.lists(st.floats(1e-3, 1e3), min_size=n_inputs, max_size=n_inputs))
    low = offset + np.zeros(n_inputs)
    hyperparameters = dict(
        max_depth=draw(st.integers(1, 5)),
        min_samples_split=draw(st.integers(1, 4)),
        split_threshold_relative=draw(st.sampled_from([1e-6, 1e-3, 0.1])),
        max_samples=draw(st.integers(3, 200)),
        detector_warmup=draw(st.integers(3, 10)),
        detector_threshold=draw(st.sampled_from([3.0, 50.0])),
    )
    return low, low + np.array(widths), draw(st.integers(1, 3)), hyperparameters


def sample_inputs(rng, tree, count) -> np.ndarray:
    """Points in and around the box, a third of them on cell edges or just below them."""
    span = tree.high - tree.low
    x = rng.uniform(tree.low - 0.2 * span, tree.high + 0.2 * span, (count, tree.n_inputs))
    on_edge = rng.random(count) < 0.33
    cells = rng.integers(0, (1 << tree.max_depth) + 1, (count, tree.n_inputs))
    fraction = cells / (1 << tree.max_depth)
    edges = np.where(cells == 1 << tree.max_depth, tree.high, tree.low + span * fraction)
    # On an edge, or one ulp below it: where a float floor lands in the wrong cell.
    below = np.nextafter(edges, -np.inf)
    x[on_edge] = np.where(rng.random(edges.shape) < 0.5, edges, below)[on_edge]
    return x


def stream(rng, tree, n_outputs, count) -> tuple[np.ndarray, np.ndarray]:
    """Inputs in and around the box; the second half zooms in on one point (the radius
    halving down to a bin), so that subtrees grow to the maximum depth."""
    x = sample_inputs(rng, tree, count)
    zoom = count // 2
    centre = rng.uniform(tree.low, tree.high)
    levels = np.linspace(1, tree.max_depth + 1, zoom)[:, None]
    radius = (tree.high - tree.low) * 2.0**-levels
    x[count - zoom :] = centre + radius * rng.uniform(-1, 1, (zoom, tree.n_inputs))
    unit = (x - tree.low) / (tree.high - tree.low)
    frequency = rng.choice([3.0, 12.0])  # 12: curved enough to split deep down
    y = np.sin(frequency * unit @ rng.normal(size=(tree.n_inputs, n_outputs)))
    y *= rng.uniform(0.1, 10)
    return x, y


def make(config, **extra) -> NestedNetwork:
    low, high, n_outputs, hyperparameters = config
    return NestedNetwork(low=low, high=high, n_outputs=n_outputs, **{**hyperparameters, **extra})


def tree_fingerprint(net) -> tuple:
    tree = net.tree
    nodes = tuple(sorted((tree.key(n), tree.model.state[n].tobytes()) for n in tree.live_nodes()))
    bins = tuple(
        sorted((b, tuple(tree.sample_time[s] for s in slots)) for b, slots in tree.bins.items())
    )
    return nodes, bins, tuple(tuple(sorted(event.items())) for event in net.events)


# -- properties -------------------------------------------------------------------------


@settings(max_examples=examples(60), deadline=None)
@given(configurations(), st.integers(0, 2**32 - 1), st.integers(20, 300))
def test_tree_invariants_after_a_stream(config, seed, count):
    net = make(config)
    rng = np.random.default_rng(seed)
    x, y = stream(rng, net.tree, config[2], count)
    for xi, yi in zip(x, y, strict=True):
        learn_checking_automatic_chops(net, xi, yi)
    check_invariants(net)
    assert net.tree.threshold() == pytest.approx(own_threshold(net, y), rel=1e-9)
    assert net.stats()["n_clipped"] == np.sum(np.any((x < net.tree.low) | (x > net.tree.high), 1))


@settings(max_examples=examples(30), deadline=None)
@given(configurations(), st.integers(0, 2**32 - 1))
def test_tree_lookup_equals_brute_force_and_predictions_are_finite(config, seed):
    net = make(config, chop=False)
    rng = np.random.default_rng(seed)
    x, y = stream(rng, net.tree, config[2], 200)
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    tree = net.tree
    probes = np.clip(sample_inputs(rng, tree, 60), tree.low, tree.high)
    corners = np.where(rng.random((8, tree.n_inputs)) < 0.5, tree.low, tree.high)
    for point in np.vstack([probes, corners]):
        path = tree.path(tree.bin_key(point.tolist()))
        # The root-to-leaf chain of nodes whose (own) boxes contain the point.
        boxes = node_boxes(tree)
        assert path[0] == 0
        assert [tree.depth[m] for m in path] == list(range(len(path)))
        assert all(tree.parent[b] == a for a, b in itertools.pairwise(path))
        containing = {m for m, box in boxes.items() if contains(*box, point, tree.high)}
        assert set(path) == containing
        assert path[-1] == brute_force_deepest(tree, point)
        prediction = net.predict_one(point)
        assert prediction.shape == (config[2],) and np.all(np.isfinite(prediction))


@settings(max_examples=examples(25), deadline=None)
@given(
    st.integers(1, 4),
    st.integers(1, 3),
    st.integers(1, 60),
    st.integers(0, 2**32 - 1),
    st.sampled_from([0.01, 100.0, 1e4]),
)
def test_tree_single_node_equals_batch_ridge(n_inputs, n_outputs, count, seed, prior_variance):
    """Differential: RLS at the root (no splits) equals batch least squares with the prior."""
    rng = np.random.default_rng(seed)
    low = rng.uniform(-10, 10, n_inputs)
    high = low + rng.uniform(0.1, 10, n_inputs)
    net = NestedNetwork(
        low=low,
        high=high,
        n_outputs=n_outputs,
        split_threshold=1e300,
        chop=False,
        prior_variance=prior_variance,
        forgetting=1.0,  # plain ridge; forgetting has its own closed-form tests
    )
    x = rng.uniform(low, high, (count, n_inputs))
    y = x @ rng.normal(size=(n_inputs, n_outputs)) + rng.normal(size=(count, n_outputs))
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    assert net.stats()["n_nodes"] == 1
    phi = np.hstack([(x - 0.5 * (low + high)) / (0.5 * (high - low)), np.ones((count, 1))])
    weights = np.linalg.solve(phi.T @ phi + np.eye(n_inputs + 1) / prior_variance, phi.T @ y).T
    np.testing.assert_allclose(net.tree.model.weights(0), weights, rtol=1e-6, atol=1e-6)
    probe = rng.uniform(low, high, n_inputs)
    expected = weights @ np.append((probe - 0.5 * (low + high)) / (0.5 * (high - low)), 1.0)
    np.testing.assert_allclose(net.predict_one(probe), expected, rtol=1e-6, atol=1e-6)


@settings(max_examples=examples(15), deadline=None)
@given(config=configurations(), seed=st.integers(0, 2**32 - 1), feed_forward=st.booleans())
def test_tree_save_load_round_trips_and_same_seed_same_tree(
    config, seed, feed_forward, tmp_path_factory
):
    cls = NestedFeedForward if feed_forward else NestedNetwork
    low, high, n_outputs, hyperparameters = config
    if feed_forward:
        hyperparameters = {**hyperparameters, "ff_maxiter": 5, "ff_retrain_every": 10}
    nets = [cls(low=low, high=high, n_outputs=n_outputs, seed=3, **hyperparameters) for _ in "ab"]
    rng = np.random.default_rng(seed)
    x, y = stream(rng, nets[0].tree, n_outputs, 120)
    for net in nets:
        for xi, yi in zip(x[:80], y[:80], strict=True):
            net.learn_one(xi, yi)
    assert tree_fingerprint(nets[0]) == tree_fingerprint(nets[1])
    path = tmp_path_factory.mktemp("save") / "net.pkl"
    nets[0].save(path)
    loaded = cls.load(path)
    probes = sample_inputs(rng, nets[0].tree, 30)
    for point in probes:
        assert np.array_equal(loaded.predict_one(point), nets[0].predict_one(point))
    # Identical after further learning too: the loaded copy is the same learner.
    for net in (nets[0], loaded):
        for xi, yi in zip(x[80:], y[80:], strict=True):
            net.learn_one(xi, yi)
    assert tree_fingerprint(loaded) == tree_fingerprint(nets[0])
    assert pickle.dumps(loaded.stats()) == pickle.dumps(nets[0].stats())


def check_chop(net, point, depth, onset) -> None:
    """Chop by hand and check: subtree gone, no pre-onset sample of the region left, the
    rest of the tree (nodes, their parameters, bins outside the region) unchanged."""
    tree = net.tree
    path = tree.path(tree.bin_key(np.clip(point, tree.low, tree.high).tolist()))
    node = path[min(depth, len(path) - 1)]
    removed_keys = {tree.key(m) for m in tree.subtree(node)}
    prefix, node_depth = tree.prefix[node], tree.depth[node]

    def in_region(bin_key):
        return bin_key >> (tree.n_inputs * (tree.max_depth - node_depth)) == prefix

    outside_nodes = {
        tree.key(m): tree.model.state[m].copy()
        for m in tree.live_nodes()
        if tree.key(m) not in removed_keys and m != node
    }
    outside_bins = {b: list(s) for b, s in tree.bins.items() if not in_region(b)}
    region_before = sum(len(s) for b, s in tree.bins.items() if in_region(b))
    chops_before = net.stats()["n_chops"]
    event = net.chop(point, depth=depth, onset=onset)
    assert net.stats()["n_chops"] == chops_before + 1  # every chop counted, once
    assert set(event) == {"sample", "onset", "depth", "nodes_removed", "samples_dropped"}
    assert event["onset"] == onset
    assert event["nodes_removed"] == len(removed_keys) and event["depth"] == node_depth
    assert not removed_keys & set(tree.node_of_key)
    assert tree.children[node] == {}
    region_after = [s for b, slots in tree.bins.items() if in_region(b) for s in slots]
    assert all(tree.sample_time[s] > onset for s in region_after)
    assert region_before - len(region_after) == event["samples_dropped"]
    assert {b: list(s) for b, s in tree.bins.items() if not in_region(b)} == outside_bins
    remaining = {tree.key(m): tree.model.state[m] for m in tree.live_nodes() if m != node}
    assert remaining.keys() == outside_nodes.keys()
    for key, row in outside_nodes.items():
        assert np.array_equal(remaining[key], row)


@settings(max_examples=examples(25), deadline=None)
@given(configurations(), st.integers(0, 2**32 - 1), st.integers(0, 4), st.floats(0, 1))
def test_tree_chop_removes_subtree_and_old_samples_only(config, seed, depth, onset_fraction):
    net = make(config, chop=False)
    rng = np.random.default_rng(seed)
    x, y = stream(rng, net.tree, config[2], 150)
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    check_chop(net, x[rng.integers(len(x))], depth, int(onset_fraction * net.tree.time))
    check_invariants(net)


# -- the tree's life, stateful ----------------------------------------------------------


class NestedNetworkLife(RuleBasedStateMachine):
    """Interleave learn (with occasional function changes), predict, chop and save/load,
    checking every invariant after every step."""

    @initialize(config=configurations(), seed=st.integers(0, 2**32 - 1))
    def start(self, config, seed):
        self.config = config
        self.net = make(config)
        self.rng = np.random.default_rng(seed)
        self.coefficients = self.rng.normal(size=(len(config[0]), config[2]))

    @rule(count=st.integers(1, 40), change=st.booleans())
    def learn(self, count, change):
        if change:
            self.coefficients = 5 * self.rng.normal(size=self.coefficients.shape)
        tree = self.net.tree
        x = sample_inputs(self.rng, tree, count)
        y = np.sin(3 * ((x - tree.low) / (tree.high - tree.low)) @ self.coefficients)
        for xi, yi in zip(x, y, strict=True):
            learn_checking_automatic_chops(self.net, xi, yi)

    @rule()
    def predict(self):
        tree = self.net.tree
        point = np.clip(sample_inputs(self.rng, tree, 1)[0], tree.low, tree.high)
        node = brute_force_deepest(tree, point)
        prediction = self.net.predict_one(point)
        assert np.all(np.isfinite(prediction))
        # The deepest node's map (to rounding: the compiled core sums in its own order).
        expected = tree.model.predict(node, point)
        np.testing.assert_allclose(prediction, expected, rtol=1e-12, atol=1e-12)

    @precondition(lambda self: self.net.tree.time > 0)
    @rule(depth=st.integers(0, 4), onset_fraction=st.floats(0, 1))
    def chop(self, depth, onset_fraction):
        point = sample_inputs(self.rng, self.net.tree, 1)[0]
        check_chop(self.net, point, depth, int(onset_fraction * self.net.tree.time))

    @rule()
    def save_and_load(self):
        loaded = pickle.loads(pickle.dumps(self.net))
        probes = sample_inputs(self.rng, self.net.tree, 5)
        for point in probes:
            assert np.array_equal(loaded.predict_one(point), self.net.predict_one(point))
        self.net = loaded

    @invariant()
    def tree_is_consistent(self):
        if hasattr(self, "net"):
            check_invariants(self.net)


TestTreeLife = NestedNetworkLife.TestCase
TestTreeLife.settings = settings(max_examples=examples(60), stateful_step_count=25, deadline=None)


@settings(max_examples=examples(6), deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 2.0]), st.sampled_from([1.0, 0.99]))
def test_automatic_chops_cut_keep_and_restart_as_documented(seed, offset, forgetting):
    """An abrupt change after a stationary phase, in bursts like reach trials: every
    automatic chop is checked (``learn_checking_automatic_chops``)."""
    rng = np.random.default_rng(seed)
    net = NestedNetwork(
        low=np.zeros(2), high=np.ones(2), n_outputs=2, max_depth=4, forgetting=forgetting
    )
    coefficients = rng.normal(size=(2, 2))
    for burst in range(160):
        centre = rng.uniform(0, 1, 2)
        x = np.clip(centre + 0.05 * rng.normal(size=(10, 2)), 0, 1)
        y = np.sin(3 * x @ coefficients) + 0.01 * rng.normal(size=(10, 2))
        if burst >= 80:  # the change: outputs negated and shifted
            y = offset - 2 * y
        for xi, yi in zip(x, y, strict=True):
            learn_checking_automatic_chops(net, xi, yi)
    event(f"automatic chops: {min(len(net.events), 5)}")
    assert net.events and all(e["sample"] > 800 for e in net.events)
    check_invariants(net)


@settings(max_examples=examples(5), deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["numpy", "compiled"]))
def test_a_root_alarm_chops_the_root(seed, core):
    """A jump of the function where the root is the only (so the local) map: the root's
    own detector must raise the alarm, and the chop is checked like every other."""
    rng = np.random.default_rng(seed)
    net = NestedNetwork(
        low=np.zeros(2), high=np.ones(2), n_outputs=1, split_threshold=1e300, core=core
    )
    coefficients = rng.normal(size=(2, 1))
    for sample in range(2000):
        x = rng.uniform(0, 1, 2)
        y = x @ coefficients + 0.01 * rng.normal(size=1)
        learn_checking_automatic_chops(net, x, y + 5 if sample >= 1000 else y)
    assert net.stats()["n_nodes"] == 1
    assert [e["depth"] for e in net.events][:1] == [0]
    assert all(e["sample"] > 1000 for e in net.events)
    # The onset estimate: the end of a run (<= 40 samples) at the change.
    assert abs(net.events[0]["onset"] - 1000) <= 40


def test_chopped_node_ids_are_reused():
    """Chop and regrow (recurring drift) must not grow the node tables without bound."""
    rng = np.random.default_rng(6)
    net = NestedNetwork(low=np.zeros(2), high=np.ones(2), n_outputs=1, max_depth=4, chop=False)
    x = rng.uniform(0, 1, (600, 2))
    y = np.sin(12 * x @ rng.normal(size=(2, 1)))
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    peak = len(net.tree.depth)
    assert peak == net.stats()["n_nodes"] > 5
    net.chop(x[0], depth=0, onset=net.tree.time)
    for xi, yi in zip(x, -y, strict=True):
        net.learn_one(xi, yi)
    assert net.stats()["n_nodes"] > 5
    assert len(net.tree.depth) == max(peak, net.stats()["n_nodes"])
    check_invariants(net)


@pytest.mark.parametrize("core", ["compiled", "numpy"])
def test_a_crowded_bin_keeps_its_newest_samples_in_order_through_evictions_and_a_chop(core):
    """Inputs that repeat one point fill one bin past ``DEQUE_AT`` (its slots then in a
    deque): evictions still drop its oldest sample first, a chop its samples up to the
    onset, and the tree's invariants hold."""
    from learners.nested_tree import DEQUE_AT

    rng = np.random.default_rng(8)
    cap, count = 3 * DEQUE_AT, 5 * DEQUE_AT
    x = np.where(rng.uniform(size=(count, 1)) < 0.9, 0.3, rng.uniform(-1, 1, (count, 2)))
    y = np.sin(3 * x[:, :1]) + 0.01 * rng.normal(size=(count, 1))
    net = NestedNetwork(
        low=-np.ones(2), high=np.ones(2), n_outputs=1, max_samples=cap, chop=False, core=core
    )
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    tree = net.tree
    crowded = tree.bin_key([0.3, 0.3])
    times = [int(tree.sample_time[s]) for s in tree.bins[crowded]]
    stored = [t for t in range(count - cap + 1, count + 1) if x[t - 1, 0] == x[t - 1, 1] == 0.3]
    assert type(tree.bins[crowded]).__name__ == "deque" and times == stored
    check_invariants(net)
    onset = stored[len(stored) // 2]
    net.chop([0.3, 0.3], onset=onset)
    kept = [t for t in stored if t > onset]
    assert len(kept) >= DEQUE_AT and type(tree.bins[crowded]).__name__ == "deque"
    assert [int(tree.sample_time[s]) for s in tree.bins[crowded]] == kept
    check_invariants(net)
    for xi, yi in zip(x[:DEQUE_AT], y[:DEQUE_AT], strict=True):
        net.learn_one(xi, yi)
    check_invariants(net)


def test_the_top_edge_is_high_where_low_plus_width_rounds_below_it():
    low, high = np.array([-7e-17, 0.0]), np.array([1.0, 1.0])
    assert low[0] + (high[0] - low[0]) < high[0]  # the rounding the documented edge avoids
    net = NestedNetwork(low=low, high=high, n_outputs=1, max_depth=3)
    assert np.array_equal(net.tree.box(0)[1], high)
    net.learn_one(high, np.ones(1))
    check_invariants(net)


@pytest.mark.parametrize("max_depth", [1, 3, 5, 6])
def test_bin_key_puts_cell_edges_and_the_ulp_below_them_in_the_right_cell(max_depth):
    """Every edge ``low + width * c / 2^D`` (the documented formula; ``high`` for the last)
    starts cell c, the float just below it is in cell c - 1, on boxes where the float
    division lands a cell off (a 1-D bin key is the cell number)."""
    rng = np.random.default_rng(max_depth)
    cells = 1 << max_depth
    boxes = [(-0.7298069899551776, 20.59720637785234), (0.2739233746429086, 0.31548765663120026)]
    boxes += [(low, low + 10 ** rng.uniform(-3, 3)) for low in rng.uniform(-1e3, 1e3, 300)]
    for low, high in boxes:
        tree = NestedNetwork(low=[low], high=[high], n_outputs=1, max_depth=max_depth).tree
        for c in range(cells + 1):
            edge = high if c == cells else low + (high - low) * (c / cells)
            assert tree.bin_key([edge]) == min(c, cells - 1), (low, high, c)
            below = np.nextafter(edge, -np.inf)
            if c > 0:
                assert tree.bin_key([below]) == c - 1, (low, high, c)


def common_path(paths) -> list[int]:
    """The longest index path every one of ``paths`` starts with."""
    common = []
    for indices in zip(*paths, strict=False):
        if len(set(indices)) > 1:
            break
        common.append(indices[0])
    return common


@pytest.mark.parametrize(
    "onsets, raises", [([10, 50, 30], [200, 120, 300]), ([10, 150, 30], [200, 120, 300])]
)
def test_a_quorum_chops_the_common_ancestor_back_to_the_first_raise(onsets, raises):
    """``chop_confirmed`` on alarms set by hand: the node cut is the lowest common ancestor
    of all the alarmed nodes (from their own index paths), the onset the earliest raise
    but not before any onset estimate (``NestedTree.chop_confirmed``)."""
    rng = np.random.default_rng(8)
    net = NestedNetwork(low=np.zeros(2), high=np.ones(2), n_outputs=1, max_depth=5)
    x = np.vstack([rng.uniform(0, 1, (800, 2)), rng.uniform(0.3, 0.45, (800, 2))])
    for xi in x:
        net.learn_one(xi, np.sin(12 * xi[:1] * xi[1:]))
    tree = net.tree
    assert not net.events
    paths = {m: index_path(tree.prefix[m], tree.depth[m], 2) for m in tree.live_nodes()}
    # Three nodes, ascending ids, whose middle one moves the common ancestor up.
    triples = [
        t
        for t in itertools.combinations(sorted(paths), 3)
        if len(common_path([paths[t[0]], paths[t[2]]])) > len(common_path([paths[m] for m in t]))
        and len(common_path([paths[m] for m in t])) > 0
    ]
    assert triples
    triple = triples[0]
    common = common_path([paths[m] for m in triple])
    ancestor = next(m for m, path in paths.items() if path == common)
    state = tree.detectors.state
    for node, onset, raised in zip(triple, onsets, raises, strict=True):
        state[node, [ALARMED, RUN_LAST, ONSET, RAISED, LATEST]] = 1, tree.time, onset, raised, 4
    removed = len(tree.subtree(ancestor))
    event = tree.chop_confirmed()
    assert event["depth"] == tree.depth[ancestor] and event["nodes_removed"] == removed
    assert event["onset"] == max(max(onsets), min(raises))
    check_invariants(net)
