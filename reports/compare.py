"""Two runs side by side: paired differences of the main metrics, run B minus run A.

Cells are paired by (scenario, learner label, seed): with the same suite seed, the seed
index fixes the targets and the plant sequence, so a pair differs only in what was changed
between the runs (a hyperparameter, the code, a learner). That is only true when the runs
agree on what defines a trial; the comparison refuses (``CompareError``) when the paired
cells differ in the number of trials, the babbling, the camera, the suite seed or the
scenario (its perturbations, schedules and drifts), and says which.

For every paired (scenario, learner, drift, metric): the medians of A and B over the
paired seeds, the median of the per-seed differences B - A with its percentile bootstrap
95 % CI, and the paired Wilcoxon signed-rank test (``reports.statistics``). Censored times
count as +inf, as in the report, so "B recovered, A never did" is a difference of -inf.
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from reports import metrics, tables
from reports.load import ReportError, Results, load_results
from reports.render import Block, BulletList, FigureBlock, Heading, Paragraph, Table
from reports.statistics import N_RESAMPLES, Summary, paired_comparison, summarize
from testbed.records import CellResult

#: The metrics compared (whole-run ones first, then per drift).
MAIN_METRICS = (
    "mean_e3",
    "final_e3",
    "success_rate",
    "moves_to_1mm",
    "learner_cpu",
    "t_rec_trials",
    "recovery_regret",
    "peak_excess",
    "tracking_excess",
)

#: Fields of a cell's definition that must agree for the pairing to mean anything.
PAIRING_FIELDS = ("trials", "babbling_samples", "babbling_move", "camera", "suite_seed")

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
    p_value: float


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
    """What makes paired cells incomparable, one line per field (with an example cell)."""
    found: dict[str, tuple[str, object, object]] = {}

    def note(field: str, cell: CellResult, value_a, value_b) -> None:
        if value_a != value_b and field not in found:
            found[field] = (cell.cell_id, value_a, value_b)

    for cell_a, cell_b in pairs:
        note("trials recorded", cell_a, len(cell_a.trials), len(cell_b.trials))
        for field in PAIRING_FIELDS:
            if field in cell_a.config and field in cell_b.config:
                note(field, cell_a, cell_a.config[field], cell_b.config[field])
        scenario_a, scenario_b = cell_a.config.get("scenario"), cell_b.config.get("scenario")
        if isinstance(scenario_a, dict) and isinstance(scenario_b, dict):
            note("scenario definition", cell_a, scenario_a, scenario_b)
        note("drifts", cell_a, cell_a.drifts, cell_b.drifts)
    return [
        f"{field}: A {value_a!r}, B {value_b!r} (e.g. cell {cell})"
        for field, (cell, value_a, value_b) in found.items()
    ]


def learner_changes(pairs: list[tuple[CellResult, CellResult]]) -> list[str]:
    """How each paired learner's definition changed from A to B (what the A/B is about)."""
    changes = {}
    for cell_a, cell_b in pairs:
        learner_a, learner_b = cell_a.config.get("learner"), cell_b.config.get("learner")
        if learner_a != learner_b and cell_a.learner not in changes:
            changes[cell_a.learner] = f"{cell_a.learner}: A {learner_a!r} -> B {learner_b!r}"
    return list(changes.values())


def _sentinel_differences(a, b, ca, cb) -> tuple[np.ndarray, float]:
    """Per-pair b - a with censored values as a stand-in larger than every difference of
    observed values, and that largest observed |difference| (to map results back)."""
    observed = np.concatenate([a[~ca], b[~cb]])
    top = float(np.max(np.abs(observed))) if observed.size else 0.0
    sentinel = 4.0 * top + 1.0
    differences = np.where(cb, sentinel, b) - np.where(ca, sentinel, a)
    both = ~ca & ~cb
    scale = float(np.max(np.abs(b[both] - a[both]))) if both.any() else 0.0
    return differences, scale


def _unsentinel(value: float, scale: float, censored: bool) -> float:
    if censored and abs(value) > scale:
        return math.copysign(math.inf, value)
    return float(value)


def difference_ci(a, b, ca=None, cb=None, *, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap 95 % CI of the median of b - a (paired); NaN for < 2 pairs."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ca = np.zeros(a.shape, bool) if ca is None else np.asarray(ca, bool)
    cb = np.zeros(b.shape, bool) if cb is None else np.asarray(cb, bool)
    if a.size < 2:
        return math.nan, math.nan
    differences, scale = _sentinel_differences(a, b, ca, cb)
    censored = bool(ca.any() or cb.any())
    if np.all(differences == differences[0]):
        value = _unsentinel(float(differences[0]), scale, censored)
        return value, value
    result = stats.bootstrap(
        (differences,),
        np.median,
        confidence_level=0.95,
        n_resamples=N_RESAMPLES,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    low, high = result.confidence_interval
    return _unsentinel(low, scale, censored), _unsentinel(high, scale, censored)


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
    for scenario, learner, drift, metric in sorted(
        groups, key=lambda g: (list(seeds).index(g[:2]), g[2] != "", g[2], order[g[3]])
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
        low, high = difference_ci(a, b, ca, cb)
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
                test.p_value,
            )
        )
    return rows


CSV_COLUMNS = (
    "scenario", "learner", "drift", "metric", "unit", "n_pairs",
    "a_median", "a_censored", "b_median", "b_censored",
    "median_difference", "ci95_low", "ci95_high", "wilcoxon_p",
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
                    number(r.ci_high), number(r.p_value),
                ]
            )  # fmt: skip


def _text(value: float) -> str:
    from reports.document import number

    return number(value)


def _difference_text(row: PairedDifference) -> str:
    text = _text(row.median_difference)
    if not math.isnan(row.ci_low):
        text += f" [{_text(row.ci_low)}, {_text(row.ci_high)}]"
    return text


def _p_text(row: PairedDifference) -> str:
    if math.isnan(row.p_value):
        return f"- (n={row.n_pairs})"
    return f"{row.p_value:.3g} (n={row.n_pairs})"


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


def comparison_blocks(
    a: Results,
    b: Results,
    pairs: list[tuple[CellResult, CellResult]],
    rows: list[PairedDifference],
    figures: list,
) -> tuple[str, list[Block]]:
    """(title, blocks) of the comparison report."""
    from reports.document import with_ci

    title = f"Comparison: {b.suite} (B) against {a.suite} (A)"
    only_a = sorted({c.cell_id for c in a.cells} - {c.cell_id for c, _ in pairs})
    only_b = sorted({c.cell_id for c in b.cells} - {c.cell_id for _, c in pairs})
    blocks: list[Block] = [
        Heading(1, title),
        Heading(2, "Runs", "runs"),
        _run_table(a, b),
        Paragraph(
            f"{len(pairs)} cells paired by scenario, learner and seed. Differences are B - A "
            "per seed; the table gives the median of A and of B over the paired seeds, the "
            "median difference with its percentile bootstrap 95 % CI, and the two-sided "
            "Wilcoxon signed-rank p on the pairs. Censored times (not recovered) count as "
            "+inf; 'n.r.' = not reached."
        ),
    ]
    changes = learner_changes(pairs)
    blocks += [Heading(2, "What changed", "changes")]
    blocks += [BulletList(tuple(changes))] if changes else [
        Paragraph("The paired learners have the same definitions in both runs.")
    ]  # fmt: skip
    if only_a or only_b:
        blocks.append(
            Paragraph(
                f"Not paired: {len(only_a)} cells only in A, {len(only_b)} only in B.",
                "warning",
            )
        )
        blocks.append(BulletList(tuple([f"A only: {c}" for c in only_a]
                                       + [f"B only: {c}" for c in only_b])))  # fmt: skip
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
        headers = ("learner", "drift", "metric", "pairs", "A median [95 % CI]",
                   "B median [95 % CI]", "B - A median [95 % CI]", "Wilcoxon p")  # fmt: skip
        blocks.append(Table(headers, tuple(table_rows)))
    blocks += [
        Heading(2, "Files", "files"),
        BulletList(
            (
                "comparison.csv: one row per scenario x learner x drift x metric: n_pairs, "
                "medians of A and B, median difference B - A with bootstrap 95 % CI, "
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
    axis.set_xlabel(f"{metric}: B - A ({unit}), median and 95 % CI over paired seeds")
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
    paired_a = [cell for cell, _ in pairs]
    paired_b = [cell for _, cell in pairs]
    observations_a = [o for cell in paired_a for o in tables.cell_observations(cell, criterion)]
    observations_b = [o for cell in paired_b for o in tables.cell_observations(cell, criterion)]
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
                "first onset (the report's ranking metric), with its bootstrap 95 % CI; "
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
