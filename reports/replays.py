"""Replays in a results directory, and the report's links to them.

``testbed replay`` (``testbed.replay``) writes ``<results>/replays/<name>.html``, a
self-contained Meshcat animation of some trials of one cell, with ``<name>.json`` beside
it: {"cell_id", "scenario", "learner", "seed", "trials", "html"}. This module only reads
those files (reports never import Drake), to link, for one seed, the replays of the trials
just before and just after each drift (the same trials as the runner's snapshots).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from reports.load import Results
from reports.render import Block, Heading, Link, LinkList, Paragraph
from reports.tables import drift_names
from testbed.records import CellResult

REPLAY_DIRECTORY = "replays"


def replay_name(cell_id: str, trials: list[int]) -> str:
    """File stem of the replay of ``trials`` of a cell."""
    return f"{cell_id}__trials_{'-'.join(str(t) for t in trials)}"


def around_drifts(cell: CellResult) -> list[tuple[str, int, int]]:
    """(drift name, trial just before it, trial just after it) for each drift of a cell
    that starts inside the run (the trial before the onset and the drift's end)."""
    drifts = sorted(cell.drifts, key=lambda d: int(d["onset"]))
    names = drift_names(drifts)
    n = len(cell.trials)
    return [
        (name, int(drift["onset"]) - 1, int(drift.get("end", drift["onset"])))
        for name, drift in zip(names, drifts, strict=True)
        if 0 < int(drift["onset"]) and int(drift.get("end", drift["onset"])) < n
    ]


def stored_replays(results_dir: Path) -> list[dict]:
    """The replay records of a results directory (whose HTML exists), sorted by name."""
    directory = Path(results_dir) / REPLAY_DIRECTORY
    records = []
    for path in sorted(directory.glob("*.json")) if directory.is_dir() else []:
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        html = directory / str(record.get("html", ""))
        if isinstance(record, dict) and html.is_file():
            records.append({**record, "path": html})
    return records


def replay_links(results: Results, report_dir: Path) -> list[Link]:
    """Links (relative to ``report_dir``) to the replays of the trials around each drift,
    for the lowest seed that has any."""
    records = stored_replays(results.directory)
    by_cell: dict[str, list[dict]] = {}
    for record in records:
        by_cell.setdefault(str(record.get("cell_id")), []).append(record)
    seeds = sorted({cell.seed for cell in results.cells if cell.cell_id in by_cell})
    links = []
    for cell in (c for c in results.cells if seeds and c.seed == seeds[0]):
        for name, before, after in around_drifts(cell):
            for record in by_cell.get(cell.cell_id, []):
                shown = [t for t in (before, after) if t in record.get("trials", [])]
                if shown:
                    href = os.path.relpath(record["path"], report_dir)
                    links.append(
                        Link(
                            f"{cell.scenario} / {cell.learner} / seed {cell.seed}: {name}",
                            Path(href).as_posix(),
                            f"(trials {', '.join(map(str, record['trials']))}; before the "
                            f"drift: {before}, after: {after})",
                        )
                    )
    return links


def replay_section(results: Results, report_dir: Path) -> list[Block]:
    """The report's "Replays" section: links, or how to make them when a drift has none."""
    links = replay_links(results, report_dir)
    if links:
        return [
            Heading(2, "Replays", "replays"),
            Paragraph(
                "3-D replays (Meshcat, self-contained HTML) of the trials just before and "
                "after each drift, re-run from the stored definition:"
            ),
            LinkList(tuple(links)),
        ]
    if not any(around_drifts(cell) for cell in results.cells):
        return []
    return [
        Heading(2, "Replays", "replays"),
        Paragraph(
            "No replays stored. `testbed replay DIR --scenario S --learner L --seed 0` "
            "re-runs the trials just before and after each drift of that cell and writes a "
            "3-D animation into DIR/replays/, linked here by the next `testbed report`."
        ),
    ]
