"""Names for learners, so suite files can refer to them (Gymnasium-style registry).

A suite names a learner either by its registered name (``nested``) or by an import path
to the user's own class (``mypackage.module:MyLearner``); both resolve here.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

from learners.base import missing_contract


@dataclass(frozen=True)
class LearnerEntry:
    """One registered learner: its name, class and a one-line description."""

    name: str
    cls: type
    description: str


_REGISTRY: dict[str, LearnerEntry] = {}


def register(name: str, cls: type, description: str) -> None:
    """Register ``cls`` under ``name``. Re-registering a name with another class is an error."""
    missing = missing_contract(cls)
    if missing:
        raise TypeError(f"{cls.__name__} lacks learner methods: {', '.join(missing)}")
    existing = _REGISTRY.get(name)
    if existing is not None and existing.cls is not cls:
        raise ValueError(f"learner name {name!r} is already registered to {existing.cls}")
    _REGISTRY[name] = LearnerEntry(name, cls, description)


def registered() -> dict[str, LearnerEntry]:
    """All registered learners by name (a copy)."""
    return dict(_REGISTRY)


def resolve(name: str) -> type:
    """The learner class for a registered name or a ``package.module:Class`` import path.

    Raises:
        ValueError: unknown name, unimportable path, or a class missing contract methods
            (the message lists what is missing).
    """
    if ":" not in name:
        if name not in _REGISTRY:
            known = ", ".join(sorted(_REGISTRY))
            raise ValueError(f"unknown learner {name!r}; registered learners: {known}")
        return _REGISTRY[name].cls
    module_name, _, attribute = name.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ValueError(
            f"cannot import module {module_name!r} for learner {name!r}: {error}"
        ) from error
    cls = getattr(module, attribute, None)
    if cls is None:
        raise ValueError(f"module {module_name!r} has no attribute {attribute!r}")
    missing = missing_contract(cls)
    if missing:
        raise ValueError(
            f"{name} does not satisfy the learner contract: missing {', '.join(missing)}"
        )
    return cls


def make_learner(name: str, *, low, high, n_outputs: int, seed: int, **hyperparameters):
    """Construct a learner by name or import path with the given box, outputs and seed."""
    cls = resolve(name)
    return cls(low=low, high=high, n_outputs=n_outputs, seed=seed, **hyperparameters)
