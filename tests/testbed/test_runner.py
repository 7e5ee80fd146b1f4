"""The runner: identical results on any executor, resumable after SIGKILL and Ctrl-C,
recomputation of changed cells only, and recorded failures.

Suites here are tiny (fast camera, 50 babbling samples, a few dozen trials) so one run takes
seconds; most of the time goes into starting spawned workers (each imports Drake).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import testbed.store
from scenarios import load_suite
from testbed.records import CellResult
from testbed.runner import run_suite
from testbed.store import TEMPORARY_SUFFIX, write_atomically

REPO_ROOT = Path(__file__).resolve().parents[2]
HELPERS = "tests.testbed.failing_learner"
#: failing_learner.GATE_VARIABLE, repeated: the helper module is importable only once the
#: ``helpers_importable`` fixture has put the repository root on sys.path.
GATE_VARIABLE = "TESTBED_TEST_GATE"

SUITE_TEMPLATE = """
name: {name}
seed: 3
seeds: 2
trials: {trials}
babbling_samples: 50
babbling_move: 0.1
camera: fast
learners: {learners}
scenarios:
  - name: wear-step
    perturbations:
      - perturbation: {{kind: link_wear, forearm: 1.08}}
        schedule: {{kind: step, at: 10}}
        label: wear
"""

#: Registered learners; each seed-0 cell also renders its drift snapshots.
MAIN_LEARNERS = "[kohonen, oracle]"
#: The oracle cells come first and finish; the gated ones block while the gate is shut.
GATED_LEARNERS = f"[oracle, {{name: '{HELPERS}:GatedKohonen', label: gated}}]"
BROKEN_LEARNERS = f"[oracle, {{name: '{HELPERS}:RaisesOnLearn', label: broken}}]"


@pytest.fixture(scope="module", autouse=True)
def helpers_importable():
    """The repository root on sys.path, so suites can name the helper learners by import
    path here and in spawned workers (which start with the parent's sys.path)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.syspath_prepend(str(REPO_ROOT))
        yield


def write_suite(directory: Path, learners: str, name: str = "runner", trials: int = 20) -> Path:
    path = directory / f"{name}.yaml"
    path.write_text(SUITE_TEMPLATE.format(name=name, learners=learners, trials=trials))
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


@pytest.fixture
def cli():
    """Start ``testbed run`` in a subprocess: ``cli(suite, out, *options, env=...)``.

    Each run gets its own session, so its pool workers can be killed with it, and the
    repository root on PYTHONPATH for the helper learners. Runs still alive at teardown (a
    failed test) are killed, so no gated run outlives its test.
    """
    started: list[subprocess.Popen] = []

    def start(suite_path: Path, out: Path, *options: str, env: dict | None = None):
        environment = {**os.environ, "PYTHONPATH": str(REPO_ROOT), **(env or {})}
        process = subprocess.Popen(
            [sys.executable, "-m", "testbed.cli", "run", str(suite_path), "--out", str(out),
             "--quiet", "--no-report", *options],
            cwd=out.parent, env=environment, start_new_session=True,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        started.append(process)
        return process

    yield start
    for process in started:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()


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


@pytest.fixture(scope="module")
def main_run(tmp_path_factory):
    """The main suite run uninterrupted with one worker (in-process): (suite, out, summary)."""
    directory = tmp_path_factory.mktemp("main")
    suite_path = write_suite(directory, MAIN_LEARNERS)
    summary = run_quietly(suite_path, directory / "out", workers=1)
    return suite_path, directory / "out", summary


@pytest.fixture(scope="module")
def gated_reference(tmp_path_factory):
    """The gated suite (gate open: plain Kohonen) run uninterrupted: (suite path, stored)."""
    directory = tmp_path_factory.mktemp("gated")
    suite_path = write_suite(directory, GATED_LEARNERS, name="gated", trials=15)
    summary = run_quietly(suite_path, directory / "out", workers=1)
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


def test_sigint_stops_cleanly_and_a_rerun_completes_the_rest(gated_reference, tmp_path, cli):
    suite_path, reference = gated_reference
    out = tmp_path / "out"
    gate = tmp_path / "gate-never-opens"
    process = cli(suite_path, out, "--workers", "1", env={GATE_VARIABLE: str(gate)})
    wait_for_cells(process, out, 2)  # in-process run, now inside the first gated cell
    os.kill(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert "interrupted" in stderr
    oracle_cells = {"wear-step__oracle__0", "wear-step__oracle__1"}
    assert_clean_store(out, oracle_cells)  # finished cells kept, valid, nothing partial
    assert json.loads((out / "manifest.json").read_text())["finished"] is None

    summary = run_quietly(suite_path, out, workers=1)
    assert set(summary.skipped) == oracle_cells
    assert len(summary.computed) == 2 and not summary.interrupted
    assert_clean_store(out, oracle_cells | set(summary.computed))
    assert stored(out) == reference


def test_changed_hyperparameter_recomputes_only_the_affected_cells(main_run, tmp_path):
    _, reference, first = main_run
    out = tmp_path / "out"
    shutil.copytree(reference, out)
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cells").iterdir()}
    changed = write_suite(
        tmp_path, "[{name: kohonen, hyperparameters: {width_final: 0.8}}, oracle]"
    )

    summary = run_quietly(changed, out, workers=1)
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

    again = run_quietly(changed, out, workers=1)
    assert not again.computed and len(again.skipped) == 4


def test_failing_cell_is_recorded_in_process_and_cleared_once_it_succeeds(tmp_path):
    out = tmp_path / "out"
    summary = run_quietly(write_suite(tmp_path, BROKEN_LEARNERS), out, workers=1)
    broken = {"wear-step__broken__0", "wear-step__broken__1"}
    assert set(summary.failed) == broken and len(summary.computed) == 2
    assert_clean_store(out, set(summary.computed), failed=broken)
    for cell in broken:
        failure = json.loads((out / "failures" / f"{cell}.json").read_text())
        assert failure["cell_id"] == cell and "RaisesOnLearn always raises" in failure["traceback"]

    fixed = write_suite(tmp_path, "[oracle, {name: kohonen, label: broken}]")
    rerun = run_quietly(fixed, out, workers=1)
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
