"""The report reads only cells of the manifest's suite; damaged stores are user errors."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from reports import ReportError, load_results
from testbed.cli import main
from tests.reports.synthetic_results import make_cell

IDS = ("stationary__nested__0", "stationary__nested__1", "stationary__mlp__0")


def write_store(directory: Path, hashes: dict[str, str] | None = None, n_trials: int = 30):
    """Cells of IDS, each with its synthetic config hash, and a manifest naming them with
    ``hashes`` (default: the cells' own)."""
    cells = {}
    for identifier in IDS:
        _, learner, seed = identifier.split("__")
        cell = make_cell("s", "stationary", learner, int(seed), n_trials)
        cells[identifier] = cell
        (directory / "cells").mkdir(parents=True, exist_ok=True)
        (directory / "cells" / f"{identifier}.json").write_text(cell.to_json())
    if hashes is None:
        hashes = {identifier: cell.config_hash for identifier, cell in cells.items()}
    manifest = {"suite": "s", "cells": list(hashes), "cell_hashes": hashes}
    (directory / "manifest.json").write_text(json.dumps(manifest))
    return cells


def test_cells_of_another_definition_are_stale_not_reported(tmp_path):
    cells = write_store(tmp_path)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    manifest["cell_hashes"]["stationary__nested__1"] = "the-edited-suite's-hash"
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    results = load_results(tmp_path)
    assert [cell.cell_id for cell in results.cells] == [
        "stationary__nested__0",
        "stationary__mlp__0",
    ]
    assert list(results.stale) == ["cells/stationary__nested__1.json"]
    assert (
        cells["stationary__nested__1"].config_hash
        in results.stale["cells/stationary__nested__1.json"]
    )
    assert results.missing == ["stationary__nested__1"]  # to be recomputed, so not complete


def test_a_cell_file_holding_another_cell_is_stale_not_counted_twice(tmp_path):
    cells = write_store(tmp_path)
    path = tmp_path / "cells" / "stationary__nested__1.json"
    path.write_text(cells["stationary__nested__0"].to_json())
    results = load_results(tmp_path)
    assert [cell.cell_id for cell in results.cells] == [
        "stationary__nested__0",
        "stationary__mlp__0",
    ]
    assert (
        "another cell (stationary__nested__0)" in results.stale["cells/stationary__nested__1.json"]
    )


def test_cells_not_in_the_suite_and_superseded_cells_are_stale(tmp_path):
    write_store(tmp_path)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    del manifest["cell_hashes"]["stationary__mlp__0"]
    manifest["cells"].remove("stationary__mlp__0")
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    index = {"stationary__nested__1": {"config_hash": "x", "status": "failed", "file": "f"}}
    (tmp_path / "index.json").write_text(json.dumps(index))
    results = load_results(tmp_path)
    assert [cell.cell_id for cell in results.cells] == ["stationary__nested__0"]
    assert results.stale == {
        "cells/stationary__mlp__0.json": "not a cell of the current suite",
        "cells/stationary__nested__1.json": "superseded by a later failure",
    }


def test_a_cell_whose_checksum_differs_from_the_index_is_unreadable(tmp_path):
    cells = write_store(tmp_path)
    index = {"stationary__nested__0": {"config_hash": "x", "status": "done", "file": "f",
                                 "sha256": "0" * 64}}  # fmt: skip
    (tmp_path / "index.json").write_text(json.dumps(index))
    results = load_results(tmp_path)
    assert "stationary__nested__0.json" in results.unreadable
    assert cells["stationary__nested__0"] not in results.cells


def test_a_stale_failure_is_not_shown_and_a_binary_one_is_listed(tmp_path):
    write_store(tmp_path)
    (tmp_path / "failures").mkdir()
    for identifier in ("stationary__mlp__0", "stationary__nested__1"):
        (tmp_path / "cells" / f"{identifier}.json").unlink()
    old = {"cell_id": "stationary__mlp__0", "config_hash": "an-old-hash", "traceback": "old"}
    (tmp_path / "failures" / "stationary__mlp__0.json").write_text(json.dumps(old))
    (tmp_path / "failures" / "stationary__nested__1.json").write_bytes(b"\xff\x00\x81binary")
    results = load_results(tmp_path)
    assert "another definition" in results.stale["failures/stationary__mlp__0.json"]
    assert [failure["cell_id"] for failure in results.failures] == ["stationary__nested__1"]
    assert results.failures[0]["traceback"].startswith("unreadable")
    assert results.missing == ["stationary__mlp__0"]


def test_a_suite_edited_and_resumed_reports_only_the_current_cells(tmp_path):
    """The issue's case: trials 40 -> 30, the re-run interrupted after one cell."""
    old = write_store(tmp_path, n_trials=40)
    new_hashes = {identifier: f"{cell.config_hash}-30" for identifier, cell in old.items()}
    rerun = dataclasses.replace(
        make_cell("s", "stationary", "nested", 0, 30),
        config_hash=new_hashes["stationary__nested__0"],
    )
    (tmp_path / "cells" / "stationary__nested__0.json").write_text(rerun.to_json())
    manifest = {"suite": "s", "cells": list(new_hashes), "cell_hashes": new_hashes}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    results = load_results(tmp_path)
    assert [len(cell.trials) for cell in results.cells] == [30]
    assert sorted(results.stale) == [
        "cells/stationary__mlp__0.json",
        "cells/stationary__nested__1.json",
    ]


@pytest.mark.parametrize(
    "content, problem",
    [
        (b"\x89PNG\x00\xff", "not readable JSON"),
        (b"[1, 2]", "expected a JSON object"),
        (b"null", "expected a JSON object"),
        (b'{"suite": "s"}', "lacks cells"),
        (b'{"suite": "s", "cells": "abc"}', "not a list"),
    ],
)
def test_a_damaged_manifest_is_a_user_error_of_report(tmp_path, capsys, content, problem):
    write_store(tmp_path)
    (tmp_path / "manifest.json").write_bytes(content)
    with pytest.raises(ReportError, match=problem):
        load_results(tmp_path)
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "manifest.json" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_only_stale_cells_is_nothing_to_report(tmp_path):
    write_store(tmp_path, hashes={identifier: "new" for identifier in IDS})
    with pytest.raises(ReportError, match=r"no completed cell of its suite.*stale 3"):
        load_results(tmp_path)
