"""The user's own learner: named by import path, checked by the loader, run through the same
conformance checks as the built-in learners. Also: the checks themselves catch broken learners.

The example learner is examples/my_learner.py, which the README quotes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from learners import make_learner, register, registry, resolve
from learners.base import check_vector
from tests.learners.test_conformance import (
    CHECKS,
    HIGH,
    LOW,
    N_OUTPUTS,
    check_bad_input_rejected,
    check_deterministic,
    check_immutable_defaults,
    check_inputs_not_mutated,
    check_name,
    check_stats_keys,
    conformance_cases,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE_PATH = "my_learner:NearestSample"


@pytest.fixture
def example_on_path(monkeypatch):
    """examples/ importable, as the user's package would be."""
    monkeypatch.syspath_prepend(str(EXAMPLES))
    return EXAMPLE_PATH


def example_factory(seed: int):
    return make_learner(EXAMPLE_PATH, low=LOW, high=HIGH, n_outputs=N_OUTPUTS, seed=seed)


@pytest.mark.parametrize("check", CHECKS, ids=check_name)
def test_the_example_learner_passes_every_conformance_check(example_on_path, check) -> None:
    check(example_factory, resolve(example_on_path))


def test_the_example_learner_learns(example_on_path) -> None:
    """The README's example is a working learner, not just a stub: on y = x1 * x2 it beats the
    mean predictor by a wide margin (nearest neighbour in 2-D with 2000 samples)."""
    learner = make_learner(example_on_path, low=[-1, -1], high=[1, 1], n_outputs=1, seed=0)
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, (2000, 2))
    for xi in x:
        learner.learn_one(xi, xi[:1] * xi[1:])
    test_x = rng.uniform(-1, 1, (300, 2))
    truth = test_x[:, 0] * test_x[:, 1]
    error = np.sqrt(
        np.mean([(learner.predict_one(t)[0] - v) ** 2 for t, v in zip(test_x, truth, strict=True)])
    )
    assert error < 0.3 * truth.std()


def test_registering_a_learner_adds_it_to_the_conformance_suite(monkeypatch, example_on_path):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))  # undone after the test
    before = {case.id for case in conformance_cases()}
    register("my-nearest", resolve(example_on_path), "a user's learner")
    added = {case.id for case in conformance_cases()} - before
    assert added == {f"my-nearest:{check_name(check)}" for check in CHECKS}
    assert "my-nearest:pickle_roundtrip" in added


# --- the loader says what is missing -----------------------------------------------------------


class NoStats:
    def __init__(self, *, low, high, n_outputs, seed=0): ...

    def predict_one(self, x): ...

    def learn_one(self, x, y): ...


class PositionalConstructor:
    def __init__(self, size): ...

    def predict_one(self, x): ...

    def learn_one(self, x, y): ...

    def stats(self): ...


def not_a_class(): ...


@pytest.mark.parametrize(
    ("path", "message"),
    [
        (f"{__name__}:NoStats", "missing stats"),
        (f"{__name__}:PositionalConstructor", "does not accept low, high, n_outputs, seed"),
        (f"{__name__}:not_a_class", "is not a class"),
        (f"{__name__}:Absent", "has no attribute 'Absent'"),
        ("no_such_package.module:Learner", "cannot import module 'no_such_package.module'"),
        ("no-such-learner", "unknown learner 'no-such-learner'; registered learners: "),
    ],
)
def test_the_loader_says_what_is_missing(path: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        resolve(path)


def test_register_refuses_a_non_learner() -> None:
    with pytest.raises(TypeError, match="missing stats"):
        register("no-stats", NoStats, "lacks stats")
    assert "no-stats" not in registry.registered()


def test_unknown_hyperparameters_are_named_with_the_accepted_ones() -> None:
    with pytest.raises(ValueError, match="no hyperparameter lattice_size; it takes: lattice_shape"):
        make_learner("kohonen", low=[0], high=[1], n_outputs=1, seed=0, lattice_size=3)


def test_hyperparameter_defaults_lists_the_constructor_keywords() -> None:
    defaults = registry.hyperparameter_defaults(resolve("mlp"))
    assert defaults["n_hidden"] == 27
    assert not {"low", "high", "n_outputs", "seed"} & set(defaults)


# --- the checks catch broken learners (each check can fail) ------------------------------------


class Reference:
    """A minimal correct learner (running mean of the outputs), to break one way at a time."""

    def __init__(self, *, low, high, n_outputs, seed=0):
        self.n_inputs, self.n_outputs, self.seed = len(low), n_outputs, seed
        self.total, self.count = np.zeros(n_outputs), 0

    def predict_one(self, x):
        check_vector(x, self.n_inputs, "x")
        return self.total / max(self.count, 1)

    def learn_one(self, x, y):
        check_vector(x, self.n_inputs, "x")
        y = check_vector(y, self.n_outputs, "y")
        self.total, self.count = self.total + y, self.count + 1

    def stats(self):
        return {"n_nodes": 1.0, "n_samples": 0.0, "memory_bytes": float(self.total.nbytes)}


class MutatesInput(Reference):
    def learn_one(self, x, y):
        super().learn_one(x, y)
        x[0] = 0.0  # writes into the caller's array


class Unseeded(Reference):
    def learn_one(self, x, y):
        super().learn_one(x, y)
        self.total = self.total + np.random.default_rng().normal(0, 1e-9, self.n_outputs)


class CountsBeforeChecking(Reference):
    def learn_one(self, x, y):
        self.count += 1  # state changes before the input is checked
        super().learn_one(x, y)
        self.count -= 1


class MutableDefault(Reference):
    def __init__(self, *, low, high, n_outputs, seed=0, sizes=[1, 2]):  # noqa: B006 (on purpose)
        super().__init__(low=low, high=high, n_outputs=n_outputs, seed=seed)


class MissingStat(Reference):
    def stats(self):
        return {"n_nodes": 1.0, "memory_bytes": 8.0}


def broken_factory(cls):
    return lambda seed: cls(low=LOW, high=HIGH, n_outputs=N_OUTPUTS, seed=seed)


def test_the_reference_learner_passes() -> None:
    for check in CHECKS:
        check(broken_factory(Reference), Reference)


@pytest.mark.parametrize(
    ("cls", "check"),
    [
        (MutatesInput, check_inputs_not_mutated),
        (Unseeded, check_deterministic),
        (CountsBeforeChecking, check_bad_input_rejected),
        (MutableDefault, check_immutable_defaults),
        (MissingStat, check_stats_keys),
    ],
    ids=lambda value: getattr(value, "__name__", str(value)),
)
def test_each_check_catches_its_kind_of_broken_learner(cls, check) -> None:
    with pytest.raises(AssertionError):
        check(broken_factory(cls), cls)
