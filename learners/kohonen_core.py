"""The Kohonen net's compiled update and prediction (numba; ``KohonenNet`` core="compiled").

One pass over the neurons finds the winner, a second applies the update rules of the
``learners.kohonen`` module docstring to every neuron, in place, with no temporaries. The
numpy code in ``KohonenNet`` stays the reference; tests/learners/test_nested_core.py checks
that both agree. Compilation is cached on disk (``learners.jit``).
"""

from __future__ import annotations

import numpy as np

from learners.jit import njit


@njit(cache=True)
def _winner(z, weights):
    best, winner = np.inf, 0
    for r in range(weights.shape[0]):
        distance = 0.0
        for k in range(weights.shape[1]):
            offset = z[k] - weights[r, k]
            distance += offset * offset
        if distance < best:
            best, winner = distance, r
    return winner


@njit(cache=True)
def predict(z, weights, outputs, jacobians):
    """The winner's local linear prediction at normalised input ``z``."""
    winner = _winner(z, weights)
    n, o = weights.shape[1], outputs.shape[1]
    prediction = outputs[winner].copy()
    for i in range(o):
        for k in range(n):
            prediction[i] += jacobians[winner, i, k] * (z[k] - weights[winner, k])
    return prediction


@njit(cache=True)
def learn(z, target, weights, outputs, jacobians, lattice, width, weight_step, output_step, reg):
    """One sample's update of every neuron (rules in the ``learners.kohonen`` docstring)."""
    winner = _winner(z, weights)
    n, o, dims = weights.shape[1], outputs.shape[1], lattice.shape[1]
    offset = np.empty(n)
    error = np.empty(o)
    spread = 2.0 * width**2
    for r in range(weights.shape[0]):
        distance = 0.0
        for k in range(dims):
            step = lattice[r, k] - lattice[winner, k]
            distance += step * step
        neighbourhood = np.exp(-distance / spread)
        norm = 0.0
        for k in range(n):
            offset[k] = z[k] - weights[r, k]
            norm += offset[k] * offset[k]
        for i in range(o):
            local = 0.0
            for k in range(n):
                local += jacobians[r, i, k] * offset[k]
            error[i] = target[i] - outputs[r, i] - local
        rate = output_step * neighbourhood
        norm += reg
        for i in range(o):
            scaled = rate * error[i]
            outputs[r, i] += scaled
            for k in range(n):
                jacobians[r, i, k] += scaled * (offset[k] / norm)
        move = weight_step * neighbourhood
        for k in range(n):
            weights[r, k] += move * offset[k]
