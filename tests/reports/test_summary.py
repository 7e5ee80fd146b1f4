"""The report answers first: a summary with the recovery matrix, the winners and the
warnings; true provenance; the oracle as a reference; one style per learner label."""

from __future__ import annotations

import json
import re

from reports import build_report
from reports.figures import KNOWN_STYLES, learner_style
from reports.formatting import millimetres, with_ci
from reports.statistics import summarize
from tests.reports.synthetic_results import write_results


def headings(html: str) -> list[str]:
    return re.findall(r"<h2[^>]*>([^<]+)</h2>", html)


def test_the_summary_comes_first_and_names_a_winner_per_drift(built_report):
    html = built_report.read_text()
    assert headings(html)[0] == "Summary"
    summary = html[html.index('id="summary"') : html.index('id="run"')]
    # The synthetic nested network recovers from the link-wear step; the MLP (6 mm floor)
    # and the frozen copy never reach the common level; the MLP's lower post-drift e3
    # makes it the runner-up.
    sentence = re.search(r"<li>link wear x1.05: ([^<]+)</li>", summary).group(1)
    assert sentence.startswith("nested recovers first to the common level")
    assert "next mlp" in sentence and "its median never recovers" in sentence
    # 2 seeds at the fewest (one cell missing, one failed): the warning says what the
    # intervals and the tests can and cannot do.
    assert "Too few seeds for confident verdicts (2 per learner at the fewest)" in summary
    assert "probability 50 %" in summary and "smallest attainable p 0.5" in summary
    assert "1 cells failed" in summary and "1 cells have not run" in summary
    assert "frozen-nested on link-wear-step / link wear x1.05 (3/3 seeds)" in summary


def test_the_run_table_states_the_camera_the_cells_used(tmp_path):
    write_results(tmp_path, scenarios=("link-wear-step",), learners=("nested",), seeds=1)
    for path in (tmp_path / "cells").glob("*.json"):
        data = json.loads(path.read_text())
        data["config"]["camera"] = "fast"
        path.write_text(json.dumps(data))
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    manifest["overrides"] = {"camera": "fast"}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    html = build_report(tmp_path).read_text()
    assert "<td>camera</td><td>fast (all 1 cells)</td>" in html
    assert "<td>command-line overrides</td><td>camera = fast</td>" in html


def test_the_oracle_reads_as_a_bound_not_as_noise(built_report):
    html = built_report.read_text()
    assert "e-0" not in html.split('id="definitions"')[0]  # no "8.61e-08 mm"
    assert "&lt; 0.001" in html
    assert millimetres(8.61e-08) == "< 0.001"
    assert millimetres(0.0) == "0"
    assert millimetres(0.0123) == "0.0123"


def test_small_samples_show_a_range_and_large_ones_an_interval():
    assert with_ci(summarize([1.0, 2.0, 3.0])) == "2 (range 1 to 3)"
    assert with_ci(summarize([float(v) for v in range(10)])) == "4.5 [1, 8]"
    assert with_ci(summarize([4.0, 4.0, 4.0])) == "4"
    censored = summarize([1.0, 9.0, 9.0], [False, True, True])
    assert with_ci(censored) == "n.r. (range 1 to n.r.) (2/3 n.r.)"
    assert with_ci(summarize([9.0, 9.0], [True, True])) == "n.r. (2/2 n.r.)"


def test_a_label_has_one_style_whatever_the_suite():
    styles = [learner_style(label) for label in KNOWN_STYLES]
    assert len({(s.color, str(s.linestyle), s.marker) for s in styles}) == len(styles)
    assert len({s.color for s in styles}) == len(styles)
    assert learner_style("my-learner") == learner_style("my-learner")
    assert learner_style("some-oracle").color == "#000000"
    assert learner_style("kohonen-frozen").linestyle == ":"


def test_figures_use_the_fixed_styles(tmp_path):
    """The same label gets the same colour in two suites that list learners differently."""
    first = write_results(
        tmp_path / "a", scenarios=("link-wear-step",), learners=("nested", "mlp"), seeds=1
    )
    second = write_results(
        tmp_path / "b", scenarios=("link-wear-step",), learners=("mlp", "frozen-nested"), seeds=1
    )
    colours = []
    for directory in (first, second):
        build_report(directory)
        svg = (directory / "report" / "figures" / "curves_link-wear-step.svg").read_text()
        colours.append(set(re.findall(r"stroke: (#[0-9a-f]{6})", svg)))
    mlp = KNOWN_STYLES["mlp"].color.lower()
    assert mlp in colours[0] and mlp in colours[1]


def test_stale_cells_are_listed_and_warned_about_not_reported(tmp_path):
    from tests.reports.test_load_stale import write_store

    write_store(tmp_path)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    manifest["cell_hashes"]["stationary__nested__1"] = "the-edited-suite's-hash"
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    html = build_report(tmp_path).read_text()
    summary = html[html.index('id="summary"') : html.index('id="run"')]
    assert "1 stored files are stale" in summary
    listed = html[html.index('id="missing"') :]
    assert "cells/stationary__nested__1.json: computed from another definition" in listed


def test_the_margin_reads_in_words():
    from reports.summary import _margin

    assert _margin(1.0) == "1 trial later"
    assert _margin(12.5) == "12.5 trials later"
    assert _margin(float("inf")) == "its median never recovers"
    assert _margin(0.0).startswith("the same median T_rec")


def test_a_paired_test_that_cannot_run_says_why():
    from reports.formatting import p_value
    from reports.statistics import paired_comparison

    assert p_value(paired_comparison([0.0] * 8, [0.0] * 8)) == "- (all 8 pairs tied: no test)"
    assert "too few pairs" in p_value(paired_comparison([1.0], [2.0]))
    assert p_value(paired_comparison([1.0, 2.0, 3.0], [2.0, 3.0, 4.0])).endswith(
        "(n=3, smallest possible 0.25)"
    )
