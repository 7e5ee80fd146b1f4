"""The compiled cores equal their numpy references: same trees, states and predictions.

Differential tests (``learners.nested_core`` against ``learners.nested_tree`` with
``LinearNodes``; ``learners.kohonen_core`` against ``KohonenNet``'s numpy update) on random
streams that exercise clipping, splits, chop-downs (a low alarm level and function
changes), evictions (a small sample cap) and forgetting. Tolerance 1e-12, relative to the
size of the state: the cores sum in another order than numpy's BLAS products. With
forgetting (< 1) the covariances grow in weakly excited directions and amplify those
rounding differences; measured up to 6e-12 on predictions, so 1e-10 there.
"""

from __future__ import annotations

import pickle

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from learners import jit
from learners.kohonen import KohonenNet
from learners.nested import COARSE, NestedNetwork
from learners.nested_core import CompiledTree
from learners.nested_tree import NestedTree
from learners.shrinkage import N_SCALARS as SHRINK_SCALARS

TOLERANCE = 1e-12
DETECTOR_TOLERANCE = 1e-9
TOLERANCE_FORGETTING = 1e-10


def close(a, b, tolerance=TOLERANCE, scale=None) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if scale is None:
        scale = max(1.0, float(np.max(np.abs(b), initial=0.0)))
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= tolerance * scale))


def assert_same_tree(compiled, reference, tolerance=TOLERANCE) -> None:
    a, b = compiled.tree, reference.tree
    assert type(a) is CompiledTree and type(b) is NestedTree
    assert compiled.events == reference.events
    assert sorted(a.node_of_key) == sorted(b.node_of_key)
    assert a.bins == b.bins and a.bin_node == b.bin_node
    assert a.groups == b.groups
    for key, node in a.node_of_key.items():
        other = b.node_of_key[key]
        assert close(a.model.state[node], b.model.state[other], tolerance)
        if a.detectors is not None:
            # The detectors' running sums of log errors accumulate rounding over every
            # sample (summed in another order by the kernel): equal to DETECTOR_TOLERANCE
            # relative, while maps and predictions stay at TOLERANCE.
            scale = max(1.0, float(np.max(np.abs(b.detectors.state))))
            assert close(
                a.detectors.state[node], b.detectors.state[other], DETECTOR_TOLERANCE, scale
            )
            scale = max(1.0, float(np.max(np.abs(b.detectors.reference))))
            assert close(
                a.detectors.reference[node],
                b.detectors.reference[other],
                DETECTOR_TOLERANCE,
                scale,
            )
            assert np.array_equal(a.detectors.seen[node], b.detectors.seen[other])
        for index in range(a.n_children):
            assert a._group_size(node, index) == b._group_size(other, index)
    live = [s for s, key in enumerate(b.slot_bin) if key is not None]
    assert [s for s, key in enumerate(a.slot_bin) if key is not None] == live
    assert np.array_equal(a.sample_x[live], b.sample_x[live])
    assert close(a.threshold(), b.threshold())
    if b.shrinkage is not None:
        # The losses are running sums over every sample, like the detectors' (tolerance).
        assert close(a.shrinkage.losses, b.shrinkage.losses, DETECTOR_TOLERANCE)
        assert a.shrinkage.chosen() == b.shrinkage.chosen()
        assert np.array_equal(a.shrinkage.candidates, b.shrinkage.candidates)
        # The arming and the count of scored samples the root's judgement waits for.
        scalars = slice(0, SHRINK_SCALARS)
        assert np.array_equal(a.shrinkage.state[scalars], b.shrinkage.state[scalars])
        assert a.model.prior_variance == b.model.prior_variance
    assert compiled.regime_in_use == reference.regime_in_use
    assert a.min_samples_split == b.min_samples_split
    assert a.model.forgetting == b.model.forgetting
    mine, theirs = compiled.stats(), reference.stats()
    # Memory differs by the compiled core's lookup tables (CompiledTree.table_bytes).
    assert mine.pop("memory_bytes") > theirs.pop("memory_bytes") and mine == theirs


@st.composite
def streams(draw):
    n_inputs = draw(st.integers(1, 5))
    n_outputs = draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2**32 - 1))
    hyperparameters = dict(
        max_depth=draw(st.integers(1, 6)),
        min_samples_split=draw(st.integers(2, 8)),
        split_threshold_relative=draw(st.sampled_from([1e-4, 1e-3, 1e-2])),
        max_samples=draw(st.sampled_from([50, 400, 100_000])),
        forgetting=draw(st.sampled_from([1.0, 0.99])),
        chop=draw(st.booleans()),
        detector_threshold=draw(st.sampled_from([2.0, 12.0])),
        detector_quorum=draw(st.integers(1, 3)),
        detector_alone=draw(st.sampled_from([6.0, 40.0])),
        detector_window=draw(st.sampled_from([40, 400])),
        detector_warmup=draw(st.integers(0, 5)),
        detector_trained=draw(st.integers(1, 3)),
        shrinkage=draw(st.sampled_from([0.0, 0.3, "auto"])),
        # Short memories let the root chop's history requirement pass within the stream.
        shrinkage_memory=draw(st.sampled_from([10, 60, 1000])),
        # Small regime_samples switch "auto" mid-stream (learners.regime).
        regime=draw(st.sampled_from(["auto", "seed", "coarse"])),
        regime_samples=draw(st.sampled_from([20, 150, 2000])),
    )
    if hyperparameters["shrinkage"] == "auto" and draw(st.booleans()):
        hyperparameters["prior_variance"] = "auto"
    count = draw(st.integers(50, 600))
    return n_inputs, n_outputs, seed, hyperparameters, count


def stream(n_inputs, n_outputs, seed, count):
    """Inputs partly outside the box (clipped); a function that changes twice."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.3, 1.3, (count, n_inputs))
    y = np.empty((count, n_outputs))
    for part in np.array_split(np.arange(count), 3):
        weights = rng.normal(size=(n_inputs, n_outputs)) * rng.uniform(0.5, 5)
        y[part] = np.sin(2 * x[part] @ weights) + 0.01 * rng.normal(size=(len(part), n_outputs))
    return x, y


@settings(max_examples=40, deadline=None)
@given(streams())
def test_compiled_core_equals_the_numpy_reference(case):
    n_inputs, n_outputs, seed, hyperparameters, count = case
    nets = [
        NestedNetwork(
            low=-np.ones(n_inputs),
            high=np.ones(n_inputs),
            n_outputs=n_outputs,
            core=core,
            **hyperparameters,
        )
        for core in ("compiled", "numpy")
    ]
    x, y = stream(n_inputs, n_outputs, seed, count)
    forgets = hyperparameters["forgetting"] != 1.0 or hyperparameters["regime"] != "seed"
    tolerance = TOLERANCE_FORGETTING if forgets else TOLERANCE
    probes = np.random.default_rng(seed + 1).uniform(-1.3, 1.3, (30, n_inputs))
    for i, (xi, yi) in enumerate(zip(x, y, strict=True)):
        for net in nets:
            net.learn_one(xi, yi)
        if i % 97 == 0:
            probe = probes[i % 30]
            assert close(nets[0].predict_one(probe), nets[1].predict_one(probe), tolerance)
    assert_same_tree(*nets, tolerance)
    for probe in probes:
        assert close(nets[0].predict_one(probe), nets[1].predict_one(probe), tolerance)
    # A pickled compiled network is the same learner.
    loaded = pickle.loads(pickle.dumps(nets[0]))
    for net in (loaded, nets[1]):
        for xi, yi in zip(x[:50], y[:50], strict=True):
            net.learn_one(xi, yi)
    assert_same_tree(loaded, nets[1], tolerance)


def test_the_streams_exercise_chops_evictions_and_deep_trees():
    """The differential test is not vacuous: its kinds of streams chop, evict, go deep."""
    hyperparameters = dict(max_depth=6, min_samples_split=2, max_samples=50, chop=True)
    net = NestedNetwork(
        low=-np.ones(2),
        high=np.ones(2),
        n_outputs=1,
        detector_threshold=2.0,
        detector_warmup=0,
        **hyperparameters,
    )
    x, y = stream(2, 1, 3, 600)
    for xi, yi in zip(x, y, strict=True):
        net.learn_one(xi, yi)
    stats = net.stats()
    assert type(net.tree) is CompiledTree
    assert stats["n_chops"] >= 1 and stats["max_depth_reached"] >= 3
    assert stats["n_samples"] <= 50 < stats["n_learned"]  # evicted
    assert stats["n_clipped"] > 0


def learn_side_by_side(nets, x, y, tolerance=TOLERANCE_FORGETTING) -> None:
    """Each sample predicted by both networks (asserted equal), then learned by both."""
    for xi, yi in zip(x, y, strict=True):
        assert close(*[net.predict_one(xi) for net in nets], tolerance)
        for net in nets:
            net.learn_one(xi, yi)


def test_compiled_core_chops_to_the_root_as_the_reference():
    """The coarse preset on a global change in 10 inputs (tests/learners/test_shrinkage.py):
    the chop back to the root, the automatic prior and the shrunk predictions agree."""
    from tests.learners.test_shrinkage import noisy_stream

    x, y = noisy_stream(9000, 1, change=8000)
    nets = [
        NestedNetwork(low=np.zeros(10), high=np.ones(10), n_outputs=1, core=core, **COARSE)
        for core in ("compiled", "numpy")
    ]
    learn_side_by_side(nets, x, y)
    assert [event["depth"] for event in nets[1].events] == [0]
    assert_same_tree(*nets, TOLERANCE_FORGETTING)


def test_compiled_core_refreshes_the_tree_as_the_reference():
    """A change of the whole map (a quorum across first-level boxes) keeps the partition in
    both cores alike: the refresh's dropped samples, carried maps and refits agree."""
    from tests.learners.test_nested_learning import HIGH, LOW, global_shift_stream

    x, y = global_shift_stream(3, 8000, 1500)
    nets = [NestedNetwork(low=LOW, high=HIGH, n_outputs=3, seed=0, core=core)
            for core in ("compiled", "numpy")]  # fmt: skip
    learn_side_by_side(nets, x, y)
    events = nets[1].events
    assert [event["nodes_removed"] for event in events][:1] == [0] and events[0]["nodes_kept"] > 1
    assert_same_tree(*nets, TOLERANCE_FORGETTING)


def test_compiled_core_switches_regime_as_the_reference():
    """``regime="auto"`` switching to the coarse settings mid-stream (10 inputs, noise 1):
    both cores switch at the same sample and stay the same learner, through the chop back
    to the root that the coarse settings arm (the global change at sample 8,000)."""
    from tests.learners.test_shrinkage import noisy_stream

    x, y = noisy_stream(9000, 1, change=8000)
    nets = [
        NestedNetwork(
            low=np.zeros(10), high=np.ones(10), n_outputs=1, core=core, regime_samples=700
        )
        for core in ("compiled", "numpy")
    ]
    learn_side_by_side(nets, x, y)
    assert [net.stats()["regime_decided_at"] for net in nets] == [700, 700]
    assert nets[0].stats()["n_splits"] > 0
    assert [event["depth"] for event in nets[1].events] == [0]
    assert_same_tree(*nets, TOLERANCE_FORGETTING)


def test_compiled_core_waits_for_the_root_chops_history_as_the_reference():
    """Two global changes (at samples 200 and 400) and a short shrinkage memory: both cores
    chop to the root at the same samples, each chop at least ``shrinkage_memory`` samples
    after the losses restarted (the history the root's judgement waits for)."""
    x, y = stream(1, 1, 0, 600)
    nets = [
        NestedNetwork(
            low=-np.ones(1),
            high=np.ones(1),
            n_outputs=1,
            core=core,
            regime="seed",
            shrinkage="auto",
            shrinkage_memory=60,
        )
        for core in ("compiled", "numpy")
    ]
    learn_side_by_side(nets, x, y)
    samples = [event["sample"] for event in nets[1].events if event["depth"] == 0]
    assert len(samples) >= 2 and min(np.diff([0, *samples])) >= 60
    assert_same_tree(*nets)


def test_unsupported_shapes_fall_back_to_the_reference():
    wide = NestedNetwork(low=-np.ones(11), high=np.ones(11), n_outputs=1)
    deep = NestedNetwork(low=-np.ones(5), high=np.ones(5), n_outputs=1, max_depth=13)
    ff = NestedNetwork(low=-np.ones(2), high=np.ones(2), n_outputs=1, node_model="ff")
    for net in (wide, deep, ff):
        assert type(net.tree) is NestedTree
        net.learn_one(np.zeros(len(net.low)), np.ones(1))


@settings(max_examples=10, deadline=None)
@given(st.integers(1, 4), st.integers(1, 3), st.integers(0, 2**32 - 1))
def test_compiled_kohonen_equals_the_numpy_reference(n_inputs, n_outputs, seed):
    rng = np.random.default_rng(seed)
    low = rng.uniform(-5, 5, n_inputs)
    high = low + rng.uniform(0.1, 10, n_inputs)
    shape = tuple(int(s) for s in rng.integers(2, 6, n_inputs if seed % 2 else 1))
    nets = [
        KohonenNet(
            low=low,
            high=high,
            n_outputs=n_outputs,
            seed=seed % 7,
            lattice_shape=shape,
            anneal_samples=200,
            core=core,
        )
        for core in ("compiled", "numpy")
    ]
    x = rng.uniform(low, high, (300, n_inputs))
    y = np.sin(x @ rng.normal(size=(n_inputs, n_outputs)))
    for xi, yi in zip(x, y, strict=True):
        for net in nets:
            net.learn_one(xi, yi)
    for name in ("_weights", "_outputs", "_jacobians"):
        assert close(getattr(nets[0], name), getattr(nets[1], name))
    for probe in rng.uniform(low, high, (20, n_inputs)):
        assert close(nets[0].predict_one(probe), nets[1].predict_one(probe))


def test_numba_cache_dir_falls_back_when_not_writable(monkeypatch, tmp_path):
    """A NUMBA_CACHE_DIR that cannot be created (a file is in the way) is not used; the
    cache goes to a writable directory named by the kernel sources' hash."""
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(blocker))
    jit._choose_cache_dir()
    chosen = jit.os.environ["NUMBA_CACHE_DIR"]
    assert not chosen.startswith(str(blocker)) and "numba-" in chosen
    assert jit._writable(jit.Path(chosen))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    jit._choose_cache_dir()
    assert jit.os.environ["NUMBA_CACHE_DIR"].startswith(str(tmp_path / "cache"))


@settings(max_examples=20, deadline=None)
@given(
    st.integers(1, 4),
    st.integers(1, 3),
    st.integers(1, 80),
    st.sampled_from([1.0, 0.99, 0.9]),
    st.integers(0, 2**32 - 1),
)
def test_linear_fit_equals_sequential_rls_with_forgetting(n_inputs, n_outputs, count, f, seed):
    """LinearNodes.fit (batch refits at split and chop) is the running RLS's result."""
    from learners.node_models import LinearNodes

    rng = np.random.default_rng(seed)
    models = [LinearNodes(n_inputs, n_outputs, prior_variance=10.0, forgetting=f) for _ in "ab"]
    for model in models:
        model.init_node(0, -1, np.zeros(n_inputs), np.ones(n_inputs))
        model.state[0, model._weights] = 0.3  # a non-zero starting map
    x = rng.uniform(-1, 1, (count, n_inputs))
    y = x @ rng.normal(size=(n_inputs, n_outputs)) + 0.1 * rng.normal(size=(count, n_outputs))
    for xi, yi in zip(x, y, strict=True):
        models[0].learn_path([0], xi, yi)
    models[1].fit(0, x, y)
    np.testing.assert_allclose(models[1].weights(0), models[0].weights(0), rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(
        models[1].covariance(0), models[0].covariance(0), rtol=1e-8, atol=1e-8
    )


def test_rls_covariance_stays_symmetric_under_forgetting():
    """With forgetting every sample divides P by the factor; an antisymmetric rounding
    residue is never damped, so an update that is not exactly symmetric let it grow as
    f^-t (f = 0.99: maps off by 1e12 after 6,000 samples). Both cores keep P symmetric
    and positive definite on a long well-excited stream."""
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 1, (6000, 10))
    y = 10 * np.sin(np.pi * x[:, :1] * x[:, 1:2]) + 5 * x[:, 2:3] + rng.normal(size=(6000, 1))
    for core in ("compiled", "numpy"):
        net = NestedNetwork(
            low=np.zeros(10),
            high=np.ones(10),
            n_outputs=1,
            forgetting=0.99,
            split_threshold=1e300,
            chop=False,
            core=core,
        )
        for xi, yi in zip(x, y, strict=True):
            net.learn_one(xi, yi)
        covariance = net.tree.model.covariance(0)
        np.testing.assert_array_equal(covariance, covariance.T)
        assert np.linalg.eigvalsh(covariance).min() > 0
        assert abs(net.predict_one(x[0])[0] - y[0, 0]) < 5.0
