"""Synthetic results directories shared by the report tests (written once per session)."""

from __future__ import annotations

import pytest

from tests.reports.synthetic_results import (
    FAILED,
    MISSING,
    write_paper_results,
    write_results,
)
from tests.reports.synthetic_results import LEARNERS_UNDER_TEST as LEARNERS
from tests.reports.synthetic_results import SCENARIOS_UNDER_TEST as SCENARIOS


@pytest.fixture(scope="session")
def results_dir(tmp_path_factory):
    return write_results(
        tmp_path_factory.mktemp("quick-results"),
        scenarios=SCENARIOS,
        learners=LEARNERS,
        seeds=3,
        n_trials=220,
        skip=(MISSING,),
        fail=(FAILED,),
    )


@pytest.fixture(scope="session")
def built_report(results_dir):
    from reports import build_report

    return build_report(results_dir)


@pytest.fixture(scope="session")
def paper_dir(tmp_path_factory):
    return write_paper_results(tmp_path_factory.mktemp("paper-results"), seeds=3, n_trials=520)
