"""The report's content: sections of blocks built from the results, tables and figures."""

from __future__ import annotations

from reports import metrics, tables
from reports.figures import FigureFile, safe_name
from reports.formatting import interval_note, millimetres, number, p_value, with_ci
from reports.load import Results
from reports.overview import OVERVIEW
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
from reports.sections import extra_sections
from reports.statistics import Summary
from reports.summary import summary_section
from reports.tables import METRICS, Observation, SummaryRow


def cameras_used(results: Results) -> str:
    """The camera of every completed cell, as recorded in the cells themselves."""
    cameras: dict[str, int] = {}
    for cell in results.cells:
        camera = str(cell.config.get("camera", "?"))
        cameras[camera] = cameras.get(camera, 0) + 1
    if len(cameras) == 1:
        return f"{next(iter(cameras))} (all {len(results.cells)} cells)"
    return ", ".join(f"{camera} ({n} cells)" for camera, n in sorted(cameras.items()))


def _overrides(manifest: dict) -> str:
    overrides = manifest.get("overrides")
    if isinstance(overrides, dict) and overrides:
        return ", ".join(f"{key} = {value}" for key, value in sorted(overrides.items()))
    return "none recorded"


def _run_section(results: Results) -> list[Block]:
    manifest = results.manifest
    expected = len(results.expected) or len(results.cells)
    rows = [
        ("suite", results.suite),
        ("camera", cameras_used(results)),
        ("command-line overrides", _overrides(manifest)),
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
        blocks.append(
            Preformatted(
                str(manifest["suite_definition"]),
                "suite definition (YAML, as written; the camera row above is what ran)",
            )
        )
    return blocks


def _completeness_section(results: Results, notes: list[str]) -> list[Block]:
    stale = results.stale
    if not (results.missing or results.failures or results.unreadable or stale or notes):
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
    if stale:
        blocks += [
            Paragraph(
                f"{len(stale)} stored files are stale and not used (a re-run recomputes them):"
            ),
            BulletList(tuple(f"{name}: {why}" for name, why in stale.items())),
        ]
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
    observations: list[Observation],
    summaries: list[SummaryRow],
    scenario: str,
    drift_list: list[str],
) -> Table:
    ranking = tables.rank_learners(observations, summaries, scenario)
    span = "after the first onset" if drift_list else "over the whole run"
    headers = ["rank", "learner", "n", f"mean e3 {span} (mm)", "final e3 (mm)", "success (%)"]
    headers += [f"T_rec common (trials): {d}" for d in drift_list]
    headers += ["learner CPU (s)", "paired p vs best (mean e3)"]
    rows = []
    for row in ranking:

        def median(metric: str, drift: str = "", learner: str = row.learner) -> str:
            summary = tables.lookup(summaries, scenario, learner, metric, drift)
            if summary is None or summary.n == 0:
                return "-"
            shown = millimetres if METRICS[metric].unit == "mm" else number
            text = shown(summary.median)
            return text + (f" ({summary.n_censored} n.r.)" if summary.n_censored else "")

        rows.append(
            (
                "ref." if row.rank is None else str(row.rank),
                row.learner,
                str(row.key.n),
                with_ci(row.key, mm=True),
                median("final_e3"),
                median("success_rate"),
                *(median("t_rec_common", d) for d in drift_list),
                median("learner_cpu"),
                "-" if row.rank is None else p_value(row.versus_best),
            )
        )
    best = next((r.learner for r in ranking if r.rank == 1), "-")
    n_seeds = min((r.key.n for r in ranking), default=0)
    return Table(
        tuple(headers),
        tuple(rows),
        f"Ranked by the median over seeds of the mean e3 {span} (lower is better); best: "
        f"{best}. Final e3: median of the last {metrics.FINAL_TRIALS} trials. References "
        f"(the oracle) are shown, not ranked. {interval_note(n_seeds)}",
    )


RECOVERY_HEADERS = (
    "drift",
    "learner",
    "n",
    "common level L (mm)",
    "T_rec common (trials)",
    "relapse common (% windows / worst mm)",
    "post-drift e3 (mm)",
    "own baseline b (mm)",
    "T_rec own (trials)",
    "T_rec own (samples)",
    "T_rec own (CPU s)",
    "relapse own (% windows / worst mm)",
    "peak excess (mm)",
    "regret (mm trials)",
    "ramp / tracking excess (mm)",
    "detection delay (trials)",
    "p vs first (T_rec common)",
)


def _relapse(share: Summary | None, peak: Summary | None) -> str:
    if share is None or share.n == 0:
        return "-"
    return f"{number(share.median)} / {millimetres(peak.median) if peak else '-'}"


def _recovery_table(
    observations: list[Observation],
    summaries: list[SummaryRow],
    scenario: str,
    drifts: list[dict],
) -> Table | None:
    rows = []
    for name in tables.drift_names(drifts):
        ranks = tables.rank_recovery(observations, summaries, scenario, name)
        order = [rank.learner for rank in ranks]
        first = order[0] if order else None
        others = [o.learner for o in observations if o.scenario == scenario]
        for learner in [*order, *(who for who in dict.fromkeys(others) if who not in order)]:

            def get(metric: str, learner: str = learner, name: str = name) -> Summary | None:
                return tables.lookup(summaries, scenario, learner, metric, name)

            tracking = get("tracking_excess") or get("ramp_mean_excess")
            own = get("t_rec_trials")
            if own is None and tracking is None:
                continue
            comparison = None
            if first and learner != first and get("t_rec_common") is not None:
                comparison = tables.compare(
                    observations, scenario, learner, first, "t_rec_common", name
                )
            rows.append(
                (
                    name,
                    learner,
                    str((own or tracking).n),
                    with_ci(get("common_level"), mm=True),
                    with_ci(get("t_rec_common")),
                    _relapse(get("relapse_share_common"), get("relapse_peak_common")),
                    with_ci(get("post_drift_e3"), mm=True),
                    with_ci(get("baseline_e3"), mm=True),
                    with_ci(own),
                    with_ci(get("t_rec_samples")),
                    with_ci(get("t_rec_cpu")),
                    _relapse(get("relapse_share"), get("relapse_peak")),
                    with_ci(get("peak_excess"), mm=True),
                    with_ci(get("recovery_regret"), mm=True),
                    with_ci(tracking, mm=True),
                    with_ci(get("detection_delay")),
                    "-" if get("t_rec_common") is None or learner == first else p_value(comparison),
                )
            )
    if not rows:
        return None
    return Table(
        RECOVERY_HEADERS,
        tuple(rows),
        "Per drift, learners in recovery order (T_rec below the common threshold "
        "L (1 + rho) + delta, L the common level; ties broken by post-drift e3); the oracle "
        "is a reference. Median over seeds with its interval; "
        "n.r. = not reached (half or more of the seeds censored); k/n n.r. = censored seeds "
        "(their regret and peak run to the horizon). Relapse: after recovering, the share of "
        "later windows above the threshold and the worst window median above it. T_rec own "
        "uses each learner's own baseline, b (1 + rho) + delta: a learner that was poor "
        "before the drift recovers at once by it, so verdicts use the common threshold.",
        collapsed=True,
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
    blocks.append(_ranking_table(observations, summaries, scenario, recoverable))
    blocks += _figure(figures, f"aligned_{safe_name(scenario)}")
    blocks += _figure(figures, f"curves_{safe_name(scenario)}")
    table = _recovery_table(observations, summaries, scenario, drifts)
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
            f"delta = {criterion.delta_mm:g} mm. Statistics over seeds: median, IQR, and "
            "the distribution-free interval of the median from order statistics, whose "
            "coverage is exact: 95 % or more from 6 seeds on, the range over seeds below "
            "(coverage 1 - 2^(1-n): 50 % for 2 seeds, 75 % for 3, 94 % for 5). Paired exact "
            "Wilcoxon signed-rank tests on shared seeds, shown with the smallest p attainable "
            "with that many pairs (2^(1-n)). Errors below 0.001 mm (the oracle's numerical "
            "noise) are shown as < 0.001."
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
    blocks += summary_section(results, observations, summaries, figures, criterion)
    blocks += _run_section(results)
    blocks += _completeness_section(results, notes)
    if paper:
        blocks += _paper_section(results, criterion.window)
    for scenario in results.scenarios():
        blocks += _scenario_section(results, observations, summaries, figures, scenario)
    overall = [f for f in figures if not f.section and f.name != OVERVIEW]
    if overall:
        blocks.append(Heading(2, "All scenarios", "all-scenarios"))
        blocks += [FigureBlock(f) for f in overall]
    blocks += extra_sections(results, observations, figures)
    blocks += _definitions_section(criterion)
    blocks += [
        Heading(2, "Files", "files"),
        BulletList(
            (
                "summary.csv: one row per scenario x learner x drift x metric with n, "
                "censored seeds, median, quartiles, the interval of the median and its "
                "coverage (ci_low, ci_high, ci_coverage)",
                "report.md: this report in Markdown (figures linked from figures/)",
                "figures/: every figure as PNG and SVG",
            )
        ),
    ]
    return title, blocks
