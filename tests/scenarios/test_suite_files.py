"""Suite files: load -> dump -> load round-trips, shipped suites validate, scenarios are pure."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import learners
from plants.parameters import NOMINAL
from scenarios import (
    NEVER,
    ORACLE,
    Constant,
    LinkWear,
    RandomWalk,
    Scenario,
    ScheduledPerturbation,
    Step,
    SuiteError,
    describe,
    dump_suite,
    load_suite,
    load_suite_text,
    shipped_suites,
)
from scenarios.suite import suite_to_dict
from tests.scenarios.scenario_strategies import MAX_TRIAL, scenarios, suites

SHIPPED = ("quick", "link-wear", "camera-recalibration", "joint-offset", "compound", "paper")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(suite=suites())
def test_yaml_load_dump_load_round_trips_to_an_equal_suite(suite):
    text = dump_suite(suite)
    loaded = load_suite_text(text, "generated.yaml")
    assert loaded == suite
    assert dump_suite(loaded) == text


@settings(max_examples=60, deadline=None)
@given(scenario=scenarios(), seed=st.integers(0, 2**32 - 1))
def test_scenario_parameters_are_a_pure_function_of_definition_and_seed(scenario, seed):
    first = scenario.parameters(MAX_TRIAL, seed)
    # A copy of the definition (as another learner's cell would hold) gives the same plants.
    twin = dataclasses.replace(scenario, perturbations=tuple(scenario.perturbations))
    assert twin.parameters(MAX_TRIAL, seed) == first
    assert scenario.parameters(MAX_TRIAL // 2, seed) == first[: MAX_TRIAL // 2]
    assert len(first) == MAX_TRIAL


@settings(max_examples=60, deadline=None)
@given(scenario=scenarios(), seed=st.integers(0, 2**32 - 1))
def test_nominal_until_is_the_first_perturbed_trial(scenario, seed):
    sequence = scenario.parameters(MAX_TRIAL, seed)
    perturbed = [t for t, p in enumerate(sequence) if p != NOMINAL]
    first = scenario.nominal_until()
    assert all(p == NOMINAL for p in sequence[: min(first, MAX_TRIAL)])
    has_walk = any(isinstance(e.schedule, RandomWalk) for e in scenario.perturbations)
    if perturbed and not has_walk:
        assert perturbed[0] == first
    for drift in scenario.drifts(MAX_TRIAL):
        assert set(drift) == {"label", "kind", "onset", "end"}
        assert 0 <= drift["onset"] <= drift["end"]


def test_drifts_and_nominal_until_of_a_scenario():
    wear = LinkWear(forearm=1.05)
    scenario = Scenario(
        "s",
        (
            ScheduledPerturbation(wear, Step(at=50), "wear"),
            ScheduledPerturbation(LinkWear(upper_arm=1.02), Constant(value=0.0)),
            ScheduledPerturbation(LinkWear(), Step(at=10)),  # identity: no drift
        ),
    )
    assert scenario.drifts(100) == [{"label": "wear", "kind": "step", "onset": 50, "end": 50}]
    assert scenario.nominal_until() == 50
    assert Scenario("none").nominal_until() == NEVER
    assert Scenario("none").parameters(3, 0) == [NOMINAL] * 3
    params = scenario.parameters(100, seed=0)
    assert params[49] == NOMINAL and params[50].forearm == pytest.approx(0.42)


def test_every_learner_sees_the_same_plants_for_a_seed_index():
    suite = load_suite_text(SUITE_WITH_WALK, "walk.yaml")
    scenario = suite.scenarios[0]
    seeds = [suite.scenario_seed(k) for k in range(suite.seeds)]
    assert len(set(seeds)) == suite.seeds
    runs = [scenario.parameters(suite.trials, seed) for seed in seeds]
    assert runs[0] != runs[1]  # seeds differ
    assert scenario.parameters(suite.trials, seeds[0]) == runs[0]


SUITE_WITH_WALK = """
name: walk
seeds: 2
trials: 50
learners: [oracle]
scenarios:
  - name: wander
    perturbations:
      - perturbation: {kind: actuator_gain, theta2: 0.8}
        schedule: {kind: random_walk, std: 0.1}
"""


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_suite_validates(name):
    assert name in shipped_suites()
    text = shipped_suites()[name].read_text()
    import yaml

    needed = [
        item if isinstance(item, str) else item["name"] for item in yaml.safe_load(text)["learners"]
    ]
    missing = [n for n in needed if n != ORACLE and n not in learners.registered()]
    if missing:
        pytest.skip(f"learners not registered yet: {missing}")
    suite = load_suite(name)
    assert suite.name == name
    assert load_suite_text(dump_suite(suite)) == suite
    assert any(scenario.drifts(suite.trials) for scenario in suite.scenarios)


def test_shipped_suites_are_listed_with_descriptions():
    rows = describe()
    sections = {heading for heading, _, _ in rows}
    assert sections == {"Perturbations", "Schedules", "Learners", "Shipped suites"}
    listed = {name: text for heading, name, text in rows if heading == "Shipped suites"}
    assert set(SHIPPED) <= set(listed) and all(listed[name] for name in SHIPPED)
    assert ("Learners", ORACLE) in {(h, n) for h, n, _ in rows}
    assert all(text for _, _, text in rows)


def test_quick_is_small():
    data = suite_to_dict(
        load_suite_text(
            shipped_suites()["quick"].read_text().replace("  - nested\n", ""), "quick.yaml"
        )
    )
    assert data["trials"] <= 400 and data["seeds"] <= 2 and len(data["scenarios"]) <= 2


def test_describe_size():
    suite = load_suite_text(SUITE_WITH_WALK, "walk.yaml")
    assert suite.describe_size() == "1 scenario x 1 learner x 2 seeds = 2 cells, 50 trials each"


def test_scenarios_by_file_from_a_scenario_file_or_another_suite(tmp_path):
    (tmp_path / "wear.yaml").write_text(
        "name: wear\nperturbations:\n  - perturbation: {kind: link_wear, forearm: 1.05}\n"
        "    schedule: {kind: step, at: 20}\n"
    )
    (tmp_path / "other.yaml").write_text(SUITE_WITH_WALK)
    (tmp_path / "suite.yaml").write_text(
        "name: s\ntrials: 50\nlearners: [oracle]\nscenarios:\n  - file: wear.yaml\n"
        "  - {file: other.yaml, scenario: wander, name: wander-2}\n"
        "  - {file: link-wear, scenario: forearm-step, name: shipped}\n"
    )
    with pytest.raises(
        SuiteError,
        match=r"link-wear.yaml:\d+: .*at: expected a trial < 50.*"
        r"included by .*suite.yaml:7",
    ):
        load_suite(tmp_path / "suite.yaml")  # the shipped scenario steps at 200 > 50 trials
    text = (tmp_path / "suite.yaml").read_text().replace("trials: 50", "trials: 300")
    (tmp_path / "suite.yaml").write_text(text)
    suite = load_suite(tmp_path / "suite.yaml")
    assert [s.name for s in suite.scenarios] == ["wear", "wander-2", "shipped"]
    assert suite.scenarios[0].drifts(300)[0]["onset"] == 20
    # Dumped inline, the suite loads back equal without the other files.
    assert load_suite_text(dump_suite(suite)) == suite


def test_random_walk_prefix_is_independent_of_the_other_pairs():
    walk = ScheduledPerturbation(LinkWear(forearm=1.1), RandomWalk(std=0.1))
    alone = Scenario("a", (walk,)).magnitudes(40, 7)[:, 0]
    with_more = Scenario("b", (walk, walk)).magnitudes(40, 7)[:, 0]
    assert np.array_equal(alone, with_more)


def test_exponent_floats_read_as_numbers():
    # PyYAML alone reads `1e-3` as a string; suite files read it as the number users mean.
    text = SUITE_WITH_WALK.replace("std: 0.1", "std: 1e-3").replace(
        "learners: [oracle]", "learners: [{name: mlp, hyperparameters: {weight_decay: 1e-6}}]"
    )
    suite = load_suite_text(text, "exp.yaml")
    assert suite.scenarios[0].perturbations[0].schedule.std == 0.001
    assert suite.learners[0].hyperparameters == {"weight_decay": 1e-6}
    assert load_suite_text(dump_suite(suite)) == suite


def test_scenario_from_dict_rebuilds_a_dumped_scenario():
    from scenarios import scenario_from_dict

    suite = load_suite_text(SUITE_WITH_WALK, "walk.yaml")
    data = suite_to_dict(suite)["scenarios"][0]
    assert scenario_from_dict(data, trials=50) == suite.scenarios[0]
    late = {
        **data,
        "perturbations": [{**data["perturbations"][0], "schedule": {"kind": "step", "at": 500}}],
    }
    assert scenario_from_dict(late).drifts(1000)[0]["onset"] == 500
    with pytest.raises(SuiteError, match=r"schedule.at: expected a trial < 50"):
        scenario_from_dict(late, trials=50)
