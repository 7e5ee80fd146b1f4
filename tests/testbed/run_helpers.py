"""Helpers of the runner tests: tiny suites, store checks, subprocess runs and their processes.

Suites here are tiny (fast camera, few babbling samples, a few dozen trials) so one run takes
seconds; most of the time goes into starting spawned workers (each imports Drake).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenarios import load_suite
from testbed.records import CellResult
from testbed.runner import run_suite
from testbed.store import TEMPORARY_SUFFIX

REPO_ROOT = Path(__file__).resolve().parents[2]
#: Learners that exit, interrupt, kill or hang their process.
MISBEHAVING = "tests.testbed.misbehaving_learners"
HELPERS = "tests.testbed.failing_learner"
#: failing_learner.GATE_VARIABLE, repeated: the helper module is importable only once the
#: ``helpers_importable`` fixture has put the repository root on sys.path.
GATE_VARIABLE = "TESTBED_TEST_GATE"

SUITE_TEMPLATE = """
name: {name}
seed: 3
seeds: {seeds}
trials: {trials}
babbling_samples: {babbling}
babbling_move: 0.1
camera: fast
learners: {learners}
scenarios:
  - name: wear-step
    perturbations:
      - perturbation: {{kind: link_wear, forearm: 1.08}}
        schedule: {{kind: step, at: {onset}}}
        label: wear
"""

#: Registered learners; each seed-0 cell also renders its drift snapshots.
MAIN_LEARNERS = "[kohonen, oracle]"
#: The oracle cells come first and finish; the gated ones block while the gate is shut.
GATED_LEARNERS = f"[oracle, {{name: '{HELPERS}:GatedKohonen', label: gated}}]"
BROKEN_LEARNERS = f"[oracle, {{name: '{HELPERS}:RaisesOnLearn', label: broken}}]"


def write_suite(
    directory: Path,
    learners: str,
    name: str = "runner",
    trials: int = 20,
    seeds: int = 2,
    babbling: int = 50,
) -> Path:
    """A one-scenario suite (a link-wear step half-way) of these learners."""
    path = directory / f"{name}.yaml"
    text = SUITE_TEMPLATE.format(
        name=name, learners=learners, trials=trials, seeds=seeds, babbling=babbling,
        onset=min(10, trials // 2),
    )  # fmt: skip
    path.write_text(text)
    return path


def stored(out: Path) -> dict[str, str]:
    """Every stored cell (measured times zeroed, as JSON) and image (as hex), by path."""
    contents = {}
    for path in sorted((out / "cells").glob("*.json")):
        result = CellResult.from_json(path.read_text())
        contents[f"cells/{path.name}"] = result.without_measured_times().to_json()
    for path in sorted((out / "images").rglob("*.png")):
        contents[str(path.relative_to(out))] = path.read_bytes().hex()
    return contents


def assert_clean_store(out: Path, done: set[str], failed: frozenset[str] = frozenset()) -> None:
    """No temporary files; the index lists exactly ``done`` and ``failed`` cells, each with
    its file; every cell file is a complete result."""
    assert not [p for p in out.rglob(f"*{TEMPORARY_SUFFIX}")], "temporary files left behind"
    index = json.loads((out / "index.json").read_text())
    assert {c for c, e in index.items() if e["status"] == "done"} == done
    assert {c for c, e in index.items() if e["status"] == "failed"} == set(failed)
    assert all((out / entry["file"]).exists() for entry in index.values())
    assert {p.stem for p in (out / "cells").glob("*.json")} == done
    for path in (out / "cells").glob("*.json"):
        result = CellResult.from_json(path.read_text())
        assert len(result.trials) == result.config["trials"]
        assert result.wall_s > 0  # the measured time is kept, in its own field


def run_quietly(suite_path: Path, out: Path, **options):
    return run_suite(load_suite(suite_path), out, quiet=True, **options)


def wait_for_cells(process: subprocess.Popen, out: Path, count: int, timeout: float = 120.0):
    """Wait until the index lists ``count`` finished cells (the process must not end)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert process.poll() is None, f"run ended early: {process.communicate()}"
        try:
            index = json.loads((out / "index.json").read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            index = {}
        if sum(entry["status"] == "done" for entry in index.values()) >= count:
            return
        time.sleep(0.05)
    pytest.fail(f"fewer than {count} cells stored within {timeout} s")


def _interruptible() -> None:
    """In the child before exec: SIGINT back to its default. A job a non-interactive
    shell starts in the background (``make test &``, ``nohup``) inherits SIGINT ignored,
    and a program started so rightly keeps ignoring Ctrl-C; the run under test would
    never see the SIGINT the tests send it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_run(suite_path: Path, out: Path, *options: str, env: dict | None = None, **popen):
    """``testbed run SUITE --out OUT --quiet --no-report OPTIONS`` in its own session (so
    its processes can be counted and killed together), with the repository root on
    PYTHONPATH for the helper learners, interruptible however pytest was started."""
    environment = {**os.environ, "PYTHONPATH": str(REPO_ROOT), **(env or {})}
    also = popen.pop("preexec_fn", None)

    def prepare() -> None:
        _interruptible()
        if also is not None:
            also()

    return subprocess.Popen(
        [sys.executable, "-m", "testbed.cli", "run", str(suite_path), "--out", str(out),
         "--quiet", "--no-report", *options],
        cwd=out.parent, env=environment, start_new_session=True, preexec_fn=prepare,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen,
    )  # fmt: skip


def session_processes(session: int) -> list[str]:
    """Live (not zombie) processes of a session, as "pid command" strings (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:  # ended meanwhile
            continue
        command = stat[stat.index("(") + 1 : stat.rindex(")")]
        state, _parent, _group, session_id = stat[stat.rindex(")") + 2 :].split()[:4]
        if int(session_id) == session and state not in "ZX":
            found.append(f"{entry.name} {command}")
    return found


def ignores_sigint(pid: int) -> bool:
    """The process ignores SIGINT (its SigIgn mask in /proc has the SIGINT bit)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigIgn:"):
            return bool(int(line.split()[1], 16) & (1 << (signal.SIGINT - 1)))
    return False


def processes_left(session: int, guard: float = 60.0) -> list[str]:
    """The session's live processes once none is left, or after ``guard`` seconds (a hang
    guard, not a time limit under test)."""
    deadline = time.monotonic() + guard
    while (left := session_processes(session)) and time.monotonic() < deadline:
        time.sleep(0.1)
    return left


def kill_session(process: subprocess.Popen) -> None:
    """SIGKILL whatever is left of a run's session (test teardown)."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    for line in session_processes(process.pid):
        try:
            os.kill(int(line.split()[0]), signal.SIGKILL)
        except ProcessLookupError:
            pass
    process.communicate()
