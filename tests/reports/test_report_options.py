"""`testbed report` options: --criterion W RHO DELTA, --paper, --out."""

from __future__ import annotations

import pytest

from reports import build_report
from reports.metrics import RecoveryCriterion
from testbed.cli import main
from tests.reports.synthetic_results import write_results


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """A small non-paper suite that has two of the seed paper's learners."""
    return write_results(
        tmp_path_factory.mktemp("small-run"),
        suite="mine",
        scenarios=("link-wear-step",),
        learners=("nested", "mlp"),
        seeds=2,
        n_trials=200,
        snapshots=False,
    )


def test_criterion_and_out_give_the_report_of_that_criterion(small_run, tmp_path, capsys):
    out = tmp_path / "strict"
    code = main(["report", str(small_run), "--out", str(out), "--criterion", "10", "0.1", "0.2"])
    assert code == 0, capsys.readouterr().err
    assert str(out / "report.html") in capsys.readouterr().out
    assert not (small_run / "report").exists()  # --out, not the default place
    html = (out / "report.html").read_text()
    assert "W = 10 trials, rho = 0.1, delta = 0.2 mm" in html

    reference = build_report(
        small_run, out=tmp_path / "reference", criterion=RecoveryCriterion(10, 0.1, 0.2e-3)
    )
    assert (out / "summary.csv").read_text() == (reference.parent / "summary.csv").read_text()
    default = build_report(small_run, out=tmp_path / "default")
    assert (out / "summary.csv").read_text() != (default.parent / "summary.csv").read_text()


@pytest.mark.parametrize(
    ("values", "complaint"),
    [(["0", "0.25", "0.5"], "W must be"), (["2.5", "0.25", "0.5"], "W must be"),
     (["25", "-1", "0.5"], "RHO and DELTA"), (["25", "0.25", "nan"], "RHO and DELTA")],
)  # fmt: skip
def test_bad_criterion_is_a_user_error(small_run, tmp_path, values, complaint, capsys):
    code = main(["report", str(small_run), "--out", str(tmp_path), "--criterion", *values])
    assert code == 2
    assert complaint in capsys.readouterr().err
    assert not (tmp_path / "report.html").exists()


def test_paper_forces_the_paper_section_on_any_suite(small_run, tmp_path, capsys):
    assert main(["report", str(small_run), "--out", str(tmp_path / "plain")]) == 0
    assert 'id="paper"' not in (tmp_path / "plain" / "report.html").read_text()
    capsys.readouterr()
    assert main(["report", str(small_run), "--out", str(tmp_path / "paper"), "--paper"]) == 0
    assert "note: no nested-ff, kohonen" in capsys.readouterr().err
    html = (tmp_path / "paper" / "report.html").read_text()
    assert 'id="paper"' in html
    assert "not measured" in html  # the absent learners' claims


def test_paper_without_any_paper_learner_is_a_user_error(tmp_path, capsys):
    run = write_results(
        tmp_path / "run", scenarios=("stationary",), learners=("oracle", "frozen-nested"),
        seeds=1, n_trials=60, snapshots=False,
    )  # fmt: skip
    assert main(["report", str(run), "--paper"]) == 2
    assert "--paper needs learners labelled nested" in capsys.readouterr().err
