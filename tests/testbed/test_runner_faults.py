"""A runner that survives its workers: learners that exit, interrupt themselves, kill their
process, segfault or hang fail only their own cells; the others finish."""

from __future__ import annotations

import json

from tests.testbed.run_helpers import (
    MISBEHAVING,
    assert_clean_store,
    processes_left,
    run_quietly,
    write_suite,
)

TINY = {"trials": 5, "seeds": 1, "babbling": 10}


def learner(cls: str, label: str) -> str:
    return f"{{name: '{MISBEHAVING}:{cls}', label: {label}}}"


def failure_of(out, label: str) -> dict:
    return json.loads((out / "failures" / f"wear-step__{label}__0.json").read_text())


def test_misbehaving_learners_fail_only_their_own_cells_with_two_workers(tmp_path, cli):
    learners = ", ".join(
        [
            learner("ExitsZero", "exits"),
            learner("RaisesKeyboardInterrupt", "interrupts"),
            learner("KillsItself", "kills"),
            learner("Segfaults", "segfaults"),
            learner("ExitsHard", "exits-hard"),
            "oracle",
        ]
    )
    out = tmp_path / "out"
    process = cli(write_suite(tmp_path, f"[{learners}]", **TINY), out, "--workers", "2")
    stdout, stderr = process.communicate(timeout=300)
    assert process.returncode == 1, stderr
    assert "1 cells computed, 0 already stored, 5 failed" in stdout
    assert "Traceback" not in stderr
    failed = {f"wear-step__{label}__0" for label in
              ("exits", "interrupts", "kills", "segfaults", "exits-hard")}  # fmt: skip
    assert_clean_store(out, {"wear-step__oracle__0"}, failed=frozenset(failed))
    assert "SystemExit: 0" in failure_of(out, "exits")["traceback"]
    assert "KeyboardInterrupt" in failure_of(out, "interrupts")["traceback"]
    assert failure_of(out, "kills")["signal"] == "SIGKILL"
    assert failure_of(out, "segfaults")["signal"] == "SIGSEGV"
    assert failure_of(out, "exits-hard")["exit_code"] == 7
    assert "exited with code 7" in failure_of(out, "exits-hard")["traceback"]
    assert processes_left(process.pid) == []


def test_one_worker_survives_a_learner_that_kills_its_process(tmp_path):
    learners = f"[{learner('KillsItself', 'kills')}, oracle]"
    out = tmp_path / "out"
    summary = run_quietly(write_suite(tmp_path, learners, **TINY), out, workers=1)
    assert summary.computed == ["wear-step__oracle__0"]  # ran after it, on a new worker
    assert summary.failed == ["wear-step__kills__0"]
    assert failure_of(out, "kills")["signal"] == "SIGKILL"
    assert "killed by SIGKILL" in failure_of(out, "kills")["traceback"]
    assert_clean_store(out, set(summary.computed), failed=frozenset(summary.failed))


def test_a_cell_past_its_timeout_is_killed_and_failed(tmp_path):
    out = tmp_path / "out"
    suite = write_suite(tmp_path, f"[{learner('Hangs', 'hangs')}]", **TINY)
    # Hangs sleeps for minutes: the run ends only because the timeout stops it.
    summary = run_quietly(suite, out, workers=1, cell_timeout=2)
    assert summary.failed == ["wear-step__hangs__0"] and not summary.computed
    assert failure_of(out, "hangs")["timeout_s"] == 2
    assert "--cell-timeout 2 s" in failure_of(out, "hangs")["traceback"]
    assert_clean_store(out, set(), failed=frozenset(summary.failed))


def test_in_process_a_learner_that_exits_fails_its_cell_only(tmp_path):
    learners = f"[{learner('ExitsZero', 'exits')}, oracle]"
    out = tmp_path / "out"
    summary = run_quietly(write_suite(tmp_path, learners, **TINY), out, in_process=True)
    assert summary.failed == ["wear-step__exits__0"] and not summary.interrupted
    assert summary.computed == ["wear-step__oracle__0"]
    assert "SystemExit: 0" in failure_of(out, "exits")["traceback"]
