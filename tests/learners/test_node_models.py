"""The node approximators on their own, against formulas written from their docstrings.

The nested-network suites drive ``LinearNodes`` through the tree (and against the
reference network); the feed-forward nodes have no reference there. Here both are checked
directly: the feed-forward net is ``y = V [tanh(U [z; 1]); 1]`` in local coordinates
``z = (x - centre) / half_width`` (parameters laid out ``[U | V]``, row-major), a child
starts as its parent's function, training reaches a stationary point of the documented
loss (squared error plus the weight decay towards the start) and nodes come due for
retraining every ``retrain_every`` samples.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from learners.node_models import FeedForwardNodes, LinearNodes
from tests.conftest import examples

shapes = st.tuples(st.integers(1, 3), st.integers(1, 2), st.integers(1, 4))  # n, o, hidden


def _net(n_inputs, n_outputs, hidden, seed, **options) -> FeedForwardNodes:
    return FeedForwardNodes(
        n_inputs, n_outputs, hidden=hidden, rng=np.random.default_rng(seed), **options
    )


def _parameters(model: FeedForwardNodes, node: int) -> np.ndarray:
    """The node's parameter vector [U | V] (after its box: centre and half widths)."""
    return model.state[node, 2 * model.n_inputs :]


def _reference_output(theta, centre, half, x, n_inputs, n_outputs, hidden) -> np.ndarray:
    """y = V [tanh(U [z; 1]); 1], z = (x - centre) / half, for rows x."""
    u = theta[: hidden * (n_inputs + 1)].reshape(hidden, n_inputs + 1)
    v = theta[hidden * (n_inputs + 1) :].reshape(n_outputs, hidden + 1)
    z = (np.atleast_2d(x) - centre) / half
    h = np.tanh(np.hstack([z, np.ones((len(z), 1))]) @ u.T)
    return np.hstack([h, np.ones((len(h), 1))]) @ v.T


def _random_root(shape, seed, **options):
    """(model, rng, centre, half, n): a feed-forward root with a random box and net."""
    n, o, hidden = shape
    rng = np.random.default_rng(seed)
    model = _net(n, o, hidden, seed, **options)
    centre, half = _random_node(model, 0, -1, rng)
    return model, rng, centre, half, n


def _random_node(model, node, parent, rng):
    """A node with a random box and random parameters."""
    n = model.n_inputs
    centre, half = rng.uniform(-2, 2, n), rng.uniform(0.1, 3, n)
    model.ensure_capacity(node + 1)
    model.init_node(node, parent, centre, half)
    _parameters(model, node)[:] = rng.normal(0, 1, _parameters(model, node).size)
    return centre, half


@settings(max_examples=examples(30), deadline=None)
@given(shapes, st.integers(0, 2**32 - 1))
def test_feed_forward_prediction_is_the_documented_net(shape, seed):
    model, rng, centre, half, n = _random_root(shape, seed)
    x = centre + half * rng.uniform(-1.5, 1.5, (7, n))
    expected = _reference_output(_parameters(model, 0), centre, half, x, *shape)
    np.testing.assert_allclose(model.predict_many(0, x), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(model.predict(0, x[0]), expected[0], rtol=1e-12, atol=1e-12)


@settings(max_examples=examples(30), deadline=None)
@given(shapes, st.integers(0, 2**32 - 1))
def test_a_child_starts_as_its_parents_function_on_its_box(shape, seed):
    model, rng, centre, half, n = _random_root(shape, seed)
    # The child's box: one orthant of the parent's (an index-th half-product).
    signs = rng.choice([-1.0, 1.0], n)
    child_centre, child_half = centre + signs * half / 2, half / 2
    model.init_node(1, 0, child_centre, child_half)
    x = child_centre + child_half * rng.uniform(-1, 1, (9, n))
    np.testing.assert_allclose(
        model.predict_many(1, x), model.predict_many(0, x), rtol=1e-10, atol=1e-10
    )
    assert model.since_training[1] == 0


def test_the_root_starts_at_zero_output_with_hidden_weights_of_scale_one_over_sqrt_m():
    """Root: V = 0 (predicts 0), U ~ N(0, 1 / (n + 1)) from the generator: same seed, same U."""
    n, hidden = 3, 4000
    nets = [_net(n, 2, hidden, 7) for _ in "ab"]
    for net in nets:
        net.ensure_capacity(1)
        net.init_node(0, -1, np.zeros(n), np.ones(n))
    theta = _parameters(nets[0], 0)
    u, v = theta[: hidden * (n + 1)], theta[hidden * (n + 1) :]
    assert np.all(v == 0.0)
    assert np.array_equal(theta, _parameters(nets[1], 0))
    assert abs(np.std(u) - 1 / np.sqrt(n + 1)) < 0.02 and abs(np.mean(u)) < 0.02
    np.testing.assert_array_equal(nets[0].predict(0, np.full(n, 0.3)), [0.0, 0.0])


def _loss(model, node, theta, start, x, y, decay):
    """0.5 sum of squared errors + 0.5 decay |theta - start|^2 (the documented loss)."""
    row = model.state[node]
    n = model.n_inputs
    prediction = _reference_output(
        theta, row[:n], row[n : 2 * n], x, n, model.n_outputs, model.hidden
    )
    return 0.5 * np.sum((prediction - y) ** 2) + 0.5 * decay * np.sum((theta - start) ** 2)


@settings(max_examples=examples(15), deadline=None)
@given(shapes, st.integers(0, 2**32 - 1), st.sampled_from([0.0, 0.1, 1.0]))
def test_training_reaches_a_stationary_point_of_the_documented_loss(shape, seed, decay):
    model, rng, centre, half, n = _random_root(shape, seed, maxiter=3000, weight_decay=decay)
    x = centre + half * rng.uniform(-1, 1, (12, n))
    y = np.sin(x @ rng.normal(size=(n, model.n_outputs)))
    start = _parameters(model, 0).copy()
    model.since_training[0] = 3
    model.fit(0, x, y)
    theta = _parameters(model, 0).copy()
    assert model.since_training[0] == 0
    before = _loss(model, 0, start, start, x, y, decay)
    assert _loss(model, 0, theta, start, x, y, decay) < before
    gradient = np.empty(theta.size)
    for k in range(theta.size):
        step = np.zeros(theta.size)
        step[k] = 1e-6
        plus = _loss(model, 0, theta + step, start, x, y, decay)
        minus = _loss(model, 0, theta - step, start, x, y, decay)
        gradient[k] = (plus - minus) / 2e-6
    assert np.max(np.abs(gradient)) < 1e-3 * max(1.0, before)


def test_training_on_one_sample_moves_towards_it_and_on_none_keeps_the_net():
    model = _net(2, 1, 3, 0)
    rng = np.random.default_rng(1)
    _random_node(model, 0, -1, rng)
    x, y = np.array([[0.2, -0.4]]), np.array([[5.0]])
    start = _parameters(model, 0).copy()
    model.since_training[0] = 4
    model.fit(0, x[:0], y[:0])
    assert np.array_equal(_parameters(model, 0), start) and model.since_training[0] == 0
    before = abs(model.predict(0, x[0])[0] - 5.0)
    model.fit(0, x, y)
    assert abs(model.predict(0, x[0])[0] - 5.0) < 0.5 * before


def test_learn_path_returns_the_errors_before_learning_and_the_nodes_due():
    n, o, hidden, every = 2, 2, 3, 4
    rng = np.random.default_rng(3)
    model = _net(n, o, hidden, 3, retrain_every=every)
    for node in range(3):
        _random_node(model, node, -1, rng)
    model.since_training[:3] = [0, 2, 1]
    theta = model.state[:3].copy()
    x, y = rng.uniform(-1, 1, n), rng.normal(size=o)
    dues = []
    for _ in range(3):
        errors, due = model.learn_path([0, 1, 2], x, y)
        expected = [np.sum((model.predict(node, x) - y) ** 2) for node in range(3)]
        np.testing.assert_allclose(errors, expected, rtol=1e-12)
        dues.append(due)
    assert np.array_equal(model.state[:3], theta)  # learning only counts; fit trains
    assert dues == [[], [1], [1, 2]]  # node 1 reached 4 at the 2nd sample, node 2 at the 3rd
    assert model.since_training[:3].tolist() == [3, 5, 4]
    model.restart(1)
    assert model.since_training[1] == 0 and np.array_equal(model.state[1], theta[1])


def test_capacity_keeps_nodes_and_counts_and_node_bytes_count_the_row():
    model = _net(2, 3, 4, 0)
    model.ensure_capacity(1)
    model.init_node(0, -1, np.zeros(2), np.ones(2))
    model.since_training[0] = 6
    row = model.state[0].copy()
    model.ensure_capacity(50)
    assert len(model.state) >= 50 and len(model.since_training) == len(model.state)
    assert np.array_equal(model.state[0], row) and model.since_training[0] == 6
    parameters = 4 * (2 + 1) + 3 * (4 + 1)
    assert model.node_bytes == 8 * (2 * 2 + parameters) + 8
    linear = LinearNodes(2, 3)
    assert linear.node_bytes == 8 * (2 * 2 + 3 * 3 + 3 * 3)


def test_a_degenerate_box_side_gets_unit_scale():
    model = LinearNodes(2, 1)
    model.init_node(0, -1, np.array([1.0, 2.0]), np.array([0.0, 0.5]))
    model.state[0, model._weights] = [1.0, 1.0, 0.0]
    # z = ((3 - 1) / 1, (2.5 - 2) / 0.5) = (2, 1): y = 3.
    assert model.predict(0, np.array([3.0, 2.5]))[0] == 3.0


@pytest.mark.parametrize("variance", [0.5, 100.0])
def test_linear_restart_keeps_the_map_and_restores_the_prior_confidence(variance):
    model = LinearNodes(2, 1, prior_variance=variance)
    model.init_node(0, -1, np.zeros(2), np.ones(2))
    np.testing.assert_array_equal(model.weights(0), np.zeros((1, 3)))
    np.testing.assert_array_equal(model.covariance(0), variance * np.eye(3))
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = rng.uniform(-1, 1, 2)
        model.learn_path([0], x, np.array([x.sum() + 1.0]))
    weights = model.weights(0).copy()
    model.restart(0)
    np.testing.assert_array_equal(model.weights(0), weights)
    np.testing.assert_array_equal(model.covariance(0), variance * np.eye(3))


def test_node_model_defaults_are_the_nested_networks():
    """A node model built on its own learns like the learner's: the class defaults equal
    the nested network's documented defaults (the README table; ff_* for the feed-forward
    nodes), and the learner's feed-forward nodes use the class's weight decay, 1e-3."""
    import inspect

    from learners.nested import NestedFeedForward, NestedNetwork

    learner = inspect.signature(NestedNetwork).parameters
    nodes = FeedForwardNodes(2, 1, rng=np.random.default_rng(0))  # the defaults in use
    for name in ("hidden", "retrain_every", "maxiter"):
        assert getattr(nodes, name) == learner[f"ff_{name}"].default, name
    assert nodes.weight_decay == 1e-3
    linear = LinearNodes(2, 1)
    for name in ("prior_variance", "forgetting"):
        assert getattr(linear, name) == learner[name].default, name
    net = NestedFeedForward(low=-np.ones(2), high=np.ones(2), n_outputs=1, seed=0)
    assert net.tree.model.weight_decay == 1e-3 and net.tree.model.hidden == 5


@settings(max_examples=examples(50), deadline=None)
@given(n_inputs=st.integers(1, 4), n_outputs=st.integers(1, 3), seed=st.integers(0, 2**16))
def test_a_carried_change_is_the_parents_change_of_function_on_the_childs_box(
    n_inputs, n_outputs, seed
):
    """``LinearNodes.carry`` (the refresh after a global change): the child's function
    changes by exactly the parent's change of function, wherever in the child's box."""
    rng = np.random.default_rng(seed)
    nodes = LinearNodes(n_inputs, n_outputs)
    centre, half = rng.normal(size=n_inputs), rng.uniform(0.5, 2.0, n_inputs)
    nodes.init_node(0, -1, centre, half)
    nodes.state[0, nodes._weights] = rng.normal(size=n_outputs * (n_inputs + 1))
    child_half = half * rng.uniform(0.1, 0.5, n_inputs)
    child_centre = centre + (half - child_half) * rng.uniform(-1, 1, n_inputs)
    nodes.init_node(1, 0, child_centre, child_half)
    nodes.state[1, nodes._weights] += rng.normal(size=n_outputs * (n_inputs + 1))  # its own
    change = rng.normal(size=(n_outputs, n_inputs + 1))
    x = child_centre + child_half * rng.uniform(-1, 1, (20, n_inputs))
    before = nodes.predict_many(1, x)
    nodes.carry(1, 0, change)
    parent_change = np.hstack([(x - centre) / half, np.ones((len(x), 1))]) @ change.T
    np.testing.assert_allclose(nodes.predict_many(1, x) - before, parent_change, atol=1e-9)
