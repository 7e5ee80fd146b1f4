"""The report answers first: a summary with the recovery matrix, the winners and the
warnings; true provenance; the oracle as a reference; one style per learner label."""

from __future__ import annotations

import csv
import html
import json
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from reports import RecoveryCriterion, build_report, load_results, metrics, tables
from reports.figures import KNOWN_STYLES, learner_style
from reports.formatting import millimetres, with_ci
from reports.statistics import summarize
from reports.summary import GAIN_NOTE, warnings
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
    assert sentence.startswith("nested recovers first below the common threshold")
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


def _summary_csv(report: Path) -> dict[tuple[str, str, str, str], dict]:
    with (report.parent / "summary.csv").open() as stream:
        return {(r["scenario"], r["learner"], r["drift"], r["metric"]): r
                for r in csv.DictReader(stream)}  # fmt: skip


@pytest.mark.parametrize("criterion", [RecoveryCriterion(), RecoveryCriterion(25, 0.5, 1.0)])
def test_the_verdict_names_the_threshold_that_decides_and_the_level_it_is_built_from(
    tmp_path, criterion
):
    """The sentence names L (1 + rho) + delta, the threshold T_rec is measured against,
    and L as what it is built from: not L alone as "the level" recovered to."""
    directory = write_results(
        tmp_path, scenarios=("link-wear-step",), learners=("nested", "mlp"), seeds=3,
        n_trials=220, snapshots=False,
    )  # fmt: skip
    report = build_report(directory, criterion=criterion)
    html = report.read_text()
    sentence = re.search(r"<li>link wear x1.05: ([^<]+)</li>", html).group(1)
    named = re.search(
        r"below the common threshold ([0-9.]+) mm \(L \(1 \+ rho\) \+ delta, common level "
        r"L = ([0-9.]+) mm\)",
        sentence,
    )
    assert named, sentence
    level_mm = float(_summary_csv(report)[("link-wear-step", "nested", "link wear x1.05",
                                          "common_level")]["median"])  # fmt: skip
    assert named.group(2) == millimetres(level_mm)
    threshold_mm = 1000 * criterion.threshold(level_mm / 1000)
    assert named.group(1) == millimetres(threshold_mm) != millimetres(level_mm)
    # That threshold decides: each seed of the winner has its first full window at or
    # below it at T_rec, and none before (every seed's L is the 1 mm cap here, so every
    # seed's threshold is the one named).
    results = load_results(directory)
    observations = tables.all_observations(results, criterion)
    drift = results.cells_of("link-wear-step", "nested")[0].drifts[0]
    for cell in results.cells_of("link-wear-step", "nested"):
        (level,) = [o.value for o in observations if o.seed == cell.seed
                    and o.learner == "nested" and o.metric == "common_level"]  # fmt: skip
        assert level == pytest.approx(level_mm)
        (t_rec,) = [o for o in observations if o.seed == cell.seed and o.learner == "nested"
                    and o.metric == "t_rec_common"]  # fmt: skip
        assert not t_rec.censored
        e3_mm = 1000 * metrics.e3_curve(cell)
        window = criterion.window

        def window_median(t: int, e3_mm=e3_mm, window=window) -> float:
            return float(np.nanmedian(e3_mm[drift["end"] + t : drift["end"] + t + window]))

        assert window_median(int(t_rec.value)) <= threshold_mm
        assert all(window_median(t) > threshold_mm for t in range(int(t_rec.value)))


def _warning_boxes(html: str) -> list[tuple[str, list[str]]]:
    """(title, bullets) of every element of class "warning", bullets those inside it."""
    void = {"img", "br", "hr", "meta", "input", "link", "source"}

    class Boxes(HTMLParser):
        def __init__(self):
            super().__init__()
            self.boxes, self.depth, self.in_item = [], 0, 0

        def handle_starttag(self, tag, attrs):
            if tag in void:
                return
            if self.depth:
                self.depth += 1
            elif "warning" in (dict(attrs).get("class") or "").split():
                self.depth = 1
                self.boxes.append(["", []])
            if self.depth and tag == "li":
                self.in_item += 1
                self.boxes[-1][1].append("")

        def handle_endtag(self, tag):
            if self.depth and tag not in void:
                self.depth -= 1
                self.in_item -= tag == "li"

        def handle_data(self, data):
            if self.depth and self.in_item:
                self.boxes[-1][1][-1] += data
            elif self.depth:
                self.boxes[-1][0] += data

    parser = Boxes()
    parser.feed(html)
    return [(title.strip(), bullets) for title, bullets in parser.boxes]


def test_the_warnings_are_inside_their_box(built_report, results_dir):
    """The Summary's box holds its title and every warning (they once rendered below an
    empty-looking box, as a list of their own)."""
    html = built_report.read_text()
    summary = html[html.index('id="summary"') : html.index('id="run"')]
    results = load_results(results_dir)
    summaries = tables.summarize_observations(tables.all_observations(results))
    expected = warnings(results, summaries)
    assert len(expected) >= 3  # too few seeds, a failed cell, a missing one, ...
    boxes = _warning_boxes(summary)
    assert boxes == [("Warnings:", expected)]
    # In Markdown the bullets are quoted with the title, one block.
    markdown = (built_report.parent / "report.md").read_text()
    quoted = "\n".join(["> **Warnings:**", ">", *(f"> - {note}" for note in expected)])
    assert quoted in markdown


def _matrix_captions(html: str) -> dict[str, str]:
    """{scenario: caption of its recovery matrix} from the Summary."""
    summary = html[html.index('id="summary"') : html.index('id="run"')]
    parts = re.split(r"<h3>([^<]+)</h3>", summary)[1:]
    captions = {}
    for scenario, body in zip(parts[::2], parts[1::2], strict=True):
        caption = re.search(r"<caption>([^<]*)</caption>", body)
        if caption:
            captions[scenario] = caption.group(1)
    return captions


def test_the_actuator_gain_note_is_only_where_a_gain_changes(tmp_path):
    write_results(tmp_path, scenarios=("link-wear-step", "camera-ramp"),
                  learners=("nested", "mlp"), seeds=2, n_trials=220, snapshots=False)  # fmt: skip
    kinds = {"link-wear-step": "actuator_gain", "camera-ramp": "camera_recalibration"}
    for path in (tmp_path / "cells").glob("*.json"):
        data = json.loads(path.read_text())
        perturbation = {"kind": kinds[data["scenario"]], "theta2": 0.85}
        data["config"]["scenario"] = {
            "name": data["scenario"],
            "perturbations": [{"perturbation": perturbation, "schedule": {"kind": "step"}}],
        }
        path.write_text(json.dumps(data))
    captions = _matrix_captions(build_report(tmp_path).read_text())
    assert set(captions) == {"link-wear-step", "camera-ramp"}
    note = html.escape(GAIN_NOTE)
    assert note in captions["link-wear-step"]
    assert note not in captions["camera-ramp"] and "gain" not in captions["camera-ramp"]


def test_no_caption_carries_the_gain_note_without_a_gain_perturbation(built_report):
    text = built_report.read_text()
    captions = re.findall(r"<caption>([^<]*)</caption>", text)
    assert len(captions) > 3
    assert not [c for c in captions if "actuator gain" in c]
