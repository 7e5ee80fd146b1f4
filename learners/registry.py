"""Names for learners, so suite files can refer to them (Gymnasium-style registry).

A suite names a learner either by its registered name (``nested``) or by an import path
to the user's own class (``mypackage.module:MyLearner``); both resolve here.
"""

from __future__ import annotations

import importlib
import inspect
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
    problems = contract_problems(cls)
    if problems:
        raise TypeError(f"{cls!r} is not a learner class: {'; '.join(problems)}")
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
    problems = contract_problems(cls)
    if problems:
        raise ValueError(f"{name} does not satisfy the learner contract: {'; '.join(problems)}")
    return cls


#: Keyword arguments every learner constructor takes besides its hyperparameters.
CONSTRUCTOR_KEYWORDS = ("low", "high", "n_outputs", "seed")


def _accepts_any_keyword(signature: inspect.Signature) -> bool:
    return any(p.kind is inspect.Parameter.VAR_KEYWORD for p in signature.parameters.values())


def contract_problems(cls) -> list[str]:
    """What keeps ``cls`` from being a learner class, in words (empty when nothing does).

    Checks that it is a class, has the contract methods and that its constructor accepts the
    keywords ``low``, ``high``, ``n_outputs`` and ``seed``.
    """
    if not isinstance(cls, type):
        return [f"{cls!r} is not a class"]
    problems = []
    missing = missing_contract(cls)
    if missing:
        problems.append(f"missing {', '.join(missing)}")
    signature = inspect.signature(cls)
    if not _accepts_any_keyword(signature):
        absent = [k for k in CONSTRUCTOR_KEYWORDS if k not in signature.parameters]
        if absent:
            problems.append(f"constructor does not accept {', '.join(absent)}")
    return problems


def hyperparameter_defaults(cls) -> dict[str, object]:
    """A learner class's hyperparameters and their defaults (constructor keywords other than
    ``low``, ``high``, ``n_outputs`` and ``seed``; ``inspect.Parameter.empty`` when required)."""
    return {
        name: parameter.default
        for name, parameter in inspect.signature(cls).parameters.items()
        if name not in CONSTRUCTOR_KEYWORDS and parameter.kind is not inspect.Parameter.VAR_KEYWORD
    }


def make_learner(name: str, *, low, high, n_outputs: int, seed: int, **hyperparameters):
    """Construct a learner by name or import path with the given box, outputs and seed.

    Raises:
        ValueError: unknown learner, or a hyperparameter the learner does not take (the
            message lists the ones it does take).
    """
    cls = resolve(name)
    if not _accepts_any_keyword(inspect.signature(cls)):
        known = hyperparameter_defaults(cls)
        unknown = sorted(set(hyperparameters) - set(known))
        if unknown:
            raise ValueError(
                f"learner {name!r} has no hyperparameter {', '.join(unknown)}; "
                f"it takes: {', '.join(known) or 'none'}"
            )
    return cls(low=low, high=high, n_outputs=n_outputs, seed=seed, **hyperparameters)
