"""Adaptation reports: read a results directory, score recovery, write the report.

``build_report(results_dir)`` writes, into ``<results_dir>/report/``:

- ``report.html``: self-contained (figures embedded), readable without a server;
- ``report.md``: the same content in Markdown, linking ``figures/*.png``;
- ``summary.csv``: one row per scenario x learner x drift x metric, with CI;
- ``figures/*.png`` and ``figures/*.svg``.

Modules: ``metrics`` (the exact definitions), ``statistics`` (over seeds), ``load`` (the
results store), ``tables`` (metrics of all cells, summaries, rankings), ``figures``,
``overview`` (the Summary's figure), ``paper`` (the seed paper's claims), ``document`` (the
report's content) and ``render`` (HTML and Markdown). Reports read results only; they never
import plants or Drake.
"""

from __future__ import annotations

import json
from pathlib import Path

from reports.load import ReportError, Results, load_results
from reports.metrics import RecoveryCriterion

__all__ = [
    "RecoveryCriterion",
    "ReportError",
    "Results",
    "build_report",
    "load_results",
    "recovery_window_note",
]

#: Sub-directory of the results directory that receives the report.
REPORT_DIRECTORY = "report"


def recovery_window_note(results: Results, criterion: RecoveryCriterion) -> str | None:
    """A note when the criterion's window W is longer than any drift leaves before the end
    of its cell: no full window then fits after a drift, and every learner reads "not
    recovered" whatever it did (None when W fits after some drift, or there is none)."""
    spans = [len(cell.trials) - drift["end"] for cell in results.cells for drift in cell.drifts]
    if not spans or criterion.window <= max(spans):
        return None
    return (
        f"the recovery window W = {criterion.window} trials is longer than the trials left "
        f"after any drift (at most {max(spans)} in this run): no learner can be seen to "
        f"recover, so every recovery reads 'not recovered'; choose W <= {max(spans)} "
        "(--criterion W RHO DELTA)"
    )


def build_report(
    results_dir: str | Path | Results,
    *,
    out: str | Path | None = None,
    paper: bool | None = None,
    criterion: RecoveryCriterion | None = None,
) -> Path:
    """Build the adaptation report of a results directory; returns the path of report.html.

    Args:
        results_dir: directory written by `testbed run` (a partial run is fine), or its
            ``load_results``.
        out: where to write; default ``<results_dir>/report``.
        paper: include the seed-paper comparison; default: when the suite is ``paper``.
        criterion: recovery criterion (W, rho, delta); default W = 25, rho = 0.25,
            delta = 0.5 mm.

    Raises:
        ReportError: not a results directory, or no completed cell.
    """
    # Imported here so that `from reports import ReportError` stays cheap for the CLI.
    from reports import document, figures, overview, render, tables

    criterion = criterion or RecoveryCriterion()
    results = results_dir if isinstance(results_dir, Results) else load_results(results_dir)
    out = Path(out) if out is not None else results.directory / REPORT_DIRECTORY
    figures_dir = out / "figures"
    figures_dir.mkdir(parents=True, exist_ok=True)
    for stale in _earlier_figures(out):
        stale.unlink()  # figures of cells that no longer exist must not linger
    before = _figure_times(figures_dir)
    observations = tables.all_observations(results, criterion)
    summaries = tables.summarize_observations(observations)
    tables.write_summary_csv(summaries, out / "summary.csv")
    figure_files, notes = figures.build_figures(
        results, observations, summaries, figures_dir, criterion
    )
    figure_files.insert(0, overview.build_overview(results, summaries, figures_dir, criterion))
    if paper is None:
        paper = results.suite == "paper"
    title, blocks = document.build_document(
        results, observations, summaries, figure_files, notes, paper=paper, criterion=criterion
    )
    (out / "report.md").write_text(render.to_markdown(title, blocks), encoding="utf-8")
    html_path = out / "report.html"
    html_path.write_text(render.to_html(title, blocks), encoding="utf-8")
    _list_figures(figures_dir, before)
    return html_path


#: In a report's figures directory: the figures its last build wrote (JSON list of names).
FIGURE_LIST = ".report-figures.json"


def _earlier_figures(out: Path) -> list[Path]:
    """The figures an earlier build of this report wrote, to delete before this one: those
    it listed, never other files (``--out`` may be a directory of the user's own figures,
    e.g. a paper's). A report written before the list existed lists none: then its PNG and
    SVG files, if a report.md says it is a report directory."""
    figures_dir = out / "figures"
    try:
        names = json.loads((figures_dir / FIGURE_LIST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        names = None
    if isinstance(names, list):
        paths = [figures_dir / Path(str(name)).name for name in names]
        return [path for path in paths if path.is_file()]
    if (out / "report.md").is_file():
        return [*figures_dir.glob("*.png"), *figures_dir.glob("*.svg")]
    return []


def _figure_times(figures_dir: Path) -> dict[str, int]:
    return {
        path.name: path.stat().st_mtime_ns
        for path in [*figures_dir.glob("*.png"), *figures_dir.glob("*.svg")]
    }


def _list_figures(figures_dir: Path, before: dict[str, int]) -> None:
    """Record the figures this build wrote: new files, or files it changed (compared with
    their modification times before the build, so no clock is compared with a file's)."""
    written = sorted(
        name for name, time_ns in _figure_times(figures_dir).items() if before.get(name) != time_ns
    )
    (figures_dir / FIGURE_LIST).write_text(json.dumps(written, indent=0), encoding="utf-8")
