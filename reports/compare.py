"""Two runs side by side: paired differences of the main metrics, run B minus run A.

Cells are paired by (scenario, learner label, seed): with the same suite seed, the seed
index fixes the targets and the plant sequence, so a pair differs only in what was changed
between the runs (a hyperparameter, the code, a learner). That is only true when the runs
agree on what defines a trial; the comparison refuses (``CompareError``) when the paired
cells differ in anything of their definition but the learner under test (the number of
trials, the babbling, the step limit, the camera, the suite seed, the scenario's
perturbations and schedules, or any other setting a cell records), and says exactly which
keys differ and how.

For every paired (scenario, learner, drift, metric): the medians of A and B over the
paired seeds, the median of the per-seed differences B - A with its
distribution-free interval (order statistics, with its exact coverage, as for every median
in the report), and the paired Wilcoxon signed-rank test (``reports.statistics``). Censored times
count as +inf, as in the report, so "B recovered, A never did" is a difference of -inf.
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from reports import metrics, tables
from reports.load import ReportError, Results, load_results
from reports.render import Block, BulletList, FigureBlock, Heading, Notice, Paragraph, Table
from reports.statistics import (
    PairedComparison,
    Summary,
    extended_differences,
    median_interval_order,
    paired_comparison,
    summarize,
)
from testbed.records import CellResult

#: The metrics compared (whole-run ones first, then per drift).
MAIN_METRICS = (
    "mean_e3",
    "final_e3",
    "success_rate",
    "moves_to_1mm",
    "learner_cpu",
    "t_rec_common",
    "t_rec_trials",
    "post_drift_e3",
    "recovery_regret",
    "peak_excess",
    "tracking_excess",
)

#: Fields of a cell's definition that may differ between paired cells: the suite's name,
#: the learner under test (what an A/B is about; listed under "What changed") and whether
#: drift snapshots were saved (pictures taken after a move change nothing). Every other
#: field, including ones a later version adds, must agree for the pairing to mean anything.
FREE_FIELDS = ("suite", "learner", "snapshots")

#: Stands for a key one run's cells do not record.
_MISSING = object()

COMPARISON_DIRECTORY = "comparison"


class CompareError(ReportError):
    """The two runs cannot be compared (a user error, with what differs)."""


@dataclass(frozen=True)
class PairedDifference:
    """One metric of one (scenario, learner, drift), B - A over the paired seeds."""

    scenario: str
    learner: str
    drift: str
    metric: str
    n_pairs: int
    a: Summary
    b: Summary
    median_difference: float
    ci_low: float
    ci_high: float
    coverage: float
    p_value: float
    min_p: float  # smallest attainable p with these pairs


def _key(cell: CellResult) -> tuple[str, str, int]:
    return (cell.scenario, cell.learner, cell.seed)


def pair_cells(a: Results, b: Results) -> list[tuple[CellResult, CellResult]]:
    """The cells both runs completed, paired by (scenario, learner, seed), in A's order.

    Raises:
        CompareError: the runs share no cell, or the paired cells differ in what defines
            a trial (see the module docstring).
    """
    by_key = {_key(cell): cell for cell in b.cells}
    pairs = [(cell, by_key[_key(cell)]) for cell in a.cells if _key(cell) in by_key]
    if not pairs:
        raise CompareError(
            f"the runs share no (scenario, learner, seed) cell: A ({a.directory}) has "
            f"scenarios {a.scenarios()} and learners {a.learners()}; B ({b.directory}) has "
            f"scenarios {b.scenarios()} and learners {b.learners()}"
        )
    differences = definition_differences(pairs)
    if differences:
        raise CompareError(
            "the runs differ in what defines a trial, so pairing their seeds means nothing: "
            + "; ".join(differences)
        )
    return pairs


def definition_differences(pairs: list[tuple[CellResult, CellResult]]) -> list[str]:
    """What makes paired cells incomparable: one line per differing key of their
    definitions (nested keys by path, e.g. ``scenario.perturbations[0].schedule.at``),
    with both values and an example cell. ``FREE_FIELDS`` are not compared."""
    found: dict[str, tuple[str, object, object]] = {}

    def note(path: str, cell: CellResult, value_a, value_b) -> None:
        for where, one, other in _leaf_differences(path, value_a, value_b):
            found.setdefault(where, (cell.cell_id, one, other))

    for cell_a, cell_b in pairs:
        note("trials recorded", cell_a, len(cell_a.trials), len(cell_b.trials))
        for field in dict.fromkeys([*cell_a.config, *cell_b.config]):
            if field not in FREE_FIELDS:
                value_a = cell_a.config.get(field, _MISSING)
                note(field, cell_a, value_a, cell_b.config.get(field, _MISSING))
        note("drifts", cell_a, cell_a.drifts, cell_b.drifts)
    return [
        f"{field}: A {_shown(value_a)}, B {_shown(value_b)} (e.g. cell {cell})"
        for field, (cell, value_a, value_b) in found.items()
    ]


def _leaf_differences(path: str, a, b):
    """(path, a, b) of every place where two JSON-like values differ, as deep as both
    have the same structure (dicts by key, lists of one length by index)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for key in dict.fromkeys([*a, *b]):
            yield from _leaf_differences(
                f"{path}.{key}", a.get(key, _MISSING), b.get(key, _MISSING)
            )
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for index, (one, other) in enumerate(zip(a, b, strict=True)):
            yield from _leaf_differences(f"{path}[{index}]", one, other)
    elif a is _MISSING or b is _MISSING or a != b:
        yield path, a, b


def _shown(value) -> str:
    return "not recorded" if value is _MISSING else repr(value)


def learner_changes(pairs: list[tuple[CellResult, CellResult]]) -> list[str]:
    """How each paired learner's definition changed from A to B (what the A/B is about)."""
    changes = {}
    for cell_a, cell_b in pairs:
        learner_a, learner_b = cell_a.config.get("learner"), cell_b.config.get("learner")
        if learner_a != learner_b and cell_a.learner not in changes:
            changes[cell_a.learner] = f"{cell_a.learner}: A {learner_a!r} -> B {learner_b!r}"
    return list(changes.values())


def paired_differences_of(a, b, ca=None, cb=None) -> np.ndarray:
    """Per-pair b - a, censored values counted as +inf: +inf when only b is censored,
    -inf when only a is, 0 when both are (a tie, as in the paired test)."""
    return extended_differences(b, a, cb, ca)


def difference_interval(a, b, ca=None, cb=None) -> tuple[float, float, float]:
    """(low, high, coverage): the distribution-free interval of the median of b - a over
    the pairs (order statistics, as ``reports.statistics`` does for every median);
    NaN for fewer than 2 pairs."""
    differences = np.sort(paired_differences_of(a, b, ca, cb))
    n = differences.size
    if n < 2:
        return math.nan, math.nan, math.nan
    k, coverage = median_interval_order(n)
    return float(differences[k - 1]), float(differences[n - k]), coverage


def paired_differences(
    observations_a: list[tables.Observation],
    observations_b: list[tables.Observation],
    pairs: list[tuple[CellResult, CellResult]],
    metric_names: tuple[str, ...] = MAIN_METRICS,
) -> list[PairedDifference]:
    """B - A of every compared metric, over the seeds both runs have."""
    seeds = defaultdict(set)
    for cell_a, _ in pairs:
        seeds[(cell_a.scenario, cell_a.learner)].add(cell_a.seed)
    index_a = {(o.scenario, o.learner, o.seed, o.drift, o.metric): o for o in observations_a}
    index_b = {(o.scenario, o.learner, o.seed, o.drift, o.metric): o for o in observations_b}
    groups = dict.fromkeys(
        (o.scenario, o.learner, o.drift, o.metric)
        for o in observations_a
        if o.metric in metric_names and o.seed in seeds[(o.scenario, o.learner)]
    )
    order = {name: k for k, name in enumerate(metric_names)}
    rows = []
    pair_order = list(seeds)
    for scenario, learner, drift, metric in sorted(  # whole-run metrics (drift "") first
        groups, key=lambda g: (pair_order.index(g[:2]), g[2], order[g[3]])
    ):
        both = [
            (index_a[key], index_b[key])
            for seed in sorted(seeds[(scenario, learner)])
            if (key := (scenario, learner, seed, drift, metric)) in index_a and key in index_b
        ]
        if not both:
            continue
        tte = tables.METRICS[metric].time_to_event
        a = np.array([x.value for x, _ in both])
        b = np.array([y.value for _, y in both])
        ca = np.array([x.censored and tte for x, _ in both])
        cb = np.array([y.censored and tte for _, y in both])
        test = paired_comparison(b, a, cb, ca)
        low, high, coverage = difference_interval(a, b, ca, cb)
        rows.append(
            PairedDifference(
                scenario,
                learner,
                drift,
                metric,
                len(both),
                summarize(a, ca),
                summarize(b, cb),
                test.median_difference,
                low,
                high,
                coverage,
                test.p_value,
                test.min_p,
            )
        )
    return rows


CSV_COLUMNS = (
    "scenario", "learner", "drift", "metric", "unit", "n_pairs",
    "a_median", "a_censored", "b_median", "b_censored",
    "median_difference", "ci_low", "ci_high", "ci_coverage", "wilcoxon_p",
)  # fmt: skip


def write_csv(rows: list[PairedDifference], path: Path) -> None:
    """comparison.csv: one row per scenario x learner x drift x metric ("inf" = n.r.)."""
    number = tables._csv_number
    with path.open("w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(CSV_COLUMNS)
        for r in rows:
            writer.writerow(
                [
                    r.scenario, r.learner, r.drift, r.metric, tables.METRICS[r.metric].unit,
                    r.n_pairs, number(r.a.median), r.a.n_censored, number(r.b.median),
                    r.b.n_censored, number(r.median_difference), number(r.ci_low),
                    number(r.ci_high), number(r.coverage), number(r.p_value),
                ]
            )  # fmt: skip


def _difference_text(row: PairedDifference) -> str:
    """ "median [low, high]" (or "(range ...)" below 95 % coverage), as the report does."""
    from reports.formatting import with_ci

    summary = Summary(row.n_pairs, 0, row.median_difference, math.nan, math.nan,
                      row.ci_low, row.ci_high, row.coverage)  # fmt: skip
    return with_ci(summary)


def _p_text(row: PairedDifference) -> str:
    from reports.formatting import p_value

    test = PairedComparison(row.n_pairs, row.median_difference, math.nan, row.p_value, row.min_p)
    return p_value(test)


def _run_table(a: Results, b: Results) -> Table:
    def describe(results: Results) -> tuple[str, ...]:
        manifest = results.manifest
        return (
            str(results.directory),
            results.suite,
            str(manifest.get("git_revision") or "-"),
            str(manifest.get("suite_hash", "-")),
            f"{len(results.cells)} cells",
        )

    rows = list(zip(("directory", "suite", "git revision", "suite hash", "completed"),
                    describe(a), describe(b), strict=True))  # fmt: skip
    return Table(("", "A", "B"), tuple(rows))


def run_names(directory_a: Path, directory_b: Path) -> tuple[str, str]:
    """Short names that tell two runs apart: the shortest trailing parts of their resolved
    directories that differ (``results/a``, ``results/b`` -> ``a``, ``b``; ``x/run``,
    ``y/run`` -> ``x/run``, ``y/run``); the directory's name for both when they are one."""
    parts_a = Path(directory_a).resolve().parts
    parts_b = Path(directory_b).resolve().parts
    for depth in range(1, max(len(parts_a), len(parts_b)) + 1):
        tail_a, tail_b = parts_a[-depth:], parts_b[-depth:]
        if tail_a != tail_b:
            return Path(*tail_a).as_posix(), Path(*tail_b).as_posix()
    return parts_a[-1], parts_b[-1]


def comparison_title(a: Results, b: Results) -> str:
    """The title, naming the runs apart by their directories (and by their suites, when
    those differ): two runs of one suite are what an A/B usually compares."""
    name_a, name_b = run_names(a.directory, b.directory)
    if a.suite == b.suite:
        return f"Comparison of two {a.suite} runs: {name_b} (B) against {name_a} (A)"
    return f"Comparison: {b.suite} in {name_b} (B) against {a.suite} in {name_a} (A)"


def comparison_blocks(
    a: Results,
    b: Results,
    pairs: list[tuple[CellResult, CellResult]],
    rows: list[PairedDifference],
    figures: list,
) -> tuple[str, list[Block]]:
    """(title, blocks) of the comparison report."""
    from reports.formatting import interval_note, with_ci

    title = comparison_title(a, b)
    only_a = sorted({c.cell_id for c in a.cells} - {c.cell_id for c, _ in pairs})
    only_b = sorted({c.cell_id for c in b.cells} - {c.cell_id for _, c in pairs})
    blocks: list[Block] = [
        Heading(1, title),
        Heading(2, "Runs", "runs"),
        _run_table(a, b),
        Paragraph(
            f"{len(pairs)} cells paired by scenario, learner and seed. Differences are B - A "
            "per seed; the table gives the median of A and of B over the paired seeds, the "
            "median difference with its distribution-free interval, and the two-sided "
            "Wilcoxon signed-rank p on the pairs. Censored times (not recovered) count as "
            "+inf; 'n.r.' = not reached. "
            + interval_note(min((r.n_pairs for r in rows), default=0))
        ),
    ]
    changes = learner_changes(pairs)
    blocks += [Heading(2, "What changed", "changes")]
    blocks += [BulletList(tuple(changes))] if changes else [
        Paragraph(
            "Nothing that defines the paired cells differs between the runs (learners, "
            "scenarios and task settings are the same): any difference comes from the code "
            "(compare the git revisions above)."
        )
    ]  # fmt: skip
    if only_a or only_b:
        blocks.append(
            Notice(
                f"Not paired: {len(only_a)} cells only in A, {len(only_b)} only in B.",
                tuple([f"A only: {c}" for c in only_a] + [f"B only: {c}" for c in only_b]),
            )
        )
    blocks += [FigureBlock(figure) for figure in figures]
    for scenario in dict.fromkeys(r.scenario for r in rows):
        blocks.append(Heading(2, f"Scenario {scenario}", f"scenario-{scenario}"))
        table_rows = []
        for r in (r for r in rows if r.scenario == scenario):
            unit = tables.METRICS[r.metric].unit
            table_rows.append(
                (
                    r.learner, r.drift or "(whole run)", f"{r.metric} ({unit})", str(r.n_pairs),
                    with_ci(r.a), with_ci(r.b), _difference_text(r),
                    _p_text(r),
                )
            )  # fmt: skip
        headers = ("learner", "drift", "metric", "pairs", "A median [interval]",
                   "B median [interval]", "B - A median [interval]", "Wilcoxon p")  # fmt: skip
        blocks.append(Table(headers, tuple(table_rows)))
    blocks += [
        Heading(2, "Files", "files"),
        BulletList(
            (
                "comparison.csv: one row per scenario x learner x drift x metric: n_pairs, "
                "medians of A and B, median difference B - A with its interval and coverage, "
                "Wilcoxon p",
                "comparison.md: this comparison in Markdown",
                "figures/: the figure as PNG and SVG",
            )
        ),
    ]
    return title, blocks


def draw_differences(rows: list[PairedDifference], metric: str = "mean_e3"):
    """Forest plot of the median difference B - A of one metric with its CI."""
    from matplotlib.figure import Figure

    chosen = [r for r in rows if r.metric == metric and not r.drift]
    figure = Figure(figsize=(7.0, 0.9 + 0.32 * max(1, len(chosen))), layout="constrained")
    axis = figure.subplots()
    for position, row in enumerate(chosen):
        low = row.ci_low if math.isfinite(row.ci_low) else row.median_difference
        high = row.ci_high if math.isfinite(row.ci_high) else row.median_difference
        axis.plot([low, high], [position, position], color="0.3", linewidth=2)
        axis.plot(row.median_difference, position, "D", color="tab:blue")
    axis.axvline(0.0, color="black", linewidth=0.8, linestyle=":")
    axis.set_yticks(range(len(chosen)), [f"{r.scenario}: {r.learner} (n={r.n_pairs})"
                                         for r in chosen], fontsize=8)  # fmt: skip
    axis.invert_yaxis()
    unit = tables.METRICS[metric].unit
    axis.set_xlabel(f"{metric}: B - A ({unit}), median and interval over paired seeds")
    return figure


def build_comparison(
    dir_a: str | Path,
    dir_b: str | Path,
    *,
    out: str | Path | None = None,
    criterion: metrics.RecoveryCriterion | None = None,
) -> Path:
    """Write the comparison report of run B against run A; returns comparison.html's path.

    Files in ``out`` (default ``<dir_b>/comparison``): comparison.html (self-contained),
    comparison.md, comparison.csv and figures/*.png|svg.

    Raises:
        ReportError: a directory is not a results directory or has no completed cell.
        CompareError: the runs share no cell, or differ in what defines a trial.
    """
    from reports import render
    from reports.figures import FigureFile, save_figure

    a, b = load_results(dir_a), load_results(dir_b)
    pairs = pair_cells(a, b)
    # Each run's own observations (its report's numbers: recovery levels are common to the
    # learners of a scenario and seed within a run), restricted to the paired cells below.
    observations_a = tables.all_observations(a, criterion)
    observations_b = tables.all_observations(b, criterion)
    rows = paired_differences(observations_a, observations_b, pairs)
    out = Path(out) if out is not None else b.directory / COMPARISON_DIRECTORY
    figures_dir = out / "figures"
    figures_dir.mkdir(parents=True, exist_ok=True)
    figures = []
    if any(r.metric == "mean_e3" and not r.drift for r in rows):
        png, svg = save_figure(draw_differences(rows), figures_dir, "difference_mean_e3")
        figures.append(
            FigureFile(
                "difference_mean_e3",
                "Mean e3, B - A",
                "Median over paired seeds of the per-seed difference in mean e3 after the "
                "first onset (the report's ranking metric), with its distribution-free interval; "
                "left of the dotted line, B has the lower error.",
                png,
                svg,
                "",
            )
        )
    write_csv(rows, out / "comparison.csv")
    title, blocks = comparison_blocks(a, b, pairs, rows, figures)
    (out / "comparison.md").write_text(render.to_markdown(title, blocks), encoding="utf-8")
    html_path = out / "comparison.html"
    html_path.write_text(render.to_html(title, blocks), encoding="utf-8")
    return html_path
