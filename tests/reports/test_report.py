"""`build_report` end to end on synthetic results: files, contents, partial runs, paper."""

from __future__ import annotations

import csv
import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import pytest

from reports import build_report, load_results
from reports.paper import combine, paper_claims, within
from reports.statistics import summarize
from testbed.cli import main
from tests.reports.synthetic_results import FAILED, MISSING, write_results
from tests.reports.synthetic_results import LEARNERS_UNDER_TEST as LEARNERS
from tests.reports.synthetic_results import SCENARIOS_UNDER_TEST as SCENARIOS

FIGURE_STEMS = [
    *(f"{kind}_{s}" for s in SCENARIOS for kind in ("curves", "cpu", "nodes_memory")),
    "camera_link-wear-step",
    "camera_camera-ramp",
    "aligned_link-wear-step",
    "aligned_camera-ramp",
    "recovery",
    "moves_to_1mm",
    "critical_difference",
    "overview",
]


def test_report_writes_every_file(built_report):
    out = built_report.parent
    assert built_report == out / "report.html" and out.name == "report"
    for name in ("report.html", "report.md", "summary.csv"):
        assert (out / name).stat().st_size > 0
    for stem in FIGURE_STEMS:
        assert (out / "figures" / f"{stem}.png").stat().st_size > 1000, stem
        assert (out / "figures" / f"{stem}.svg").read_text().lstrip().startswith("<?xml")


def test_html_is_self_contained_and_embeds_every_figure(built_report):
    text = built_report.read_text()
    embedded = re.findall(r'<img src="data:image/svg\+xml;base64,[A-Za-z0-9+/=]+"', text)
    assert len(embedded) == len(FIGURE_STEMS)
    # Nothing is fetched: no external sources, no links other than in-page anchors.
    assert not re.search(r'src="(?!data:)', text)
    assert not re.search(r'href="(?!#)', text)


def test_partial_run_says_which_cells_are_missing(built_report):
    for text in (built_report.read_text(), (built_report.parent / "report.md").read_text()):
        assert MISSING in text
        assert FAILED in text
        assert "partial run" in text


def test_markdown_links_existing_figures(built_report):
    markdown = (built_report.parent / "report.md").read_text()
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", markdown)
    assert len(links) == len(FIGURE_STEMS)
    assert all((built_report.parent / link).is_file() for link in links)


def read_summary(built_report) -> list[dict]:
    with (built_report.parent / "summary.csv").open() as stream:
        return list(csv.DictReader(stream))


def test_summary_has_every_learner_and_scenario_with_censoring(built_report):
    rows = read_summary(built_report)
    pairs = {(r["scenario"], r["learner"]) for r in rows if r["metric"] == "mean_e3"}
    assert pairs == {(s, learner) for s in SCENARIOS for learner in LEARNERS}
    frozen = [
        r
        for r in rows
        if r["learner"] == "frozen-nested" and r["metric"] == "t_rec_trials" and r["drift"]
    ]
    assert frozen and all(r["median"] == "inf" and r["n_censored"] == r["n_seeds"] for r in frozen)
    nested = next(
        r
        for r in rows
        if (r["scenario"], r["learner"], r["metric"])
        == ("link-wear-step", "nested", "t_rec_trials")
    )
    assert nested["n_censored"] == "0"
    low, median, high = (float(nested[k]) for k in ("ci_low", "median", "ci_high"))
    assert low <= median <= high
    # The missing cell shows as one seed fewer.
    mlp = next(
        r
        for r in rows
        if (r["scenario"], r["learner"], r["metric"]) == ("camera-ramp", "mlp", "mean_e3")
    )
    assert mlp["n_seeds"] == "2"


def test_ranking_puts_the_adaptive_learner_above_the_frozen_one(built_report):
    html = built_report.read_text()
    section = html[html.index('id="scenario-link-wear-step"') :]
    section = section[section.index("Ranked by the median") :]
    table = section[: section.index("</table>")]
    ranked = re.findall(r"<tr><td>(\d+|ref\.)</td><td>([^<]+)</td>", table)
    order = [learner for rank, learner in ranked if rank != "ref."]
    assert order.index("nested") < order.index("frozen-nested")
    assert ("ref.", "oracle") in ranked


def test_cli_report_exit_codes(results_dir, tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    assert "not a results directory" in capsys.readouterr().err


def test_reports_never_import_drake_or_plants(tmp_path):
    write_results(tmp_path, scenarios=("link-wear-step",), learners=("nested",), seeds=1)
    code = (
        "import sys; from reports import build_report; "
        f"build_report({str(tmp_path)!r}); "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('pydrake', 'plants')]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    completed = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120
    )
    assert completed.returncode == 0, completed.stdout + completed.stderr


@pytest.fixture(scope="module")
def paper_results(paper_dir):
    return load_results(paper_dir)


def test_paper_claims_on_a_run_that_matches_the_seed(paper_results):
    scenario, stop, claims = paper_claims(paper_results)
    assert (scenario, stop) == ("stationary", 520)
    verdicts = {claim.topic: claim.verdict for claim in claims}
    # The synthetic Kohonen net is still learning at 520 trials: its final e3's range
    # (9.64-10.1 mm) crosses the 10 mm edge of the seed's ~5 mm level.
    assert verdicts.pop("Kohonen net's level") == "inconclusive"
    assert set(verdicts.values()) == {"agrees"}, verdicts
    cpu = next(c for c in claims if c.topic.startswith("CPU"))
    assert "first 500 trials" in cpu.measured


def test_paper_verdicts_come_from_intervals_not_medians():
    def summary(low, median, high):
        return summarize([low, median, high])

    # The run's CPU ratio 26.6x [18.2, 37.1] was called "disagrees" against 30x-120x.
    assert within(summary(18.2, 26.6, 37.1), 30.0, 120.0) == "inconclusive"
    assert within(summary(18.2, 21.0, 25.0), 30.0, 120.0) == "disagrees"
    assert within(summary(40.0, 60.0, 90.0), 30.0, 120.0) == "agrees"
    # nested vs nested-ff e3 ratio [0.9, 2.6] was called "agrees" against 2/3-1.5.
    assert within(summary(0.9, 1.2, 2.6), 2 / 3, 1.5) == "inconclusive"
    assert within(summarize([1.0]), 0.0, 2.0) == "inconclusive"  # one seed: no interval
    assert combine("agrees", "inconclusive") == "inconclusive"
    assert combine("agrees", "disagrees", "inconclusive") == "disagrees"
    assert combine("agrees", "agrees") == "agrees"


def test_paper_claims_state_a_disagreement_plainly(paper_results):
    # Give the feed-forward nested network the linear one's CPU time: no 60x speed-up.
    linear = {c.seed: c for c in paper_results.cells_of("stationary", "nested")}
    cells = []
    for cell in paper_results.cells:
        if cell.learner == "nested-ff":
            times = [t.learner_cpu_s for t in linear[cell.seed].trials]
            trials = [
                dataclasses.replace(t, learner_cpu_s=s)
                for t, s in zip(cell.trials, times, strict=True)
            ]
            cell = dataclasses.replace(cell, trials=trials)
        cells.append(cell)
    _, _, claims = paper_claims(dataclasses.replace(paper_results, cells=cells))
    cpu = next(c for c in claims if c.topic.startswith("CPU"))
    assert cpu.verdict == "disagrees"
    assert "less of a speed-up than the seed's 60x" in cpu.measured


def test_paper_claims_without_the_learners_say_not_measured(results_dir):
    _, _, claims = paper_claims(load_results(results_dir))
    verdicts = {claim.topic: claim.verdict for claim in claims}
    assert verdicts["CPU: nested linear vs nested feed-forward"] == "not measured"
    assert verdicts["1 mm within 20 feedback steps"] in ("agrees", "disagrees", "inconclusive")


@pytest.mark.slow
def test_paper_report_has_the_claims_section(paper_dir, tmp_path):
    path = build_report(paper_dir, out=tmp_path)
    text = Path(path).read_text()
    assert "The seed paper&#x27;s claims beside this run" in text
    assert "around 60 times as fast" in text


def test_report_survives_odd_cells(tmp_path):
    """All-failed trials, missing stats, a random walk, a drift after the end, no trials."""
    from tests.reports.synthetic_results import make_cell

    drifts = [
        {"label": "walk", "kind": "random_walk", "onset": 20, "end": 59},
        {"label": "late", "kind": "step", "onset": 500, "end": 500},
    ]
    (tmp_path / "cells").mkdir()
    good = make_cell("odd", "walk", "nested", 0, 60, drifts=drifts)
    failed = make_cell("odd", "walk", "mlp", 0, 60, drifts=drifts)
    failed.trials = [
        dataclasses.replace(t, errors=[], moves_to_precision=None, failure="NaN output", stats={})
        for t in failed.trials
    ]
    empty = dataclasses.replace(make_cell("odd", "walk", "kohonen", 0, 1, drifts=drifts), trials=[])
    for cell in (good, failed, empty):
        (tmp_path / "cells" / f"{cell.cell_id}.json").write_text(cell.to_json())
    path = build_report(tmp_path)
    rows = read_summary(path)
    tracking = [r for r in rows if r["metric"] == "tracking_excess"]
    assert [r["learner"] for r in tracking] == ["nested"]
    failures = next(r for r in rows if r["learner"] == "mlp" and r["metric"] == "failed_trials")
    assert failures["median"] == "60"
    assert not any(r["drift"] == "late" for r in rows)
