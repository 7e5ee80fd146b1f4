"""The learning-quality guard (docs/development/quality.md).

``test_learner_holds_its_reference`` (marker ``quality``, run by ``make quality``, not by
``make test``) runs the whole quality suite once and checks every learner x scenario against
``tests/quality/reference.json``. The other tests hold the guard's own logic and the stored
file's coherence with the suite, cheaply, inside ``make test``.
"""

from __future__ import annotations

import math

import pytest

from tests.quality import guard, pages

REFERENCE = guard.load_reference()
PAIRS = [
    (scenario, learner)
    for scenario, learners in REFERENCE["figures"].items()
    for learner in learners
]


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    cells = guard.run(tmp_path_factory.mktemp("quality"))
    return guard.measure(cells, REFERENCE["levels"])


@pytest.mark.quality
def test_every_cell_is_measured(measured):
    assert sorted(measured) == sorted(REFERENCE["figures"])
    for scenario, learners in REFERENCE["figures"].items():
        assert sorted(measured[scenario]) == sorted(learners), scenario


@pytest.mark.quality
@pytest.mark.parametrize(
    ("scenario", "learner"), PAIRS, ids=[f"{scenario}-{learner}" for scenario, learner in PAIRS]
)
def test_learner_holds_its_reference(measured, scenario, learner):
    only = {scenario: {learner: REFERENCE["figures"][scenario][learner]}}
    got = {scenario: {learner: measured.get(scenario, {}).get(learner, {})}}
    exact = guard.is_exact(REFERENCE)
    findings = guard.compare(got, dict(REFERENCE, figures=only), exact=exact)
    assert not findings, "\n".join(map(str, findings))


# -- the guard's logic and the stored file (part of `make test`) ------------------------


def _entry(seeds, scenario="forearm-step", name="t_rec_common"):
    return {"seeds": list(seeds), "censored": [False] * len(seeds), "mean": sum(seeds) / len(seeds),
            "tolerance": guard.tolerance(guard.BY_NAME[name], seeds, scenario)}  # fmt: skip


def _reference(name, seeds, scenario="forearm-step"):
    return {"figures": {scenario: {"nested": {name: _entry(seeds, scenario, name)}}}}


def _measured(name, seeds, scenario="forearm-step"):
    return {scenario: {"nested": {name: {"seeds": list(seeds), "censored": [False] * len(seeds)}}}}


def test_tolerance_is_the_spread_of_a_difference_of_means_or_the_floor():
    seeds = [10.0, 20.0, 30.0, 40.0]
    sd = math.sqrt(sum((x - 25.0) ** 2 for x in seeds) / 3)
    assert guard.tolerance(guard.BY_NAME["t_rec_own"], seeds, "x") == pytest.approx(
        guard.K * sd * math.sqrt(2 / 4)
    )
    assert guard.tolerance(guard.BY_NAME["t_rec_own"], [5.0, 5.0], "x") == 3.0
    # 5 % of 2 mm beats the 0.02 mm floor.
    assert guard.tolerance(guard.BY_NAME["final_e3"], [2.0, 2.0], "x") == pytest.approx(0.1)


def test_the_control_tolerates_no_chop():
    assert guard.tolerance(guard.BY_NAME["chops"], [0.0, 0.0], guard.CONTROL) == 0.0
    assert guard.tolerance(guard.BY_NAME["chops"], [0.0, 0.0], "forearm-step") == 0.5
    found = guard.compare(_measured("chops", [0, 0, 1], guard.CONTROL),
                          _reference("chops", [0, 0, 0], guard.CONTROL))  # fmt: skip
    assert [f.kind for f in found] == ["changed"]


def test_worse_fails_naming_learner_scenario_figure_reference_and_value():
    (finding,) = guard.compare(
        _measured("t_rec_common", [40, 50]), _reference("t_rec_common", [9, 9])
    )
    assert finding.kind == "worse"
    assert str(finding) == (
        "nested on forearm-step: t_rec_common worse: 45 trials against the reference's "
        "9 trials (tolerance 3)"
    )


def test_within_the_tolerance_is_no_finding():
    assert (
        guard.compare(_measured("t_rec_common", [11, 12]), _reference("t_rec_common", [9, 9])) == []
    )


def test_much_better_is_reported_as_an_improvement_to_bank():
    (finding,) = guard.compare(
        _measured("final_e3", [0.2, 0.2]), _reference("final_e3", [0.5, 0.5])
    )
    assert finding.kind == "better"
    assert str(finding).endswith(f"an improvement to bank with {guard.COMMAND}")


def test_an_equal_figure_fails_on_a_change_either_way():
    for seeds in ([0, 0], [3, 3]):
        (finding,) = guard.compare(_measured("root_chops", seeds), _reference("root_chops", [1, 2]))
        assert finding.kind == "changed"


def test_missing_and_unexpected_figures_are_findings():
    reference = _reference("chops", [1, 1])
    found = guard.compare(_measured("size", [10, 10]), reference)
    assert sorted((f.kind, f.figure) for f in found) == [
        ("missing", "chops"),
        ("unexpected", "size"),
    ]


def test_exact_mode_refuses_any_difference():
    reference = _reference("final_e3", [0.5, 0.5])
    assert guard.compare(_measured("final_e3", [0.5, 0.5]), reference, exact=True) == []
    (finding,) = guard.compare(_measured("final_e3", [0.5, 0.5000001]), reference, exact=True)
    assert finding.kind == "differs"


def test_the_reference_covers_every_learner_and_scenario_of_the_suite():
    from scenarios import load_suite

    suites = [load_suite(path) for path in guard.SUITES]
    scenarios = {s.name for suite in suites for s in suite.scenarios}
    assert set(REFERENCE["figures"]) == scenarios
    for scenario, learners in REFERENCE["figures"].items():
        assert set(learners) == {spec.label for suite in suites for spec in suite.learners}
        for learner, figures in learners.items():
            seeds = next(suite.seeds for suite in suites if learner in
                         {spec.label for spec in suite.learners})  # fmt: skip
            for name, entry in figures.items():
                assert len(entry["seeds"]) == seeds, (scenario, learner, name)
                assert entry["mean"] == pytest.approx(sum(entry["seeds"]) / seeds)
                assert entry["tolerance"] == guard.tolerance(
                    guard.BY_NAME[name], entry["seeds"], scenario
                )


def test_the_reference_was_made_from_the_suite_files_as_they_are():
    """A suite edit without ``make quality-reference`` fails here, in ``make test``."""
    assert REFERENCE["suites_sha256"] == guard.suites_hash()


def test_the_manual_page_is_the_reference_as_stored():
    assert pages.REFERENCE_PAGE.read_text() == pages.reference_page(REFERENCE)


def test_every_break_still_applies_to_the_source():
    from tests.quality import breaks

    for item in breaks.BREAKS:
        for file, text, _ in item.edits:
            assert (guard.ROOT / file).read_text().count(text) == 1, (item.name, file, text)
