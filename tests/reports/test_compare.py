"""`testbed compare`: paired differences of two runs, and clear refusals."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import re
import shutil
from collections import namedtuple

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from reports import load_results, tables
from reports.compare import (
    MAIN_METRICS,
    build_comparison,
    comparison_title,
    difference_interval,
    pair_cells,
    paired_differences,
    run_names,
)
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


def test_two_runs_of_one_suite_are_named_apart_by_their_directories(run_a, run_b, comparison):
    out, _ = comparison
    title = re.search(r"<h1>([^<]+)</h1>", (out / "comparison.html").read_text()).group(1)
    # Both runs are of the synthetic suite "quick": its name alone cannot tell them apart.
    assert load_results(run_a).suite == load_results(run_b).suite == "quick"
    assert title == f"Comparison of two quick runs: {run_b.name} (B) against {run_a.name} (A)"
    assert (out / "comparison.md").read_text().startswith(f"# {title}\n")


def test_run_names_are_the_shortest_tails_that_differ(tmp_path):
    assert run_names(tmp_path / "results" / "a", tmp_path / "results" / "b") == ("a", "b")
    assert run_names(tmp_path / "x" / "run", tmp_path / "y" / "run") == ("x/run", "y/run")
    assert run_names(tmp_path / "run", tmp_path / "run") == ("run", "run")


def test_runs_of_two_suites_are_named_by_suite_and_directory(small_run, tmp_path):
    other = tmp_path / "renamed"
    shutil.copytree(small_run, other)
    manifest = json.loads((other / "manifest.json").read_text())
    manifest["suite"] = "my-study"
    (other / "manifest.json").write_text(json.dumps(manifest))
    title = comparison_title(load_results(small_run), load_results(other))
    assert title == f"Comparison: my-study in renamed (B) against quick in {small_run.name} (A)"


def test_unpaired_cells_are_listed_inside_their_warning_box(run_a, tmp_path):
    b = tmp_path / "b"
    shutil.copytree(run_a, b)
    for path in (b / "cells").glob("stationary__mlp__*.json"):
        path.unlink()
    html = build_comparison(run_a, b, out=tmp_path / "c").read_text()
    box = re.search(r'<aside class="warning"[^>]*>(.*?)</aside>', html, re.DOTALL).group(1)
    assert "3 cells only in A" in box
    listed = re.findall(r"<li>A only: ([^<]+)</li>", box)
    assert listed == [f"stationary__mlp__{seed}" for seed in range(3)]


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


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """One scenario, two learners, two seeds: enough to pair, cheap to copy and load."""
    return write_results(
        tmp_path_factory.mktemp("small"), scenarios=("link-wear-step",),
        learners=("nested", "mlp"), seeds=2, n_trials=60, snapshots=False,
    )  # fmt: skip


def _differently_defined(run, tmp_path, change_a, change_b) -> str:
    """``testbed compare``'s error (it must refuse) on two copies of a run changed apart."""
    a, b = tmp_path / "a", tmp_path / "b"
    shutil.copytree(run, a)
    shutil.copytree(run, b)
    _rewrite_cells(a, change_a)
    _rewrite_cells(b, change_b)
    return _refusal(a, b)


def _refusal(a, b) -> str:
    import io
    from contextlib import redirect_stderr

    error = io.StringIO()
    with redirect_stderr(error):
        assert main(["compare", str(a), str(b)]) == 2
    return error.getvalue()


def _with_config(**fields):
    return lambda cell: dataclasses.replace(cell, config={**cell.config, **fields})


@pytest.mark.parametrize(
    ("field", "value_a", "value_b"),
    [("max_step", 0.7, 0.35), ("tolerance", 5e-4, 1e-3), ("feedback_steps", 20, 10)],
)
def test_runs_that_differ_in_any_task_setting_are_a_user_error(
    small_run, tmp_path, field, value_a, value_b
):
    """Every field of a cell's definition counts, not a fixed list: a task setting added
    to the cells later (here ``tolerance``, ``feedback_steps``) is compared too."""
    error = _differently_defined(
        small_run, tmp_path, _with_config(**{field: value_a}), _with_config(**{field: value_b})
    )
    assert f"{field}: A {value_a!r}, B {value_b!r}" in error


def test_a_setting_recorded_in_one_run_only_is_a_difference(small_run, tmp_path):
    error = _differently_defined(small_run, tmp_path, lambda cell: cell, _with_config(max_step=0.7))
    assert "max_step: A not recorded, B 0.7" in error


def test_a_scenario_difference_names_the_key_that_differs(small_run, tmp_path):
    def scenario(at):
        return _with_config(
            scenario={"name": "s", "perturbations": [{"schedule": {"kind": "step", "at": at}}]}
        )

    error = _differently_defined(small_run, tmp_path, scenario(150), scenario(100))
    assert "scenario.perturbations[0].schedule.at: A 150, B 100" in error
    assert "'name'" not in error  # only what differs, not the whole scenario


def test_the_learner_snapshots_and_suite_name_may_differ(small_run, tmp_path):
    b = tmp_path / "b"
    shutil.copytree(small_run, b)
    _rewrite_cells(
        b,
        lambda cell: dataclasses.replace(
            cell,
            suite="renamed",
            config={**cell.config, "suite": "renamed", "snapshots": True, "learner": "x"},
        ),
    )
    assert len(pair_cells(load_results(small_run), load_results(b))) == len(load_results(b).cells)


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
    assert "Nothing that defines the paired cells differs between the runs" in html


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


# -- paired_differences against a slow reference --------------------------------------------

_Cell = namedtuple("_Cell", "scenario learner seed")
#: Two time-to-event metrics (censored counts as +inf), two plain ones, one not compared.
_METRICS = ("mean_e3", "t_rec_common", "t_rec_trials", "recovery_regret", "mean_e1")
_KEYS = st.tuples(  # 120 keys, about half of them observed: groups of several seeds
    st.sampled_from(["s1", "s2"]),
    st.sampled_from(["l1", "l2"]),
    st.integers(0, 2),
    st.sampled_from(["d1", ""]),
    st.sampled_from(_METRICS),
)
#: (value, censored): small integers, so that ties and equal differences are common.
_OBSERVED = st.tuples(st.integers(0, 4).map(float), st.booleans())
_RUN = st.dictionaries(_KEYS, _OBSERVED, min_size=20, max_size=80)


def _observations_of(run: dict) -> list[tables.Observation]:
    return [tables.Observation(*key, value, censored) for key, (value, censored) in run.items()]


def _coverage(n: int, k: int) -> float:
    """Of [X_(k), X_(n+1-k)] for the median of n values."""
    return float(1 - 2 * stats.binom.cdf(k - 1, n, 0.5))


def reference_rows(run_a: dict, run_b: dict, pairs) -> list[tuple]:
    """Per paired (scenario, learner) in the pairs' order, its whole-run metrics, then
    each drift by name, metrics in MAIN_METRICS order: the seeds both runs observed, B - A
    with censored = +inf (both censored: 0), its median and order-statistic interval."""
    paired = {}
    for cell, _ in pairs:
        paired.setdefault((cell.scenario, cell.learner), set()).add(cell.seed)
    rows = []
    for (scenario, learner), seeds in paired.items():
        groups = {
            (drift, metric)
            for (s, lr, seed, drift, metric) in run_a
            if (s, lr) == (scenario, learner) and seed in seeds and metric in MAIN_METRICS
        }
        for drift, metric in sorted(
            groups, key=lambda g: (g[0] != "", g[0], MAIN_METRICS.index(g[1]))
        ):
            tte = tables.METRICS[metric].time_to_event
            both = [
                (run_a[key], run_b[key])
                for seed in sorted(seeds)
                if (key := (scenario, learner, seed, drift, metric)) in run_a and key in run_b
            ]
            if not both:
                continue
            differences, values_a, values_b = [], [], []
            for (a, censored_a), (b, censored_b) in both:
                censored_a, censored_b = censored_a and tte, censored_b and tte
                values_a.append(math.inf if censored_a else a)
                values_b.append(math.inf if censored_b else b)
                if censored_a and censored_b:
                    differences.append(0.0)
                else:
                    differences.append(values_b[-1] - values_a[-1])
            n = len(differences)
            differences.sort()
            with np.errstate(invalid="ignore"):
                median = float(np.median(differences))
            if n < 2:
                interval = (math.nan, math.nan, math.nan)
            else:
                k = max([1] + [k for k in range(2, (n + 1) // 2 + 1) if _coverage(n, k) >= 0.95])
                interval = (differences[k - 1], differences[n - k], _coverage(n, k))
            rows.append(
                (scenario, learner, drift, metric, n, float(np.median(values_a)),
                 float(np.median(values_b)), median, *interval)
            )  # fmt: skip
    return rows


@settings(max_examples=150, deadline=None)
@given(
    _RUN,
    st.lists(st.none() | _OBSERVED, min_size=80, max_size=80),
    _RUN,
    st.lists(
        st.tuples(st.sampled_from(["s1", "s2"]), st.sampled_from(["l1", "l2"]), st.integers(0, 2)),
        unique=True,
        min_size=4,
        max_size=12,
    ),
)
def test_paired_differences_equal_a_slow_reference(run_a, shared, more_b, cells):
    """Random runs with missing seeds on either side, censored and plain values, several
    drifts and a metric that is not compared: every row, in order, as the reference. B
    observes some of A's keys (its own value and censoring) and keys of its own."""
    shared_b = {key: seen for key, seen in zip(run_a, shared, strict=False) if seen}
    run_b = {**more_b, **shared_b}
    pairs = [(_Cell(*cell), _Cell(*cell)) for cell in cells]
    rows = paired_differences(_observations_of(run_a), _observations_of(run_b), pairs)
    got = [
        (r.scenario, r.learner, r.drift, r.metric, r.n_pairs, r.a.median, r.b.median,
         r.median_difference, r.ci_low, r.ci_high, r.coverage)
        for r in rows
    ]  # fmt: skip
    expected = reference_rows(run_a, run_b, pairs)
    assert [g[:5] for g in got] == [e[:5] for e in expected]
    for g, e in zip(got, expected, strict=True):
        np.testing.assert_allclose(g[5:], e[5:], rtol=1e-12)  # NaN equals NaN here


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 12), st.integers(0, 2**32 - 1))
def test_b_lower_on_every_seed_is_a_negative_difference_everywhere(n, seed):
    """B better than A on every paired seed: the median difference, both interval ends
    and the sign all say B is lower, and the p-value is the smallest the pairs allow."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(1, 5, n)
    b = a - rng.uniform(0.01, 1, n)
    run_a = {("s", "l", i, "", "mean_e3"): (a[i], False) for i in range(n)}
    run_b = {("s", "l", i, "", "mean_e3"): (b[i], False) for i in range(n)}
    pairs = [(_Cell("s", "l", i), _Cell("s", "l", i)) for i in range(n)]
    (row,) = paired_differences(_observations_of(run_a), _observations_of(run_b), pairs)
    assert row.median_difference < 0 and row.ci_low <= row.median_difference <= row.ci_high < 0
    assert row.b.median < row.a.median
    assert row.p_value == pytest.approx(row.min_p)
