"""The cell pool's bookkeeping, with scripted workers: every cell ends reported or failed,
whenever its worker dies. (Real dying workers: ``test_runner_faults.py``.)"""

from __future__ import annotations

import pytest

from testbed import pool as pool_module
from testbed.pool import CellPool


class _ScriptedProcess:
    """A worker process alive for its first ``alive_calls`` liveness checks, then killed
    (SIGKILL)."""

    def __init__(self, alive_calls: int):
        self.alive_calls = alive_calls
        self.dead = False
        self.exitcode = None

    def is_alive(self) -> bool:
        if self.alive_calls == 0:
            self.dead, self.exitcode = True, -9
        self.alive_calls = max(0, self.alive_calls - 1)
        return not self.dead

    def join(self, timeout=None) -> None:
        pass


class _ScriptedConnection:
    """A pipe whose worker sends ``messages`` and then nothing; EOF once the worker is dead
    and everything was read."""

    def __init__(self, process: _ScriptedProcess, messages):
        self.process, self.messages = process, list(messages)

    def poll(self) -> bool:
        return bool(self.messages) or self.process.dead

    def recv(self):
        if self.messages:
            return self.messages.pop(0)
        raise EOFError


def _scripted_workers(monkeypatch, scripts):
    """Replace the pool's workers by scripted ones, one per script, in creation order."""
    scripts = iter(scripts)

    class Worker:
        def __init__(self, _context, report_trials):
            alive_calls, messages = next(scripts)
            self.process = _ScriptedProcess(alive_calls)
            self.connection = _ScriptedConnection(self.process, messages)
            self.spec, self.started = None, None

        def assign(self, spec) -> None:
            self.spec = spec

        def kill(self) -> None:
            pass

        def stop(self) -> None:
            pass

    monkeypatch.setattr(pool_module, "_Worker", Worker)
    monkeypatch.setattr(CellPool, "_wait", lambda self, workers: None)


@pytest.mark.parametrize("alive_calls", [0, 1, 2, 3, 4])
def test_a_worker_dying_at_any_check_fails_its_cell_and_the_next_cell_runs(
    monkeypatch, alive_calls
):
    # alive_calls = 1 is the window that lost a cell: alive when the pipe was drained, dead
    # when the pool next asked.
    done = ("done", "result")
    _scripted_workers(monkeypatch, [(alive_calls, [("started", None)]), (10**6, [done])])
    outcomes = []
    CellPool(workers=1).run(
        ["killed", "next"], lambda spec, outcome: outcomes.append((spec, outcome))
    )
    assert [spec for spec, _ in outcomes] == ["killed", "next"]
    assert outcomes[0][1][0] == "failed" and outcomes[0][1][2] == {"signal": "SIGKILL"}
    assert outcomes[1][1] == done


@pytest.mark.parametrize("alive_calls", [0, 1, 2])
def test_a_result_sent_before_the_worker_died_is_reported_not_failed(monkeypatch, alive_calls):
    done = ("done", "result")
    _scripted_workers(monkeypatch, [(alive_calls, [("started", None), done])])
    outcomes = []
    CellPool(workers=1).run(["cell"], lambda spec, outcome: outcomes.append((spec, outcome)))
    assert outcomes == [("cell", done)]
