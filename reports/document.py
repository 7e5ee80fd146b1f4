"""The report's content: sections of blocks built from the results, tables and figures."""

from __future__ import annotations

import math

from reports import metrics, tables
from reports.figures import FigureFile, safe_name
from reports.load import Results
from reports.paper import paper_claims
from reports.render import (
    Block,
    BulletList,
    FigureBlock,
    Heading,
    Paragraph,
    Preformatted,
    Table,
)
from reports.statistics import PairedComparison, Summary
from reports.tables import METRICS, Observation, SummaryRow


def number(value: float, digits: int = 3) -> str:
    """A value for a table: 3 significant digits, "n.r." (not reached) for +inf."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if math.isinf(value):
        return "n.r." if value > 0 else "-inf"
    if abs(value) >= 10**digits:
        return f"{value:.0f}"
    return f"{value:.{digits}g}"


def with_ci(summary: Summary | None, digits: int = 3) -> str:
    """ "median [CI low, CI high]" (CI omitted when undefined), and censored seeds."""
    if summary is None or summary.n == 0:
        return "-"
    text = number(summary.median, digits)
    if not math.isnan(summary.ci_low):
        text += f" [{number(summary.ci_low, digits)}, {number(summary.ci_high, digits)}]"
    if summary.n_censored:
        text += f" ({summary.n_censored}/{summary.n} cens.)"
    return text


def p_value(comparison: PairedComparison | None) -> str:
    if comparison is None:
        return "(best)"
    if math.isnan(comparison.p_value):
        return f"- (n={comparison.n_pairs})"
    return f"{comparison.p_value:.3g} (n={comparison.n_pairs})"


def _run_section(results: Results) -> list[Block]:
    manifest = results.manifest
    expected = len(results.expected) or len(results.cells)
    rows = [
        ("suite", results.suite),
        ("suite hash", str(manifest.get("suite_hash", "-"))),
        ("git revision", str(manifest.get("git_revision") or "-")),
        ("host", str(manifest.get("host", "-"))),
        ("started", str(manifest.get("started", "-"))),
        ("finished", str(manifest.get("finished") or "not finished")),
        (
            "cells",
            f"{len(results.cells)} completed of {expected} expected; "
            f"{len(results.failures)} failed; {len(results.missing)} missing",
        ),
    ]
    versions = manifest.get("versions") or {}
    if versions:
        rows.append(("versions", ", ".join(f"{k} {v}" for k, v in sorted(versions.items()))))
    blocks: list[Block] = [
        Heading(2, "Run", "run"),
        Table(("run", ""), tuple(rows)),
    ]
    if manifest.get("suite_definition"):
        blocks.append(Preformatted(str(manifest["suite_definition"]), "suite definition (YAML)"))
    return blocks


def _completeness_section(results: Results, notes: list[str]) -> list[Block]:
    if not (results.missing or results.failures or results.unreadable or notes):
        return []
    blocks: list[Block] = [Heading(2, "Missing, failed and skipped", "missing")]
    if results.missing or results.failures or results.unreadable:
        blocks.append(
            Paragraph(
                "This is a partial run: the statistics below use only the completed cells, "
                "and the number of seeds is shown beside every figure and table.",
                "warning",
            )
        )
    if results.missing:
        blocks += [
            Paragraph(f"{len(results.missing)} cells not (yet) run:"),
            BulletList(tuple(results.missing)),
        ]
    for failure in results.failures:
        blocks.append(
            Preformatted(
                str(failure.get("traceback", "")),
                f"failed: {failure.get('cell_id', '?')}",
            )
        )
    if results.unreadable:
        blocks.append(
            BulletList(tuple(f"unreadable {n}: {why}" for n, why in results.unreadable.items()))
        )
    if notes:
        blocks += [Paragraph("Notes:"), BulletList(tuple(notes))]
    return blocks


def _drift_table(drifts: list[dict]) -> Table:
    rows = []
    for drift, name, horizon in zip(
        drifts, tables.drift_names(drifts), metrics.horizons(drifts, 10**9), strict=True
    ):
        rows.append(
            (
                name,
                str(drift.get("kind", "-")),
                str(drift.get("onset")),
                str(drift.get("end")),
                "end of run" if horizon == 10**9 else str(horizon),
            )
        )
    return Table(("drift", "kind", "onset (trial)", "end (trial)", "horizon"), tuple(rows))


def _ranking_table(
    results: Results,
    observations: list[Observation],
    summaries: list[SummaryRow],
    scenario: str,
    drift_list: list[str],
) -> Table:
    ranking = tables.rank_learners(observations, summaries, scenario)
    headers = ["rank", "learner", "n", "mean e3 (mm) [95 % CI]", "final e3 (mm)", "success (%)"]
    headers += [f"T_rec (trials): {d}" for d in drift_list]
    headers += ["learner CPU (s)", "Wilcoxon p vs best (mean e3)"]
    rows = []
    for row in ranking:

        def median(metric: str, drift: str = "", learner: str = row.learner) -> str:
            summary = tables.lookup(summaries, scenario, learner, metric, drift)
            if summary is None or summary.n == 0:
                return "-"
            text = number(summary.median)
            return text + (f" ({summary.n_censored} cens.)" if summary.n_censored else "")

        rows.append(
            (
                "ref." if row.rank is None else str(row.rank),
                row.learner,
                str(row.key.n),
                with_ci(row.key),
                median("final_e3"),
                median("success_rate"),
                *(median("t_rec_trials", d) for d in drift_list),
                median("learner_cpu"),
                "-" if row.rank is None else p_value(row.versus_best),
            )
        )
    best = next((r.learner for r in ranking if r.rank == 1), "-")
    return Table(
        tuple(headers),
        tuple(rows),
        f"Ranking by median mean e3 after the first onset (lower is better); best: {best}; "
        "references (oracle) are shown, not ranked.",
    )


def _recovery_table(
    observations: list[Observation],
    summaries: list[SummaryRow],
    scenario: str,
    learners: list[str],
    drifts: list[dict],
    best: str | None,
) -> Table | None:
    headers = (
        "drift",
        "learner",
        "n",
        "baseline b (mm)",
        "T_rec (trials) [95 % CI]",
        "T_rec (samples)",
        "T_rec (CPU s)",
        "peak excess (mm)",
        "regret (mm trials)",
        "ramp / tracking excess (mm)",
        "detection delay (trials)",
        f"p vs {best} (T_rec)",
    )
    rows = []
    for name in tables.drift_names(drifts):
        for learner in learners:

            def get(metric: str, learner: str = learner, name: str = name) -> Summary | None:
                return tables.lookup(summaries, scenario, learner, metric, name)

            tracking = get("tracking_excess") or get("ramp_mean_excess")
            trials = get("t_rec_trials")
            if trials is None and tracking is None:
                continue
            comparison = None
            if best and learner != best and trials is not None:
                comparison = tables.compare(
                    observations, scenario, learner, best, "t_rec_trials", name
                )
            rows.append(
                (
                    name,
                    learner,
                    str((trials or tracking).n),
                    with_ci(get("baseline_e3")),
                    with_ci(trials),
                    with_ci(get("t_rec_samples")),
                    with_ci(get("t_rec_cpu")),
                    with_ci(get("peak_excess")),
                    with_ci(get("recovery_regret")),
                    with_ci(tracking),
                    with_ci(get("detection_delay")),
                    "-" if trials is None else p_value(comparison),
                )
            )
    if not rows:
        return None
    return Table(
        headers,
        tuple(rows),
        "Median over seeds [bootstrap 95 % CI]; n.r. = not reached (half or more of the seeds "
        "censored); cens. = seeds that did not recover (their regret and peak run to the "
        "horizon). Paired Wilcoxon p against the scenario's best-ranked learner.",
    )


def _chop_table(summaries: list[SummaryRow], scenario: str, learners: list[str]) -> Table | None:
    rows = []
    for learner in learners:
        chops = tables.lookup(summaries, scenario, learner, "n_chops")
        false = tables.lookup(summaries, scenario, learner, "false_chops_per_1000")
        if chops is None:
            continue
        rows.append((learner, str(chops.n), with_ci(chops), with_ci(false)))
    if not rows:
        return None
    return Table(
        ("learner", "n", "chops per run", "false chops per 1000 stationary trials"),
        tuple(rows),
        "Learners that chop (restart subtrees on detected change).",
    )


def _figure(figures: list[FigureFile], name: str) -> list[Block]:
    return [FigureBlock(f) for f in figures if f.name == name]


def _scenario_section(
    results: Results,
    observations: list[Observation],
    summaries: list[SummaryRow],
    figures: list[FigureFile],
    scenario: str,
) -> list[Block]:
    learners = results.learners(scenario)
    first = results.cells_of(scenario, learners[0])[0]
    drifts = sorted(first.drifts, key=lambda d: int(d["onset"]))
    seeds = {learner: len(results.cells_of(scenario, learner)) for learner in learners}
    blocks: list[Block] = [
        Heading(2, f"Scenario: {scenario}", f"scenario-{safe_name(scenario)}"),
        Paragraph(
            f"{len(first.trials)} trials per cell; seeds per learner: "
            + ", ".join(f"{who} {n}" for who, n in seeds.items())
            + "."
        ),
    ]
    if drifts:
        blocks.append(_drift_table(drifts))
    else:
        blocks.append(Paragraph("No drift: a stationary plant."))
    recoverable = [
        n
        for n, d in zip(tables.drift_names(drifts), drifts, strict=True)
        if d.get("kind") != "random_walk"
    ]
    blocks.append(_ranking_table(results, observations, summaries, scenario, recoverable))
    blocks += _figure(figures, f"curves_{safe_name(scenario)}")
    ranking = tables.rank_learners(observations, summaries, scenario)
    best = next((r.learner for r in ranking if r.rank == 1), None)
    table = _recovery_table(observations, summaries, scenario, learners, drifts, best)
    if table is not None:
        blocks += [Heading(3, "Recovery"), table]
    chops = _chop_table(summaries, scenario, learners)
    if chops is not None:
        blocks.append(chops)
    blocks += _figure(figures, f"camera_{safe_name(scenario)}")
    blocks += [Heading(3, "Cost")]
    blocks += _figure(figures, f"cpu_{safe_name(scenario)}")
    blocks += _figure(figures, f"nodes_memory_{safe_name(scenario)}")
    return blocks


def _paper_section(results: Results, window: int) -> list[Block]:
    scenario, stop, claims = paper_claims(results, window)
    disagreements = [c.topic for c in claims if c.verdict == "disagrees"]
    summary = f"Measured on scenario {scenario!r}, trials 0-{stop - 1}. " + (
        f"The measurement disagrees with the seed on: {', '.join(disagreements)}."
        if disagreements
        else "No measured claim disagrees with the seed."
    )
    return [
        Heading(2, "The seed paper's claims beside this run", "paper"),
        Paragraph(summary, "warning" if disagreements else ""),
        Table(
            ("claim", "seed paper", "measured", "verdict", "criterion"),
            tuple((c.topic, c.seed, c.measured, c.verdict, c.criterion) for c in claims),
        ),
    ]


def _definitions_section(criterion: metrics.RecoveryCriterion) -> list[Block]:
    rows = tuple(
        (m.name, m.unit, m.description + (" (censored counts as +inf)" if m.time_to_event else ""))
        for m in METRICS.values()
    )
    return [
        Heading(2, "Definitions", "definitions"),
        Paragraph(
            f"Recovery criterion: W = {criterion.window} trials, rho = {criterion.rho:g}, "
            f"delta = {criterion.delta * 1000:g} mm. Statistics over seeds: median, IQR, "
            "percentile bootstrap 95 % CI of the median (scipy.stats.bootstrap, 2000 "
            "resamples), paired Wilcoxon signed-rank tests on shared seeds."
        ),
        Table(("metric (summary.csv)", "unit", "definition"), rows),
        Preformatted(metrics.__doc__ or "", "exact definitions (reports/metrics.py)"),
    ]


def build_document(
    results: Results,
    observations: list[Observation],
    summaries: list[SummaryRow],
    figures: list[FigureFile],
    notes: list[str],
    *,
    paper: bool,
    criterion: metrics.RecoveryCriterion,
) -> tuple[str, list[Block]]:
    """(title, blocks) of the whole report."""
    title = f"Adaptation report: {results.suite}"
    blocks: list[Block] = [Heading(1, title)]
    blocks += _run_section(results)
    blocks += _completeness_section(results, notes)
    if paper:
        blocks += _paper_section(results, criterion.window)
    for scenario in results.scenarios():
        blocks += _scenario_section(results, observations, summaries, figures, scenario)
    overall = [f for f in figures if not f.section]
    if overall:
        blocks.append(Heading(2, "All scenarios", "all-scenarios"))
        blocks += [FigureBlock(f) for f in overall]
    blocks += _definitions_section(criterion)
    blocks += [
        Heading(2, "Files", "files"),
        BulletList(
            (
                "summary.csv: one row per scenario x learner x drift x metric with n, "
                "censored seeds, median, quartiles and bootstrap 95 % CI",
                "report.md: this report in Markdown (figures linked from figures/)",
                "figures/: every figure as PNG and SVG",
            )
        ),
    ]
    return title, blocks
