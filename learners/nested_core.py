"""The nested network's compiled core: the per-sample path in numba (linear nodes).

``CompiledTree`` is ``NestedTree`` with the hot path of ``learn`` and ``predict`` in two
numba kernels: input check and clipping, bin key, path lookup, RLS on every node of the
path, the output statistics, the detector update (the same ``run_update`` the reference
runs, compiled), the split bookkeeping and the sample's arrays; a split's arithmetic (the
child's box and inherited map, its batch fit, the subspace's error) runs in small kernels.
The bookkeeping of rare events stays in Python on the same structures as the reference:
the bins' sample lists, splits, chop-downs, evictions.
The per-node lookup tables the kernels need (child ids, stored samples and error counts
per subspace) are arrays of shape (nodes, 2^n), so the core is used when ``2^n <= 1024``
and the bin key fits in 62 bits (``supported``); otherwise ``NestedNetwork`` uses the
reference. The reference (``NestedTree`` with ``LinearNodes``) stays the definition:
tests/learners/test_nested_core.py checks that both give the same tree and predictions.

Compilation is cached on disk (``cache=True``, see ``learners.jit``): a fresh clone
compiles once and later processes load the machine code.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from learners.change_detection import QUORUM_REACHED, RunDetectorBank, path_update, reset_row
from learners.jit import njit
from learners.nested_tree import DEQUE_AT, NestedTree
from learners.node_models import LinearNodes
from learners.shrinkage import ARM, ARMED, FADE, HISTORY, SCORED
from learners.shrinkage import N_SCALARS as SHRINK_SCALARS

#: Largest 2^n the per-node tables allow, and most bits of a bin key.
MAX_CHILDREN = 1024
MAX_KEY_BITS = 62

# Rows of the int table ``nodes[node, row, index]``.
CHILD, GROUP, COUNT, NEEDED = 0, 1, 2, 3
# Layout of ``floats``: low (n), width (n), high (n), these scalars, the outputs' running
# mean (o) and sum of squared deviations (o).
OUT_COUNT, ABS_THRESHOLD, REL_THRESHOLD, FORGETTING, ROOT_CHOP = 0, 1, 2, 3, 4
N_SCALARS = 5
# Status bits of the learn kernel (negative: bad input, nothing changed).
CLIPPED, ALARM, SPLIT_CHECK, QUORUM, STOPPED_PAYING = 1, 2, 4, 8, 16
BAD_X, BAD_Y = -1, -2
# ``ints`` = [n, o, D, cells, min_samples_split as built (no kernel reads it: a subspace's
#             split need is in nodes[:, NEEDED]), has_detector,
#             spread (cells entries), shifts (D + 1 entries)].
HEADER = 6


def supported(n_inputs: int, max_depth: int) -> bool:
    """Whether the compiled core handles this shape."""
    return (1 << n_inputs) <= MAX_CHILDREN and n_inputs * max_depth <= MAX_KEY_BITS


@njit(cache=True)
def _clip_and_key(x, xc, ints, floats):
    """Clip ``x`` into the box (into ``xc``), return (bin key, clipped?) or (-1, 0) when
    ``x`` is not finite."""
    n = ints[0]
    for k in range(n):
        if not np.isfinite(x[k]):
            return -1, 0
    clipped = 0
    for k in range(n):
        value, low, high = x[k], floats[k], floats[2 * n + k]
        if value < low:
            value, clipped = low, 1
        elif value > high:
            value, clipped = high, 1
        xc[k] = value
    return _key(xc, ints, floats), clipped


@njit(cache=True)
def _key(xc, ints, floats):
    """NestedTree.bin_key: the edges decide where the float division lands off a cell."""
    n, cells = ints[0], ints[3]
    key = 0
    for k in range(n):
        value, low, width = xc[k], floats[k], floats[n + k]
        cell = min(int((value - low) / width * cells), cells - 1)
        if cell > 0 and value < low + width * (cell / cells):
            cell -= 1
        elif cell < cells - 1 and value >= low + width * ((cell + 1) / cells):
            cell += 1
        key |= ints[HEADER + cell] << k
    return key


@njit(cache=True)
def _path(key, ints, nodes, path):
    """Fill ``path`` with the node ids root -> deepest; return its length."""
    n, depth, cells = ints[0], ints[2], ints[3]
    shifts = HEADER + cells
    mask = (1 << n) - 1
    node, length = 0, 1
    path[0] = 0
    for d in range(1, depth + 1):
        child = nodes[node, CHILD, (key >> ints[shifts + d]) & mask]
        if child < 0:
            break
        node = child
        path[length] = node
        length += 1
    return length


@njit(cache=True)
def _threshold(floats, n, o):
    """NestedTree.threshold, from the output statistics in ``floats``."""
    base = 3 * n
    absolute = floats[base + ABS_THRESHOLD]
    if not np.isnan(absolute):
        return absolute
    count = max(floats[base + OUT_COUNT], 1.0)
    m2 = 0.0
    for k in range(o):
        m2 += floats[base + N_SCALARS + o + k]
    variance = m2 / count
    mean_square = 0.0
    for k in range(o):
        mean = floats[base + N_SCALARS + k]
        mean_square += mean * mean
    mean_square += variance
    return floats[base + REL_THRESHOLD] * max(variance, 1e-9 * mean_square, 1e-300)


@njit(cache=True)
def predict_linear(x, ints, floats, nodes, model, shrink):
    """(status, prediction): status as ``learn_linear``'s (CLIPPED or BAD_X); the
    deepest node's map, or the path's shrunk by ``shrink`` (a ``PathShrinkage`` state;
    empty: none)."""
    n, o = ints[0], ints[1]
    xc = np.empty(n)
    path = np.empty(ints[2] + 1, dtype=np.int64)
    key, clipped = _clip_and_key(x, xc, ints, floats)
    if key < 0:
        return BAD_X, np.zeros(o)
    length = _path(key, ints, nodes, path)
    if shrink.size == 0 or length == 1:
        return clipped, node_predict(model[path[length - 1]], xc, n, o)
    predictions = np.empty((length, o))
    leverages = np.empty(length)
    for position in range(length):
        row = model[path[position]]
        predictions[position] = node_predict(row, xc, n, o)
        leverages[position] = _leverage(row, xc, n, o)
    prediction = np.empty(o)
    _combine(predictions, leverages, length, _chosen(shrink), prediction)
    return clipped, prediction


@njit(cache=True)
def _leverage(row, xc, n, o):
    """phi' P phi of one node at ``xc`` (``LinearNodes.path_terms``)."""
    m = n + 1
    phi = np.empty(m)
    for k in range(n):
        phi[k] = (xc[k] - row[k]) / row[n + k]
    phi[n] = 1.0
    covariance = 2 * n + o * m
    total = 0.0
    for i in range(m):
        p_phi = 0.0
        for k in range(m):
            p_phi += phi[k] * row[covariance + k * m + i]
        total += p_phi * phi[i]
    return total


@njit(cache=True)
def _chosen(shrink):
    """``PathShrinkage.chosen``: the candidate with the lowest loss, the first on ties."""
    count = (shrink.size - SHRINK_SCALARS) // 2
    best = 0
    for i in range(1, count):
        if shrink[SHRINK_SCALARS + count + i] < shrink[SHRINK_SCALARS + count + best]:
            best = i
    return shrink[SHRINK_SCALARS + best]


@njit(cache=True)
def _combine(predictions, leverages, length, lam, out):
    """``PathShrinkage.combine`` into ``out``."""
    o = out.size
    if lam == 0.0:
        for j in range(o):
            out[j] = predictions[length - 1, j]
        return
    for j in range(o):
        out[j] = predictions[0, j]
    if lam == np.inf:
        return
    for k in range(1, length):
        weight = 1.0 + lam * leverages[k]
        for j in range(o):
            out[j] += (predictions[k, j] - predictions[k - 1, j]) / weight


@njit(cache=True)
def _score(shrink, predictions, leverages, length, y):
    """``PathShrinkage.update``: every candidate scored on the sample."""
    o = y.size
    count = (shrink.size - SHRINK_SCALARS) // 2
    fade = shrink[FADE]
    combined = np.empty(o)
    for i in range(count):
        _combine(predictions, leverages, length, shrink[SHRINK_SCALARS + i], combined)
        total = 0.0
        for j in range(o):
            error = y[j] - combined[j]
            total += error * error
        loss = SHRINK_SCALARS + count + i
        shrink[loss] = fade * shrink[loss] + total
    shrink[SCORED] += 1.0


@njit(cache=True)
def _stopped_paying(shrink):
    """``PathShrinkage.subtree_stopped_paying``."""
    count = (shrink.size - SHRINK_SCALARS) // 2
    if count < 2 or shrink[SHRINK_SCALARS + count - 1] != np.inf:
        return False
    if shrink[SCORED] < shrink[HISTORY]:
        return False
    losses = SHRINK_SCALARS + count
    best = shrink[losses]
    for i in range(1, count - 1):
        best = min(best, shrink[losses + i])
    root = shrink[losses + count - 1]
    if root > 0.0 and root >= ARM * best:
        shrink[ARMED] = 1.0
        return False
    return shrink[ARMED] != 0.0 and root <= best


@njit(cache=True)
def node_predict(row, xc, n, o):
    """One linear node's prediction at ``xc`` (``LinearNodes.predict``, summed in order)."""
    prediction = np.zeros(o)
    m = n + 1
    for j in range(o):
        total = 0.0
        for k in range(n):
            total += row[2 * n + j * m + k] * ((xc[k] - row[k]) / row[n + k])
        prediction[j] = total + row[2 * n + j * m + n]
    return prediction


@njit(cache=True)
def learn_linear(
    x,
    y,
    ints,
    floats,
    nodes,
    split_sum,
    model,
    detectors,
    references,
    seen,
    tally,
    parameters,
    sample_x,
    sample_y,
    sample_time,
    slot,
    time,
    shrink,
    path,
    errors,
):
    """One sample's compiled path (NestedTree.learn up to the Python-side events), and
    the sample written into the sample arrays at ``slot`` (its bin lists stay Python's).
    ``path`` and ``errors`` (max depth + 1 entries) receive the path's node ids and their
    prequential squared errors (what the regime's watch reads).

    Returns (status, bin key, deepest node, its subspace index, alarm node, path length):
    status bits
    CLIPPED, ALARM (the alarm node's detector confirmed a change alone: chop it), QUORUM
    (a quorum of alarms: ``NestedTree.chop_confirmed``), STOPPED_PAYING (the subtree
    stopped paying: ``NestedTree.chop_to_root``), SPLIT_CHECK (the
    deepest node's subspace is due a split check), or BAD_X / BAD_Y with nothing changed.
    """
    n, o, depth = ints[0], ints[1], ints[2]
    for k in range(n):  # every check before any write: bad input changes nothing
        if not np.isfinite(x[k]):
            return BAD_X, 0, 0, 0, -1, 0
    for j in range(o):
        if not np.isfinite(y[j]):
            return BAD_Y, 0, 0, 0, -1, 0
    # Scratch arrays here, not arguments: each argument costs the dispatcher ~0.1 us.
    xc = np.empty(n)
    subspaces = np.empty(depth + 1, dtype=np.int64)
    key, clipped = _clip_and_key(x, xc, ints, floats)
    sample_x[slot] = xc
    sample_y[slot] = y
    sample_time[slot] = time
    length = _path(key, ints, nodes, path)
    m = n + 1
    base = 3 * n
    forgetting = floats[base + FORGETTING]
    phi = np.empty(m)
    p_phi = np.empty(m)
    shrinking = shrink.size > 0
    predictions = np.empty((length, o))
    leverages = np.empty(length)
    for position in range(length):
        row = model[path[position]]
        for k in range(n):
            phi[k] = (xc[k] - row[k]) / row[n + k]
        phi[n] = 1.0
        weights, covariance = 2 * n, 2 * n + o * m
        denominator = forgetting
        for i in range(m):
            total = 0.0
            for k in range(m):
                total += row[covariance + i * m + k] * phi[k]
            p_phi[i] = total
            denominator += phi[i] * total
        if shrinking:  # phi' P phi: _leverage's products in its order (P is symmetric)
            leverage = 0.0
            for i in range(m):
                leverage += p_phi[i] * phi[i]
            leverages[position] = leverage
        squared = 0.0
        for j in range(o):
            total = 0.0
            for k in range(m):
                total += row[weights + j * m + k] * phi[k]
            if shrinking:
                predictions[position, j] = total
            error = y[j] - total
            squared += error * error
            for k in range(m):
                row[weights + j * m + k] += error * (p_phi[k] / denominator)
        for i in range(m):
            for k in range(m):
                # p_i p_k / d: exactly symmetric (LinearNodes.learn_path says why).
                row[covariance + i * m + k] -= (p_phi[i] * p_phi[k]) / denominator
        if forgetting != 1.0:
            for i in range(m * m):
                row[covariance + i] /= forgetting
        errors[position] = squared
    if shrinking:
        _score(shrink, predictions, leverages, length, y)
    # Output statistics (NestedTree._track_outputs).
    count = floats[base + OUT_COUNT] + 1.0
    floats[base + OUT_COUNT] = count
    for k in range(o):
        mean = floats[base + N_SCALARS + k]
        delta = y[k] - mean
        mean += delta / count
        floats[base + N_SCALARS + k] = mean
        floats[base + N_SCALARS + o + k] += delta * (y[k] - mean)
    mask, shifts = (1 << n) - 1, HEADER + ints[3]
    for position in range(length):
        subspaces[position] = (
            0 if position == depth else (key >> ints[shifts + position + 1]) & mask
        )
    deepest, index = path[length - 1], subspaces[length - 1]
    nodes[deepest, GROUP, index] += 1  # the sample is stored in this subspace
    status = clipped
    error = errors[length - 1]
    if ints[5] == 1:
        fired = path_update(
            detectors,
            references,
            seen,
            tally,
            path,
            subspaces,
            errors,
            length,
            float(time),
            parameters,
        )
        if fired >= 0:
            return status | ALARM, key, deepest, index, path[fired], length
        if fired == QUORUM_REACHED:
            return status | QUORUM, key, deepest, index, -1, length
    if floats[base + ROOT_CHOP] != 0.0 and _stopped_paying(shrink):
        return status | STOPPED_PAYING, key, deepest, index, -1, length
    if length - 1 < depth:
        split_sum[deepest, index] += error
        nodes[deepest, COUNT, index] += 1
        counted = nodes[deepest, COUNT, index]
        if counted >= nodes[deepest, NEEDED, index]:
            if split_sum[deepest, index] > _threshold(floats, n, o) * counted:
                status |= SPLIT_CHECK
    return status, key, deepest, index, -1, length


@njit(cache=True)
def _edge(cell, k, ints, floats):
    """NestedTree.edges for one cell edge of dimension ``k``."""
    n, cells = ints[0], ints[3]
    if cell >= cells:
        return floats[2 * n + k]
    return floats[k] + floats[n + k] * (cell / cells)


@njit(cache=True)
def init_linear_node(state, node, parent, prefix, depth, prior_variance, ints, floats):
    """``NestedTree.box`` and ``LinearNodes.init_node`` in one, with the same arithmetic:
    the box of the node at ``depth`` on index path ``prefix``, P = v I, and the parent's
    map rewritten in the node's coordinates (zero without a parent)."""
    n, o, max_depth = ints[0], ints[1], ints[2]
    m = n + 1
    block = 1 << (max_depth - depth)
    row = state[node]
    row[:] = 0.0
    for k in range(n):
        coordinate = 0
        for b in range(depth):
            coordinate |= ((prefix >> (n * b + k)) & 1) << b
        low = _edge(coordinate * block, k, ints, floats)
        high = _edge((coordinate + 1) * block, k, ints, floats)
        row[k] = 0.5 * (low + high)
        half = 0.5 * (high - low)
        row[n + k] = half if half > 0 else 1.0
    covariance = 2 * n + o * m
    for i in range(m):
        row[covariance + i * m + i] = prior_variance
    if parent >= 0:
        above = state[parent]
        for j in range(o):
            weights = 2 * n + j * m
            offset = 0.0
            for k in range(n):
                slope = above[weights + k]
                row[weights + k] = slope * (row[n + k] / above[n + k])
                offset += slope * ((row[k] - above[k]) / above[n + k])
            row[weights + n] = above[weights + n] + offset


@njit(cache=True)
def reset_detector(rows, reference, seen, tally, node, time):
    """``RunDetectorBank.reset`` of a row that exists."""
    reset_row(rows[node], reference[node], seen[node], time, tally)


@njit(cache=True)
def fit_linear(row, inputs, outputs, n, o, forgetting):
    """``LinearNodes.fit`` on one node's row: the same formulas, the products summed in
    order and the inverses by LAPACK's gesv (as numpy's ``inv``)."""
    count, m = inputs.shape[0], n + 1
    weights, covariance = 2 * n, 2 * n + o * m
    phi = np.empty((count, m))
    weighted = np.empty((count, m))
    for i in range(count):
        age = forgetting ** float(count - 1 - i)
        for k in range(n):
            phi[i, k] = (inputs[i, k] - row[k]) / row[n + k]
        phi[i, n] = 1.0
        for k in range(m):
            weighted[i, k] = phi[i, k] * age
    identity = np.eye(m)
    prior = row[covariance : covariance + m * m].copy().reshape(m, m)
    gram = np.linalg.solve(prior, identity) * forgetting ** float(count)
    for a in range(m):
        for b in range(m):
            total = 0.0
            for i in range(count):
                total += weighted[i, a] * phi[i, b]
            gram[a, b] += total
    inverse = np.linalg.solve(gram, identity)
    residual = np.empty((count, o))
    for i in range(count):
        for j in range(o):
            total = 0.0
            for k in range(m):
                total += phi[i, k] * row[weights + j * m + k]
            residual[i, j] = outputs[i, j] - total
    moment = np.zeros((m, o))
    for a in range(m):
        for j in range(o):
            total = 0.0
            for i in range(count):
                total += weighted[i, a] * residual[i, j]
            moment[a, j] = total
    for j in range(o):
        for a in range(m):
            total = 0.0
            for b in range(m):
                total += inverse[a, b] * moment[b, j]
            row[weights + j * m + a] += total
    for a in range(m):
        for b in range(m):
            row[covariance + a * m + b] = 0.5 * (inverse[a, b] + inverse[b, a])


@njit(cache=True)
def mean_squared_error_linear(row, inputs, outputs, n, o):
    """``LinearNodes.mean_squared_error`` with ``node_predict``'s arithmetic."""
    total = 0.0
    for i in range(inputs.shape[0]):
        prediction = node_predict(row, inputs[i], n, o)
        for j in range(o):
            residual = prediction[j] - outputs[i, j]
            total += residual * residual
    return total / inputs.shape[0]


class CompiledLinearNodes(LinearNodes):
    """``LinearNodes`` whose single-point prediction is the compiled kernel's, so that a
    compiled network's prediction equals its deepest node's map bit for bit; batch fits
    and predictions run in kernels too (a split's cost)."""

    def predict(self, node: int, x: np.ndarray) -> np.ndarray:
        point = np.asarray(x, dtype=np.float64)
        return node_predict(self.state[node], point, self.n_inputs, self.n_outputs)

    def mean_squared_error(self, node: int, inputs: np.ndarray, outputs: np.ndarray) -> float:
        return mean_squared_error_linear(
            self.state[node], inputs, outputs, self.n_inputs, self.n_outputs
        )

    def fit(self, node: int, inputs: np.ndarray, outputs: np.ndarray) -> None:
        if len(inputs):
            fit_linear(
                self.state[node], inputs, outputs, self.n_inputs, self.n_outputs, self.forgetting
            )


class CompiledTree(NestedTree):
    """``NestedTree`` whose per-sample path runs in the kernels above (linear nodes only).

    Same constructor, structures and inspection methods as ``NestedTree``; the per-subspace
    counts live in the int table ``_nodes[node, row, index]`` (rows CHILD, GROUP, COUNT,
    NEEDED) and ``_split_sum``, the output statistics in ``_floats``.
    """

    def __init__(self, low, high, n_outputs, **kwargs):
        n_children = 1 << len(low)
        self._nodes = np.zeros((0, 4, n_children), dtype=np.int64)
        self._split_sum = np.zeros((0, n_children))
        self._min_split = int(kwargs["min_samples_split"])
        super().__init__(low, high, n_outputs, **kwargs)
        n, o, depth = self.n_inputs, self.n_outputs, self.max_depth
        has_detector = self.detectors is not None
        header = [n, o, depth, self._cells, self.min_samples_split, int(has_detector)]
        self._ints = np.array([*header, *self._spread, *self._shifts], dtype=np.int64)
        scalars = np.zeros(N_SCALARS)
        scalars[ABS_THRESHOLD] = np.nan if self.split_threshold is None else self.split_threshold
        scalars[REL_THRESHOLD] = self.split_threshold_relative
        scalars[FORGETTING] = self.model.forgetting
        scalars[ROOT_CHOP] = float(self.root_chop)
        self._shrink = np.zeros(0) if self.shrinkage is None else self.shrinkage.state
        self._floats = np.concatenate([low, high - low, high, scalars, np.zeros(2 * o)])
        self.x_shape, self.y_shape = (n,), (o,)  # what the kernels take
        self._path = np.zeros(depth + 1, dtype=np.int64)  # the last sample's path, errors
        self._errors = np.zeros(depth + 1)
        self._path_length = 0
        if not has_detector:  # placeholders of the kernel's detector arguments
            self._no_detectors = RunDetectorBank(n_subspaces=n_children)
            self._no_detectors.reset(0, 0)
        self._bank = self._no_detectors if self.detectors is None else self.detectors

    @property
    def table_bytes(self) -> int:
        return int(self._nodes[0].nbytes + self._split_sum[0].nbytes)

    # -- the per-sample path ------------------------------------------------------------

    def learn_raw(self, x: np.ndarray, y: np.ndarray) -> int:
        """Learn one sample (float64 vectors of the right shapes, maybe not finite).

        Returns the kernel's status: CLIPPED bit set when ``x`` was clipped; BAD_X or
        BAD_Y (negative) with the tree unchanged when an input is not finite."""
        if self.fit_watch is not None and self.fit_watch.watching:
            return self._learn_watching(x, y)
        return self._learn_raw(x, y)

    def _learn_watching(self, x: np.ndarray, y: np.ndarray) -> int:
        """``learn_raw`` while ``learners.regime`` watches the path's errors (the kernel's,
        computed on its way: the watch costs no second pass over the path)."""
        status = self._learn_raw(x, y)
        if status >= 0:
            length = self._path_length
            self._watch_fit(self._path[:length].tolist(), self._errors[:length].tolist())
        return status

    def _learn_raw(self, x: np.ndarray, y: np.ndarray) -> int:
        slot = self._write
        if slot == len(self.slot_bin):  # the sample buffer must grow first
            if not (np.isfinite(x).all() and np.isfinite(y).all()):
                return BAD_X if not np.isfinite(x).all() else BAD_Y
            self._grow_samples()
        bank = self._bank
        status, key, deepest, index, alarm_node, length = learn_linear(
            x,
            y,
            self._ints,
            self._floats,
            self._nodes,
            self._split_sum,
            self.model.state,
            bank.state,
            bank.reference,
            bank.seen,
            bank.tally,
            bank.parameters,
            self.sample_x,
            self.sample_y,
            self.sample_time,
            slot,
            self.time + 1,
            self._shrink,
            self._path,
            self._errors,
        )
        if status < 0:
            return status
        self._path_length = length
        self.time += 1
        self._store_slot(slot, key, deepest, index)
        if status & ALARM:
            self.respond(alarm_node, self.detectors.onset(alarm_node))
        elif status & QUORUM:
            self.chop_confirmed()
        elif status & STOPPED_PAYING:
            if self.children[0]:
                self.chop_to_root()
        elif status & SPLIT_CHECK:
            self._consider_split(deepest, index)
        return status

    def _store_slot(self, slot: int, key: int, node: int, index: int) -> None:
        """``NestedTree._store_sample`` after the kernel wrote the sample's arrays and
        counted it in ``node``'s subspace ``index``: evict, then list it in its bin."""
        if self.slot_bin[slot] is not None:
            self._evict(slot)
        self.slot_bin[slot] = key
        slots = self.bins.get(key)
        if slots is None:
            self.bins[key] = [slot]
            self.bin_node[key] = node
            groups = self.groups[node]
            group = groups.get(index)
            if group is None:
                groups[index] = {key: None}
            else:
                group[key] = None
        else:
            slots.append(slot)
            if len(slots) >= DEQUE_AT and type(slots) is list:
                self.bins[key] = deque(slots)
        self.n_live += 1
        self._write = (slot + 1) % self.max_samples

    def predict_raw(self, x: np.ndarray) -> tuple[int, np.ndarray]:
        """(status, prediction) for a float64 vector of the right shape (CLIPPED or BAD_X)."""
        return predict_linear(
            x, self._ints, self._floats, self._nodes, self.model.state, self._shrink
        )

    def learn(self, x: np.ndarray, y: np.ndarray) -> None:
        self.learn_raw(x, y)

    def retune(self, **settings) -> None:
        """``NestedTree.retune``, then the kernels' copies of what it changed."""
        super().retune(**settings)
        self._min_split = self.min_samples_split
        np.minimum(self._nodes[:, NEEDED], self.min_samples_split, out=self._nodes[:, NEEDED])
        scalars = 3 * self.n_inputs
        self._floats[scalars + FORGETTING] = self.model.forgetting
        self._floats[scalars + ROOT_CHOP] = float(self.root_chop)
        self._shrink = np.zeros(0) if self.shrinkage is None else self.shrinkage.state

    def predict(self, x: np.ndarray) -> np.ndarray:
        return self.predict_raw(x)[1]

    def threshold(self) -> float:
        return float(_threshold(self._floats, self.n_inputs, self.n_outputs))

    # -- the per-subspace tables --------------------------------------------------------

    def _reset_node(self, node: int) -> None:
        parent = self.parent[node]
        if parent < 0:  # the root, made by NestedTree.__init__ before the kernels' tables
            super()._reset_node(node)
            return
        self.model.ensure_capacity(node + 1)
        self._update_prior()
        init_linear_node(
            self.model.state,
            node,
            parent,
            self.prefix[node],
            self.depth[node],
            self.model.prior_variance,
            self._ints,
            self._floats,
        )
        bank = self.detectors
        if bank is not None:
            if node < len(bank.state):
                reset_detector(
                    bank.state, bank.reference, bank.seen, bank.tally, node, float(self.time)
                )
            else:
                bank.reset(node, self.time)  # grows its arrays

    def _new_node(self, depth: int, prefix: int, parent: int) -> int:
        node = super()._new_node(depth, prefix, parent)
        if parent >= 0:
            self._nodes[parent, CHILD, prefix & (self.n_children - 1)] = node
        return node

    def _move_group(self, node: int, index: int, child: int) -> None:
        # NestedTree._move_group with the child index inline and the counts in one row
        # view: a split moves every bin of a subspace, one by one.
        child_groups, bin_node, bins = self.groups[child], self.bin_node, self.bins
        depth = self.depth[child]
        shift, mask = self._shifts[min(depth + 1, self.max_depth)], self.n_children - 1
        if depth == self.max_depth:
            mask = 0  # one subspace at max depth
        counts = self._nodes[child, GROUP]
        for bin_key in self.groups[node].pop(index):
            bin_node[bin_key] = child
            child_index = (bin_key >> shift) & mask
            group = child_groups.get(child_index)
            if group is None:
                child_groups[child_index] = {bin_key: None}
            else:
                group[bin_key] = None
            counts[child_index] += len(bins[bin_key])

    def _group_size(self, node: int, index: int) -> int:
        return int(self._nodes[node, GROUP, index])

    def _add_to_group(self, node: int, index: int, count: int) -> None:
        self._nodes[node, GROUP, index] += count

    def _clear_counts(self, node: int) -> None:
        if node >= len(self._nodes):
            size = max(node + 1, 2 * len(self._nodes), 8)
            nodes = np.zeros((size, *self._nodes.shape[1:]), dtype=np.int64)
            nodes[: len(self._nodes)] = self._nodes
            split_sum = np.zeros((size, self._split_sum.shape[1]))
            split_sum[: len(self._split_sum)] = self._split_sum
            self._nodes, self._split_sum = nodes, split_sum
        self._nodes[node, CHILD] = -1
        self._nodes[node, GROUP] = 0
        self._nodes[node, COUNT] = 0
        self._nodes[node, NEEDED] = self._min_split
        self._split_sum[node] = 0.0

    def _restart_split_counts(self, node: int) -> None:
        self._nodes[node, COUNT] = 0
        self._nodes[node, NEEDED] = self._min_split
        self._split_sum[node] = 0.0

    def _restart_split_count(self, node: int, index: int, needed: int | None) -> None:
        self._nodes[node, COUNT, index] = 0
        self._nodes[node, NEEDED, index] = self._min_split if needed is None else needed
        self._split_sum[node, index] = 0.0
