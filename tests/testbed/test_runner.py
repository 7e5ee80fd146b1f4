"""The runner: identical results on any executor, resumable after SIGKILL and Ctrl-C,
recomputation of changed cells only, and recorded failures.

Suites here are tiny (see ``run_helpers``); the reference runs are in-process (cheapest),
the runs under test use worker processes.
"""

from __future__ import annotations

import json
import os
import shutil
import signal

import pytest

import testbed.store
from testbed.store import TEMPORARY_SUFFIX, write_atomically
from tests.testbed.run_helpers import (
    BROKEN_LEARNERS,
    GATE_VARIABLE,
    GATED_LEARNERS,
    MAIN_LEARNERS,
    assert_clean_store,
    ignores_sigint,
    processes_left,
    run_quietly,
    session_processes,
    stored,
    wait_for_cells,
    write_suite,
)


@pytest.fixture(scope="module")
def main_run(tmp_path_factory):
    """The main suite run uninterrupted in-process: (suite, out, summary)."""
    directory = tmp_path_factory.mktemp("main")
    suite_path = write_suite(directory, MAIN_LEARNERS)
    summary = run_quietly(suite_path, directory / "out", in_process=True)
    return suite_path, directory / "out", summary


@pytest.fixture(scope="module")
def gated_reference(tmp_path_factory):
    """The gated suite (gate open: plain Kohonen) run uninterrupted: (suite path, stored)."""
    directory = tmp_path_factory.mktemp("gated")
    suite_path = write_suite(directory, GATED_LEARNERS, name="gated", trials=15)
    summary = run_quietly(suite_path, directory / "out", in_process=True)
    assert len(summary.computed) == 4 and not summary.failed
    return suite_path, stored(directory / "out")


def test_one_worker_run_stores_every_cell(main_run):
    _, out, summary = main_run
    assert len(summary.computed) == 4 and not summary.failed and not summary.interrupted
    assert_clean_store(out, set(summary.computed))
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["finished"] is not None and sorted(manifest["cells"]) == sorted(
        summary.computed
    )
    assert any(name.startswith("images/") for name in stored(out))  # seed-0 drift snapshots


def test_two_workers_give_bit_identical_cells(main_run, tmp_path):
    suite_path, reference, _ = main_run
    summary = run_quietly(suite_path, tmp_path / "out", workers=2)
    assert len(summary.computed) == 4
    assert stored(tmp_path / "out") == stored(reference)


def test_dask_local_cluster_gives_bit_identical_cells(main_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    suite_path, reference, _ = main_run
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        summary = run_quietly(suite_path, tmp_path / "out", scheduler=cluster.scheduler_address)
    assert len(summary.computed) == 4 and not summary.failed
    assert stored(tmp_path / "out") == stored(reference)


def test_sigkill_part_way_then_rerun_matches_an_uninterrupted_run(gated_reference, tmp_path, cli):
    suite_path, reference = gated_reference
    out = tmp_path / "out"
    gate = tmp_path / "gate-never-opens"
    process = cli(suite_path, out, "--workers", "2", env={GATE_VARIABLE: str(gate)})
    wait_for_cells(process, out, 2)  # the oracle cells; both workers now wait at the gate
    os.killpg(process.pid, signal.SIGKILL)  # the parent and its pool workers
    process.wait(timeout=30)
    assert process.returncode == -signal.SIGKILL
    oracle_cells = {"wear-step__oracle__0", "wear-step__oracle__1"}
    assert {p.stem for p in (out / "cells").glob("*.json")} == oracle_cells
    # The gate keeps the kill away from any write; these are what a kill landing inside
    # a write would leave (truncated temporaries, the real files untouched), one of them
    # of a cell that the re-run will not rewrite (as after the suite was edited).
    for name in ("cells/wear-step__gated__0.json", "index.json", "cells/retired__x__0.json"):
        (out / (name + TEMPORARY_SUFFIX)).write_text('{"trials": [')

    summary = run_quietly(suite_path, out, workers=1)
    assert set(summary.skipped) == oracle_cells  # resumed, not recomputed
    assert set(summary.computed) == {"wear-step__gated__0", "wear-step__gated__1"}
    assert_clean_store(out, oracle_cells | set(summary.computed))
    assert stored(out) == reference


@pytest.mark.parametrize("workers", ["1", "2"])
def test_ctrl_c_stops_at_once_keeps_finished_cells_and_leaves_no_process(
    gated_reference, tmp_path, cli, workers
):
    suite_path, reference = gated_reference
    out = tmp_path / "out"
    gate = tmp_path / "gate-never-opens"
    process = cli(suite_path, out, "--workers", workers, env={GATE_VARIABLE: str(gate)})
    wait_for_cells(process, out, 2)  # the oracle cells; the gated ones are in flight
    helpers = [
        line for line in session_processes(process.pid) if int(line.split()[0]) != process.pid
    ]
    assert len(helpers) >= int(workers)
    # Only the main process may act on Ctrl-C (a worker would report its cell failed).
    assert all(ignores_sigint(int(line.split()[0])) for line in helpers), helpers
    os.killpg(process.pid, signal.SIGINT)  # as a terminal does: the whole process group
    # The gated cells wait at the gate for minutes: ending before that means they were
    # killed, not waited for.
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    assert processes_left(process.pid) == []  # workers and the resource tracker are gone
    oracle_cells = {"wear-step__oracle__0", "wear-step__oracle__1"}
    assert_clean_store(out, oracle_cells)  # finished cells kept, valid, nothing partial
    assert json.loads((out / "manifest.json").read_text())["finished"] is None
    if workers != "1":
        return
    summary = run_quietly(suite_path, out, in_process=True)
    assert set(summary.skipped) == oracle_cells
    assert len(summary.computed) == 2 and not summary.interrupted
    assert_clean_store(out, oracle_cells | set(summary.computed))
    assert stored(out) == reference


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
def test_killing_the_main_process_leaves_no_worker_behind(gated_reference, tmp_path, cli, how):
    suite_path, _ = gated_reference
    out = tmp_path / "out"
    gate = tmp_path / "gate-never-opens"
    process = cli(suite_path, out, "--workers", "2", env={GATE_VARIABLE: str(gate)})
    wait_for_cells(process, out, 2)  # both workers now wait at the gate
    os.kill(process.pid, how)  # the main process only
    process.communicate(timeout=60)
    assert process.returncode == -how
    assert processes_left(process.pid) == []


def test_changed_hyperparameter_recomputes_only_the_affected_cells(main_run, tmp_path):
    _, reference, first = main_run
    out = tmp_path / "out"
    shutil.copytree(reference, out)
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cells").iterdir()}
    changed = write_suite(
        tmp_path, "[{name: kohonen, hyperparameters: {width_final: 0.8}}, oracle]"
    )

    summary = run_quietly(changed, out, in_process=True)
    kohonen = {c for c in first.computed if "__kohonen__" in c}
    assert set(summary.computed) == kohonen
    assert set(summary.skipped) == set(first.computed) - kohonen
    after = {p.name: p.stat().st_mtime_ns for p in (out / "cells").iterdir()}
    for cell in summary.skipped:  # untouched on disk
        assert after[f"{cell}.json"] == before[f"{cell}.json"]
    old, new = stored(reference), stored(out)
    for cell in kohonen:
        assert old[f"cells/{cell}.json"] != new[f"cells/{cell}.json"]
        result = json.loads(new[f"cells/{cell}.json"])
        assert result["config"]["learner"]["hyperparameters"] == {"width_final": 0.8}
    assert_clean_store(out, set(first.computed))

    again = run_quietly(changed, out, in_process=True)
    assert not again.computed and len(again.skipped) == 4


def test_failing_cell_is_recorded_in_process_and_cleared_once_it_succeeds(tmp_path):
    out = tmp_path / "out"
    summary = run_quietly(write_suite(tmp_path, BROKEN_LEARNERS), out, in_process=True)
    broken = {"wear-step__broken__0", "wear-step__broken__1"}
    assert set(summary.failed) == broken and len(summary.computed) == 2
    assert_clean_store(out, set(summary.computed), failed=broken)
    for cell in broken:
        failure = json.loads((out / "failures" / f"{cell}.json").read_text())
        assert failure["cell_id"] == cell and "RaisesOnLearn always raises" in failure["traceback"]

    fixed = write_suite(tmp_path, "[oracle, {name: kohonen, label: broken}]")
    rerun = run_quietly(fixed, out, in_process=True)
    assert set(rerun.computed) == broken and len(rerun.skipped) == 2
    assert_clean_store(out, set(summary.computed) | broken)
    assert not list((out / "failures").glob("*.json"))


def test_failing_cell_in_workers_makes_testbed_run_exit_non_zero(tmp_path, cli):
    out = tmp_path / "out"
    process = cli(write_suite(tmp_path, BROKEN_LEARNERS), out, "--workers", "2")
    stdout, stderr = process.communicate(timeout=180)
    assert process.returncode == 1, stderr
    broken = {"wear-step__broken__0", "wear-step__broken__1"}
    assert_clean_store(out, {"wear-step__oracle__0", "wear-step__oracle__1"}, failed=broken)
    for cell in broken:
        failure = json.loads((out / "failures" / f"{cell}.json").read_text())
        assert failure["traceback"].startswith("Traceback (most recent call last)")
        assert "in learn_one" in failure["traceback"]  # the worker's own frames
        assert "RaisesOnLearn always raises" in failure["traceback"]
        assert f"failed: {cell}" in stderr
    assert "2 cells computed, 0 already stored, 2 failed" in stdout


@pytest.mark.parametrize("step", ["fsync", "replace"])
def test_an_interrupted_write_keeps_the_old_file_and_leaves_no_temporary(
    tmp_path, monkeypatch, step
):
    path = tmp_path / "cells" / "a.json"
    write_atomically(path, b"old")

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(testbed.store.os, step, interrupt)  # Ctrl-C arrives at this step
    with pytest.raises(KeyboardInterrupt):
        write_atomically(path, b"new")
    monkeypatch.undo()
    assert path.read_bytes() == b"old"
    assert sorted(tmp_path.rglob("*")) == [tmp_path / "cells", path]


def test_damaged_and_foreign_cells_are_recomputed_with_a_note(main_run, tmp_path):
    _, reference, first = main_run
    out = tmp_path / "out"
    shutil.copytree(reference, out)
    truncated, emptied, foreign, intact = sorted(first.computed)
    text = (out / "cells" / f"{truncated}.json").read_text()
    (out / "cells" / f"{truncated}.json").write_text(text[: len(text) // 3])
    (out / "cells" / f"{emptied}.json").write_text("")
    shutil.copy(out / "cells" / f"{intact}.json", out / "cells" / f"{foreign}.json")
    dead = {"pid": 4_000_000, "host": "gone", "started": "2026-01-01T00:00:00+00:00"}
    (out / ".lock").write_text(json.dumps(dead))  # a lock file left by a killed run
    notes = []

    summary = run_quietly(main_run[0], out, in_process=True, warn=notes.append)
    assert set(summary.recomputed) == {truncated, emptied, foreign}
    assert summary.skipped == [intact] and set(summary.computed) == set(summary.recomputed)
    assert any("took over the lock" in note and "pid 4000000 on gone" in note for note in notes)
    for cell in summary.recomputed:
        assert any(note.startswith(f"note: recomputing {cell}: cells/") for note in notes)
    assert_clean_store(out, set(first.computed))
    assert stored(out) == stored(reference)


def test_a_camera_override_is_what_the_manifest_and_the_cells_say(tmp_path):
    suite_path = write_suite(tmp_path, "[oracle]", trials=3, seeds=1, babbling=10)
    suite_path.write_text(suite_path.read_text().replace("camera: fast", "camera: rendered"))
    out = tmp_path / "out"
    run_quietly(suite_path, out, in_process=True, camera="fast")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["overrides"] == {"camera": "fast"} and manifest["camera"] == "fast"
    assert manifest["runs"][-1]["overrides"] == {"camera": "fast"}
    assert "camera: fast" in manifest["suite_definition"]
    cell = json.loads((out / "cells" / "wear-step__oracle__0.json").read_text())
    assert cell["config"]["camera"] == "fast"
    assert manifest["cell_hashes"] == {"wear-step__oracle__0": cell["config_hash"]}

    run_quietly(suite_path, out, in_process=True)  # resumed without the override
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["overrides"] == {} and "camera: rendered" in manifest["suite_definition"]
    assert manifest["camera"] == "rendered"
    assert [run["overrides"] for run in manifest["runs"]] == [{"camera": "fast"}, {}]
    cell = json.loads((out / "cells" / "wear-step__oracle__0.json").read_text())
    assert cell["config"]["camera"] == "rendered"  # recomputed: the definition changed


def test_a_second_run_on_the_same_directory_is_refused_and_the_first_finishes(
    gated_reference, tmp_path, cli
):
    suite_path, reference = gated_reference
    out = tmp_path / "out"
    gate = tmp_path / "gate"
    first = cli(suite_path, out, "--workers", "1", env={GATE_VARIABLE: str(gate)})
    wait_for_cells(first, out, 2)  # the first run holds the lock, inside a gated cell
    second = cli(suite_path, out, "--workers", "1")
    _, stderr = second.communicate(timeout=120)
    assert second.returncode == 2, stderr
    assert f"in use by another testbed run (pid {first.pid} on " in stderr
    assert len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr
    gate.touch()
    _, stderr = first.communicate(timeout=300)
    assert first.returncode == 0, stderr
    assert stored(out) == reference
