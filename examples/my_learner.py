"""Your own learner: any class with this contract; a suite names it my_learner:NearestSample."""

import numpy as np

from learners.base import check_vector


class NearestSample:
    """Predicts the output of the nearest of the last ``memory`` samples (zeros before any)."""

    def __init__(self, *, low, high, n_outputs, seed=0, memory=2000):
        self.low, self.high, self.n_outputs, self.memory = low, high, n_outputs, memory
        self.xs, self.ys = [], []  # recent inputs (scaled by the box size) and outputs

    def _scaled(self, x):  # raises ValueError on a wrong shape, NaN or inf
        return check_vector(x, len(self.low), "x") / (np.asarray(self.high) - self.low)

    def predict_one(self, x):
        z = self._scaled(x)
        if not self.xs:
            return np.zeros(self.n_outputs)
        return self.ys[int(np.argmin(np.sum((np.array(self.xs) - z) ** 2, axis=1)))].copy()

    def learn_one(self, x, y):
        z, y = self._scaled(x), check_vector(y, self.n_outputs, "y")  # check all, then change
        self.xs, self.ys = [*self.xs, z][-self.memory :], [*self.ys, y][-self.memory :]

    def stats(self):
        stored = len(self.xs)
        return {
            "n_nodes": 1.0,
            "n_samples": float(stored),
            "memory_bytes": 8.0 * stored * (len(self.low) + self.n_outputs),
        }
