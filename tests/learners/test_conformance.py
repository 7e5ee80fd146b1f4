"""Conformance suite: every registered learner passes every check (test ids ``learner:check``).

The cases are generated from ``learners.registered()`` at collection time, so registering a
learner adds it here with no other change (river ``checks/``, scikit-learn
``parametrize_with_checks``). Each check takes a factory ``seed -> learner`` and the learner's
class, so the same checks run on a user's class (tests/learners/test_user_learner.py).

Learners are built with their default hyperparameters on a reach-task-like box: 5 inputs of
very different scales (radians, pixels, pixel area) and 3 outputs.
"""

from __future__ import annotations

import inspect
import math
import pickle
from collections.abc import Callable
from types import MappingProxyType

import numpy as np
import pytest

import learners
from learners import REQUIRED_STATS, make_learner, registered, resolve

LOW = np.array([-1.5, 0.0, 0.0, 0.0, 50.0])  # theta2, theta3 (rad), x, y (px), A (px^2)
HIGH = np.array([1.5, 2.5, 128.0, 128.0, 3000.0])
N_OUTPUTS = 3
N_TRAIN = 150  # enough for the MLP's first fits (every 50) and a few tree splits; cheap

Factory = Callable[[int], object]


def stream(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """n samples (x, y) of a smooth 5-D -> 3-D function on the box, inputs uniform in it."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(LOW, HIGH, size=(n, LOW.size))
    z = 2.0 * (x - LOW) / (HIGH - LOW) - 1.0
    y = np.stack(
        [np.sin(2 * z[:, 0] + z[:, 2]), np.cos(2 * z[:, 1]) * z[:, 3], z[:, 0] * z[:, 4]], axis=1
    )
    return x, y


def probes() -> np.ndarray:
    """Inputs to compare predictions at: random points in the box (seeded)."""
    return np.random.default_rng(99).uniform(LOW, HIGH, size=(20, LOW.size))


def predictions(learner, points: np.ndarray | None = None) -> np.ndarray:
    points = probes() if points is None else points
    return np.array([learner.predict_one(p) for p in points])


def train(learner, x: np.ndarray, y: np.ndarray) -> None:
    for xi, yi in zip(x, y, strict=True):
        learner.learn_one(xi, yi)


def trained(make: Factory, seed: int = 0, n: int = N_TRAIN):
    learner = make(seed)
    train(learner, *stream(n, seed=1))
    return learner


def check_deterministic(make: Factory, cls: type) -> None:
    """Same seed and samples (interleaved with predictions) give identical predictions."""
    x, y = stream(N_TRAIN, seed=2)
    runs = []
    for _ in range(2):
        learner = make(7)
        seen = []
        for i, (xi, yi) in enumerate(zip(x, y, strict=True)):
            if i % 10 == 0:
                seen.append(learner.predict_one(xi))
            learner.learn_one(xi, yi)
        runs.append((np.array(seen), predictions(learner)))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


def check_predict_does_not_learn(make: Factory, cls: type) -> None:
    """predict_one changes nothing: predicting a lot between samples gives the same learner."""
    x, y = stream(N_TRAIN, seed=3)
    quiet, busy = make(0), make(0)
    for xi, yi in zip(x, y, strict=True):
        predictions(busy, probes()[:3])
        quiet.learn_one(xi, yi)
        busy.learn_one(xi, yi)
    np.testing.assert_array_equal(predictions(quiet), predictions(busy))
    np.testing.assert_array_equal(predictions(busy), predictions(busy))


def check_inputs_not_mutated(make: Factory, cls: type) -> None:
    """learn_one and predict_one leave the caller's arrays as they were (read-only ones too)."""
    learner = make(0)
    x, y = stream(N_TRAIN, seed=4)
    for i, (xi, yi) in enumerate(zip(x, y, strict=True)):
        x_copy, y_copy = xi.copy(), yi.copy()
        if i % 2:
            # Read-only arrays turn an in-place write into an error instead of a silent change.
            xi.setflags(write=False)
            yi.setflags(write=False)
        learner.learn_one(xi, yi)
        learner.predict_one(xi)
        np.testing.assert_array_equal(xi, x_copy)
        np.testing.assert_array_equal(yi, y_copy)


def check_pickle_roundtrip(make: Factory, cls: type) -> None:
    """A pickled copy predicts identically, before and after both learn the same samples."""
    fresh = make(0)
    np.testing.assert_array_equal(
        predictions(pickle.loads(pickle.dumps(fresh))), predictions(fresh)
    )
    learner = trained(make)
    copy = pickle.loads(pickle.dumps(learner))
    np.testing.assert_array_equal(predictions(copy), predictions(learner))
    more_x, more_y = stream(50, seed=5)
    train(learner, more_x, more_y)
    train(copy, more_x, more_y)
    np.testing.assert_array_equal(predictions(copy), predictions(learner))
    assert copy.stats().keys() == learner.stats().keys()


def bad_vectors(size: int) -> list[tuple[str, np.ndarray]]:
    """Named invalid inputs for a vector of length ``size``."""
    nan, inf = np.ones(size), np.ones(size)
    nan[size // 2] = np.nan
    inf[-1] = np.inf
    return [
        ("too long", np.ones(size + 1)),
        ("too short", np.ones(size - 1)),
        ("2-D", np.ones((1, size))),
        ("scalar", np.float64(1.0)),
        ("NaN", nan),
        ("inf", inf),
        ("-inf", -inf),
    ]


def check_bad_input_rejected(make: Factory, cls: type) -> None:
    """Wrong shape, NaN and inf raise ValueError and leave the learner unchanged.

    "Unchanged" is behavioural: after the rejected calls the learner predicts, and goes on
    learning, exactly like a pickled copy taken before them. Checked on a fresh learner too,
    since learned state is created on first use.
    """
    good_x, good_y = stream(1, seed=6)
    for learner in (make(0), trained(make)):
        before = pickle.loads(pickle.dumps(learner))
        for label, bad in bad_vectors(LOW.size):
            with pytest.raises(ValueError):
                learner.learn_one(bad, good_y[0])
            with pytest.raises(ValueError):
                learner.predict_one(bad)
            assert label  # named for the failure message above
        for _, bad in bad_vectors(N_OUTPUTS):
            with pytest.raises(ValueError):
                learner.learn_one(good_x[0], bad)
        np.testing.assert_array_equal(predictions(learner), predictions(before))
        more_x, more_y = stream(60, seed=7)
        train(learner, more_x, more_y)
        train(before, more_x, more_y)
        np.testing.assert_array_equal(predictions(learner), predictions(before))


def check_finite_predictions(make: Factory, cls: type) -> None:
    """Predictions are finite float vectors of length n_outputs: untrained, trained, at the box
    corners and centre, and up to half a box width outside it."""
    corners = np.array(np.meshgrid(*zip(LOW, HIGH, strict=True))).reshape(LOW.size, -1).T
    width = HIGH - LOW
    outside = np.random.default_rng(8).uniform(LOW - width / 2, HIGH + width / 2, (20, LOW.size))
    points = np.vstack([probes(), corners, (LOW + HIGH)[None] / 2, outside])
    for learner in (make(0), trained(make)):
        for point in points:
            value = learner.predict_one(point)
            assert isinstance(value, np.ndarray), type(value)
            assert value.shape == (N_OUTPUTS,), value.shape
            assert value.dtype.kind == "f", value.dtype
            assert np.all(np.isfinite(value)), (point, value)


def is_immutable(value) -> bool:
    """Whether a default value is safely immutable (no list, array, dict or other container)."""
    if value is None or isinstance(value, (bool, int, float, complex, str, bytes)):
        return True
    if isinstance(value, (tuple, frozenset)):
        return all(is_immutable(item) for item in value)
    if isinstance(value, MappingProxyType):
        return all(is_immutable(item) for item in value.values())
    return False


def check_immutable_defaults(make: Factory, cls: type) -> None:
    """No constructor default is a list, array, dict or other mutable object."""
    parameters = inspect.signature(cls).parameters.values()
    mutable = {
        p.name: p.default
        for p in parameters
        if p.default is not inspect.Parameter.empty and not is_immutable(p.default)
    }
    assert not mutable, f"{cls.__name__} has mutable defaults: {mutable}"


def check_stats_keys(make: Factory, cls: type) -> None:
    """stats() has REQUIRED_STATS, as finite non-negative numbers, untrained and trained."""
    for learner in (make(0), trained(make)):
        stats = learner.stats()
        missing = [key for key in REQUIRED_STATS if key not in stats]
        assert not missing, f"stats() lacks {missing}"
        for key, value in stats.items():
            assert isinstance(value, (int, float)) and not isinstance(value, bool), (key, value)
            assert math.isfinite(value), (key, value)
        for key in REQUIRED_STATS:
            assert stats[key] >= 0, (key, stats[key])
    assert stats["n_samples"] <= N_TRAIN
    assert stats["memory_bytes"] > 0, "a trained learner holds some memory"


CHECKS = (
    check_deterministic,
    check_predict_does_not_learn,
    check_inputs_not_mutated,
    check_pickle_roundtrip,
    check_bad_input_rejected,
    check_finite_predictions,
    check_immutable_defaults,
    check_stats_keys,
)


def check_name(check) -> str:
    return check.__name__.removeprefix("check_")


def factory(name: str) -> Factory:
    """Construct learner ``name`` with its default hyperparameters on the test box."""

    def make(seed: int):
        return make_learner(name, low=LOW, high=HIGH, n_outputs=N_OUTPUTS, seed=seed)

    return make


def conformance_cases() -> list:
    """One pytest case per (registered learner, check), with id ``learner:check``."""
    return [
        pytest.param(name, check, id=f"{name}:{check_name(check)}")
        for name in sorted(registered())
        for check in CHECKS
    ]


@pytest.mark.parametrize(("name", "check"), conformance_cases())
def test_conformance(name: str, check) -> None:
    check(factory(name), resolve(name))


def test_builtin_learners_are_registered() -> None:
    """The suite is not vacuous: the built-in learners are in it."""
    names = set(learners.registered())
    assert {"kohonen", "mlp", "frozen"} <= names
