"""Shared test set-up: figures draw off-screen; hypothesis profiles.

Hypothesis profiles (``HYPOTHESIS_PROFILE`` picks one; the ``CI`` variable forces "ci"):

- "ci": derandomized (the same examples every run, so a red CI is reproducible), no
  example database.
- "dev" (default elsewhere): random exploration, examples that failed are replayed first.
- "mutation": derandomized, no shrinking, for ``make mutation`` (the same examples for every
  mutant); tests that size their runs with ``examples(n)`` run a fifth of them.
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
PROFILE = "ci" if os.environ.get("CI") else os.environ.get("HYPOTHESIS_PROFILE", "dev")
settings.load_profile(PROFILE)


def examples(count: int) -> int:
    """``count`` hypothesis examples; a fifth (at least 5) under the "mutation" profile, where
    each of ~2000 mutants reruns the tests and a kill needs only one failing example."""
    return max(5, count // 5) if PROFILE == "mutation" else count
