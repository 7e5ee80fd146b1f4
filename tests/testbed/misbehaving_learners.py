"""Learners that misbehave the way user code does: exit, interrupt, kill or hang their process.

Named in suites by import path (``tests.testbed.misbehaving_learners:<Class>``), like
``failing_learner``. Each constructs fine (the suite loader builds every learner once) and
misbehaves in ``predict_one``, which the first trial calls after babbling.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import time

import numpy as np

#: Longest a ``Hangs`` learner sleeps, seconds: a test that forgets its run fails, not hangs.
HANG_S = 300.0


class _Quiet:
    def __init__(self, *, low, high, n_outputs: int, seed: int = 0) -> None:
        self.low, self.high, self.n_outputs, self.seed = low, high, n_outputs, seed

    def learn_one(self, x, y) -> None:
        pass

    def predict_one(self, x) -> np.ndarray:
        self.misbehave()
        return np.zeros(self.n_outputs)

    def misbehave(self) -> None:
        raise NotImplementedError

    def stats(self) -> dict[str, float]:
        return {"n_nodes": 0.0, "n_samples": 0.0, "memory_bytes": 0.0}


class ExitsZero(_Quiet):
    """``sys.exit(0)`` in ``predict_one``."""

    def misbehave(self) -> None:
        sys.exit(0)


class RaisesKeyboardInterrupt(_Quiet):
    """Raises ``KeyboardInterrupt`` itself (no signal involved)."""

    def misbehave(self) -> None:
        raise KeyboardInterrupt


class KillsItself(_Quiet):
    """Sends SIGKILL to its own process (as the OOM killer would)."""

    def misbehave(self) -> None:
        os.kill(os.getpid(), signal.SIGKILL)


class ExitsHard(_Quiet):
    """``os._exit(7)``: no exception, no clean-up."""

    def misbehave(self) -> None:
        os._exit(7)


class Segfaults(_Quiet):
    """Reads address 0 (a segmentation fault in native code)."""

    def misbehave(self) -> None:
        ctypes.string_at(0)


class Hangs(_Quiet):
    """Sleeps (a learner stuck in a loop)."""

    def misbehave(self) -> None:
        time.sleep(HANG_S)
