"""Node approximators of the nested network, all nodes of one kind in contiguous arrays.

Every node works in its own local coordinates ``z = (x - centre) / half_width``, so
``z`` lies in [-1, 1] on the node's box whatever the input units: that keeps the
least-squares problems of deep (small) nodes well conditioned and makes one prior
variance meaningful at every depth. A new node starts from its parent's map rewritten
in its own coordinates (the same function), so a child with few samples deviates from
the coarser fit only as far as its data asks.

``LinearNodes``: ``y = W [z; 1]`` by recursive least squares (RLS).
``FeedForwardNodes``: the seed paper's nodes, a tanh net with ``hidden`` units trained by
conjugate gradient (scipy) on the node's samples when created and every
``retrain_every`` samples routed through it.

Both expose: ``ensure_capacity``, ``init_node``, ``restart``, ``fit``, ``learn_path`` (prequential
squared errors of the path's nodes and the nodes due for a refit), ``predict``,
``predict_many``, ``mean_squared_error`` and ``node_bytes``.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize


class _NodeArrays:
    """Per-node rows ``[centre | half_width | parameters]`` in one contiguous array."""

    def __init__(self, n_inputs: int, n_outputs: int, n_parameters: int):
        self.n_inputs = n_inputs
        self.n_outputs = n_outputs
        self._centre = slice(0, n_inputs)
        self._half = slice(n_inputs, 2 * n_inputs)
        self._parameters = slice(2 * n_inputs, 2 * n_inputs + n_parameters)
        self.state = np.zeros((0, 2 * n_inputs + n_parameters))

    def ensure_capacity(self, size: int) -> None:
        """Make room for nodes 0 .. size-1 (amortised doubling)."""
        if size > len(self.state):
            grown = np.zeros((max(size, 2 * len(self.state), 8), self.state.shape[1]))
            grown[: len(self.state)] = self.state
            self.state = grown

    def _set_box(self, node: int, centre: np.ndarray, half: np.ndarray) -> None:
        self.ensure_capacity(node + 1)
        self.state[node] = 0.0
        self.state[node, self._centre] = centre
        # A degenerate (zero-width) box would divide by zero; any scale is right for it.
        self.state[node, self._half] = np.where(half > 0, half, 1.0)

    def _local(self, node: int, x: np.ndarray) -> np.ndarray:
        row = self.state[node]
        return (x - row[self._centre]) / row[self._half]

    def _from_parent(self, node: int, parent: int) -> tuple[np.ndarray, np.ndarray]:
        """(scale, shift) with z_parent = shift + scale * z_node."""
        parent_row, row = self.state[parent], self.state[node]
        scale = row[self._half] / parent_row[self._half]
        shift = (row[self._centre] - parent_row[self._centre]) / parent_row[self._half]
        return scale, shift

    def mean_squared_error(self, node: int, inputs: np.ndarray, outputs: np.ndarray) -> float:
        """``node``'s squared error summed over outputs, averaged over the samples."""
        residual = self.predict_many(node, inputs) - outputs
        return float(np.mean(np.sum(residual * residual, axis=1)))

    @property
    def node_bytes(self) -> int:
        """Bytes of one node's state."""
        return 8 * self.state.shape[1]


class LinearNodes(_NodeArrays):
    """Linear maps updated by RLS with prior covariance ``prior_variance * I``.

    Args:
        prior_variance: prior variance of each parameter (in output units, per unit of
            local coordinate); the batch equivalent is ridge regression towards the prior
            map with penalty ``1 / prior_variance``. Measured (20k samples of a
            5-D function with outputs of order 1 and noise 0.1, test MSE): 100 -> 0.0177,
            10 -> 0.0168, 1 -> 0.0124. The default stays 100 because the prior never fades
            (with forgetting 1) and the reach task is noise-free: there 1 biases every deep
            node for ever (``quick``, fast camera: e3 0.51 mm before the drift vs 0.32 mm,
            neither drift recovered). Priors set from the output variance over the recent
            prediction error, or chosen by leave-one-out at each split, did no better there;
            1 / the shrinkage chosen online (``NestedNetwork(prior_variance="auto")``) helps
            noisy streams but not the reach task either (docs/measurements/friedman.md).
        forgetting: RLS forgetting factor in (0, 1]; 1 = no forgetting. Per update of the
            node: each sample the node learns divides P by it, so older samples weigh
            ``forgetting^k`` after k more (``fit`` is the batch equivalent). P stays exactly
            symmetric (see ``learn_path``), without which any factor < 1 diverged.
            Directions the node's inputs never excite are not protected: P grows there
            as ``forgetting^-k`` (covariance wind-up), harmless while its inputs keep
            moving (the reach task, FriedmanDrift) but a risk for a node fed one
            repeated point for thousands of samples.
    """

    #: A parent's change of map can be carried down to its children (``carry``).
    carries_changes = True

    def __init__(self, n_inputs: int, n_outputs: int, *, prior_variance=100.0, forgetting=1.0):
        m = n_inputs + 1
        super().__init__(n_inputs, n_outputs, n_outputs * m + m * m)
        self.prior_variance = float(prior_variance)
        self.forgetting = float(forgetting)
        start = 2 * n_inputs
        self._weights = slice(start, start + n_outputs * m)
        self._covariance = slice(start + n_outputs * m, start + n_outputs * m + m * m)

    def weights(self, node: int) -> np.ndarray:
        """The (n_outputs, n_inputs + 1) map of ``node`` in its local coordinates."""
        return self.state[node, self._weights].reshape(self.n_outputs, -1)

    def covariance(self, node: int) -> np.ndarray:
        m = self.n_inputs + 1
        return self.state[node, self._covariance].reshape(m, m)

    def init_node(self, node: int, parent: int, centre, half) -> None:
        """Reset ``node`` to its prior: the parent's map (zero for the root), P = v I."""
        self._set_box(node, centre, half)
        m = self.n_inputs + 1
        self.state[node, self._covariance] = (self.prior_variance * np.eye(m)).ravel()
        if parent >= 0:
            scale, shift = self._from_parent(node, parent)
            parent_weights = self.weights(parent)
            slopes = parent_weights[:, :-1]
            weights = np.empty_like(parent_weights)
            weights[:, :-1] = slopes * scale
            weights[:, -1] = parent_weights[:, -1] + slopes @ shift
            self.state[node, self._weights] = weights.ravel()

    def carry(self, node: int, parent: int, parent_change: np.ndarray) -> None:
        """Add ``parent_change``, a change of the parent's map in the parent's coordinates,
        to ``node``'s map, rewritten in the node's coordinates (``init_node``'s rewrite:
        the same change of the function on the node's box)."""
        scale, shift = self._from_parent(node, parent)
        slopes = parent_change[:, :-1]
        change = np.empty_like(parent_change)
        change[:, :-1] = slopes * scale
        change[:, -1] = parent_change[:, -1] + slopes @ shift
        self.state[node, self._weights] += change.ravel()

    def restart(self, node: int) -> None:
        """Keep ``node``'s map but forget its confidence: P = v I (after a chop-down)."""
        m = self.n_inputs + 1
        self.state[node, self._covariance] = (self.prior_variance * np.eye(m)).ravel()

    def fit(self, node: int, inputs: np.ndarray, outputs: np.ndarray) -> None:
        """Batch update of ``node`` from its current state on samples (rows, oldest first),
        exactly the RLS result of learning them one by one, forgetting included: with
        ``k`` samples and factor ``f`` the prior precision is weighted ``f^k`` and sample
        ``i`` (1-based) ``f^(k - i)``."""
        if len(inputs) == 0:
            return
        phi = np.hstack([self._local(node, inputs), np.ones((len(inputs), 1))])
        prior_weights = self.weights(node)
        count = len(inputs)
        age = self.forgetting ** np.arange(count - 1, -1, -1, dtype=np.float64)
        weighted = phi * age[:, None]
        prior = np.linalg.inv(self.covariance(node)) * self.forgetting**count
        covariance = np.linalg.inv(prior + weighted.T @ phi)
        residual = outputs - phi @ prior_weights.T
        weights = prior_weights + (covariance @ (weighted.T @ residual)).T
        self.state[node, self._weights] = weights.ravel()
        self.state[node, self._covariance] = (0.5 * (covariance + covariance.T)).ravel()

    def learn_path(self, nodes, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, list[int]]:
        """One RLS step for every node in ``nodes`` at once.

        Returns:
            (squared errors of each node's prediction before the update, [] as no node
            needs a batch refit).
        """
        rows = self.state[nodes]
        count, n, m, o = len(rows), self.n_inputs, self.n_inputs + 1, self.n_outputs
        phi = np.ones((count, m))
        phi[:, :n] = (x - rows[:, self._centre]) / rows[:, self._half]
        # Weights and covariance are adjacent in a row: one product gives the predictions
        # and P phi.
        stacked = rows[:, self._weights.start : self._covariance.stop].reshape(count, o + m, m)
        update = np.matmul(stacked, phi[:, :, None])[:, :, 0]
        p_phi = update[:, o:]
        denominator = (self.forgetting + (phi * p_phi).sum(axis=1))[:, None, None]
        error = y - update[:, :o]
        # P -= (P phi)(P phi)' / d, each entry p_i p_k / d: exactly symmetric, as P must
        # stay. (p_i (p_k / d) is not, and with forgetting < 1 the antisymmetric part of
        # P is divided by the factor on every sample without ever being damped: it grew
        # as f^-t and blew the maps up, e.g. f = 0.99 after a few thousand samples.)
        outer = p_phi[:, :, None] * p_phi[:, None, :]
        stacked[:, :o] += error[:, :, None] * (p_phi[:, None, :] / denominator)
        stacked[:, o:] -= outer / denominator
        if self.forgetting != 1.0:
            stacked[:, o:] /= self.forgetting
        self.state[nodes] = rows
        return (error * error).sum(axis=1), []

    def predict(self, node: int, x: np.ndarray) -> np.ndarray:
        weights = self.weights(node)
        return weights[:, :-1] @ self._local(node, x) + weights[:, -1]

    def path_terms(self, nodes, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(predictions (nodes, outputs), leverages phi' P phi (nodes,)) of ``nodes`` at
        ``x``: what ``learners.shrinkage`` combines."""
        predictions = np.empty((len(nodes), self.n_outputs))
        leverages = np.empty(len(nodes))
        for position, node in enumerate(nodes):
            predictions[position] = self.predict(node, x)
            phi = np.append(self._local(node, x), 1.0)
            leverages[position] = phi @ self.covariance(node) @ phi
        return predictions, leverages

    def predict_many(self, node: int, inputs: np.ndarray) -> np.ndarray:
        weights = self.weights(node)
        return self._local(node, inputs) @ weights[:, :-1].T + weights[:, -1]


class FeedForwardNodes(_NodeArrays):
    """tanh nets ``y = V [tanh(U [z; 1]); 1]`` trained by conjugate gradient (scipy).

    Args:
        hidden: hidden units per node (5 in the seed paper).
        retrain_every: samples routed through a node between retrainings.
        maxiter: conjugate-gradient iterations per training.
        weight_decay: penalty pulling the parameters towards their values before the
            training (keeps few-sample fits near the inherited function).
        rng: generator for the root's initial hidden weights.
    """

    #: A net's change is no map to rewrite in a child's coordinates: a global change
    #: chops the tree instead (``NestedTree.respond``).
    carries_changes = False

    def __init__(
        self,
        n_inputs: int,
        n_outputs: int,
        *,
        hidden=5,
        retrain_every=25,
        maxiter=50,
        weight_decay=1e-3,
        rng: np.random.Generator,
    ):
        self.hidden = int(hidden)
        self._n_u = self.hidden * (n_inputs + 1)
        super().__init__(n_inputs, n_outputs, self._n_u + n_outputs * (self.hidden + 1))
        self.retrain_every = int(retrain_every)
        self.maxiter = int(maxiter)
        self.weight_decay = float(weight_decay)
        self.rng = rng
        self.since_training = np.zeros(0, dtype=np.int64)

    def ensure_capacity(self, size: int) -> None:
        super().ensure_capacity(size)
        if len(self.since_training) < len(self.state):
            grown = np.zeros(len(self.state), dtype=np.int64)
            grown[: len(self.since_training)] = self.since_training
            self.since_training = grown

    def _split_parameters(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = self.n_inputs + 1
        u = theta[..., : self._n_u].reshape(*theta.shape[:-1], self.hidden, m)
        v = theta[..., self._n_u :].reshape(*theta.shape[:-1], self.n_outputs, self.hidden + 1)
        return u, v

    def init_node(self, node: int, parent: int, centre, half) -> None:
        """Reset ``node``: the parent's net in local coordinates, random for the root."""
        self._set_box(node, centre, half)
        self.since_training[node] = 0
        theta = self.state[node, self._parameters]
        u, v = self._split_parameters(theta)
        if parent >= 0:
            scale, shift = self._from_parent(node, parent)
            parent_u, parent_v = self._split_parameters(self.state[parent, self._parameters])
            u[:, :-1] = parent_u[:, :-1] * scale
            u[:, -1] = parent_u[:, -1] + parent_u[:, :-1] @ shift
            v[:] = parent_v
        else:
            u[:] = self.rng.normal(0.0, 1.0 / np.sqrt(self.n_inputs + 1), size=u.shape)
        self.state[node, self._parameters] = theta

    def restart(self, node: int) -> None:
        """Keep ``node``'s net (its next training starts from it; after a chop-down)."""
        self.since_training[node] = 0

    def _forward(self, theta: np.ndarray, z: np.ndarray):
        u, v = self._split_parameters(theta)
        hidden = np.tanh(z @ u[:, :-1].T + u[:, -1])
        return hidden @ v[:, :-1].T + v[:, -1], hidden

    def fit(self, node: int, inputs: np.ndarray, outputs: np.ndarray) -> None:
        """Conjugate-gradient training of ``node`` on samples (rows), from its current net."""
        self.since_training[node] = 0
        if len(inputs) == 0:
            return
        z = self._local(node, inputs)
        start = self.state[node, self._parameters].copy()
        decay = self.weight_decay

        def loss_and_gradient(theta):
            prediction, hidden = self._forward(theta, z)
            residual = prediction - outputs
            _, v = self._split_parameters(theta)
            grad_v = np.hstack([residual.T @ hidden, residual.sum(0)[:, None]])
            back = (residual @ v[:, :-1]) * (1.0 - hidden * hidden)
            grad_u = np.hstack([back.T @ z, back.sum(0)[:, None]])
            difference = theta - start
            loss = 0.5 * np.sum(residual * residual) + 0.5 * decay * difference @ difference
            gradient = np.concatenate([grad_u.ravel(), grad_v.ravel()]) + decay * difference
            return loss, gradient

        result = minimize(
            loss_and_gradient, start, jac=True, method="CG", options={"maxiter": self.maxiter}
        )
        if np.all(np.isfinite(result.x)):
            self.state[node, self._parameters] = result.x

    def learn_path(self, nodes, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, list[int]]:
        """Prequential squared errors of the path's nets; the nodes now due for retraining."""
        rows = self.state[nodes]
        z = (x - rows[:, self._centre]) / rows[:, self._half]
        u, v = self._split_parameters(rows[:, self._parameters])
        hidden = np.tanh(np.einsum("lhm,lm->lh", u[:, :, :-1], z) + u[:, :, -1])
        prediction = np.einsum("loh,lh->lo", v[:, :, :-1], hidden) + v[:, :, -1]
        error = y - prediction
        self.since_training[nodes] += 1
        due = [int(node) for node in nodes if self.since_training[node] >= self.retrain_every]
        return np.sum(error * error, axis=1), due

    def predict(self, node: int, x: np.ndarray) -> np.ndarray:
        return self._forward(self.state[node, self._parameters], self._local(node, x))[0]

    def predict_many(self, node: int, inputs: np.ndarray) -> np.ndarray:
        return self._forward(self.state[node, self._parameters], self._local(node, inputs))[0]

    @property
    def node_bytes(self) -> int:
        return 8 * self.state.shape[1] + 8  # + its samples-since-training count
