"""The learner contract shared by every learner, and input checking helpers.

A learner is an online regressor on numpy vectors (River's ``learn_one`` /
``predict_one``, without dicts). It is constructed from keyword hyperparameters plus
the input box and a seed::

    learner = SomeLearner(low=[0, 0], high=[1, 1], n_outputs=3, seed=0, **hyperparameters)
    y = learner.predict_one(np.array([0.2, 0.4]))   # (n_inputs,) -> (n_outputs,)
    learner.learn_one(x, y)
    learner.stats()                                 # {"n_nodes": ..., "n_samples": ..., ...}

Bad input (wrong shape, NaN or inf) raises ``ValueError`` naming the problem and leaves
the learner unchanged. A learner knows nothing of robots.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

#: Keys every learner's ``stats()`` must contain (all values are floats).
REQUIRED_STATS = ("n_nodes", "n_samples", "memory_bytes")

#: Methods a class must have to be used as a learner.
CONTRACT_METHODS = ("predict_one", "learn_one", "stats")


@runtime_checkable
class Learner(Protocol):
    """The online-learner contract (see the module docstring)."""

    def predict_one(self, x: np.ndarray) -> np.ndarray: ...

    def learn_one(self, x: np.ndarray, y: np.ndarray) -> None: ...

    def stats(self) -> dict[str, float]: ...


def check_vector(value, size: int, name: str) -> np.ndarray:
    """Return ``value`` as a new float64 vector of length ``size``.

    Raises:
        ValueError: naming ``name`` when the shape is wrong or a value is NaN or inf.
    """
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = "NaN" if np.any(np.isnan(array)) else "inf"
        raise ValueError(f"{name} contains {bad}: {array.tolist()}")
    return array.copy()


def check_box(low, high) -> tuple[np.ndarray, np.ndarray]:
    """Validate an input box; return (low, high) as float64 vectors.

    Raises:
        ValueError: when shapes differ, values are not finite, or low >= high anywhere.
    """
    low_array = np.asarray(low, dtype=np.float64).ravel()
    high_array = np.asarray(high, dtype=np.float64).ravel()
    if low_array.shape != high_array.shape or low_array.size == 0:
        raise ValueError(
            f"low and high must be non-empty vectors of one length, got "
            f"{low_array.shape} and {high_array.shape}"
        )
    if not (np.all(np.isfinite(low_array)) and np.all(np.isfinite(high_array))):
        raise ValueError("low and high must be finite")
    if np.any(low_array >= high_array):
        raise ValueError(f"low must be < high in every dimension, got {low_array} / {high_array}")
    return low_array, high_array


def missing_contract(cls) -> list[str]:
    """Names of the contract methods ``cls`` lacks (empty when it satisfies the contract)."""
    return [name for name in CONTRACT_METHODS if not callable(getattr(cls, name, None))]
