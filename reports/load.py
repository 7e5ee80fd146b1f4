"""Reading a results directory written by `testbed run`.

Layout (the runner's contract)::

    <results dir>/
      manifest.json            suite, suite_hash, suite_definition, cells (all expected),
                               versions, git_revision, started, finished, host
      cells/<cell_id>.json     CellResult.to_json() of every completed cell
      failures/<cell_id>.json  {"cell_id", "scenario", "learner", "seed", "traceback"}
      images/<cell_id>/*.png   wrist-camera snapshots named by CellResult.snapshots

A partial run (interrupted, or some cells failed) is fine: whatever is there is read, and
the expected cells that are neither complete nor failed are listed as missing.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from testbed.records import CellResult


class ReportError(Exception):
    """A user error: the directory is not a results directory or holds nothing to report."""


@dataclass
class Results:
    """What a results directory holds.

    Attributes:
        directory: the results directory.
        manifest: manifest.json as a dict ({} when absent).
        cells: completed cells, sorted by (scenario, learner, seed).
        failures: failure records of failed cells.
        unreadable: {file name: reason} for cell files that could not be parsed.
    """

    directory: Path
    manifest: dict
    cells: list[CellResult]
    failures: list[dict] = field(default_factory=list)
    unreadable: dict[str, str] = field(default_factory=dict)

    @property
    def suite(self) -> str:
        """Suite name from the manifest, else from the cells."""
        if self.manifest.get("suite"):
            return str(self.manifest["suite"])
        return self.cells[0].suite if self.cells else "?"

    @property
    def expected(self) -> list[str]:
        """All cell ids the suite defines (from the manifest)."""
        return list(self.manifest.get("cells") or [])

    @property
    def missing(self) -> list[str]:
        """Expected cells that neither completed nor failed (not run yet, or unreadable)."""
        done = {cell.cell_id for cell in self.cells}
        done |= {str(failure.get("cell_id")) for failure in self.failures}
        return [cell for cell in self.expected if cell not in done]

    def scenarios(self) -> list[str]:
        """Scenario names in the order the suite lists them (first appearance)."""
        return list(dict.fromkeys(cell.scenario for cell in self.cells))

    def learners(self, scenario: str | None = None) -> list[str]:
        """Learner labels (of one scenario), in suite order."""
        return list(
            dict.fromkeys(
                cell.learner for cell in self.cells if scenario is None or cell.scenario == scenario
            )
        )

    def cells_of(self, scenario: str, learner: str) -> list[CellResult]:
        """The completed cells of one scenario and learner, by seed."""
        return [c for c in self.cells if c.scenario == scenario and c.learner == learner]


def _read_json(path: Path) -> dict:
    with path.open(encoding="utf-8") as stream:
        return json.load(stream)


def _suite_order(manifest: dict) -> dict[str, int]:
    """Position of each cell id in the manifest, so cells sort in suite order."""
    return {cell: index for index, cell in enumerate(manifest.get("cells") or [])}


def load_results(directory: str | Path) -> Results:
    """Read a results directory.

    Raises:
        ReportError: the path is not a directory, is not a results directory (neither
            manifest.json nor cells/), or holds no completed cell.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise ReportError(f"{directory} is not a directory")
    manifest_path = directory / "manifest.json"
    cells_dir = directory / "cells"
    if not manifest_path.is_file() and not cells_dir.is_dir():
        raise ReportError(
            f"{directory} is not a results directory: it has neither manifest.json nor cells/ "
            "(write one with `testbed run SUITE --out DIR`)"
        )
    manifest: dict = {}
    if manifest_path.is_file():
        try:
            manifest = _read_json(manifest_path)
        except (OSError, json.JSONDecodeError) as error:
            raise ReportError(f"{manifest_path} is not readable JSON: {error}") from error
    cells: list[CellResult] = []
    unreadable: dict[str, str] = {}
    for path in sorted(cells_dir.glob("*.json")) if cells_dir.is_dir() else []:
        try:
            cells.append(CellResult.from_json(path.read_text(encoding="utf-8")))
        except (OSError, ValueError, TypeError, KeyError) as error:
            # A damaged cell file should not hide the rest of the run; it is listed in the
            # report as unreadable instead.
            unreadable[path.name] = f"{type(error).__name__}: {error}"
    if manifest.get("cells"):
        # Cells of learners or scenarios since removed from the suite are not reported.
        expected_ids = set(manifest["cells"])
        cells = [cell for cell in cells if cell.cell_id in expected_ids]
    failures = []
    failures_dir = directory / "failures"
    for path in sorted(failures_dir.glob("*.json")) if failures_dir.is_dir() else []:
        try:
            failures.append(_read_json(path))
        except (OSError, json.JSONDecodeError) as error:
            failures.append({"cell_id": path.stem, "traceback": f"unreadable: {error}"})
    if not cells:
        expected = len(manifest.get("cells") or [])
        raise ReportError(
            f"{directory} holds no completed cell (expected {expected}, failed "
            f"{len(failures)}, unreadable {len(unreadable)}): nothing to report yet"
        )
    order = _suite_order(manifest)
    cells.sort(key=lambda c: (order.get(c.cell_id, len(order)), c.scenario, c.learner, c.seed))
    return Results(directory, manifest, cells, failures, unreadable)
