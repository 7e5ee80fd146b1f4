"""The results store: one file per cell, written atomically, plus a manifest and an index.

Layout of a results directory::

    manifest.json            suite definition and hash, expected cells, versions, git
                             revision, start/end times, host
    index.json               cell id -> {"config_hash", "status": "done" | "failed", "file"}
    cells/<cell_id>.json     a CellResult (testbed.records)
    failures/<cell_id>.json  {"cell_id", "scenario", "learner", "seed", "config_hash",
                              "traceback"}
    images/<cell_id>/*.png   wrist-camera snapshots named in the CellResult

Every file is written to a temporary name in the same directory, fsynced and renamed, so
a killed run leaves either the old file or the new one, never a truncated one. Stale
temporary files of a killed run are removed when the store is opened.
"""

from __future__ import annotations

import json
import os
import platform
import socket
import subprocess
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

from testbed.records import CellResult

TEMPORARY_SUFFIX = ".partial"
VERSIONED_PACKAGES = ("oscar-testbed", "drake", "numpy", "scipy", "matplotlib")


def write_atomically(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file, fsync and rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(path.name + TEMPORARY_SUFFIX)
    try:
        with open(temporary, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:  # Ctrl-C (or a full disk) mid-write: leave no temporary behind
        temporary.unlink(missing_ok=True)
        raise


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _versions() -> dict[str, str]:
    versions = {"python": platform.python_version()}
    for package in VERSIONED_PACKAGES:
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return versions


def _git_revision() -> str | None:
    try:
        completed = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return completed.stdout.strip() or None


class ResultsStore:
    """A results directory (see the module docstring)."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        for stale in self.root.rglob(f"*{TEMPORARY_SUFFIX}"):
            stale.unlink()
        self.index = self._read_json("index.json", default={})

    def _read_json(self, name: str, default):
        path = self.root / name
        return json.loads(path.read_text()) if path.exists() else default

    def _write_json(self, name: str, value) -> None:
        write_atomically(self.root / name, json.dumps(value, indent=1).encode())

    # -------------------------------------------------------------------- manifest
    def start(self, suite_name: str, suite_yaml: str, suite_hash: str, cell_ids: list[str]):
        """Write the manifest of a run that is starting."""
        self._write_json(
            "manifest.json",
            {
                "suite": suite_name,
                "suite_hash": suite_hash,
                "suite_definition": suite_yaml,
                "cells": cell_ids,
                "versions": _versions(),
                "git_revision": _git_revision(),
                "started": _now(),
                "finished": None,
                "host": socket.gethostname(),
            },
        )

    def finish(self) -> None:
        """Stamp the manifest with the end time."""
        manifest = self._read_json("manifest.json", default={})
        manifest["finished"] = _now()
        self._write_json("manifest.json", manifest)

    # ----------------------------------------------------------------------- cells
    def is_complete(self, cell_id: str, config_hash: str) -> bool:
        """The cell has a stored result computed from the same definition."""
        entry = self.index.get(cell_id)
        return (
            entry is not None
            and entry["status"] == "done"
            and entry["config_hash"] == config_hash
            and (self.root / entry["file"]).exists()
        )

    def write_cell(self, result: CellResult, images: dict[str, bytes]) -> None:
        """Store a finished cell: images first, then the result, then the index."""
        for relative, data in images.items():
            write_atomically(self.root / relative, data)
        relative = f"cells/{result.cell_id}.json"
        write_atomically(self.root / relative, result.to_json().encode())
        failure = self.root / "failures" / f"{result.cell_id}.json"
        if failure.exists():
            failure.unlink()
        self._record(result.cell_id, result.config_hash, "done", relative)

    def write_failure(self, cell_id: str, config_hash: str, details: dict) -> None:
        """Store why a cell failed (its traceback)."""
        relative = f"failures/{cell_id}.json"
        failure = {"cell_id": cell_id, "config_hash": config_hash, **details}
        write_atomically(self.root / relative, json.dumps(failure, indent=1).encode())
        self._record(cell_id, config_hash, "failed", relative)

    def _record(self, cell_id: str, config_hash: str, status: str, relative: str) -> None:
        self.index[cell_id] = {"config_hash": config_hash, "status": status, "file": relative}
        self._write_json("index.json", self.index)

    def read_cell(self, cell_id: str) -> CellResult:
        return CellResult.from_json((self.root / "cells" / f"{cell_id}.json").read_text())
