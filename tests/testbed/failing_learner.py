"""Learners for the runner tests, named in suites by import path.

Suites refer to them as ``tests.testbed.failing_learner:<Class>``, so the repository root
must be on ``sys.path`` of whichever process runs the cell: the tests prepend it in the
pytest process (spawned pool workers inherit the parent's ``sys.path``) and set
``PYTHONPATH`` for ``testbed run`` subprocesses.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from learners.kohonen import KohonenNet

#: Environment variable naming a file; while it is set and the file is missing, a
#: ``GatedKohonen`` blocks in its first ``learn_one`` (so a test can interrupt a run at a
#: known point without racing it).
GATE_VARIABLE = "TESTBED_TEST_GATE"

#: Longest wait at a gate, seconds: a test that forgets to kill its run fails, not hangs.
GATE_TIMEOUT = 120.0


class RaisesOnLearn:
    """Constructs fine (so the suite validates) but raises in ``learn_one``, which motor
    babbling calls before the first trial: the whole cell fails.

    (A constructor that raises cannot serve: the suite loader constructs every learner once
    to check its hyperparameters, so the suite would be rejected before anything runs.)
    """

    def __init__(self, *, low, high, n_outputs: int, seed: int = 0) -> None:
        self.low, self.high, self.n_outputs, self.seed = low, high, n_outputs, seed

    def predict_one(self, x) -> np.ndarray:
        return np.zeros(self.n_outputs)

    def learn_one(self, x, y) -> None:
        raise RuntimeError("RaisesOnLearn always raises (test helper)")

    def stats(self) -> dict[str, float]:
        return {"n_nodes": 0.0, "n_samples": 0.0, "memory_bytes": 0.0}


class GatedKohonen(KohonenNet):
    """A ``KohonenNet`` (identical results) whose first ``learn_one`` waits at the gate
    named by ``$TESTBED_TEST_GATE`` (no wait when the variable is unset)."""

    def learn_one(self, x, y) -> None:
        gate = os.environ.get(GATE_VARIABLE)
        if gate and not getattr(self, "_gate_passed", False):
            deadline = time.monotonic() + GATE_TIMEOUT
            while not Path(gate).exists():
                if time.monotonic() > deadline:
                    raise RuntimeError(f"gate {gate} never opened")
                time.sleep(0.02)
            self._gate_passed = True
        super().learn_one(x, y)
