"""Reading the results store: user errors, partial runs, damaged files."""

from __future__ import annotations

import json

import pytest

from reports import ReportError, load_results
from tests.reports.synthetic_results import FAILED, MISSING, make_cell


def test_not_a_directory_is_a_user_error(tmp_path):
    with pytest.raises(ReportError, match="is not a directory"):
        load_results(tmp_path / "nowhere")


def test_directory_without_results_is_a_user_error(tmp_path):
    with pytest.raises(ReportError, match="not a results directory"):
        load_results(tmp_path)


def test_results_without_cells_is_a_user_error(tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps({"suite": "quick", "cells": ["a__b__0"]}))
    with pytest.raises(ReportError, match="no completed cell"):
        load_results(tmp_path)


def test_partial_run_lists_missing_and_failed_cells(results_dir):
    results = load_results(results_dir)
    assert results.missing == [MISSING]
    assert [f["cell_id"] for f in results.failures] == [FAILED]
    assert len(results.cells) == len(results.expected) - 2
    assert results.scenarios() == ["stationary", "link-wear-step", "camera-ramp"]
    assert results.learners() == ["nested", "mlp", "oracle", "frozen-nested"]


def test_damaged_cell_file_is_reported_not_fatal(tmp_path):
    (tmp_path / "cells").mkdir()
    cell = make_cell("quick", "stationary", "nested", 0, 30)
    (tmp_path / "cells" / f"{cell.cell_id}.json").write_text(cell.to_json())
    (tmp_path / "cells" / "broken__x__0.json").write_text('{"suite": ')
    results = load_results(tmp_path)
    assert [c.cell_id for c in results.cells] == [cell.cell_id]
    assert list(results.unreadable) == ["broken__x__0.json"]
    assert results.suite == "quick"  # from the cells when the manifest is absent
