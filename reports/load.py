"""Reading a results directory written by `testbed run`.

Layout (the runner's contract)::

    <results dir>/
      manifest.json            suite, suite_hash, suite_definition, cells (all expected),
                               cell_hashes ({cell id: config hash} of the current suite),
                               overrides, versions, git_revision, started, finished, host,
                               runs
      index.json               {cell id: {config_hash, status, file, sha256}}
      cells/<cell_id>.json     CellResult.to_json() of every completed cell
      failures/<cell_id>.json  {"cell_id", "scenario", "learner", "seed", "config_hash",
                                "traceback"}
      images/<cell_id>/*.png   wrist-camera snapshots named by CellResult.snapshots

A partial run (interrupted, or some cells failed) is fine: whatever is there is read, and
the expected cells that are neither complete nor failed are listed as missing. Only cells
of the manifest's suite are used: a cell file computed from another definition (its config
hash differs from the manifest's), holding another cell, of a cell not in the suite, or
superseded by a later failure is listed as stale, never shown under a current label.
"""

from __future__ import annotations

import hashlib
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
        unreadable: {file name: reason} for cell files that could not be parsed (or
            whose checksum differs from index.json).
        stale: {file relative to the directory: reason} for cell and failure files that
            do not belong to the manifest's suite (not used in the report).
    """

    directory: Path
    manifest: dict
    cells: list[CellResult]
    failures: list[dict] = field(default_factory=list)
    unreadable: dict[str, str] = field(default_factory=dict)
    stale: dict[str, str] = field(default_factory=dict)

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


def _read_json(path: Path):
    """A JSON file's value. Raises ValueError (also for non-UTF-8 bytes) or OSError."""
    return json.loads(path.read_bytes())


def _suite_order(manifest: dict) -> dict[str, int]:
    """Position of each cell id in the manifest, so cells sort in suite order."""
    return {cell: index for index, cell in enumerate(manifest.get("cells") or [])}


def _read_manifest(path: Path) -> dict:
    """manifest.json, checked for the keys the report needs."""
    try:
        manifest = _read_json(path)
    except (OSError, ValueError) as error:
        raise ReportError(f"{path} is not readable JSON: {error}") from error
    if not isinstance(manifest, dict):
        raise ReportError(
            f"{path} is damaged: expected a JSON object, got {type(manifest).__name__}"
        )
    missing = [key for key in ("suite", "cells") if key not in manifest]
    if missing:
        raise ReportError(f"{path} is damaged: it lacks {', '.join(missing)}")
    cells = manifest["cells"]
    if not isinstance(cells, list) or not all(isinstance(cell, str) for cell in cells):
        raise ReportError(f"{path} is damaged: 'cells' is not a list of cell ids")
    hashes = manifest.get("cell_hashes")
    if hashes is not None and not isinstance(hashes, dict):
        raise ReportError(f"{path} is damaged: 'cell_hashes' is not a map of cell ids")
    return manifest


def _read_index(directory: Path, unreadable: dict[str, str]) -> dict:
    """index.json's entries by cell id ({} when absent; noted as unreadable if damaged)."""
    path = directory / "index.json"
    if not path.is_file():
        return {}
    try:
        index = _read_json(path)
    except (OSError, ValueError) as error:
        unreadable[path.name] = f"{type(error).__name__}: {error}"
        return {}
    if not isinstance(index, dict) or not all(isinstance(e, dict) for e in index.values()):
        unreadable[path.name] = "not an index"
        return {}
    return index


def _why_stale(cell_id: str, config_hash, kind: str, manifest: dict, index: dict) -> str | None:
    """Why a cell or failure file (of ``cell_id``, with ``config_hash``) is not part of the
    manifest's suite, or None when it is."""
    expected = manifest.get("cells")
    if expected is not None and cell_id not in set(expected):
        return "not a cell of the current suite"
    wanted = (manifest.get("cell_hashes") or {}).get(cell_id)
    if wanted is not None and config_hash != wanted:
        return (
            f"computed from another definition (config hash {config_hash}; the suite's is {wanted})"
        )
    entry = index.get(cell_id)
    if entry is not None and entry.get("status") != kind:
        return "superseded by a later " + ("failure" if kind == "done" else "result")
    return None


def _read_cells(directory: Path, manifest: dict, index: dict, unreadable, stale):
    cells: list[CellResult] = []
    cells_dir = directory / "cells"
    for path in sorted(cells_dir.glob("*.json")) if cells_dir.is_dir() else []:
        try:
            data = path.read_bytes()
            cell = CellResult.from_json(data.decode("utf-8"))
        except (OSError, ValueError, TypeError, KeyError, AttributeError) as error:
            # A damaged cell file should not hide the rest of the run; it is listed in the
            # report as unreadable instead.
            unreadable[path.name] = f"{type(error).__name__}: {error}"
            continue
        checksum = (index.get(path.stem) or {}).get("sha256")
        if checksum is not None and checksum != hashlib.sha256(data).hexdigest():
            unreadable[path.name] = "its checksum differs from index.json (damaged)"
            continue
        relative = f"cells/{path.name}"
        if cell.cell_id != path.stem:
            stale[relative] = f"holds the result of another cell ({cell.cell_id})"
            continue
        reason = _why_stale(cell.cell_id, cell.config_hash, "done", manifest, index)
        if reason is not None:
            stale[relative] = reason
            continue
        cells.append(cell)
    return cells


def _read_failures(directory: Path, manifest: dict, index: dict, done: set[str], stale):
    failures = []
    failures_dir = directory / "failures"
    for path in sorted(failures_dir.glob("*.json")) if failures_dir.is_dir() else []:
        try:
            failure = _read_json(path)
        except (OSError, ValueError) as error:
            failure = {"cell_id": path.stem, "traceback": f"unreadable: {error}"}
        if not isinstance(failure, dict):
            failure = {"cell_id": path.stem, "traceback": "unreadable: not a JSON object"}
        failure["cell_id"] = str(failure.get("cell_id", path.stem))
        if failure["cell_id"] in done:
            continue  # the cell succeeded later
        # An unreadable failure has no hash to compare: it is listed unless foreign.
        config_hash = failure.get("config_hash", (manifest.get("cell_hashes") or {}).get(path.stem))
        reason = _why_stale(failure["cell_id"], config_hash, "failed", manifest, index)
        if reason is not None:
            stale[f"failures/{path.name}"] = reason
            continue
        failures.append(failure)
    return failures


def load_results(directory: str | Path) -> Results:
    """Read a results directory.

    Raises:
        ReportError: the path is not a directory, is not a results directory (neither
            manifest.json nor cells/), its manifest is damaged, or it holds no completed
            cell of its suite.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise ReportError(f"{directory} is not a directory")
    manifest_path = directory / "manifest.json"
    if not manifest_path.is_file() and not (directory / "cells").is_dir():
        raise ReportError(
            f"{directory} is not a results directory: it has neither manifest.json nor cells/ "
            "(write one with `testbed run SUITE --out DIR`)"
        )
    manifest = _read_manifest(manifest_path) if manifest_path.is_file() else {}
    unreadable: dict[str, str] = {}
    stale: dict[str, str] = {}
    index = _read_index(directory, unreadable)
    cells = _read_cells(directory, manifest, index, unreadable, stale)
    done = {cell.cell_id for cell in cells}
    failures = _read_failures(directory, manifest, index, done, stale)
    if not cells:
        expected = len(manifest.get("cells") or [])
        raise ReportError(
            f"{directory} holds no completed cell of its suite (expected {expected}, failed "
            f"{len(failures)}, unreadable {len(unreadable)}, stale {len(stale)}): nothing to "
            "report yet"
        )
    order = _suite_order(manifest)
    cells.sort(key=lambda c: (order.get(c.cell_id, len(order)), c.scenario, c.learner, c.seed))
    return Results(directory, manifest, cells, failures, unreadable, stale)
