"""Report sections built outside ``reports.document``: the ranking across scenarios and
the links to replays. ``document.build_document`` calls ``extra_sections`` once."""

from __future__ import annotations

from reports.figures import FigureFile
from reports.load import Results
from reports.ranking import ranking_section
from reports.render import Block
from reports.replays import replay_section
from reports.tables import Observation


def extra_sections(
    results: Results, observations: list[Observation], figures: list[FigureFile]
) -> list[Block]:
    """Ranking (with its diagram, written next to the other figures) and replay links.

    The report directory is where the figures are (``<out>/figures``); without figures
    there is neither a diagram nor a place to link from.
    """
    figures_directory = figures[0].png.parent if figures else None
    blocks = ranking_section(results, observations, figures_directory)
    if figures_directory is not None:
        blocks += replay_section(results, figures_directory.parent)
    return blocks
