"""Shared test set-up: figures draw off-screen."""

import matplotlib

matplotlib.use("Agg")
