"""Shared test set-up: figures draw off-screen; hypothesis profiles.

Hypothesis profiles (``HYPOTHESIS_PROFILE`` picks one; the ``CI`` variable forces "ci"):

- "ci": derandomized (the same examples every run, so a red CI is reproducible), no
  example database.
- "dev" (default elsewhere): random exploration, examples that failed are replayed first.
- "mutation": derandomized and quiet, for ``make mutation`` (same examples for every mutant).
"""

from __future__ import annotations

import os

import matplotlib
from hypothesis import HealthCheck, Phase, settings

matplotlib.use("Agg")

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", derandomize=False)
settings.register_profile(
    "mutation",
    derandomize=True,
    database=None,
    phases=[Phase.explicit, Phase.reuse, Phase.generate],  # no shrinking: a kill is a kill
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
settings.load_profile("ci" if os.environ.get("CI") else os.environ.get("HYPOTHESIS_PROFILE", "dev"))
