"""A tiny real run (fast camera, 12 trials, one step drift at trial 6) for replay tests."""

from __future__ import annotations

from pathlib import Path

TINY_SUITE = """
name: tiny
seed: 3
seeds: 1
trials: 12
babbling_samples: 60
camera: fast
learners:
  - nested
scenarios:
  - name: wear
    perturbations:
      - perturbation: {kind: link_wear, forearm: 1.08}
        schedule: {kind: step, at: 6}
        label: wear
"""


def tiny_run(directory: Path) -> Path:
    """Run the tiny suite into ``directory`` (in this process) and return it."""
    from scenarios import load_suite_text
    from testbed.runner import run_suite

    summary = run_suite(load_suite_text(TINY_SUITE), directory, workers=1, quiet=True)
    assert not summary.failed, summary.failed
    return directory
