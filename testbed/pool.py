"""Cells in local child processes that may die: a small pool that survives its workers.

``concurrent.futures.ProcessPoolExecutor`` marks every pending cell failed when one worker
dies and cannot be rebuilt; here each worker is a spawned process with its own pipe, so
the pool always knows which cell a worker was running. A worker that dies (kill -9, a
segfault, the OOM killer, a learner calling ``os._exit``) or overruns ``cell_timeout``
fails only its own cell, with the signal or exit code recorded, and is replaced.

Workers die with the pool's process (``PR_SET_PDEATHSIG`` on Linux, else they poll their
parent), ignore SIGINT (Ctrl-C reaches the whole terminal process group; the parent alone
decides, and kills them), and turn any ``BaseException`` of a cell (``SystemExit``, a
``KeyboardInterrupt`` raised by learner code) into a failed cell.

Create the pool in the main thread: Linux sends the parent-death signal when the thread
that started a worker ends.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import multiprocessing.connection
import os
import signal
import sys
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable

from testbed.cell import CellSpec, run_cell

#: Linux ``prctl`` option (from <linux/prctl.h>): signal to receive when the parent dies.
PR_SET_PDEATHSIG = 1
#: How often workers without a parent-death signal check their parent, seconds.
PARENT_POLL_S = 1.0
#: How long a worker asked to stop may take before it is killed, seconds.
STOP_GRACE_S = 5.0

#: ("done", (CellResult, images)) or ("failed", description).
Outcome = tuple


def run_cell_catching(spec: CellSpec, on_trial: Callable[[int], None] | None = None) -> Outcome:
    """Run a cell; any ``BaseException`` (also ``SystemExit``) is a failed cell.

    Catching here, in the worker, keeps the worker's own traceback and works the same on
    every executor.
    """
    try:
        return "done", run_cell(spec, on_trial=on_trial)
    except BaseException:  # a learner's exit or interrupt fails its cell only
        return "failed", traceback.format_exc(), {}


def _die_with_parent(parent_pid: int) -> None:
    """Make this process end when ``parent_pid`` does (SIGKILL via prctl, else polling)."""
    armed = False
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)
    if not armed:

        def watch() -> None:
            while os.getppid() == parent_pid:
                time.sleep(PARENT_POLL_S)
            os._exit(1)

        threading.Thread(target=watch, daemon=True, name="parent-watch").start()


def _worker_main(connection, parent_pid: int) -> None:
    """A worker: receive (spec, report trials) messages, send back outcomes, until None.

    The plant (and with it Drake) is imported before the first cell, so start-up does not
    count towards a cell's time limit, which starts with the "started" message.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent_pid)
    import plants.oscar  # noqa: F401 (start-up work, before any cell's clock)

    while True:
        try:
            message = connection.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        spec, report_trials = message
        connection.send(("started", None))
        on_trial = (lambda trial: connection.send(("trial", trial))) if report_trials else None
        connection.send(run_cell_catching(spec, on_trial))


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while a worker starts, so the child starts with it ignored (an
    ignored disposition survives exec) and a Ctrl-C during its start-up prints nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def describe_death(exitcode: int | None) -> tuple[str, dict]:
    """A sentence and the record fields for a worker that ended while running a cell."""
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"the worker process running this cell was killed by {name}", {"signal": name}
    return (
        f"the worker process running this cell exited with code {exitcode}",
        {"exit_code": exitcode},
    )


class _Worker:
    def __init__(self, context, report_trials: bool) -> None:
        self.connection, child = context.Pipe(duplex=True)
        self.process = context.Process(
            target=_worker_main, args=(child, os.getpid()), daemon=True, name="testbed-cell"
        )
        with _sigint_ignored():
            self.process.start()
        child.close()
        self.report_trials = report_trials
        self.spec: CellSpec | None = None
        self.started: float | None = None  # when the cell started (monotonic seconds)

    def assign(self, spec: CellSpec) -> None:
        self.spec, self.started = spec, None
        self.connection.send((spec, self.report_trials))

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join()
        self.connection.close()

    def stop(self) -> None:
        """Ask the idle worker to end; kill it if it does not."""
        with contextlib.suppress(OSError):
            self.connection.send(None)
        self.process.join(STOP_GRACE_S)
        self.kill()


class CellPool:
    """Run cells on ``workers`` spawned processes, replacing any that die.

    Args:
        workers: number of worker processes.
        cell_timeout: seconds a cell may run before its worker is killed (None: no limit).
        on_trial: called with (spec, trial index) after each trial (progress bars).
    """

    def __init__(
        self,
        workers: int,
        cell_timeout: float | None = None,
        on_trial: Callable[[CellSpec, int], None] | None = None,
    ) -> None:
        self.size = workers
        self.cell_timeout = cell_timeout
        self.on_trial = on_trial
        self._context = multiprocessing.get_context("spawn")

    def run(self, specs: Iterable[CellSpec], on_outcome: Callable[[CellSpec, Outcome], None]):
        """Run every cell; ``on_outcome(spec, outcome)`` is called in this process as each
        ends. On any exception (Ctrl-C included) the workers are killed at once."""
        pending = deque(specs)
        workers: list[_Worker] = []
        try:
            while pending or any(worker.spec for worker in workers):
                self._assign(pending, workers)
                self._wait(workers)
                for worker in list(workers):
                    if self._collect(worker, on_outcome) or self._overran(worker, on_outcome):
                        worker.kill()
                        workers.remove(worker)
            for worker in workers:
                worker.stop()
        finally:
            for worker in workers:
                worker.kill()

    def _assign(self, pending: deque, workers: list[_Worker]) -> None:
        for worker in workers:
            if pending and worker.spec is None:
                worker.assign(pending.popleft())
        while pending and len(workers) < self.size:
            worker = _Worker(self._context, report_trials=self.on_trial is not None)
            workers.append(worker)
            worker.assign(pending.popleft())

    def _wait(self, workers: list[_Worker]) -> None:
        handles = [worker.connection for worker in workers if worker.spec is not None]
        handles += [worker.process.sentinel for worker in workers]
        timeout = None
        if self.cell_timeout is not None:
            now = time.monotonic()
            deadlines = [w.started + self.cell_timeout - now for w in workers if w.started]
            timeout = max(0.0, min(deadlines, default=1.0))  # 1 s: until a cell starts
        multiprocessing.connection.wait(handles, timeout)

    def _collect(self, worker: _Worker, on_outcome) -> bool:
        """Handle every message the worker has sent; a dead worker fails its cell. Returns
        whether the worker is dead.

        Liveness is read once, before the pipe is drained: a worker dead by then has sent
        all it ever will, so its cell is either reported or failed here. (Read after the
        draining, a death in between removed the worker with its cell neither reported nor
        failed: a CI run lost a killed cell that way.) A worker that dies later is seen on
        the next pass.
        """
        alive = worker.process.is_alive()
        while worker.spec is not None:
            try:
                if not worker.connection.poll():
                    break
                message = worker.connection.recv()
            except (EOFError, OSError):  # died, perhaps mid-message
                alive = False
                break
            if message[0] == "started":
                worker.started = time.monotonic()
                continue
            if message[0] == "trial":
                self.on_trial(worker.spec, message[1])
                continue
            spec, worker.spec = worker.spec, None
            on_outcome(spec, message)
        if alive:
            return False
        worker.process.join()
        if worker.spec is not None:
            reason, fields = describe_death(worker.process.exitcode)
            spec, worker.spec = worker.spec, None
            on_outcome(spec, ("failed", reason, fields))
        return True

    def _overran(self, worker: _Worker, on_outcome) -> bool:
        if worker.spec is None or worker.started is None or self.cell_timeout is None:
            return False
        if time.monotonic() - worker.started < self.cell_timeout:
            return False
        worker.kill()
        spec, worker.spec = worker.spec, None
        reason = (
            f"the cell ran longer than --cell-timeout {self.cell_timeout:g} s; "
            "its worker was killed"
        )
        on_outcome(spec, ("failed", reason, {"timeout_s": self.cell_timeout}))
        return True
