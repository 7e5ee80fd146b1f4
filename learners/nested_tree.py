"""The nested network's tree: 2^n-ary box subdivision, bins of samples, split and chop-down.

Geometry. With ``D = max_depth`` every dimension of the input box is cut into ``2^D`` equal
cells by the edges ``edge(c) = low + (high - low) * c / 2^D`` (``edge(2^D) = high``); a
node at depth d is a block of ``2^(D-d)`` cells per dimension, so a child's box is exactly
its parent's index-th half-product (all boxes share the same edges, no rounding drift).
A point's cell coordinates ``c_k`` give its whole index path at once: the child index at
depth d has bit k set iff bit ``D-1-d`` of ``c_k`` is set (x_k >= that box's midpoint).
The index path interleaved into one integer is the point's *bin key*; the key of its
ancestor at depth d is ``bin_key >> n (D - d)``. Lookup is at most D dict probes.

Bookkeeping. A bin (a depth-D cell holding at least one stored sample) is linked to the
deepest existing node containing it; each node groups its bins by its child index, so a
split moves exactly one group. Samples live in ring-buffer arrays (oldest evicted first
at ``max_samples``); each bin lists its sample slots in arrival order, in a list or, once
it holds ``DEQUE_AT`` samples, a deque (``slot_list``).
"""

from __future__ import annotations

from collections import deque
from itertools import islice

import numpy as np

from learners.change_detection import QUORUM_REACHED, RunDetectorBank
from learners.regime import COARSE, FitWatch
from learners.shrinkage import PathShrinkage

#: Samples from which a bin keeps its slots in a deque instead of a list. An eviction
#: removes a bin's oldest (first) slot: O(length) in a list, O(1) in a deque. With 10^5
#: samples in one bin (inputs that repeat one point: the "point" stream of
#: benchmarks/bench_nested.py, splits off) lists made learn_one cost 23.8 us against 5.8
#: at 10^3 stored, deques 6.0 against 6.0. But an empty deque takes 760 bytes against a
#: list's 64, and most bins hold one sample or a few.
DEQUE_AT = 64


def slot_list(slots: list[int]) -> list[int] | deque[int]:
    """A bin's container for ``slots`` (arrival order): a deque from ``DEQUE_AT`` on."""
    return deque(slots) if len(slots) >= DEQUE_AT else slots


class NestedTree:
    """Tree, bins and samples of one nested network (used through ``NestedNetwork``).

    Args:
        low, high: the input box (validated float vectors).
        n_outputs: output dimension.
        model: node approximators (``LinearNodes`` or ``FeedForwardNodes``).
        detectors: change detectors per node, or None to disable chop-down.
        max_depth: depth of the bins.
        split_threshold: absolute split level of a subspace's mean squared error (summed
            over outputs), or None to use ``split_threshold_relative`` x the total output
            variance seen so far.
        min_samples_split: stored samples a subspace needs before it may split.
        max_samples: cap on stored samples.
        max_train: most recent samples a refit (feed-forward retraining) uses.
        shrinkage: the prediction's shrinkage along the path (``learners.shrinkage``;
            linear nodes), or None to predict with the deepest node (the seed).
        auto_prior: set each new node's prior variance from ``shrinkage``.
        root_chop: chop back to the root when the subtree stopped paying (``shrinkage``).
        fit_watch: the regime's watch (``learners.regime``), or None when it is fixed.
        coarse: ``retune``'s arguments for the coarse regime (with ``fit_watch``).
    """

    def __init__(
        self,
        low,
        high,
        n_outputs,
        *,
        model,
        detectors: RunDetectorBank | None,
        max_depth,
        split_threshold,
        split_threshold_relative,
        min_samples_split,
        max_samples,
        max_train,
        shrinkage: PathShrinkage | None,
        auto_prior: bool,
        root_chop: bool,
        fit_watch: FitWatch | None,
        coarse: dict | None,
    ):
        self.low, self.high = low, high
        self.n_inputs, self.n_outputs = len(low), int(n_outputs)
        self.max_depth = int(max_depth)
        self.n_children = 1 << self.n_inputs
        self.model, self.detectors = model, detectors
        self.split_threshold = split_threshold
        self.split_threshold_relative = float(split_threshold_relative)
        self.min_samples_split = int(min_samples_split)
        self.max_samples = int(max_samples)
        self.max_train = int(max_train)
        if (auto_prior or root_chop) and shrinkage is None:
            raise ValueError("auto_prior and root_chop need a shrinkage")
        self.shrinkage, self.auto_prior, self.root_chop = shrinkage, auto_prior, root_chop
        if (fit_watch is None) != (coarse is None):
            raise ValueError("fit_watch and coarse come together")
        self.fit_watch, self.coarse = fit_watch, coarse
        n, depth = self.n_inputs, self.max_depth
        self._cells = 1 << depth
        self._low, self._width = low.tolist(), (high - low).tolist()
        # spread[c]: the bits of c moved to positions 0, n, 2n, ... (interleaving table).
        self._spread = [
            sum(((c >> b) & 1) << (n * b) for b in range(depth)) for c in range(self._cells)
        ]
        self._shifts = [n * (depth - d) for d in range(depth + 1)]
        # Nodes: parallel lists indexed by node id; ids of chopped nodes are reused.
        self.node_of_key: dict[int, int] = {}
        self.depth: list[int] = []
        self.prefix: list[int] = []
        self.parent: list[int] = []
        self.children: list[dict[int, None]] = []
        self.groups: list[dict[int, dict[int, None]]] = []  # child index -> bins (ordered)
        self.split_stats: list[dict[int, list]] = []  # child index -> [sum, count, needed]
        self.group_size: list[dict[int, int]] = []  # child index -> stored samples
        self._free: list[int] = []
        # Bins and samples.
        self.bins: dict[int, list[int] | deque[int]] = {}  # bin key -> slots (slot_list)
        self.bin_node: dict[int, int] = {}
        self.sample_x = np.zeros((0, n))
        self.sample_y = np.zeros((0, self.n_outputs))
        self.sample_time = np.zeros(0, dtype=np.int64)
        self.slot_bin: list[int | None] = []
        self._write = 0
        self.n_live = 0
        self.time = 0
        self.n_splits = self.n_chops = 0
        self.events: list[dict[str, int]] = []
        self._output_count = 0
        self._output_mean = [0.0] * self.n_outputs
        self._output_m2 = [0.0] * self.n_outputs
        self._new_node(0, 0, -1)

    # -- geometry ---------------------------------------------------------------------

    def edges(self, cells: np.ndarray) -> np.ndarray:
        """Coordinates of the cell edges ``cells`` (int array, last axis = dimension)."""
        cells = np.asarray(cells)
        edge = self.low + (self.high - self.low) * (cells / self._cells)
        return np.where(cells >= self._cells, self.high, edge)

    def prefix_cells(self, prefix: int, depth: int) -> np.ndarray:
        """Per-dimension block coordinates (in units of 2^(D-depth) cells) of a path."""
        n = self.n_inputs
        return np.array(
            [sum(((prefix >> (n * b + k)) & 1) << b for b in range(depth)) for k in range(n)]
        )

    def box(self, node: int) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) corners of ``node``'s box."""
        block = 1 << (self.max_depth - self.depth[node])
        cells = self.prefix_cells(self.prefix[node], self.depth[node]) * block
        return self.edges(cells), self.edges(cells + block)

    def bin_key(self, xs: list[float]) -> int:
        """Bin key of a point already clipped into the box (a list of floats)."""
        key, cells = 0, self._cells
        for k, (value, low, width) in enumerate(zip(xs, self._low, self._width, strict=True)):
            cell = min(int((value - low) / width * cells), cells - 1)
            # The float division may land one cell off; the edges decide.
            if cell > 0 and value < low + width * (cell / cells):
                cell -= 1
            elif cell < cells - 1 and value >= low + width * ((cell + 1) / cells):
                cell += 1
            key |= self._spread[cell] << k
        return key

    def path(self, bin_key: int) -> list[int]:
        """Node ids from the root to the deepest existing node containing ``bin_key``."""
        nodes, node_of_key, stride = [0], self.node_of_key, self.max_depth + 1
        for d in range(1, stride):
            node = node_of_key.get((bin_key >> self._shifts[d]) * stride + d)
            if node is None:
                break
            nodes.append(node)
        return nodes

    def child_index(self, node: int, bin_key: int) -> int:
        """Index of ``node``'s subspace that contains ``bin_key`` (0 at max depth)."""
        d = self.depth[node]
        if d == self.max_depth:
            return 0
        return (bin_key >> self._shifts[d + 1]) & (self.n_children - 1)

    def key(self, node: int) -> int:
        return self.prefix[node] * (self.max_depth + 1) + self.depth[node]

    def live_nodes(self) -> list[int]:
        return sorted(self.node_of_key.values())

    #: Bytes per node of lookup tables beyond the node model (a compiled tree has some).
    table_bytes = 0

    # -- learning ---------------------------------------------------------------------

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Prediction at ``x`` (clipped into the box): the deepest node's, or the path's
        shrunk by ``shrinkage``."""
        nodes = self.path(self.bin_key(x.tolist()))
        if self.shrinkage is None or len(nodes) == 1:
            return self.model.predict(nodes[-1], x)
        return self.shrinkage.predict(*self.model.path_terms(nodes, x))

    def learn(self, x: np.ndarray, y: np.ndarray) -> None:
        """Learn one sample (``x`` clipped into the box, both validated)."""
        nodes, errors = self._learn(x, y)
        if self.fit_watch is not None and self.fit_watch.watching:
            self._watch_fit(nodes, errors)  # the errors the learning step computed anyway

    def path_errors(self, x: np.ndarray, y: np.ndarray) -> tuple[list[int], list[float]]:
        """(the path's nodes, their squared errors at ``(x, y)``), before it is learned:
        what the regime's watch is given (learning computes them on its way)."""
        nodes = self.path(self.bin_key(x.tolist()))
        return nodes, [float(np.sum((self.model.predict(n, x) - y) ** 2)) for n in nodes]

    def _watch_fit(self, nodes: list[int], errors: list[float]) -> None:
        """``learners.regime``: switch to the coarse settings when the watch says so."""
        if self.fit_watch.observe(nodes, errors, self.threshold(), self.time) == COARSE:
            self.retune(**self.coarse)

    def retune(
        self,
        *,
        min_samples_split: int,
        forgetting: float,
        shrinkage: PathShrinkage | None,
        auto_prior: bool,
        root_chop: bool,
    ) -> None:
        """Change the split size, forgetting and shrinkage mid-stream (the coarse regime).
        Subspaces waiting for more samples than the new split size are checked at it."""
        if (auto_prior or root_chop) and shrinkage is None:
            raise ValueError("auto_prior and root_chop need a shrinkage")
        self.min_samples_split = int(min_samples_split)
        for stats in self.split_stats:
            for entry in stats.values():
                entry[2] = min(entry[2], self.min_samples_split)
        self.model.forgetting = float(forgetting)
        self.shrinkage, self.auto_prior, self.root_chop = shrinkage, auto_prior, root_chop
        self._update_prior()

    def _learn(self, x: np.ndarray, y: np.ndarray) -> tuple[list[int], list[float]]:
        """Learn one sample; returns the path's nodes and their prequential squared errors."""
        self.time += 1
        bin_key = self.bin_key(x.tolist())
        nodes = self.path(bin_key)
        if self.shrinkage is not None:  # scored before the sample is learned
            self.shrinkage.update(*self.model.path_terms(nodes, x), y)
        squared_errors, due = self.model.learn_path(nodes, x, y)
        errors = squared_errors.tolist()
        self._track_outputs(y.tolist())
        deepest = nodes[-1]
        self._store(x, y, bin_key, deepest)
        if self.detectors is not None:
            subspaces = [self.child_index(node, bin_key) for node in nodes]
            fired = self.detectors.update(nodes, subspaces, errors, self.time)
            if fired == QUORUM_REACHED:
                self.chop_confirmed()
                return nodes, errors
            if fired >= 0:  # one detector confirmed a change alone
                self.respond(nodes[fired], self.detectors.onset(nodes[fired]))
                return nodes, errors
        if self.root_chop and self.shrinkage.subtree_stopped_paying():
            if self.children[0]:  # (armed only once the root had children)
                self.chop_to_root()
            return nodes, errors
        for node in due:
            self.model.fit(node, *self._node_samples(node, self.max_train))
        if self.depth[deepest] < self.max_depth:
            self._count_error(deepest, self.child_index(deepest, bin_key), errors[-1])
        return nodes, errors

    def _track_outputs(self, ys: list[float]) -> None:
        self._output_count += 1
        for k, value in enumerate(ys):
            delta = value - self._output_mean[k]
            self._output_mean[k] += delta / self._output_count
            self._output_m2[k] += delta * (value - self._output_mean[k])

    def threshold(self) -> float:
        """Current split level of a subspace's mean squared error (output units^2)."""
        if self.split_threshold is not None:
            return float(self.split_threshold)
        count = max(self._output_count, 1)
        variance = sum(self._output_m2) / count
        mean_square = sum(m * m for m in self._output_mean) + variance
        # Constant outputs: a floor keeps rounding noise from splitting every subspace.
        return self.split_threshold_relative * max(variance, 1e-9 * mean_square, 1e-300)

    # Per-subspace counts (a compiled tree keeps them in arrays instead).
    def _group_size(self, node: int, index: int) -> int:
        return self.group_size[node].get(index, 0)

    def _add_to_group(self, node: int, index: int, count: int) -> None:
        sizes = self.group_size[node]
        total = sizes.get(index, 0) + count
        if total:
            sizes[index] = total
        else:
            del sizes[index]

    def _clear_counts(self, node: int) -> None:
        self.split_stats[node], self.group_size[node] = {}, {}

    def _restart_split_count(self, node: int, index: int, needed: int | None) -> None:
        """Restart the subspace's error count; the next check after ``needed`` samples
        (None: forget the subspace, as after its split)."""
        if needed is None:
            self.split_stats[node].pop(index, None)
        else:
            self.split_stats[node][index] = [0.0, 0, needed]

    def _count_error(self, node: int, index: int, error: float) -> None:
        stats = self.split_stats[node].get(index)
        if stats is None:
            stats = self.split_stats[node][index] = [0.0, 0, self.min_samples_split]
        stats[0] += error
        stats[1] += 1
        if stats[1] >= stats[2] and stats[0] > self.threshold() * stats[1]:
            self._consider_split(node, index)

    def _consider_split(self, node: int, index: int) -> None:
        """The running (prequential) error says split: confirm with the node's current
        error on the stored samples of the subspace (the paper's E_node)."""
        slots = self._slots(self.groups[node].get(index, {}))
        if len(slots) >= self.min_samples_split:
            inputs, outputs = self.sample_x[slots], self.sample_y[slots]
            if self.model.mean_squared_error(node, inputs, outputs) > self.threshold():
                self._split(node, index, inputs, outputs)
                return
        # Next check after as many new samples as were checked: amortised O(1) per sample.
        self._restart_split_count(node, index, max(self.min_samples_split, len(slots)))

    def _split(self, node: int, index: int, inputs: np.ndarray, outputs: np.ndarray) -> None:
        child = self._new_node(
            self.depth[node] + 1, (self.prefix[node] << self.n_inputs) | index, node
        )
        self._restart_split_count(node, index, None)
        self._add_to_group(node, index, -self._group_size(node, index))
        self._move_group(node, index, child)
        self.model.fit(child, inputs, outputs)
        self.n_splits += 1

    def _move_group(self, node: int, index: int, child: int) -> None:
        """Link the bins of ``node``'s subspace ``index`` to ``child`` (its new node)."""
        child_groups = self.groups[child]
        for bin_key in self.groups[node].pop(index):
            self.bin_node[bin_key] = child
            child_index = self.child_index(child, bin_key)
            child_groups.setdefault(child_index, {})[bin_key] = None
            self._add_to_group(child, child_index, len(self.bins[bin_key]))

    def _new_node(self, depth: int, prefix: int, parent: int) -> int:
        node = self._free.pop() if self._free else len(self.depth)
        if node == len(self.depth):
            for column in (self.depth, self.prefix, self.parent):
                column.append(0)
            self.children.append({})
            self.groups.append({})
            self.split_stats.append({})
            self.group_size.append({})
        self.depth[node], self.prefix[node], self.parent[node] = depth, prefix, parent
        self.children[node], self.groups[node] = {}, {}
        if self.fit_watch is not None:
            self.fit_watch.forget(node)
        self.node_of_key[self.key(node)] = node
        if parent >= 0:
            self.children[parent][node] = None
        self._clear_counts(node)
        self._reset_node(node)
        return node

    def _reset_node(self, node: int) -> None:
        self._update_prior()
        low, high = self.box(node)
        self.model.init_node(node, self.parent[node], 0.5 * (low + high), 0.5 * (high - low))
        if self.detectors is not None:
            self.detectors.reset(node, self.time)

    # -- samples ----------------------------------------------------------------------

    def _store(self, x: np.ndarray, y: np.ndarray, bin_key: int, node: int) -> None:
        self._store_sample(x, y, bin_key, node)
        self._add_to_group(node, self.child_index(node, bin_key), 1)

    def _store_sample(self, x: np.ndarray, y: np.ndarray, bin_key: int, node: int) -> None:
        slot = self._write
        if slot == len(self.slot_bin):
            self._grow_samples()
        elif self.slot_bin[slot] is not None:
            self._evict(slot)
        self.sample_x[slot], self.sample_y[slot] = x, y
        self.sample_time[slot] = self.time
        self.slot_bin[slot] = bin_key
        slots = self.bins.get(bin_key)
        if slots is None:
            slots = self.bins[bin_key] = []
            self.bin_node[bin_key] = node
            self.groups[node].setdefault(self.child_index(node, bin_key), {})[bin_key] = None
        slots.append(slot)
        if len(slots) >= DEQUE_AT and type(slots) is list:
            self.bins[bin_key] = deque(slots)
        self.n_live += 1
        self._write = (slot + 1) % self.max_samples

    def _grow_samples(self) -> None:
        size = min(self.max_samples, max(64, 2 * len(self.slot_bin)))
        for name in ("sample_x", "sample_y", "sample_time"):
            old = getattr(self, name)
            new = np.zeros((size, *old.shape[1:]), dtype=old.dtype)
            new[: len(old)] = old
            setattr(self, name, new)
        self.slot_bin.extend([None] * (size - len(self.slot_bin)))

    def _evict(self, slot: int) -> None:
        bin_key = self.slot_bin[slot]
        slots = self.bins[bin_key]
        # The globally oldest sample is the oldest of its bin.
        if type(slots) is list:
            del slots[0]
        else:
            slots.popleft()
        self.slot_bin[slot] = None
        self.n_live -= 1
        node = self.bin_node[bin_key]
        self._add_to_group(node, self.child_index(node, bin_key), -1)
        if not slots:
            self._remove_bin(bin_key)

    def _remove_bin(self, bin_key: int) -> None:
        node = self.bin_node.pop(bin_key)
        del self.bins[bin_key]
        index = self.child_index(node, bin_key)
        group = self.groups[node][index]
        del group[bin_key]
        if not group:
            del self.groups[node][index]

    def _slots(self, bin_keys) -> np.ndarray:
        """Sample slots of the given bins, in arrival order (deterministic fits)."""
        slots = np.array([s for b in bin_keys for s in self.bins[b]], dtype=np.int64)
        return slots[np.argsort(self.sample_time[slots], kind="stable")]

    def _node_samples(self, node: int, limit: int) -> tuple[np.ndarray, np.ndarray]:
        """The newest ``limit`` samples of the bins linked to ``node``."""
        slots = self._slots([b for group in self.groups[node].values() for b in group])
        slots = slots[-limit:]
        return self.sample_x[slots], self.sample_y[slots]

    # -- chop-down --------------------------------------------------------------------

    def subtree(self, node: int) -> list[int]:
        """Descendants of ``node`` (not itself), in a canonical order."""
        found, stack = [], sorted(self.children[node], reverse=True)
        while stack:
            child = stack.pop()
            found.append(child)
            stack.extend(sorted(self.children[child], reverse=True))
        return found

    def chop_confirmed(self) -> dict[str, int]:
        """Chop after a quorum of alarms: the lowest common ancestor of the alarmed nodes
        (its subtree holds them all), back to the earliest time one of them was raised."""
        alarmed = self.detectors.alarmed(self.time)
        ancestors = self._ancestors(alarmed[0])
        for node in alarmed[1:]:
            mine = set(self._ancestors(node))
            ancestors = [a for a in ancestors if a in mine]
        # A change comes after every alarmed detector's onset estimate and, if it raised
        # them all, before the first of their raises. Erring late drops the few samples
        # after the change but before the first raise; erring early keeps samples from
        # before the change, and those hold the regrown maps back: on the reach task's
        # camera refocus (rendered camera, seed 0) the latest onset was 437 samples before
        # the change, and chopped back to it the root never recovered (chopped back to the
        # change itself, it recovered within 50 trials).
        onset = max(self.detectors.onset(node) for node in alarmed)
        raised = min(self.detectors.raised(node) for node in alarmed)
        return self.respond(ancestors[-1], max(onset, raised))

    def respond(self, node: int, onset: int) -> dict[str, int]:
        """The response to a change confirmed at ``node``, in proportion to its extent: a
        change whose alarms span the whole tree (``node`` is the root with children) keeps
        the partition and refits every map (``refresh``) when the node models can carry a
        parent's change down (linear maps); any other change is chopped where it is."""
        if node == 0 and self.children[0] and self.model.carries_changes:
            return self.refresh(onset)
        return self.chop(node, onset)

    def refresh(self, onset: int) -> dict[str, int]:
        """Adapt the whole tree to a change of the whole map without regrowing it.

        Every sample learned at or before ``onset`` is dropped, as a chop of the root would.
        Unlike that chop, the partition stays, and so does what each node's map knows of
        the map's shape (its refinement of its parent's map): top-down, each node takes
        on its parent's change of map, rewritten in its own coordinates (the common part of
        the change, which the root, refitted on every sample since the change, has already
        learnt), forgets its confidence (P = v I: new samples dominate at once) and is
        refitted on its region's samples after the change. A region that no sample has
        visited since the change thus predicts with the old refinement on the new coarse
        map, not with the stale old map; the split counts and detectors start afresh.
        """
        dropped = self._drop_samples(onset)
        self._update_prior()
        change: dict[int, np.ndarray] = {}
        nodes = [0, *self.subtree(0)]  # parents before their children
        for node in nodes:
            before = self.model.weights(node).copy()
            parent = self.parent[node]
            if parent >= 0:
                self.model.carry(node, parent, change[parent])
            self.model.restart(node)
            self.model.fit(node, *self._region_samples(node))
            change[node] = self.model.weights(node) - before
            self._restart_split_counts(node)
            if self.detectors is not None:
                self.detectors.reset(node, self.time)
        if self.shrinkage is not None:
            self.shrinkage.reset()  # the losses scored the maps before the change
        event = {
            "sample": self.time,
            "onset": int(onset),
            "depth": 0,
            "nodes_removed": 0,
            "nodes_kept": len(nodes),
            "samples_dropped": dropped,
        }
        self.events.append(event)
        self.n_chops += 1
        return event

    def _drop_samples(self, onset: int) -> int:
        """Drop every stored sample learned at or before ``onset``; return how many."""
        dropped = 0
        for bin_key in list(self.bins):
            slots = self.bins[bin_key]
            old = 0
            for slot in slots:  # arrival order: the old ones first
                if self.sample_time[slot] > onset:
                    break
                old += 1
            if not old:
                continue
            node = self.bin_node[bin_key]
            self._add_to_group(node, self.child_index(node, bin_key), -old)
            for slot in islice(slots, old):
                self.slot_bin[slot] = None
            dropped += old
            if old == len(slots):
                self._remove_bin(bin_key)
            else:
                self.bins[bin_key] = slot_list(list(islice(slots, old, None)))
        self.n_live -= dropped
        return dropped

    def _region_samples(self, node: int) -> tuple[np.ndarray, np.ndarray]:
        """The newest ``max_train`` stored samples of ``node``'s box (its subtree's too)."""
        region = [node, *self.subtree(node)]
        slots = self._slots([b for n in region for group in self.groups[n].values() for b in group])
        slots = slots[-self.max_train :]
        return self.sample_x[slots], self.sample_y[slots]

    def _restart_split_counts(self, node: int) -> None:
        """Forget every subspace's error count of ``node`` (the next check after the
        usual minimum of samples)."""
        self.split_stats[node] = {}

    def chop_to_root(self) -> dict[str, int]:
        """Chop the whole subtree when it stopped paying (``learners.shrinkage``): the
        root's map is kept, and the samples older than half the losses' memory, which
        mostly describe the function before the change, are dropped."""
        return self.chop(0, self.time - self.shrinkage.memory // 2)

    def _update_prior(self) -> None:
        if self.auto_prior:
            self.model.prior_variance = self.shrinkage.prior_variance()

    def _ancestors(self, node: int) -> list[int]:
        """Root -> ``node``."""
        chain = [node]
        while self.parent[chain[-1]] >= 0:
            chain.append(self.parent[chain[-1]])
        return chain[::-1]

    def chop(self, node: int, onset: int) -> dict[str, int]:
        """Remove ``node``'s subtree, drop its region's samples that arrived at or before
        sample ``onset``, refit ``node`` (from its own map, with the prior's confidence)
        on the rest and record the event."""
        removed = self.subtree(node)
        region = [b for n in [node, *removed] for group in self.groups[n].values() for b in group]
        for child in removed:
            if self.detectors is not None:  # an alarmed row of a removed node no longer counts
                self.detectors.reset(child, self.time)
            del self.node_of_key[self.key(child)]
            self.children[child], self.groups[child] = {}, {}
            self._clear_counts(child)
            self.parent[child] = -1
            self._free.append(child)
        self.children[node], self.groups[node] = {}, {}
        self._clear_counts(node)
        dropped = 0
        for bin_key in region:
            slots = self.bins[bin_key]
            keep = [s for s in slots if self.sample_time[s] > onset]
            for slot in islice(slots, len(slots) - len(keep)):  # the oldest ones
                self.slot_bin[slot] = None
            dropped += len(slots) - len(keep)
            if keep:
                self.bins[bin_key] = slot_list(keep)
                self.bin_node[bin_key] = node
                index = self.child_index(node, bin_key)
                self.groups[node].setdefault(index, {})[bin_key] = None
                self._add_to_group(node, index, len(keep))
            else:
                del self.bins[bin_key], self.bin_node[bin_key]
        self.n_live -= dropped
        # Restart from the node's own map with the prior's confidence, not from scratch
        # (zero at the root): the kept samples may excite only a few input directions
        # (on the reach task, the trials after a chop converge on the goal and teach
        # little more than "no move at the goal"); from zero the map would stay zero
        # in the others, the arm would stop moving and its samples would never excite
        # them again. Samples after the change overrule the old map where they say
        # anything, as they did a fresh prior.
        self._update_prior()
        self.model.restart(node)
        if self.detectors is not None:
            self.detectors.reset(node, self.time)
        if node == 0 and self.shrinkage is not None:
            self.shrinkage.reset()  # the losses scored a tree that is gone
        self.model.fit(node, *self._node_samples(node, self.max_train))
        event = {
            "sample": self.time,
            "onset": int(onset),
            "depth": self.depth[node],
            "nodes_removed": len(removed),
            "samples_dropped": dropped,
        }
        self.events.append(event)
        self.n_chops += 1
        return event
