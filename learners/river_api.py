"""The project's learners as River estimators: dicts of features in, a number or a dict out.

River (https://riverml.xyz) passes each sample as a dict of named features and, for a
multi-target regressor, a dict of named targets. :class:`LearnerRegressor` (a
``river.base.Regressor``, one output) and :class:`LearnerMultiTargetRegressor` (a
``river.base.MultiTargetRegressor``) wrap any learner of this project, so it can be used with
``river.evaluate.progressive_val_score``, River's pipelines and River's
``check_estimator``::

    from river import datasets, evaluate, metrics
    from learners.river_api import LearnerRegressor

    # Friedman's features are named 0 .. 9 and lie in [0, 1].
    model = LearnerRegressor("nested", features=range(10), low=[0.0] * 10, high=[1.0] * 10)
    stream = datasets.synth.Friedman(seed=1).take(1000)
    print(evaluate.progressive_val_score(stream, model, metrics.MAE()))

The wrapper adds no learning: it turns the feature dict into a vector in ``features`` order,
calls the learner's ``predict_one`` / ``learn_one`` and reads the output back. The learner is
built on the first ``learn_one`` from its name (or class), the box, the number of targets and
the seed; nothing is added to the learner registry.

The box (``low``, ``high``) sets every learner's resolution (the nested network and XCSF clip
inputs to it). Without one the wrapper finds it from the stream: the first ``warm_up``
samples are kept, the box is their range widened by ``margin`` of it on each side, and the
learner is then built and learns them in order (meanwhile ``predict_one`` returns the mean of
the targets so far). :func:`box_from_samples` computes the same box from samples at hand::

    low, high = box_from_samples(datasets.TrumpApproval().take(200), features)

When 10 % or more of a block of 100 learned samples lie outside the box (a wrong box, or
features that drift out of the warm-up's range), a ``UserWarning`` names the share and the
features, once per estimator; ``n_outside_box`` counts those samples.

River's conventions, as its own regressors follow them:

* Before the first ``learn_one``, ``predict_one`` returns 0.0 (``LearnerRegressor``) or one
  0.0 per target when the targets were named, else ``{}`` (``LearnerMultiTargetRegressor``);
  during a warm-up, the mean of the targets learned so far.
* Features not in ``features`` are ignored; a listed feature that is missing (absent or None)
  takes the centre of its range, the value at which a River linear model on standardised
  inputs would count it (zero after scaling). So features may appear and disappear. The first
  sample in which a listed feature is absent while an unlisted one is given (a misspelt name,
  perhaps) raises a ``UserWarning`` naming both, once per estimator.
* Feature values and targets are real numbers (bools and numpy numbers too); a string, even
  "1", is an error, as it would be for River's linear models.
* ``learn_one`` returns None and changes neither ``x`` nor ``y``; ``predict_one`` changes
  nothing; ``clone()`` gives an untrained copy with the same parameters.
"""

from __future__ import annotations

import inspect
import math
import numbers
import warnings
from collections.abc import Mapping, Sequence

import numpy as np

from learners.base import check_box
from learners.registry import contract_problems, hyperparameter_defaults, resolve

try:
    from river import base as river_base
except ImportError as error:  # optional extra
    raise ImportError(
        "learners.river_api needs River: pip install 'oscar-testbed[river]'"
    ) from error


def learner_class(learner) -> type:
    """The learner class for a registered name, a ``package.module:Class`` path or a class.

    Raises:
        ValueError: unknown name or a class that is not a learner.
        TypeError: anything else (an instance, say: the wrapper builds its own learner).
    """
    if isinstance(learner, str):
        return resolve(learner)
    if isinstance(learner, type):
        problems = contract_problems(learner)
        if problems:
            raise ValueError(f"{learner!r} is not a learner class: {'; '.join(problems)}")
        return learner
    raise TypeError(
        f"learner must be a registered name, an import path or a learner class, got {learner!r}"
        " (the wrapper builds the learner itself, with the box and the number of targets)"
    )


def _check_hyperparameters(cls: type, hyperparameters: Mapping | None) -> None:
    if hyperparameters is None:
        return
    if not isinstance(hyperparameters, Mapping):
        raise TypeError(f"hyperparameters must be a mapping or None, got {hyperparameters!r}")
    signature = inspect.signature(cls)
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in signature.parameters.values()):
        return
    known = hyperparameter_defaults(cls)
    unknown = sorted(set(hyperparameters) - set(known))
    if unknown:
        raise ValueError(
            f"learner {cls.__name__} has no hyperparameter {', '.join(map(str, unknown))}; "
            f"it takes: {', '.join(known) or 'none'}"
        )


def _number(value, message: str) -> float:
    """``value`` as a float when it is a real number (a bool or numpy number too, not a
    string), else ValueError(``message``)."""
    if not isinstance(value, (numbers.Real, np.bool_)):
        raise ValueError(message)
    return float(value)


def _bounds(values, features: tuple, name: str) -> np.ndarray:
    """``values`` (a mapping by feature name, or a sequence in feature order) as a vector."""
    if isinstance(values, Mapping):
        missing = [f for f in features if f not in values]
        extra = [k for k in values if k not in features]
        if missing or extra:
            raise ValueError(
                f"{name} must give every feature once: missing {missing}, extra {extra}"
            )
        values = [values[f] for f in features]
    elif not isinstance(values, Sequence) and not isinstance(values, np.ndarray):
        raise TypeError(f"{name} must be a mapping by feature name or a sequence, got {values!r}")
    array = np.asarray(values, dtype=np.float64).ravel()
    if array.size != len(features):
        raise ValueError(f"{name} has {array.size} values for {len(features)} features")
    return array


#: The wrapper warns once when at least this share of a block of learned samples lies
#: outside the box, counted over blocks of ``OUTSIDE_BLOCK`` samples (so a late drift out of
#: the box is caught as soon as an early one).
OUTSIDE_SHARE = 0.1
OUTSIDE_BLOCK = 100
#: The box of a feature absent from every sample the box is found from: centred on 0, where
#: River's linear models count an absent feature.
UNSEEN_BOX = (-1.0, 1.0)


def _names(features) -> tuple:
    if isinstance(features, (str, bytes)) or not isinstance(features, (Sequence, np.ndarray)):
        raise TypeError(f"features must be a sequence of names, got {features!r}")
    names = tuple(features)
    if not names or len(set(names)) != len(names):
        raise ValueError(f"features must be non-empty and unique, got {names}")
    return names


def _check_margin(margin) -> float:
    if isinstance(margin, bool) or not isinstance(margin, numbers.Real):
        raise TypeError(f"margin must be a number, got {margin!r}")
    if not (math.isfinite(margin) and margin > 0):
        raise ValueError(f"margin must be finite and > 0 (a share of each range), got {margin!r}")
    return float(margin)


def _row(x: Mapping, names: tuple) -> np.ndarray:
    """The values of ``names`` in ``x`` as a vector, NaN where missing (absent or None).

    Raises:
        TypeError: ``x`` is not a mapping.
        ValueError: a value is not a number, or is NaN or infinite.
    """
    if not isinstance(x, Mapping):
        raise TypeError(f"x must be a dict of features, got {type(x).__name__}")
    row = np.full(len(names), np.nan)
    for k, name in enumerate(names):
        value = x.get(name)
        if value is None:
            continue
        row[k] = _number(value, f"feature {name!r} is not a number: {value!r}")
        if not math.isfinite(row[k]):
            raise ValueError(f"feature {name!r} is {value!r}; give None for a missing value")
    return row


def _box_of_rows(rows: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The range of each column of ``rows`` (NaN: missing), widened by ``margin`` of it on
    each side; a constant column by ``margin`` of its magnitude (at least ``margin``), a
    column without any value gets ``UNSEEN_BOX``."""
    width = rows.shape[1]
    low, high = np.full(width, UNSEEN_BOX[0]), np.full(width, UNSEEN_BOX[1])
    seen = ~np.all(np.isnan(rows), axis=0)
    if np.any(seen):
        smallest, largest = np.nanmin(rows[:, seen], axis=0), np.nanmax(rows[:, seen], axis=0)
        span = largest - smallest
        magnitude = np.maximum(np.maximum(np.abs(smallest), np.abs(largest)), 1.0)
        pad = margin * np.where(span > 0, span, magnitude)
        low[seen], high[seen] = smallest - pad, largest + pad
    return low, high


def box_from_samples(samples, features: Sequence, margin: float = 0.1) -> tuple[dict, dict]:
    """The box of ``features`` over ``samples``: each feature's range, widened by ``margin``
    of it on each side, as ``(low, high)`` dicts by feature name (the estimators take them).

    The same rule as the estimators' warm-up. A feature that is constant over the samples is
    widened by ``margin`` of its magnitude (at least ``margin``); one absent from every sample
    gets ``UNSEEN_BOX``.

    Args:
        samples: feature dicts, or ``(x, y)`` pairs such as a River dataset yields.
        features: the feature names.
        margin: share of each range added on each side (> 0).

    Raises:
        ValueError: a value is not a number or not finite, or ``samples`` is empty.
    """
    names = _names(features)
    margin = _check_margin(margin)
    rows = []
    for sample in samples:
        is_pair = isinstance(sample, tuple) and len(sample) == 2 and isinstance(sample[0], Mapping)
        rows.append(_row(sample[0] if is_pair else sample, names))
    if not rows:
        raise ValueError("samples is empty: the box needs at least one sample")
    low, high = _box_of_rows(np.array(rows), margin)
    return dict(zip(names, low.tolist(), strict=True)), dict(zip(names, high.tolist(), strict=True))


def _share_list(counts: np.ndarray, names: tuple, total: int, most: int = 5) -> str:
    order = [k for k in np.argsort(-counts, kind="stable") if counts[k]]
    shown = [f"{names[k]!r} ({counts[k] / total:.0%})" for k in order[:most]]
    more = f" and {len(order) - most} more" if len(order) > most else ""
    return ", ".join(shown) + more


class _LearnerEstimator:
    """The dict-to-vector plumbing both River estimators share (see the module docstring)."""

    def _setup(self, learner, features, low, high, seed, hyperparameters, warm_up, margin):
        names = _names(features)
        self._class = learner_class(learner)
        _check_hyperparameters(self._class, hyperparameters)
        if (low is None) != (high is None):
            raise ValueError(
                "give both low and high, or neither (the box is then the range of the first "
                "warm_up samples, widened by margin)"
            )
        if isinstance(warm_up, bool) or not isinstance(warm_up, numbers.Integral) or warm_up < 1:
            raise ValueError(f"warm_up must be a whole number of samples >= 1, got {warm_up!r}")
        _check_margin(margin)
        self._low = self._high = self._centre = None
        if low is not None:
            self._low, self._high = check_box(
                _bounds(low, names, "low"), _bounds(high, names, "high")
            )
            self._centre = (self._low + self._high) / 2.0
        self.learner = learner
        self.features = features
        self.low = low
        self.high = high
        self.seed = seed
        self.hyperparameters = hyperparameters
        self.warm_up = warm_up
        self.margin = margin
        self._names = names
        self._learner = None
        self.n_learned = 0
        #: Learned samples with a feature outside the box (after the box is fixed).
        self.n_outside_box = 0
        self._warned = False  # the misspelt-feature warning is given once
        self._warned_outside = False  # and so is the outside-the-box one
        self._block = [0, 0]  # samples learned in this block, and how many were outside
        self._block_features = np.zeros(len(names), dtype=np.int64)
        self._warm_rows: list = []  # the warm-up's samples (NaN: missing) and targets
        self._warm_targets: list = []

    @property
    def box(self) -> tuple[dict, dict] | None:
        """The box as ``(low, high)`` dicts by feature name; None until a warm-up fixes it."""
        if self._low is None:
            return None
        names = self._names
        low = dict(zip(names, self._low.tolist(), strict=True))
        return low, dict(zip(names, self._high.tolist(), strict=True))

    def _row(self, x: Mapping) -> np.ndarray:
        row = _row(x, self._names)
        if not self._warned and np.isnan(row).any():
            missing = [n for k, n in enumerate(self._names) if np.isnan(row[k]) and n not in x]
            if missing:
                self._warn_if_misspelt(missing, x)
        return row

    def _vector(self, row: np.ndarray) -> np.ndarray:
        """The learner's input: missing features at the centre of their range."""
        return np.where(np.isnan(row), self._centre, row)

    def _warn_if_misspelt(self, missing: list, x: Mapping) -> None:
        unlisted = [key for key in x if key not in self._names]
        if unlisted:
            self._warned = True
            warnings.warn(
                f"features {missing} are missing and take the centre of their range, while "
                f"{unlisted} are given but not among the features: a misspelt name? (said once)",
                UserWarning,
                stacklevel=4,
            )

    def _build(self, n_outputs: int) -> None:
        self._learner = self._class(
            low=self._low,
            high=self._high,
            n_outputs=n_outputs,
            seed=self.seed,
            **dict(self.hyperparameters or {}),
        )

    def _learn(self, row: np.ndarray, target: np.ndarray) -> None:
        """Learn one checked sample, or keep it while the warm-up lasts."""
        self.n_learned += 1
        if self._low is None:
            self._warm_rows.append(row)
            self._warm_targets.append(target)
            if len(self._warm_rows) >= self.warm_up:
                self._fix_box()
            return
        if self._learner is None:
            self._build(target.size)
        self._count_outside(row)
        self._learner.learn_one(self._vector(row), target)

    def _fix_box(self) -> None:
        """End the warm-up: the box from its samples, then the learner learns them in order."""
        self._low, self._high = check_box(*_box_of_rows(np.array(self._warm_rows), self.margin))
        self._centre = (self._low + self._high) / 2.0
        self._build(self._warm_targets[0].size)
        for row, target in zip(self._warm_rows, self._warm_targets, strict=True):
            self._learner.learn_one(self._vector(row), target)
        self._warm_rows, self._warm_targets = [], []

    def _warm_up_mean(self) -> np.ndarray | None:
        """The mean of the targets learned so far while warming up (None when none were)."""
        if not self._warm_targets:
            return None
        return np.mean(self._warm_targets, axis=0)

    def _count_outside(self, row: np.ndarray) -> None:
        outside = (row < self._low) | (row > self._high)  # NaN (missing) is never outside
        self._block[0] += 1
        if outside.any():
            self.n_outside_box += 1
            self._block[1] += 1
            self._block_features += outside
        if self._block[0] < OUTSIDE_BLOCK:
            return
        if not self._warned_outside and self._block[1] >= OUTSIDE_SHARE * OUTSIDE_BLOCK:
            self._warn_outside()
        self._block = [0, 0]
        self._block_features[:] = 0

    def _warn_outside(self) -> None:
        self._warned_outside = True
        count = self._block[1]
        where = _share_list(self._block_features, self._names, OUTSIDE_BLOCK)
        helper = "box_from_samples in learners.river_api computes them from samples"
        if self.low is None:
            cause = (
                f"the box is the range of the first {self.warm_up} samples widened by "
                f"margin={self.margin}, and these features left it (a feature that grows "
                f"with time, such as a date, always does): give low and high that contain the "
                f"data ({helper}), or a longer warm_up or a larger margin"
            )
        else:
            cause = (
                f"give low and high that contain the data ({helper}), or leave both out to "
                "take the range of the first warm_up samples"
            )
        warnings.warn(
            f"{count} of the last {OUTSIDE_BLOCK} samples learned ({count / OUTSIDE_BLOCK:.0%}) "
            f"lie outside the box low/high in features {where}; the learner clips or "
            f"extrapolates such inputs and its resolution is set by the box. To fix: {cause} "
            "(said once)",
            UserWarning,
            stacklevel=5,
        )

    def stats(self) -> dict[str, float]:
        """The wrapped learner's ``stats()`` (empty before it is built: before the first
        ``learn_one``, or until the warm-up ends)."""
        return {} if self._learner is None else dict(self._learner.stats())


class LearnerRegressor(_LearnerEstimator, river_base.Regressor):
    """A project learner as a River regressor with one target (see the module docstring).

    Args:
        learner: a registered learner name (``"nested"``), a ``package.module:Class`` import
            path, or a learner class; built on the first ``learn_one``.
        features: the feature names, in the order of the learner's input vector.
        low, high: the input box: a mapping by feature name, or a sequence in ``features``
            order (units of the features). Both None (the default): the range of the first
            ``warm_up`` samples, widened by ``margin`` of it on each side.
        seed: the learner's seed.
        hyperparameters: keyword hyperparameters of the learner (a mapping, or None for its
            defaults).
        warm_up: without a box, the samples kept to find it; the learner is built after
            them and learns them in order (meanwhile ``predict_one`` gives their mean).
        margin: without a box, the share of each feature's warm-up range added on each side.
    """

    def __init__(
        self,
        learner,
        features: Sequence,
        low=None,
        high=None,
        seed: int = 0,
        hyperparameters: Mapping | None = None,
        warm_up: int = 100,
        margin: float = 0.1,
    ) -> None:
        self._setup(learner, features, low, high, seed, hyperparameters, warm_up, margin)

    def learn_one(self, x, y) -> None:
        """Learn one sample (``y`` a number)."""
        row = self._row(x)
        target = _number(y, f"y must be a finite number, got {y!r}")
        if not math.isfinite(target):
            raise ValueError(f"y must be a finite number, got {y!r}")
        self._learn(row, np.array([target]))

    def predict_one(self, x) -> float:
        """The learner's prediction; 0.0 before the first ``learn_one``, the targets' mean
        during a warm-up."""
        row = self._row(x)
        if self._learner is None:
            mean = self._warm_up_mean()
            return 0.0 if mean is None else float(mean[0])
        return float(self._learner.predict_one(self._vector(row))[0])

    @classmethod
    def _unit_test_params(cls):
        yield {"learner": "kohonen", "features": ("a", "b"), "low": (0.0, 0.0), "high": (1, 1)}


class LearnerMultiTargetRegressor(_LearnerEstimator, river_base.MultiTargetRegressor):
    """A project learner as a River multi-target regressor (see the module docstring).

    Args:
        learner: a registered learner name (``"nested"``), a ``package.module:Class`` import
            path, or a learner class; built on the first ``learn_one`` with one output per
            target.
        features: the feature names, in the order of the learner's input vector.
        low, high: the input box: a mapping by feature name, or a sequence in ``features``
            order (units of the features). Both None (the default): the range of the first
            ``warm_up`` samples, widened by ``margin`` of it on each side.
        targets: the target names, in the order of the learner's output vector; None takes
            them from the first ``learn_one``'s ``y`` (in its order). Every later ``y`` must
            have exactly these keys.
        seed: the learner's seed.
        hyperparameters: keyword hyperparameters of the learner (a mapping, or None for its
            defaults).
        warm_up: without a box, the samples kept to find it; the learner is built after
            them and learns them in order (meanwhile ``predict_one`` gives their mean).
        margin: without a box, the share of each feature's warm-up range added on each side.
    """

    def __init__(
        self,
        learner,
        features: Sequence,
        low=None,
        high=None,
        targets: Sequence | None = None,
        seed: int = 0,
        hyperparameters: Mapping | None = None,
        warm_up: int = 100,
        margin: float = 0.1,
    ) -> None:
        self._setup(learner, features, low, high, seed, hyperparameters, warm_up, margin)
        if targets is not None:
            names = tuple(targets)
            if isinstance(targets, (str, bytes)) or not names or len(set(names)) != len(names):
                raise ValueError(
                    f"targets must be a non-empty sequence of unique names: {targets!r}"
                )
        self.targets = targets
        self._targets = None if targets is None else tuple(targets)

    def learn_one(self, x, y) -> None:
        """Learn one sample (``y`` a dict with a number for every target)."""
        row = self._row(x)
        if not isinstance(y, Mapping) or not y:
            raise ValueError(f"y must be a non-empty dict of targets, got {y!r}")
        names = self._targets if self._targets is not None else tuple(y)
        if set(y) != set(names):
            raise ValueError(f"y must have exactly the targets {list(names)}, got {list(y)}")
        message = f"every target must be a finite number, got {y!r}"
        target = np.array([_number(y[name], message) for name in names])
        if not np.all(np.isfinite(target)):
            raise ValueError(f"every target must be a finite number, got {y!r}")
        self._targets = names
        self._learn(row, target)

    def predict_one(self, x) -> dict:
        """A number per target; before the first ``learn_one``, 0.0 per named target (or {});
        during a warm-up, the targets' means."""
        row = self._row(x)
        if self._learner is None:
            mean = self._warm_up_mean()
            if mean is None:
                return {name: 0.0 for name in self._targets or ()}
            return {name: float(v) for name, v in zip(self._targets, mean, strict=True)}
        values = self._learner.predict_one(self._vector(row))
        return {name: float(v) for name, v in zip(self._targets, values, strict=True)}

    @classmethod
    def _unit_test_params(cls):
        yield {"learner": "kohonen", "features": ("a", "b"), "low": (0.0, 0.0), "high": (1, 1)}
