"""A slow, obviously-correct nested network to differ the fast one against.

Written from the seed paper (section II) and the documented contract of ``learners.nested``,
``learners.nested_tree`` and ``learners.node_models`` (their docstrings), not from the fast
code: it shares no function, no data structure and no encoding with it. Nothing is kept
incrementally that can be recomputed: every sample ever learned stays in a log, and each
question (which bins exist, which node a bin belongs to, a node's map, a subspace's running
error, the split level) is answered by scanning that log.

The contract, as the reference reads it:

- Geometry. Dimension k of the box is cut into ``2^D`` cells by the edges
  ``low + (high - low) * c / 2^D`` (the last edge is ``high``); a point lies in the cell whose
  lower edge is the largest one ``<= x`` (the top cell is closed). A node is named by its
  *index path* (i_1, ..., i_d), i_j in [0, 2^n): bit k of i_j says x_k lies in the upper half
  of the depth j-1 box. A bin is a depth-D cell holding a stored sample.
- Nodes map ``x`` by ``W [z; 1]`` in local coordinates ``z = (x - centre) / half_width`` of
  their box. A node's map is the ridge solution of its history: a prior map ``W0`` with
  penalty ``1 / prior_variance``, the samples fitted in one batch when the node was
  (re)started (oldest first), then every sample routed through it since, all weighted as
  RLS with forgetting ``lam`` weighs them: a sample followed by k others weighs ``lam^k``,
  the prior ``lam^(all samples)``.
- A child starts from its parent's map as the same function, P = v I, then is fitted on the
  stored samples of its subspace. Its root starts from the zero map.
- Split. The prequential error (squared, summed over outputs, of the deepest node's
  prediction before it learns the sample) of each sample is counted for the deepest node's
  subspace containing it. Once a subspace has counted ``needed`` samples (first
  ``min_samples_split``) and their mean exceeds the split level, it is checked on its stored
  samples: it splits when it holds at least ``min_samples_split`` of them and the node's mean
  squared error on them exceeds the split level; otherwise counting restarts, with ``needed``
  = the number of stored samples checked (but at least ``min_samples_split``).
- Split level: ``split_threshold``, or ``split_threshold_relative`` x the total (summed over
  outputs, population) variance of every output learned so far, floored at 1e-9 x the mean
  squared output (constant outputs) and 1e-300.
- Storage: a sample is forgotten ``max_samples`` learn steps after it arrived (the store is a
  ring of ``max_samples`` slots, one per learn step; a chop's holes are not refilled early).
- Chop at a node: its descendants go; its region's samples that arrived at or before
  ``onset`` go; the node restarts from its current map (P = v I) fitted on the rest; all
  counting of its subspaces restarts.

A comparison within rounding of the split level cannot be decided the same way by two
implementations that round differently: the reference raises ``NearTie`` and the
differential test discards the example.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class NearTie(Exception):
    """A split decision lies within rounding error of the split level."""


@dataclass
class LoggedSample:
    time: int
    x: np.ndarray
    y: np.ndarray
    cells: tuple[int, ...]  # index path of the sample's depth-D cell
    deepest: tuple[int, ...]  # path of the deepest node when it arrived
    error: float  # the deepest node's prequential squared error
    alive: bool = True


@dataclass
class ReferenceNode:
    path: tuple[int, ...]
    prior: np.ndarray  # (n_outputs, n_inputs + 1) map at the (re)start
    batch: list[int]  # times of the samples fitted at the (re)start
    epoch: int  # time of the (re)start
    online: list[int] = field(default_factory=list)  # times learned by RLS since
    checks: dict[int, tuple[int, int]] = field(default_factory=dict)  # index -> (time, needed)


class ReferenceNestedNetwork:
    """Linear nested network without automatic chop-down (see the module docstring)."""

    def __init__(
        self,
        *,
        low,
        high,
        n_outputs,
        max_depth=6,
        split_threshold=None,
        split_threshold_relative=1e-3,
        min_samples_split=None,
        prior_variance=100.0,
        forgetting=1.0,
        max_samples=100_000,
    ):
        self.low = np.array(low, dtype=float)
        self.high = np.array(high, dtype=float)
        self.n = len(self.low)
        self.n_outputs = int(n_outputs)
        self.max_depth = int(max_depth)
        self.split_threshold = split_threshold
        self.relative = float(split_threshold_relative)
        self.min_split = 2 * (self.n + 1) if min_samples_split is None else min_samples_split
        self.prior_variance = float(prior_variance)
        self.forgetting = float(forgetting)
        self.max_samples = int(max_samples)
        self.time = 0
        self.log: dict[int, LoggedSample] = {}
        self.nodes: dict[tuple[int, ...], ReferenceNode] = {
            (): ReferenceNode((), np.zeros((self.n_outputs, self.n + 1)), [], 0)
        }
        self.n_splits = 0
        self.events: list[dict[str, int]] = []
        self._edges: list[list[float]] = []
        self._boxes: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}

    # -- geometry ----------------------------------------------------------------------

    def edge(self, k: int, c: int) -> float:
        cells = 2**self.max_depth
        if c == cells:
            return float(self.high[k])
        return float(self.low[k] + (self.high[k] - self.low[k]) * (c / cells))

    def cell_path(self, x: np.ndarray) -> tuple[int, ...]:
        """Index path (length D) of the cell containing ``x`` (inside the box)."""
        if not self._edges:
            self._edges = [
                [self.edge(k, c) for c in range(2**self.max_depth)] for k in range(self.n)
            ]
        cells = [
            max(c for c, edge in enumerate(self._edges[k]) if edge <= x[k]) for k in range(self.n)
        ]
        path, start = [], [0] * self.n
        for depth in range(self.max_depth):
            half = 2 ** (self.max_depth - depth - 1)
            upper = [cells[k] >= start[k] + half for k in range(self.n)]
            path.append(sum(1 << k for k in range(self.n) if upper[k]))
            start = [start[k] + half * upper[k] for k in range(self.n)]
        return tuple(path)

    def box(self, path: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        if path not in self._boxes:
            self._boxes[path] = self._box(path)
        return self._boxes[path]

    def _box(self, path: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        start, size = [0] * self.n, 2**self.max_depth
        for index in path:
            size //= 2
            start = [start[k] + size * ((index >> k) & 1) for k in range(self.n)]
        low = np.array([self.edge(k, start[k]) for k in range(self.n)])
        high = np.array([self.edge(k, start[k] + size) for k in range(self.n)])
        return low, high

    def features(self, path: tuple[int, ...], x: np.ndarray) -> np.ndarray:
        """[z; 1] rows for the points ``x`` (rows) in ``path``'s local coordinates."""
        low, high = self.box(path)
        centre, half = 0.5 * (low + high), 0.5 * (high - low)
        half = np.where(half > 0, half, 1.0)
        z = (np.atleast_2d(x) - centre) / half
        return np.hstack([z, np.ones((len(z), 1))])

    def path_nodes(self, cells: tuple[int, ...]) -> list[tuple[int, ...]]:
        """Existing nodes containing the cell, root first (the tree is prefix-closed)."""
        found = [()]
        while len(found[-1]) < self.max_depth and cells[: len(found[-1]) + 1] in self.nodes:
            found.append(cells[: len(found[-1]) + 1])
        return found

    def _clip(self, x) -> np.ndarray:
        return np.clip(np.array(x, dtype=float), self.low, self.high)

    # -- node maps ---------------------------------------------------------------------

    def node_map(self, path: tuple[int, ...]) -> np.ndarray:
        """The node's (n_outputs, n_inputs + 1) map, from its history in closed form."""
        node = self.nodes[path]
        times = node.batch + node.online
        if not times:
            return node.prior.copy()
        # Exponentially weighted least squares over the node's history in arrival order (the
        # batch first, as if learned one by one at the restart): the sample j samples before
        # the newest weighs lam^j, the prior lam^(all samples).
        weights = self.forgetting ** np.arange(len(times) - 1, -1, -1, dtype=float)
        phi = self.features(path, np.array([self.log[t].x for t in times]))
        residual = np.array([self.log[t].y for t in times]) - phi @ node.prior.T
        prior_weight = self.forgetting ** len(times)
        precision = prior_weight * np.eye(len(phi[0])) / self.prior_variance
        precision += (phi * weights[:, None]).T @ phi
        moment = (phi * weights[:, None]).T @ residual
        return node.prior + np.linalg.solve(precision, moment).T

    def node_predict(self, path: tuple[int, ...], x: np.ndarray) -> np.ndarray:
        return self.features(path, x) @ self.node_map(path).T

    def child_prior(self, parent: tuple[int, ...], child: tuple[int, ...]) -> np.ndarray:
        """The parent's map as a function, written in the child's local coordinates."""
        low, high = self.box(child)
        centre, half = 0.5 * (low + high), 0.5 * (high - low)
        points = np.vstack([centre, centre + np.diag(half)])
        values = self.node_predict(parent, points)
        prior = np.empty((self.n_outputs, self.n + 1))
        prior[:, -1] = values[0]
        prior[:, :-1] = (values[1:] - values[0]).T
        return prior

    # -- learning ----------------------------------------------------------------------

    def split_level(self) -> float:
        if self.split_threshold is not None:
            return float(self.split_threshold)
        outputs = np.array([s.y for s in self.log.values()])
        if len(outputs) == 0:
            return self.relative * 1e-300
        variance = float(np.var(outputs, axis=0).sum())
        mean_square = float(np.mean(np.sum(outputs**2, axis=1)))
        return self.relative * max(variance, 1e-9 * mean_square, 1e-300)

    def _exceeds(self, value: float, level: float, count: int) -> bool:
        outputs = np.array([s.y for s in self.log.values()])
        scale = count * float(np.mean(np.sum(outputs**2, axis=1)))
        if abs(value - level) <= 1e-9 * max(abs(value), abs(level)) + 1e-11 * scale:
            raise NearTie(f"{value!r} vs {level!r}")
        return value > level

    def stored(self, prefix: tuple[int, ...]) -> list[LoggedSample]:
        """Live samples in the region of ``prefix``, oldest first."""
        # The log is a dict filled in time order.
        return [s for s in self.log.values() if s.alive and s.cells[: len(prefix)] == prefix]

    def learn_one(self, x, y) -> None:
        self.time += 1
        x, y = self._clip(x), np.array(y, dtype=float)
        cells = self.cell_path(x)
        nodes = self.path_nodes(cells)
        deepest = nodes[-1]
        error = float(np.sum((self.node_predict(deepest, x)[0] - y) ** 2))
        self.log[self.time] = LoggedSample(self.time, x, y, cells, deepest, error)
        for path in nodes:
            self.nodes[path].online.append(self.time)
        expired = self.log.get(self.time - self.max_samples)
        if expired is not None:
            expired.alive = False
        if len(deepest) < self.max_depth:
            self._count(deepest, cells[len(deepest)])

    def _count(self, path: tuple[int, ...], index: int) -> None:
        node = self.nodes[path]
        since, needed = node.checks.get(index, (node.epoch, self.min_split))
        counted = [
            s
            for s in self.log.values()
            if s.time > since and s.deepest == path and s.cells[len(path)] == index
        ]
        if len(counted) < needed:
            return
        total = sum(s.error for s in counted)  # in arrival order
        if not self._exceeds(total, self.split_level() * len(counted), len(counted)):
            return
        child = (*path, index)
        samples = self.stored(child)
        if len(samples) >= self.min_split:
            residual = self.node_predict(path, np.array([s.x for s in samples]))
            residual -= np.array([s.y for s in samples])
            mean_error = float(np.mean(np.sum(residual**2, axis=1)))
            if self._exceeds(mean_error, self.split_level(), 1):
                node.checks.pop(index, None)
                prior = self.child_prior(path, child)
                self.nodes[child] = ReferenceNode(
                    child, prior, [s.time for s in samples], self.time
                )
                self.n_splits += 1
                return
        node.checks[index] = (self.time, max(self.min_split, len(samples)))

    def predict_one(self, x) -> np.ndarray:
        x = self._clip(x)
        return self.node_predict(self.path_nodes(self.cell_path(x))[-1], x)[0]

    def chop(self, x, depth=None, onset=None) -> dict[str, int]:
        nodes = self.path_nodes(self.cell_path(self._clip(x)))
        path = nodes[-1] if depth is None else nodes[min(depth, len(nodes) - 1)]
        onset = self.time if onset is None else onset
        removed = [p for p in self.nodes if len(p) > len(path) and p[: len(path)] == path]
        for p in removed:
            del self.nodes[p]
        dropped = 0
        for sample in self.stored(path):
            if sample.time <= onset:
                sample.alive = False
                dropped += 1
        prior = self.node_map(path)
        kept = [s.time for s in self.stored(path)]
        self.nodes[path] = ReferenceNode(path, prior, kept, self.time)
        event = {
            "sample": self.time,
            "onset": onset,
            "depth": len(path),
            "nodes_removed": len(removed),
            "samples_dropped": dropped,
        }
        self.events.append(event)
        return event

    # -- views -------------------------------------------------------------------------

    def bins(self) -> dict[tuple[int, ...], list[int]]:
        """Cell path -> arrival times of its live samples, for every non-empty cell."""
        found: dict[tuple[int, ...], list[int]] = {}
        for sample in self.stored(()):
            found.setdefault(sample.cells, []).append(sample.time)
        return found

    def bin_owner(self, cells: tuple[int, ...]) -> tuple[int, ...]:
        """The deepest node containing the cell."""
        return self.path_nodes(cells)[-1]
