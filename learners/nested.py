"""The nested network (seed paper, section II) as an online learner on numpy vectors.

The input box is split recursively into 2^n equal children; every node holds a local
approximator trained by all samples routed through it, prediction uses the deepest node
on the input's path, a subspace whose error stays above the threshold becomes a child, and
a node whose prequential error departs from its history is chopped down (subtree removed,
pre-change samples of its region dropped, node refitted from its own map); a change of the
whole map keeps the partition instead, every node refitted on its parent's new map
(``NestedTree.refresh``). See
``learners.nested_tree`` for the geometry and bookkeeping, ``learners.node_models`` for
the node approximators and ``learners.change_detection`` for the detector.

Example:
    >>> import numpy as np
    >>> net = NestedNetwork(low=[0, 0], high=[1, 1], n_outputs=1, seed=0)
    >>> net.predict_one(np.array([0.5, 0.5]))
    array([0.])
    >>> rng = np.random.default_rng(0)
    >>> for x in rng.uniform(0, 1, (2000, 2)):
    ...     net.learn_one(x, np.array([np.sin(3 * x[0]) * x[1]]))
    >>> bool(abs(net.predict_one(np.array([0.3, 0.7]))[0] - np.sin(0.9) * 0.7) < 0.01)
    True
"""

from __future__ import annotations

import inspect
import pickle

import numpy as np

from learners.base import check_box, check_vector
from learners.change_detection import RunDetectorBank, evidence_scale
from learners.nested_core import BAD_X, CLIPPED, CompiledLinearNodes, CompiledTree, supported
from learners.nested_tree import NestedTree
from learners.node_models import FeedForwardNodes, LinearNodes
from learners.regime import COARSE as COARSE_REGIME
from learners.regime import SAMPLES, FitWatch
from learners.regime import SEED as SEED_REGIME
from learners.registry import (
    HyperparameterError,
    check_choice,
    check_flag,
    check_integer,
    check_number,
    register,
)
from learners.shrinkage import CANDIDATES, MEMORY, PRIOR_BOUNDS, PathShrinkage

NODE_MODELS = ("linear", "ff")
CORES = ("compiled", "numpy")
REGIMES = ("auto", "seed", "coarse")
#: Former names of regimes, still accepted: "noisy" is "coarse" (what ``regime="auto"``
#: detects is a tree that stays coarse for its split threshold, noisy outputs or not).
FORMER_REGIMES = {"noisy": "coarse"}
#: Hyperparameters for a tree that stays coarse for its split threshold (noisy outputs,
#: a rough function) and drift, e.g. River's FriedmanDrift: early splits, forgetting, and
#: the shrinkage and prior chosen online, with the chop back to the root
#: (``learners.shrinkage``). Each of them hurts the noise-free reach task, where the
#: defaults stay the seed's (docs/measurements/friedman.md).
COARSE = {
    "min_samples_split": 4,
    "forgetting": 0.998,
    "shrinkage": "auto",
    "prior_variance": "auto",
}
NOISY = COARSE  # its former name


class NestedNetwork:
    """Nested network with linear (default) or feed-forward node models.

    Changes missed by design (docs/guide/nested-network.md; measured by
    ``benchmarks/measure_detection.py`` with 5 inputs, 3 outputs and the defaults): the
    detector tolerates a rise of a node's typical squared error by ``detector_delta`` nats
    (1: a factor of about 2.7), so a global change small against the output noise sigma is
    not chopped. With i.i.d. inputs a change of RMS about a per output was chopped 68-474 samples
    after it at a >= 2 sigma and missed at a <= 1.5 sigma; with bursts of 40 samples it was
    chopped after 917-5,815 samples at a >= 5 sigma and missed at a <= 2 sigma. Gradual drift
    is not detected (``forgetting`` is for it), and the chop back to the root fires only when
    the root alone predicts as well as the tree.

    Args:
        low, high: the input box (input units); inputs outside it are clipped into it.
        n_outputs: output dimension.
        seed: seeds the feed-forward nets' initial weights (linear nodes use none).
        max_depth: depth of the bins (a node has at most this depth).
        node_model: "linear" (recursive least squares) or "ff" (5-hidden-unit tanh nets,
            conjugate gradient); None = the class default.
        split_threshold: absolute split level of a subspace's mean squared error, summed
            over outputs (output units^2); None = relative.
        split_threshold_relative: split level as a fraction of the total output variance
            seen so far (used when ``split_threshold`` is None).
        min_samples_split: stored samples a subspace needs to split; None = 2 (n + 1).
        prior_variance: linear nodes' prior parameter variance (ridge towards the parent's
            map with penalty 1 / prior_variance, in local coordinates), or "auto": set for
            each new node from the chosen shrinkage, 1 / lambda within
            ``learners.shrinkage.PRIOR_BOUNDS`` (needs ``shrinkage="auto"``).
        shrinkage: how far the prediction trusts each node's refinement of its parent's
            map (``learners.shrinkage``; linear nodes): 0 = the deepest node's map (the
            seed), a number lambda > 0 fixes it, "auto" chooses it online among
            ``learners.shrinkage.CANDIDATES`` by prequential squared error and, with
            ``chop``, also chops the tree back to its root when the root alone predicts as
            well as the tree (a global change). The default is 0 by measurement: on the
            noise-free reach task the other choices raised e3 before the drift or lost the
            refocus recovery (``quick``, fast camera, 2 seeds: 0.325 mm with 0; 0.33 with 0.03,
            refocus recovered in one cell of two; 0.40 with 0.3; 0.49 with "auto" and the
            automatic prior, also one of two; docs/development/decisions.md),
            while on noisy streams "auto" lowers the error (``COARSE``;
            docs/measurements/friedman.md).
        shrinkage_memory: samples over which the candidates' squared errors are faded.
        regime: "auto" (default), "seed" or "coarse" ("noisy", its former name, is
            accepted). "coarse" replaces each of ``min_samples_split``, ``forgetting``,
            ``shrinkage`` and ``prior_variance`` left at its default by ``COARSE``'s
            value; "seed" keeps them; "auto" starts as "seed" and switches to "coarse"
            mid-stream when, after ``regime_samples`` samples, no node has fitted to
            within 10 x the split threshold (``learners.regime``). That is what it
            detects, not noise: noisy outputs and a rough noise-free function both leave
            the seed's tree coarse for its threshold. Linear nodes only ("auto" is "seed"
            for feed-forward nodes).
        regime_samples: the samples "auto" waits for a node fitting that well.
        forgetting: RLS forgetting factor in (0, 1], applied per sample routed through a
            node, so a node forgets in units of its *own* samples (0.998: a memory of
            about 500 of them). The default 1 (no forgetting) is measured: 0.998 tracks
            gradual global drift better (``regime="seed"``, FriedmanDrift seeds 42-44, mean
            prequential MAE of ``nested_mae`` in benchmarks/bench_friedman.py: gra 2.25 vs
            2.54, gsg 2.53 vs 2.68) but made the detector chop 3 of 6 stationary reach
            cells of the ``paper`` suite (0 of 6 with 1), and the reach task's refocus was
            not recovered with either (docs/development/decisions.md).
        max_samples: cap on stored samples (oldest evicted first).
        chop: enable chop-down.
        detector_delta, detector_threshold, detector_clip, detector_memory,
        detector_warmup, detector_gap, detector_run, detector_trained, detector_quorum,
        detector_alone, detector_window:
            the chop-down detector per node (``learners.change_detection.RunDetectorBank``):
            Page-Hinkley on runs of consecutive samples (a burst, a trial) of the log
            error relative to the node's own history in the same subspace, confirmed
            by the deepest node's; a change is confirmed when ``detector_quorum``
            detectors are alarmed at once (each with evidence in the last
            ``detector_window`` samples), and their lowest common ancestor is chopped
            (the root for a global change), or when one detector's statistic passes
            ``detector_alone``. delta, threshold, alone and clip in nats of evidence (at
            three outputs; with fewer, the evidence is divided by
            ``learners.change_detection.evidence_scale``, 2.3 for one); memory (of the
            references) in samples; warmup in runs; gap (largest spacing within a run)
            and run (most samples in a run) in samples; trained: samples a subspace
            must have seen before its errors count (fewer: the map extrapolates there).
        ff_hidden, ff_retrain_every, ff_maxiter, ff_max_train: feed-forward nodes' hidden
            units, samples between retrainings, CG iterations, and most recent samples a
            retraining uses.
        core: "compiled" (numba kernels for the per-sample path, ``learners.nested_core``;
            used for linear nodes when 2^n <= 1024 and n * max_depth <= 62, else the
            reference) or "numpy" (the reference implementation, ``NestedTree``).
    """

    default_node_model = "linear"

    def __init__(
        self,
        *,
        low,
        high,
        n_outputs: int,
        seed: int = 0,
        max_depth: int = 6,
        node_model: str | None = None,
        split_threshold: float | None = None,
        split_threshold_relative: float = 1e-3,
        min_samples_split: int | None = None,
        prior_variance: float | str = 100.0,
        shrinkage: float | str = 0.0,
        shrinkage_memory: int = MEMORY,
        regime: str = "auto",
        regime_samples: int = SAMPLES,
        forgetting: float = 1.0,
        max_samples: int = 100_000,
        chop: bool = True,
        detector_delta: float = 1.0,
        detector_threshold: float = 8.0,
        detector_quorum: int = 3,
        detector_alone: float = 40.0,
        detector_window: int = 400,
        detector_clip: float = 4.0,
        detector_memory: int = 100,
        detector_warmup: int = 5,
        detector_gap: int = 5,
        detector_run: int = 40,
        detector_trained: int = 3,
        ff_hidden: int = 5,
        ff_retrain_every: int = 25,
        ff_maxiter: int = 50,
        ff_max_train: int = 2000,
        core: str = "compiled",
    ):
        self.low, self.high, self.n_outputs, self.seed = low, high, n_outputs, seed
        self.max_depth = max_depth
        self.node_model = node_model
        self.split_threshold = split_threshold
        self.split_threshold_relative = split_threshold_relative
        self.min_samples_split = min_samples_split
        self.prior_variance = prior_variance
        self.shrinkage = shrinkage
        self.shrinkage_memory = shrinkage_memory
        self.regime = FORMER_REGIMES.get(regime, regime) if isinstance(regime, str) else regime
        self.regime_samples = regime_samples
        self.forgetting = forgetting
        self.max_samples = max_samples
        self.chop_down = chop
        self.detector_delta = detector_delta
        self.detector_threshold = detector_threshold
        self.detector_quorum = detector_quorum
        self.detector_alone = detector_alone
        self.detector_window = detector_window
        self.detector_clip = detector_clip
        self.detector_memory = detector_memory
        self.detector_warmup = detector_warmup
        self.detector_gap = detector_gap
        self.detector_run = detector_run
        self.detector_trained = detector_trained
        self.ff_hidden = ff_hidden
        self.ff_retrain_every = ff_retrain_every
        self.ff_maxiter = ff_maxiter
        self.ff_max_train = ff_max_train
        self.core = core
        self._tree: NestedTree | None = None
        self._n_clipped = 0
        self._n_clipped_predict = 0
        self._check_hyperparameters()

    def _check_hyperparameters(self) -> None:
        """Refuse a bad setting now: the tree is built at the first sample, and a suite is
        validated by constructing its learners (``learners.registry``)."""
        n_inputs = len(check_box(self.low, self.high)[0])
        check_integer("n_outputs", self.n_outputs, 1)
        check_integer("max_depth", self.max_depth, 0, 64)
        if self.node_model is not None:
            check_choice("node_model", self.node_model, NODE_MODELS)
        if self.split_threshold is not None:
            check_number("split_threshold", self.split_threshold, 0.0)
        check_number("split_threshold_relative", self.split_threshold_relative, 0.0)
        if self.min_samples_split is not None:
            check_integer("min_samples_split", self.min_samples_split, 1)
        for name, value in (("prior_variance", self.prior_variance), ("shrinkage", self.shrinkage)):
            if isinstance(value, str):
                check_choice(name, value, ("auto",))
            else:
                check_number(name, value, 0.0, low_open=name == "prior_variance")
        check_choice("regime", self.regime, REGIMES)
        check_number("forgetting", self.forgetting, 0.0, 1.0, low_open=True)
        check_flag("chop", self.chop_down)
        for name in ("detector_threshold", "detector_alone", "detector_clip"):
            check_number(name, getattr(self, name), 0.0, low_open=True)
        check_number("detector_delta", self.detector_delta, 0.0)
        at_least = {"shrinkage_memory": 1, "regime_samples": 1, "max_samples": 1}
        at_least |= {f"detector_{name}": 1 for name in ("quorum", "window", "memory", "run")}
        at_least |= {"detector_warmup": 0, "detector_gap": 0, "detector_trained": 0}
        at_least |= {f"ff_{name}": 1 for name in ("hidden", "retrain_every", "maxiter")}
        at_least |= {"ff_max_train": 1}
        for name, low in at_least.items():
            check_integer(name, getattr(self, name), low)
        check_choice("core", self.core, CORES)
        # The combinations, as _build will use them (e.g. prior_variance="auto" needs
        # shrinkage="auto", which regime="coarse" may supply).
        kind = self.node_model or self.default_node_model
        if self.regime == COARSE_REGIME and kind != "linear":
            raise HyperparameterError(
                "regime", 'regime="coarse" needs linear nodes (node_model="linear")'
            )
        changes = self._coarse_values() if kind == "linear" else {}
        self._settings(kind, n_inputs, changes if self.regime == COARSE_REGIME else {})
        if self.regime == "auto" and changes:
            self._settings(kind, n_inputs, changes)

    # -- state ------------------------------------------------------------------------

    @property
    def tree(self) -> NestedTree:
        """The tree (created on first use)."""
        if self._tree is None:
            self._tree = self._build()
        return self._tree

    def _build(self) -> NestedTree:
        low, high = check_box(self.low, self.high)
        n_inputs, n_outputs = len(low), int(self.n_outputs)
        if n_outputs < 1:
            raise ValueError(f"n_outputs must be >= 1, got {self.n_outputs}")
        if not 0 <= int(self.max_depth) <= 64:
            raise ValueError(f"max_depth must be in [0, 64], got {self.max_depth}")
        depth = int(self.max_depth)
        kind = self.node_model or self.default_node_model
        if self.core not in CORES:
            raise ValueError(f"core must be one of {CORES}, got {self.core!r}")
        compiled = self.core == "compiled" and kind == "linear" and supported(n_inputs, depth)
        if self.regime not in REGIMES:
            raise ValueError(f"regime must be one of {REGIMES}, got {self.regime!r}")
        if self.regime == COARSE_REGIME and kind != "linear":
            raise ValueError('regime="coarse" needs linear nodes (node_model="linear")')
        changes = self._coarse_values() if kind == "linear" else {}
        coarse_now = self.regime == COARSE_REGIME
        settings = self._settings(kind, n_inputs, changes if coarse_now else {})
        fit_watch = coarse = None
        if self.regime == "auto" and changes:
            fit_watch = FitWatch(self.regime_samples)
            coarse = self._settings(kind, n_inputs, changes)
            coarse.pop("prior_variance")  # set by the tree (``auto_prior``) or unchanged
        if kind == "linear":
            model = (CompiledLinearNodes if compiled else LinearNodes)(
                n_inputs,
                n_outputs,
                prior_variance=settings.pop("prior_variance"),
                forgetting=settings.pop("forgetting"),
            )
            max_train = self.max_samples
        elif kind == "ff":
            model = FeedForwardNodes(
                n_inputs,
                n_outputs,
                hidden=self.ff_hidden,
                retrain_every=self.ff_retrain_every,
                maxiter=self.ff_maxiter,
                rng=np.random.default_rng(np.random.SeedSequence(self.seed)),
            )
            max_train = self.ff_max_train
        else:
            raise ValueError(f"node_model must be one of {NODE_MODELS}, got {kind!r}")
        detectors = None
        if self.chop_down:
            detectors = RunDetectorBank(
                delta=self.detector_delta,
                threshold=self.detector_threshold,
                quorum=self.detector_quorum,
                alone=self.detector_alone,
                window=self.detector_window,
                clip=self.detector_clip,
                memory=self.detector_memory,
                warmup=self.detector_warmup,
                gap=self.detector_gap,
                run_length=self.detector_run,
                trained=self.detector_trained,
                scale=evidence_scale(n_outputs),
                n_subspaces=1 << n_inputs,
            )
        for model_setting in ("prior_variance", "forgetting"):
            settings.pop(model_setting, None)
        return (CompiledTree if compiled else NestedTree)(
            low,
            high,
            n_outputs,
            model=model,
            detectors=detectors,
            max_depth=self.max_depth,
            split_threshold=self.split_threshold,
            split_threshold_relative=self.split_threshold_relative,
            max_samples=self.max_samples,
            max_train=max_train,
            **settings,
            fit_watch=fit_watch,
            coarse=coarse,
        )

    def _coarse_values(self) -> dict:
        """``COARSE``'s value for each of its hyperparameters left at its default."""
        defaults = inspect.signature(NestedNetwork.__init__).parameters
        values = {
            name: value
            for name, value in COARSE.items()
            if getattr(self, name) == defaults[name].default
        }
        if values.get("shrinkage", self.shrinkage) != "auto":  # the prior needs it
            values.pop("prior_variance", None)
        return values

    def _settings(self, kind: str, n_inputs: int, values: dict) -> dict:
        """The tree's split size, forgetting and shrinkage, and the first node's prior,
        from the hyperparameters with ``values`` in place of some."""
        hyper = {name: getattr(self, name) for name in COARSE} | values
        min_samples = hyper["min_samples_split"]
        shrinkage = self._shrinkage(kind, hyper["shrinkage"])
        chosen = shrinkage is not None and shrinkage.n_candidates > 1  # "auto"
        auto_prior = self._auto_prior(hyper["prior_variance"], chosen)
        return {
            "min_samples_split": 2 * (n_inputs + 1) if min_samples is None else min_samples,
            "forgetting": hyper["forgetting"],
            "shrinkage": shrinkage,
            "auto_prior": auto_prior,
            "root_chop": self.chop_down and chosen,
            "prior_variance": PRIOR_BOUNDS[1] if auto_prior else hyper["prior_variance"],
        }

    @staticmethod
    def _auto_prior(value, chosen_shrinkage: bool) -> bool:
        """Whether ``prior_variance`` is "auto" (which needs ``shrinkage="auto"``)."""
        if isinstance(value, str):
            if value != "auto":
                raise ValueError(f'prior_variance must be "auto" or a number > 0, got {value!r}')
            if not chosen_shrinkage:
                raise ValueError('prior_variance="auto" needs shrinkage="auto" (it is 1 / lambda)')
            return True
        if not float(value) > 0:
            raise ValueError(f'prior_variance must be "auto" or a number > 0, got {value!r}')
        return False

    def _shrinkage(self, kind: str, value) -> PathShrinkage | None:
        """A ``shrinkage`` hyperparameter as a ``PathShrinkage`` (None: the seed's
        deepest-node prediction)."""
        if isinstance(value, str):
            if value != "auto":
                raise ValueError(f'shrinkage must be "auto" or a number >= 0, got {value!r}')
            candidates = CANDIDATES
        else:
            if not float(value) >= 0:
                raise ValueError(f'shrinkage must be "auto" or a number >= 0, got {value!r}')
            if float(value) == 0:
                return None
            candidates = (float(value),)
        if kind != "linear":  # feed-forward nodes have no RLS variance to shrink by
            raise ValueError(f"shrinkage {value!r} needs linear nodes (node_model='linear')")
        return PathShrinkage(candidates, self.shrinkage_memory)

    def _clipped(self, x) -> tuple[np.ndarray, bool]:
        """``x`` validated (``check_vector``'s rules) and clipped into the box."""
        tree = self.tree
        array = np.array(x, dtype=np.float64)
        # Fast path for the common good vector; check_vector words the error otherwise.
        if array.shape != (tree.n_inputs,) or not np.isfinite(array).all():
            check_vector(x, tree.n_inputs, "x")
        if (array < tree.low).any() or (array > tree.high).any():
            return np.minimum(np.maximum(array, tree.low), tree.high), True
        return array, False

    # -- the learner contract ---------------------------------------------------------

    def predict_one(self, x: np.ndarray) -> np.ndarray:
        """Prediction (n_outputs,) at ``x`` (n_inputs,); zeros before any learning."""
        tree = self._tree if self._tree is not None else self.tree
        if type(tree) is CompiledTree:
            array = np.asarray(x, dtype=np.float64)
            if array.shape == tree.x_shape:
                status, prediction = tree.predict_raw(array)
                if status >= 0:
                    self._n_clipped_predict += status
                    return prediction
            check_vector(x, tree.n_inputs, "x")  # raises, naming what is wrong
        x, was_clipped = self._clipped(x)
        self._n_clipped_predict += was_clipped
        return tree.predict(x)

    def learn_one(self, x: np.ndarray, y: np.ndarray) -> None:
        """Learn one sample; raises ValueError (learner unchanged) on bad input."""
        tree = self._tree if self._tree is not None else self.tree
        if type(tree) is CompiledTree:
            x_array = np.asarray(x, dtype=np.float64)
            y_array = np.asarray(y, dtype=np.float64)
            if x_array.shape == tree.x_shape and y_array.shape == tree.y_shape:
                status = tree.learn_raw(x_array, y_array)
                if status >= 0:
                    self._n_clipped += status & CLIPPED
                    return
                if status == BAD_X:
                    check_vector(x, tree.n_inputs, "x")
            check_vector(x, tree.n_inputs, "x")
            check_vector(y, tree.n_outputs, "y")  # one of these raises
        x, was_clipped = self._clipped(x)
        y = np.array(y, dtype=np.float64)
        if y.shape != (self.tree.n_outputs,) or not np.isfinite(y).all():
            check_vector(y, self.tree.n_outputs, "y")
        self._n_clipped += was_clipped
        self.tree.learn(x, y)

    def stats(self) -> dict[str, float]:
        """Counts and sizes: nodes (total and by depth), bins, samples, memory, events, the
        shrinkage lambda in use and the regime (``learners.regime``)."""
        tree = self.tree
        watch = tree.fit_watch
        depths = np.bincount(
            [tree.depth[n] for n in tree.live_nodes()], minlength=tree.max_depth + 1
        )
        result = {
            "n_nodes": float(len(tree.node_of_key)),
            "n_samples": float(tree.n_live),
            "memory_bytes": float(self._memory_bytes()),
            "n_bins": float(len(tree.bins)),
            "n_learned": float(tree.time),
            "n_splits": float(tree.n_splits),
            "n_chops": float(tree.n_chops),
            "n_clipped": float(self._n_clipped),
            "n_clipped_predict": float(self._n_clipped_predict),
            "max_depth_reached": float(np.flatnonzero(depths).max()),
            # The lambda that predicts (learners.shrinkage); 0 = the deepest node's map.
            "shrinkage": 0.0 if tree.shrinkage is None else tree.shrinkage.chosen(),
            # learners.regime: 1 once in the coarse regime (no node fitted within 10 x
            # the split threshold, or regime="coarse"); the sample "auto" decided at.
            "coarse": float(self.regime_in_use == COARSE_REGIME),
            "regime_decided_at": float(0 if watch is None else watch.decided_at),
        }
        result.update({f"nodes_depth_{d}": float(count) for d, count in enumerate(depths)})
        return result

    def _memory_bytes(self) -> int:
        """Bytes of what is stored and of the tree (not of buffer capacity)."""
        tree = self.tree
        n_nodes = len(tree.node_of_key)
        # A stored sample: x, y and its time (8 B each) plus its slot id in its bin's list.
        samples = tree.n_live * (8 * (tree.n_inputs + tree.n_outputs + 1) + 8)
        detectors = 0 if tree.detectors is None else tree.detectors.nbytes(n_nodes)
        # Python containers, estimated per entry (exact sizing would cost a full scan):
        # a bin ~ 200 B (dict entries, list, link), a node ~ 600 B.
        containers = 200 * len(tree.bins) + 600 * n_nodes
        nodes = n_nodes * (tree.model.node_bytes + tree.table_bytes)
        return samples + nodes + detectors + containers

    @property
    def regime_in_use(self) -> str:
        """ "seed" or "coarse" (``learners.regime``), or "undecided" while
        ``regime="auto"`` watches whether some node fits."""
        watch = self.tree.fit_watch
        if watch is not None:
            return watch.decision
        return COARSE_REGIME if self.regime == COARSE_REGIME else SEED_REGIME

    @property
    def events(self) -> list[dict[str, int]]:
        """Chop-down events, oldest first: dicts with "sample" (learn count at the chop),
        "onset" (the estimated change point: the region's samples learned at or before it
        were dropped), "depth", "nodes_removed" and "samples_dropped"."""
        return self.tree.events

    # -- extras -----------------------------------------------------------------------

    def chop(self, x, depth: int | None = None, onset: int | None = None) -> dict[str, int]:
        """Chop down by hand: the node at ``depth`` (None = deepest) on ``x``'s path,
        dropping its region's samples learned at or before sample ``onset`` (None = all)."""
        x, _ = self._clipped(x)
        tree = self.tree
        nodes = tree.path(tree.bin_key(x.tolist()))
        node = nodes[-1] if depth is None else nodes[min(int(depth), len(nodes) - 1)]
        return tree.chop(node, tree.time if onset is None else int(onset))

    def save(self, path) -> None:
        """Write the whole learner (hyperparameters and state) to ``path`` (pickle)."""
        with open(path, "wb") as file:
            pickle.dump(self, file, protocol=pickle.HIGHEST_PROTOCOL)

    @classmethod
    def load(cls, path) -> NestedNetwork:
        """Read a learner written by ``save`` (a pickle: load only files you trust)."""
        with open(path, "rb") as file:
            learner = pickle.load(file)
        if not isinstance(learner, cls):
            raise ValueError(f"{path} holds a {type(learner).__name__}, not a {cls.__name__}")
        return learner


class NestedFeedForward(NestedNetwork):
    """The seed paper's nested feed-forward network: ``NestedNetwork`` with ff nodes."""

    default_node_model = "ff"


register(
    "nested",
    NestedNetwork,
    "Nested network (seed paper): 2^n-ary tree of recursive-least-squares linear maps "
    "with split on subspace error and Page-Hinkley chop-down.",
)
register(
    "nested-ff",
    NestedFeedForward,
    "Nested feed-forward network (seed paper): the nested tree with 5-hidden-unit "
    "conjugate-gradient nets per node.",
)
