"""The results store proves what it holds: checksums, hashes, the run lock, the manifest.

These tests need no plant: cells are small hand-made ``CellResult`` values.
"""

from __future__ import annotations

import json
import os
import socket
import threading

import pytest
from hypothesis import given
from hypothesis import strategies as st

from testbed.records import CellResult, TrialRecord
from testbed.store import (
    LOCK_FILE,
    TEMPORARY_SUFFIX,
    ResultsStore,
    StoreError,
    StoreLocked,
    write_atomically,
)

ORDINARY = ("not stored", "failed before", "definition changed")


def make_cell(learner: str = "nested", seed: int = 0, config_hash: str = "h1") -> CellResult:
    trial = TrialRecord(
        trial=0, errors=[0.01, 0.002], moves_to_precision=None, sensed_success=False,
        lost_steps=0, failure=None, samples_learned=2, total_samples=12, learner_cpu_s=0.001,
    )  # fmt: skip
    return CellResult(
        suite="s", scenario="wear", learner=learner, seed=seed, config_hash=config_hash,
        config={"trials": 1}, babbling_samples=10, drifts=[], trials=[trial], wall_s=0.5,
    )  # fmt: skip


@pytest.fixture
def store(tmp_path):
    with ResultsStore(tmp_path / "out") as opened:
        yield opened


def stored_cell(store: ResultsStore, **kwargs) -> CellResult:
    cell = make_cell(**kwargs)
    store.write_cell(cell, {})
    assert store.check(cell.cell_id, cell.config_hash) is None
    return cell


def test_a_stored_cell_is_proven_after_reopening(tmp_path):
    with ResultsStore(tmp_path / "out") as store:
        cell = stored_cell(store)
    with ResultsStore(tmp_path / "out") as reopened:
        assert reopened.check(cell.cell_id, "h1") is None
        assert reopened.check(cell.cell_id, "h2") == "definition changed"
        assert reopened.check("wear__other__0", "h1") == "not stored"
        assert reopened.read_cell(cell.cell_id) == cell


@pytest.mark.parametrize(
    "damage",
    ["truncate", "empty", "one digit changed", "deleted", "another cell's content", "not utf-8"],
)
def test_a_damaged_or_foreign_cell_file_is_not_counted_as_stored(store, damage):
    cell = stored_cell(store)
    path = store.root / "cells" / f"{cell.cell_id}.json"
    text = path.read_text()
    if damage == "truncate":
        path.write_text(text[: len(text) // 2])
    elif damage == "empty":
        path.write_text("")
    elif damage == "one digit changed":
        path.write_text(text.replace("0.002", "0.003"))
    elif damage == "deleted":
        path.unlink()
    elif damage == "another cell's content":
        path.write_text(make_cell(learner="mlp").to_json())
    else:
        path.write_bytes(b"\xff\xfe" + text.encode())
    reason = store.check(cell.cell_id, "h1")
    assert reason is not None and reason not in ORDINARY
    assert f"cells/{cell.cell_id}.json" in reason


def test_a_failure_replaces_the_older_result_and_a_result_replaces_the_failure(store):
    cell = stored_cell(store)
    store.write_failure(cell.cell_id, "h1", {"traceback": "boom"})
    assert not (store.root / "cells" / f"{cell.cell_id}.json").exists()
    assert store.check(cell.cell_id, "h1") == "failed before"
    assert store.index[cell.cell_id]["status"] == "failed"
    stored_cell(store)
    assert not (store.root / "failures" / f"{cell.cell_id}.json").exists()


@pytest.mark.parametrize("content", [b"garbage{", b'{"a": {"config_hash": ', b"[1, 2]", b"\xff"])
def test_a_damaged_index_is_an_error_naming_it_unless_started_afresh(tmp_path, content):
    out = tmp_path / "out"
    out.mkdir()
    (out / "index.json").write_bytes(content)
    with pytest.raises(StoreError, match=r"index\.json is damaged.*--force"):
        ResultsStore(out)
    with ResultsStore(out, fresh_index=True) as store:  # what --force does
        assert store.index == {}


@pytest.mark.parametrize("content", [b"\x00\x01binary", b"[]", b"null", b'{"suite": '])
def test_a_damaged_manifest_is_an_error_naming_it(store, content):
    (store.root / "manifest.json").write_bytes(content)
    with pytest.raises(StoreError, match=r"manifest\.json is damaged"):
        store.read_manifest()


def start(store: ResultsStore, suite_hash: str = "sh1", overrides: dict | None = None) -> None:
    store.start("s", "name: s\n", suite_hash, {"wear__nested__0": "h1"}, overrides or {}, {})


def test_the_manifest_keeps_the_first_start_and_records_each_resume(tmp_path):
    with ResultsStore(tmp_path / "out") as store:
        start(store, overrides={"camera": "fast"})
        store.finish({"computed": 1, "skipped": 0, "failed": 0})
        first = store.read_manifest()
    (tmp_path / "out" / "manifest.json").write_text(
        json.dumps({**first, "started": "2020-01-01T00:00:00+00:00"})  # an old first start
    )
    with ResultsStore(tmp_path / "out") as store:
        start(store, suite_hash="sh2")
        manifest = store.read_manifest()
    assert manifest["started"] == "2020-01-01T00:00:00+00:00"
    assert manifest["finished"] is None and manifest["suite_hash"] == "sh2"
    assert manifest["overrides"] == {}  # the current run's
    assert [run["suite_hash"] for run in manifest["runs"]] == ["sh1", "sh2"]
    assert [run["overrides"] for run in manifest["runs"]] == [{"camera": "fast"}, {}]
    assert manifest["runs"][0]["computed"] == 1 and manifest["runs"][1]["finished"] is None
    assert manifest["cell_hashes"] == {"wear__nested__0": "h1"}


def test_a_second_store_on_the_same_directory_is_refused_naming_the_holder(store):
    with pytest.raises(StoreLocked) as caught:
        ResultsStore(store.root)
    message = str(caught.value)
    assert f"pid {os.getpid()} on {socket.gethostname()}" in message and "started 20" in message
    store.close()
    with ResultsStore(store.root) as again:  # free once released
        assert again.taken_over_from is None  # a clean release leaves no holder behind


def test_a_lock_left_by_a_dead_run_is_taken_over_and_named(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    dead = {"pid": 4_000_000, "host": "elsewhere", "started": "2026-01-01T00:00:00+00:00"}
    (out / LOCK_FILE).write_text(json.dumps(dead))  # written, but no process holds the flock
    with ResultsStore(out) as store:
        assert store.taken_over_from == dead
        holder = json.loads((out / LOCK_FILE).read_text())
        assert holder["pid"] == os.getpid()


def test_opening_removes_temporaries_of_killed_runs(tmp_path):
    out = tmp_path / "out"
    (out / "cells").mkdir(parents=True)
    (out / "cells" / f"a.json.x1y2{TEMPORARY_SUFFIX}").write_text('{"trials": [')
    with ResultsStore(out):
        assert not list(out.rglob(f"*{TEMPORARY_SUFFIX}"))


def test_concurrent_writes_of_one_file_use_distinct_temporaries(tmp_path):
    path = tmp_path / "index.json"
    errors = []

    def write_many(value: int) -> None:
        try:
            for _ in range(50):
                write_atomically(path, json.dumps({"writer": value}).encode())
        except OSError as error:  # a shared temporary name fails with FileNotFoundError
            errors.append(error)

    threads = [threading.Thread(target=write_many, args=(n,)) for n in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    assert json.loads(path.read_text())["writer"] in range(4)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["index.json"]


@given(st.binary(max_size=2000))
def test_write_atomically_round_trips(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("atomic") / "sub" / "file.bin"
    write_atomically(path, data)
    assert path.read_bytes() == data


@pytest.mark.parametrize("where", ["a file", "under a file"])
def test_an_output_path_that_cannot_be_a_directory_is_an_error_naming_it(tmp_path, where):
    blocker = tmp_path / "blocker"
    blocker.write_text("not a directory")
    out = blocker if where == "a file" else blocker / "out"
    with pytest.raises(StoreError, match="blocker"):
        ResultsStore(out)


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only directory")
def test_a_read_only_output_directory_is_an_error_naming_it(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    out.chmod(0o500)
    try:
        with pytest.raises(StoreError, match="out"):
            ResultsStore(out)
    finally:
        out.chmod(0o700)


def test_a_cell_copied_with_its_index_entry_under_another_name_is_foreign(store):
    cell = stored_cell(store)
    other = "wear__mlp__0"
    (store.root / "cells" / f"{other}.json").write_bytes(
        (store.root / "cells" / f"{cell.cell_id}.json").read_bytes()
    )
    store.index[other] = {**store.index[cell.cell_id], "file": f"cells/{other}.json"}
    assert "holds another cell (wear__nested__0" in store.check(other, "h1")
