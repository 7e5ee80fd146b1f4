"""`testbed compare`: paired differences of two runs, and clear refusals."""

from __future__ import annotations

import csv
import dataclasses
import math
import shutil

import numpy as np
import pytest

from reports import load_results, tables
from reports.compare import build_comparison, difference_interval, pair_cells
from testbed.cli import main
from testbed.records import CellResult
from tests.reports.synthetic_results import write_results

LEARNERS = ("nested", "mlp", "frozen-nested")


def _rewrite_cells(directory, change) -> None:
    """Apply ``change(cell) -> cell`` to every stored cell of a results directory."""
    for path in (directory / "cells").glob("*.json"):
        path.write_text(change(CellResult.from_json(path.read_text())).to_json())


def _halve_mlp_errors(cell: CellResult) -> CellResult:
    """Run B: the MLP's errors halved, as if a hyperparameter made it twice as precise."""
    if cell.learner != "mlp":
        return cell
    trials = [dataclasses.replace(t, errors=[e / 2 for e in t.errors]) for t in cell.trials]
    config = {**cell.config, "learner": {"name": "mlp", "hyperparameters": {"lr": 0.02}}}
    return dataclasses.replace(cell, trials=trials, config=config)


@pytest.fixture(scope="module")
def run_a(tmp_path_factory):
    return write_results(
        tmp_path_factory.mktemp("run-a"),
        scenarios=("stationary", "link-wear-step"),
        learners=LEARNERS,
        seeds=3,
        n_trials=200,
        snapshots=False,
    )


@pytest.fixture(scope="module")
def run_b(run_a, tmp_path_factory):
    directory = tmp_path_factory.mktemp("run-b") / "b"
    shutil.copytree(run_a, directory)
    _rewrite_cells(directory, _halve_mlp_errors)
    return directory


@pytest.fixture(scope="module")
def comparison(run_a, run_b, tmp_path_factory):
    out = tmp_path_factory.mktemp("comparison")
    assert main(["compare", str(run_a), str(run_b), "--out", str(out)]) == 0
    with (out / "comparison.csv").open() as stream:
        return out, list(csv.DictReader(stream))


def test_paired_differences_are_b_minus_a_per_seed(run_a, run_b, comparison):
    _, rows = comparison
    a = tables.all_observations(load_results(run_a))
    for scenario in ("stationary", "link-wear-step"):
        per_seed = tables.values_by_seed(a, scenario, "mlp", "", "mean_e3")
        # Halving every error halves mean e3: B - A = -A / 2 for each seed.
        expected = float(np.median([-value / 2 for value, _ in per_seed.values()]))
        (row,) = [
            r
            for r in rows
            if (r["scenario"], r["learner"], r["drift"], r["metric"])
            == (scenario, "mlp", "", "mean_e3")
        ]
        assert float(row["median_difference"]) == pytest.approx(expected, rel=1e-5)
        assert float(row["ci_low"]) <= float(row["median_difference"]) <= float(row["ci_high"])
        assert int(row["n_pairs"]) == 3
        assert float(row["wilcoxon_p"]) == pytest.approx(0.25)  # 3 pairs, all one sign
    unchanged = [r for r in rows if r["learner"] != "mlp"]
    assert unchanged and all(float(r["median_difference"]) == 0.0 for r in unchanged)
    assert all(r["wilcoxon_p"] == "" for r in unchanged)  # all ties: no test


def test_comparison_report_says_what_changed(comparison):
    out, _ = comparison
    html = (out / "comparison.html").read_text()
    markdown = (out / "comparison.md").read_text()
    for text in (html, markdown):
        assert "What changed" in text and "&#x27;lr&#x27;: 0.02" in html
        assert "Scenario link-wear-step" in text
    assert (out / "figures" / "difference_mean_e3.svg").is_file()
    assert 'src="data:image/svg+xml;base64,' in html


def test_censored_recoveries_pair_to_infinite_differences():
    # A recovered in 10 and 5 trials on seeds 0 and 2 and never on seed 1; B on all three.
    low, high, coverage = difference_interval(
        [10.0, 80.0, 5.0], [4.0, 6.0, 5.0], [False, True, False], None
    )
    assert (low, high) == (-math.inf, 0.0)  # 3 pairs: the range of (-6, -inf, 0)
    assert coverage == pytest.approx(0.75)
    both = difference_interval([80.0, 1.0], [90.0, 3.0], [True, False], [True, False])
    assert both[:2] == (0.0, 2.0)  # both censored: a tie


def test_difference_interval_is_the_order_statistic_interval_of_the_differences():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=9), rng.normal(size=9) + 1.0
    d = np.sort(b - a)
    # 9 pairs: order statistics 2 and 8 cover the median with 1 - 2 P(Bin(9, 1/2) <= 1).
    coverage = 1 - 2 * (1 + 9) / 2**9
    assert difference_interval(a, b) == pytest.approx((d[1], d[7], coverage))


def test_runs_that_share_nothing_are_a_user_error(run_a, tmp_path, capsys):
    other = write_results(
        tmp_path / "other", scenarios=("camera-ramp",), learners=("oracle",), seeds=1,
        n_trials=60, snapshots=False,
    )  # fmt: skip
    assert main(["compare", str(run_a), str(other), "--out", str(tmp_path / "c")]) == 2
    error = capsys.readouterr().err
    assert "share no (scenario, learner, seed) cell" in error
    assert "camera-ramp" in error and "stationary" in error


def test_runs_with_different_trials_are_a_user_error(run_a, tmp_path, capsys):
    shorter = write_results(
        tmp_path / "short", scenarios=("stationary", "link-wear-step"), learners=LEARNERS,
        seeds=3, n_trials=150, snapshots=False,
    )  # fmt: skip
    assert main(["compare", str(run_a), str(shorter), "--out", str(tmp_path / "c")]) == 2
    assert "trials recorded: A 200, B 150" in capsys.readouterr().err
    assert not (tmp_path / "c" / "comparison.html").exists()


@pytest.mark.parametrize(
    ("field", "value_a", "value_b"),
    [("camera", "rendered", "fast"), ("babbling_samples", 500, 200), ("suite_seed", 0, 1)],
)
def test_runs_with_a_different_definition_are_a_user_error(
    run_a, tmp_path, field, value_a, value_b, capsys
):
    a, b = tmp_path / "a", tmp_path / "b"
    shutil.copytree(run_a, a)
    shutil.copytree(run_a, b)

    def setter(value):
        return lambda cell: dataclasses.replace(cell, config={**cell.config, field: value})

    _rewrite_cells(a, setter(value_a))
    _rewrite_cells(b, setter(value_b))
    assert main(["compare", str(a), str(b)]) == 2
    error = capsys.readouterr().err
    assert f"{field}: A {value_a!r}, B {value_b!r}" in error
    assert "pairing their seeds means nothing" in error


def test_pairing_uses_only_shared_cells(run_a, tmp_path):
    b = tmp_path / "b"
    shutil.copytree(run_a, b)
    for path in (b / "cells").glob("stationary__mlp__*.json"):
        path.unlink()
    pairs = pair_cells(load_results(run_a), load_results(b))
    assert len(pairs) == len(load_results(run_a).cells) - 3
    assert all(x.cell_id == y.cell_id for x, y in pairs)
    html = build_comparison(run_a, b, out=tmp_path / "c").read_text()
    assert "3 cells only in A" in html


def test_a_real_ab_of_one_hyperparameter(tmp_path, capsys):
    """Two real runs of one suite, the nested network's forgetting factor changed in B."""
    from scenarios import load_suite_text
    from testbed.runner import run_suite
    from tests.testbed.replay_run import TINY_SUITE

    variant = TINY_SUITE.replace(
        "  - nested\n", "  - {name: nested, hyperparameters: {forgetting: 0.98}}\n"
    )
    assert variant != TINY_SUITE
    for name, text in (("a", TINY_SUITE), ("b", variant)):
        run_suite(load_suite_text(text), tmp_path / name, workers=1, quiet=True)
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    out = tmp_path / "b" / "comparison"
    html = (out / "comparison.html").read_text()
    assert "forgetting" in html and "0.98" in html  # what changed
    with (out / "comparison.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    mean_e3 = [r for r in rows if r["metric"] == "mean_e3" and not r["drift"]]
    assert len(mean_e3) == 1 and mean_e3[0]["n_pairs"] == "1"
    a = load_results(tmp_path / "a").cells[0]
    b = load_results(tmp_path / "b").cells[0]
    onset = a.drifts[0]["onset"]
    expected = 1000 * (np.nanmean([t.e3 for t in b.trials[onset:]])
                       - np.nanmean([t.e3 for t in a.trials[onset:]]))  # fmt: skip
    assert float(mean_e3[0]["median_difference"]) == pytest.approx(expected, rel=1e-5)
