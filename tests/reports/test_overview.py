"""The Summary's figure: where it sits, what it draws, and its text alternative."""

from __future__ import annotations

import csv
import html
import math
import re

import numpy as np
import pytest
from matplotlib.collections import LineCollection

from reports import RecoveryCriterion, load_results, tables
from reports.formatting import millimetres, number
from reports.overview import draw_overview, median_interval_band, overview_panels
from reports.statistics import summarize


@pytest.mark.parametrize("n_seeds", [1, 2, 3, 5, 6, 9, 14])
def test_the_band_is_the_interval_of_the_median_the_tables_give(n_seeds):
    """Differential: per trial, the band equals ``summarize``'s median and interval of
    the seeds with a value (NaN trials dropped, as the tables drop them)."""
    rng = np.random.default_rng(n_seeds)
    matrix = rng.lognormal(0.0, 1.0, (n_seeds, 40))
    matrix[rng.random(matrix.shape) < 0.2] = math.nan
    median, low, high = median_interval_band(matrix)
    for trial in range(matrix.shape[1]):
        column = matrix[:, trial]
        values = column[np.isfinite(column)]
        if values.size == 0:
            assert math.isnan(median[trial]) and math.isnan(low[trial])
            continue
        summary = summarize(values)
        assert median[trial] == pytest.approx(summary.median)
        if values.size < 2:
            assert math.isnan(low[trial]) and math.isnan(high[trial])
        else:
            assert (low[trial], high[trial]) == (summary.ci_low, summary.ci_high)


def _figure(text: str) -> tuple[str, str]:
    """(alt text, caption) of the overview figure of a report page."""
    found = re.search(
        r'<figure id="fig-overview"><img src="[^"]+" alt="([^"]*)">'
        r"<figcaption>(.*?)</figcaption></figure>",
        text,
    )
    assert found, "no overview figure"
    return html.unescape(found.group(1)), html.unescape(found.group(2))


def _said_of(alt: str, scenarios: list[str], scenario: str, drift: str) -> str:
    """What the alt text says of one drift: from its threshold to the end of its part."""
    starts = sorted(alt.index(f" {name}: ") for name in scenarios)
    start = alt.index(f" {scenario}: ")
    end = next((k for k in starts if k > start), len(alt))
    segment = alt[start:end].strip().rstrip(".")
    said = segment.split(f"{drift} at trial ", 1)[1]
    return said.split(", ", 1)[1].split("; ", 1)[0]


def test_the_figure_opens_the_summary_above_the_warnings_and_verdicts(built_report):
    text = built_report.read_text()
    summary = text[text.index('id="summary"') : text.index('id="run"')]
    position = summary.index('<figure id="fig-overview">')
    assert position < summary.index('<aside class="warning"') < summary.index("<h3>")
    assert text.count('id="fig-overview"') == 1  # not repeated under "All scenarios"
    assert "![" in (built_report.parent / "report.md").read_text().split("## Run")[0]


def test_the_alt_text_says_who_recovers_with_the_numbers_of_the_verdicts(built_report, results_dir):
    """Per scenario and drift, the alt text names the threshold the verdict sentence
    names, every adapting learner's median T_rec from summary.csv, and who never
    recovers; a stationary scenario says it has no drift."""
    text = built_report.read_text()
    alt, caption = _figure(text)
    with (built_report.parent / "summary.csv").open() as stream:
        rows = {(r["scenario"], r["learner"], r["drift"], r["metric"]): r
                for r in csv.DictReader(stream)}  # fmt: skip
    results = load_results(results_dir)
    for scenario in results.scenarios():
        assert f"{scenario}: " in alt
    assert "stationary: no drift." in alt
    drifts = {"link-wear-step": "link wear x1.05", "camera-ramp": "camera tilt 3 deg"}
    for scenario, drift in drifts.items():
        sentence = re.search(rf"<li>{re.escape(drift)}: ([^<]+)</li>", text).group(1)
        threshold = re.search(r"common threshold ([0-9.]+) mm", sentence).group(1)
        said = _said_of(alt, results.scenarios(), scenario, drift)
        assert said.startswith(f"common threshold {threshold} mm: ")
        adapting = [w for w in results.learners(scenario) if not tables.is_reference(w)]
        for learner in adapting:
            median = float(rows[(scenario, learner, drift, "t_rec_common")]["median"])
            if math.isfinite(median):
                assert f"{learner} {number(median)}" in said
            else:
                assert learner in said.split("while")[1]
        assert "oracle" not in said  # a reference is not scored
    assert "L (1 + rho) + delta" in caption and "rho = 0.25, delta = 0.5 mm" in caption
    assert "covers the median with probability 50 %" in caption  # 2 seeds at the fewest


def test_the_figure_draws_the_deciding_threshold_and_the_recoveries(results_dir):
    """The dashed line of each drift is L (1 + rho) + delta of the median L, from the
    drift's end to its horizon; a marker sits on it at each learner's median T_rec."""
    criterion = RecoveryCriterion(25, 0.5, 1.0)
    results = load_results(results_dir)
    summaries = tables.summarize_observations(tables.all_observations(results, criterion))
    panels = overview_panels(results, summaries, criterion)
    assert [p.scenario for p in panels] == results.scenarios()
    figure = draw_overview(panels)
    for axis, panel in zip(figure.axes, panels, strict=False):
        lines = [c for c in axis.collections if isinstance(c, LineCollection)]
        drawn = sorted(tuple(np.ravel(s)) for c in lines for s in c.get_segments())
        expected = []
        for drift in panel.recoveries:
            level = tables.lookup(summaries, panel.scenario, "nested", "common_level", drift.name)
            threshold = 1000 * criterion.threshold(level.median / 1000)
            assert drift.threshold_mm == pytest.approx(threshold)
            expected.append((drift.tau, threshold, drift.horizon - 1, threshold))
            markers = {(line.get_xdata()[0], line.get_ydata()[0]) for line in axis.lines
                       if line.get_marker() == "v"}  # fmt: skip
            for learner, t_rec in drift.t_rec.items():
                if math.isfinite(t_rec) and not tables.is_reference(learner):
                    assert (drift.tau + t_rec, drift.threshold_mm) in markers
            assert millimetres(threshold) in " ".join(t.get_text() for t in axis.texts)
        assert np.allclose(drawn, sorted(expected)) and len(drawn) == len(expected)
    assert any(panel.recoveries for panel in panels)
