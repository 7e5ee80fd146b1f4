"""The XCSF adapter: known answers on a piecewise-linear function, drift, seeds and isolation.

The conformance suite (tests/learners/test_conformance.py, ``-k xcsf``) covers the contract;
these tests check what XCSF is meant to do. The package documents ``e0`` as the target error
below which a classifier is accurate; on a piecewise-linear function, which linear
classifiers can represent exactly within each piece, the population's held-out error must
come below it.
"""

from __future__ import annotations

import importlib
import os
import pickle
import sys

import numpy as np
import pytest

pytest.importorskip("xcsf", reason="the xcsf extra is not installed (pip install '.[xcsf]')")

import xcsf

import learners
from learners import xcsf_adapter
from learners.xcsf_adapter import XCSF

E0 = 0.01


def piecewise(x: np.ndarray) -> np.ndarray:
    """A continuous piecewise-linear function on [0, 1]^2: kinks at x0 = 0.3, 0.7, x1 = 0.5."""
    x0, x1 = x[:, 0], x[:, 1]
    ramp = np.where(x0 < 0.3, 2 * x0, np.where(x0 < 0.7, 0.6 - 0.5 * (x0 - 0.3), x0 - 0.3))
    return (ramp + 0.5 * np.maximum(x1 - 0.5, 0.0))[:, None]


def changed(x: np.ndarray) -> np.ndarray:
    """The same function with an extra slope where x0 > 0.5 (an abrupt local change)."""
    return piecewise(x) + np.where(x[:, 0] > 0.5, 0.3 * (x[:, 0] - 0.5), 0.0)[:, None]


def make(seed: int = 1, **hyperparameters) -> XCSF:
    settings = {"pop_size": 200, "e0": E0} | hyperparameters
    return XCSF(low=[0.0, 0.0], high=[1.0, 1.0], n_outputs=1, seed=seed, **settings)


def learn(learner: XCSF, function, n: int, seed: int) -> None:
    x = np.random.default_rng(seed).uniform(0.0, 1.0, (n, 2))
    for xi, yi in zip(x, function(x), strict=True):
        learner.learn_one(xi, yi)


def held_out_mae(learner: XCSF, function) -> float:
    x = np.random.default_rng(123).uniform(0.0, 1.0, (1000, 2))
    predicted = np.array([learner.predict_one(point) for point in x])
    return float(np.abs(predicted - function(x)).mean())


def predictions(learner: XCSF) -> np.ndarray:
    x = np.random.default_rng(7).uniform(0.0, 1.0, (30, 2))
    return np.array([learner.predict_one(point) for point in x])


def test_registered_with_the_package() -> None:
    assert learners.registered()["xcsf"].cls is XCSF


def test_learns_a_piecewise_linear_function_below_the_target_error() -> None:
    learner = make()
    assert held_out_mae(learner, piecewise) > 0.3  # untrained: predicts 0 everywhere
    learner.learn_one(np.array([0.2, 0.3]), np.array([0.4]))
    assert learner.stats()["n_nodes"] == 1  # the population starts empty and covers
    learn(learner, piecewise, 10_000, seed=0)
    assert held_out_mae(learner, piecewise) < E0
    assert learner.stats()["system_error"] < E0
    assert 0 < learner.stats()["n_nodes"] <= 200


def test_evolutionary_replacement_tracks_an_abrupt_change_and_is_what_learns() -> None:
    """After the function changes, the GA and deletion replace the niche's classifiers: the
    error on the new function falls below e0 within 3,000 samples. With the GA switched off
    (theta_ea beyond the run), covering alone leaves a population that never gets close."""
    learner = make()
    learn(learner, piecewise, 10_000, seed=0)
    assert held_out_mae(learner, changed) > 3 * E0  # the change is visible
    learn(learner, changed, 3_000, seed=1)
    assert held_out_mae(learner, changed) < E0

    no_ga = make(theta_ea=1e9)
    learn(no_ga, piecewise, 10_000, seed=0)
    assert held_out_mae(no_ga, piecewise) > 3 * E0


def test_same_seed_same_learner_bit_for_bit_and_seeds_differ() -> None:
    runs = []
    for seed in (5, 5, 6):
        learner = make(seed)
        learn(learner, piecewise, 600, seed=0)
        runs.append(predictions(learner))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_learners_in_one_process_do_not_share_random_numbers() -> None:
    """Interleaving two learners, and building a raw ``xcsf.XCS`` (whose constructor reseeds
    the package's process-wide generator) between steps, changes neither learner."""
    alone = make(3)
    learn(alone, piecewise, 600, seed=0)
    first, second = make(3), make(4)
    x = np.random.default_rng(0).uniform(0.0, 1.0, (600, 2))
    for k, (xi, yi) in enumerate(zip(x, piecewise(x), strict=True)):
        first.learn_one(xi, yi)
        second.learn_one(xi[::-1], yi)
        if k % 100 == 0:
            xcsf.XCS(x_dim=2, y_dim=1, n_actions=1)
    np.testing.assert_array_equal(predictions(first), predictions(alone))


def test_a_pending_normal_of_the_package_generator_does_not_leak_into_a_learner() -> None:
    """The package caches every second Box-Muller normal in static variables; other code
    drawing an odd number of normals leaves one pending. Each learning step starts without
    it, so such a draw between steps changes nothing."""
    undisturbed, disturbed = make(8), make(8)
    x = np.random.default_rng(0).uniform(0.0, 1.0, (600, 2))
    for xi, yi in zip(x, piecewise(x), strict=True):
        undisturbed.learn_one(xi, yi)
        xcsf_adapter._RANDOM._normal(0.0, 1.0)  # one normal: its pair's second is cached
        disturbed.learn_one(xi, yi)
    np.testing.assert_array_equal(predictions(disturbed), predictions(undisturbed))


def test_pickle_round_trip_leaves_the_working_directory_alone(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    learner = make()
    learn(learner, piecewise, 400, seed=0)
    copy = pickle.loads(pickle.dumps(learner))
    assert os.listdir(tmp_path) == []
    learn(learner, changed, 300, seed=2)
    learn(copy, changed, 300, seed=2)
    np.testing.assert_array_equal(predictions(copy), predictions(learner))
    assert copy.stats() == learner.stats()


def test_inputs_outside_the_box_predict_as_at_its_border() -> None:
    learner = XCSF(low=[-2.0, 10.0], high=[2.0, 20.0], n_outputs=1, seed=0, pop_size=200)
    x = np.random.default_rng(0).uniform([-2.0, 10.0], [2.0, 20.0], (500, 2))
    for xi in x:
        learner.learn_one(xi, [xi[0] + 0.1 * xi[1]])
    np.testing.assert_array_equal(
        learner.predict_one([5.0, 30.0]), learner.predict_one([2.0, 20.0])
    )
    np.testing.assert_array_equal(
        learner.predict_one([-9.0, 15.0]), learner.predict_one([-2.0, 15.0])
    )


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("pop_size", 0),
        ("e0", 0.0),
        ("beta", 1.5),
        ("theta_ea", -1.0),
        ("condition", "hyperellipsoid"),
        ("rls_forgetting", 0.0),
        ("rls_forgetting", 1.01),
        ("spread_min", 2.0),
    ],
)
def test_bad_hyperparameters_name_the_problem(name: str, value) -> None:
    with pytest.raises(ValueError, match=name):
        make(**{name: value})


def test_both_rectangle_conditions_learn() -> None:
    for condition in ("hyperrectangle_csr", "hyperrectangle_ubr"):
        learner = make(condition=condition)
        learn(learner, piecewise, 3_000, seed=0)
        assert held_out_mae(learner, piecewise) < 3 * E0, condition


def test_without_the_package_the_adapter_is_not_registered(monkeypatch) -> None:
    registered_names = []
    monkeypatch.setattr(
        "learners.registry.register", lambda name, *a: registered_names.append(name)
    )
    monkeypatch.setitem(sys.modules, "xcsf", None)  # makes `import xcsf` raise ImportError
    spec = importlib.util.find_spec("learners.xcsf_adapter")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.xcsf is None
    assert registered_names == []
    with pytest.raises(ImportError, match="xcsf"):
        module.XCSF(low=[0.0], high=[1.0], n_outputs=1)


@pytest.mark.parametrize(
    ("n_inputs", "low", "high", "bound"), [(1, 100.0, 200.0, 0.5), (10, -5.0, 5.0, 0.8)]
)
def test_the_defaults_learn_on_1_and_10_inputs_whatever_the_box(n_inputs, low, high, bound):
    """The ``ridge`` streams of benchmarks/measure_peer_defaults.py on boxes far from the
    unit one: with its defaults (only the box given) the prequential MAE is well below the
    running mean's."""
    from tests.learners.test_lwpr import ridge_stream
    from tests.learners.test_ssgpr import prequential_ratio

    x, y = ridge_stream(n_inputs, 3000, seed=n_inputs)
    box = np.full(n_inputs, low), np.full(n_inputs, high)
    learner = XCSF(low=box[0], high=box[1], n_outputs=1)
    assert prequential_ratio(learner, box[0] + x * (high - low), y) < bound
