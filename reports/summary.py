"""The report's first section: who recovers fastest from each drift, and how sure that is.

First a figure of the median e3 per scenario with the recovery thresholds (``reports.overview``),
then the warnings a reader needs before believing any of it (too few seeds, failed or
missing cells, learners that mostly never recovered), and per scenario one sentence per
drift naming the winner and the margin, and a learner x drift matrix of the recovery time
below the common threshold ``L (1 + rho) + delta`` (``reports.metrics``: the same threshold
for every learner of a seed, built from the common level L).
"""

from __future__ import annotations

import math

from reports import tables
from reports.figures import FigureFile
from reports.formatting import interval_note, millimetres, number, p_value, with_ci
from reports.load import Results
from reports.metrics import RecoveryCriterion
from reports.overview import OVERVIEW
from reports.render import Block, BulletList, FigureBlock, Heading, Notice, Paragraph, Table
from reports.statistics import ALPHA, CONFIDENCE, median_interval_order, smallest_wilcoxon_p
from reports.tables import Observation, SummaryRow

#: Censored-majority warnings listed before the rest are summarised as a count.
MAX_LISTED = 10


def scenario_drifts(results: Results, scenario: str) -> list[tuple[str, dict]]:
    """(name, drift) of a scenario's drifts that start inside the run, by onset."""
    first = results.cells_of(scenario, results.learners(scenario)[0])[0]
    drifts = sorted(first.drifts, key=lambda d: int(d["onset"]))
    n_trials = len(first.trials)
    return [
        (name, drift)
        for name, drift in zip(tables.drift_names(drifts), drifts, strict=True)
        if int(drift["onset"]) < n_trials
    ]


def _seed_counts(results: Results) -> list[int]:
    return [
        len(results.cells_of(scenario, learner))
        for scenario in results.scenarios()
        for learner in results.learners(scenario)
    ]


def warnings(results: Results, summaries: list[SummaryRow]) -> list[str]:
    """What a reader must know before trusting the verdicts below."""
    notes = []
    fewest = min(_seed_counts(results), default=0)
    if fewest and median_interval_order(fewest)[1] < CONFIDENCE:
        notes.append(
            f"Too few seeds for confident verdicts ({fewest} per learner at the fewest). "
            + interval_note(fewest)
        )
    elif fewest and smallest_wilcoxon_p(fewest) >= ALPHA:
        notes.append(
            f"{fewest} seeds per learner: no paired test can reach p < {ALPHA:g} "
            f"(smallest attainable p {smallest_wilcoxon_p(fewest):.2g})."
        )
    if results.failures:
        notes.append(f"{len(results.failures)} cells failed (see 'Missing, failed and skipped').")
    if results.missing:
        notes.append(f"{len(results.missing)} cells have not run: this is a partial run.")
    if results.stale:
        notes.append(
            f"{len(results.stale)} stored files are stale (another definition, foreign or "
            "superseded): not used (see 'Missing, failed and skipped')."
        )
    censored = [
        f"{row.learner} on {row.scenario} / {row.drift} ({row.summary.n_censored}/"
        f"{row.summary.n} seeds)"
        for row in summaries
        if row.metric == "t_rec_common"
        and not tables.is_reference(row.learner)
        and row.summary.n
        and 2 * row.summary.n_censored >= row.summary.n
    ]
    if censored:
        listed = "; ".join(censored[:MAX_LISTED])
        more = f"; and {len(censored) - MAX_LISTED} more" if len(censored) > MAX_LISTED else ""
        notes.append(
            "Not back below the common threshold by half or more of the seeds (median n.r.): "
            f"{listed}{more}."
        )
    return notes


def perturbation_kinds(results: Results, scenario: str) -> set[str]:
    """The perturbation kinds (``actuator_gain``, ``link_wear``, ...) a scenario's cells
    record in their definition; empty when they record none."""
    kinds = set()
    for cell in results.cells:
        definition = cell.config.get("scenario")
        if cell.scenario != scenario or not isinstance(definition, dict):
            continue
        for entry in definition.get("perturbations") or ():
            perturbation = entry.get("perturbation") if isinstance(entry, dict) else None
            if isinstance(perturbation, dict) and perturbation.get("kind"):
                kinds.add(str(perturbation["kind"]))
    return kinds


#: Said under the recovery matrix of a scenario with an actuator gain perturbation.
GAIN_NOTE = (
    "Feedback hides an actuator gain change from e3 (the later moves correct a short first "
    "move); e1, the first move's error, shows it."
)


def _matrix(
    summaries: list[SummaryRow],
    scenario: str,
    learners: list[str],
    drifts: list[tuple],
    gain: bool,
) -> Table:
    headers = [
        "learner",
        *(name for name, _ in drifts),
        "mean e3 after first onset (mm)",
        "mean e1 after first onset (mm)",
    ]
    rows = []
    for learner in learners:
        cells = []
        for name, drift in drifts:
            if drift.get("kind") == "random_walk":
                tracking = tables.lookup(summaries, scenario, learner, "tracking_excess", name)
                cells.append("tracking excess " + with_ci(tracking, mm=True) + " mm")
            else:
                t_rec = tables.lookup(summaries, scenario, learner, "t_rec_common", name)
                cells.append(with_ci(t_rec))
        mean_e3 = tables.lookup(summaries, scenario, learner, "mean_e3")
        mean_e1 = tables.lookup(summaries, scenario, learner, "mean_e1")
        rows.append((learner, *cells, with_ci(mean_e3, mm=True), with_ci(mean_e1, mm=True)))
    caption = (
        "T_rec below the common threshold, trials after the drift's end (n.r. = median not "
        "reached)."
    )
    return Table(tuple(headers), tuple(rows), caption + (" " + GAIN_NOTE if gain else ""))


def _margin(trials: float) -> str:
    """How much later the runner-up recovers, in words."""
    if math.isinf(trials):
        return "its median never recovers"
    if trials == 0:
        return "the same median T_rec (ranked by mean e3 after the drift)"
    return f"{number(trials)} trial{'' if trials == 1 else 's'} later"


def threshold_text(level_mm: float | None, criterion: RecoveryCriterion) -> str:
    """The threshold that decides recovery, with the common level L it is built from:
    "common threshold 1.01 mm (L (1 + rho) + delta, L = 0.406 mm)". ``level_mm`` is the
    median L over seeds; the threshold is affine and increasing in L, so the threshold of
    the median L is the median threshold."""
    if level_mm is None or not math.isfinite(level_mm):
        return "common threshold L (1 + rho) + delta"
    threshold_mm = 1000.0 * criterion.threshold(level_mm / 1000.0)
    return (
        f"common threshold {millimetres(threshold_mm)} mm (L (1 + rho) + delta, common level "
        f"L = {millimetres(level_mm)} mm)"
    )


def drift_sentence(
    observations: list[Observation],
    summaries: list[SummaryRow],
    scenario: str,
    drift: str,
    criterion: RecoveryCriterion | None = None,
) -> str:
    """The winner of one drift and the margin to the runner-up, in one sentence."""
    criterion = criterion or RecoveryCriterion()
    ranks = tables.rank_recovery(observations, summaries, scenario, drift)
    if not ranks:
        return f"{drift}: no recovery could be measured."
    level = tables.lookup(summaries, scenario, ranks[0].learner, "common_level", drift)
    level_text = threshold_text(level.median if level else None, criterion)
    best = ranks[0]
    if len(ranks) == 1:
        return f"{drift}: {best.learner} alone, T_rec {with_ci(best.t_rec)} trials ({level_text})."
    second = ranks[1]
    t_test, e3_test = second.versus_best
    if math.isfinite(best.t_rec.median):
        margin_text = _margin(second.t_rec.median - best.t_rec.median)
        return (
            f"{drift}: {best.learner} recovers first below the {level_text}, T_rec "
            f"{with_ci(best.t_rec)} trials; next {second.learner}, {with_ci(second.t_rec)}: "
            f"{margin_text}; paired p {p_value(t_test)}."
        )
    return (
        f"{drift}: no learner's median gets back below the {level_text} before the horizon; "
        f"lowest post-drift e3 {best.learner} {with_ci(best.post_drift, mm=True)} mm, next "
        f"{second.learner} {with_ci(second.post_drift, mm=True)} mm; paired p "
        f"{p_value(e3_test)}."
    )


def _stationary_sentence(observations, summaries, scenario: str) -> str:
    ranking = [r for r in tables.rank_learners(observations, summaries, scenario) if r.rank]
    if not ranking:
        return f"{scenario}: nothing to rank."
    best = ranking[0]
    text = f"{scenario} (no drift): lowest mean e3 {best.learner} {with_ci(best.key, mm=True)} mm"
    if len(ranking) > 1:
        second = ranking[1]
        text += (
            f"; next {second.learner} {with_ci(second.key, mm=True)} mm; paired p "
            f"{p_value(second.versus_best)}"
        )
    return text + "."


def summary_section(
    results: Results,
    observations: list[Observation],
    summaries: list[SummaryRow],
    figures: list[FigureFile] = (),
    criterion: RecoveryCriterion | None = None,
) -> list[Block]:
    """Heading, the overview figure (when drawn), warnings, and per scenario one sentence a
    drift and the recovery matrix."""
    criterion = criterion or RecoveryCriterion()
    learners_all = results.learners()
    blocks: list[Block] = [
        Heading(2, "Summary", "summary"),
        Paragraph(
            f"{len(results.scenarios())} scenarios x {len(learners_all)} learners "
            f"({', '.join(learners_all)}); {len(results.cells)} cells."
        ),
    ]
    blocks += [FigureBlock(f) for f in figures if f.name == OVERVIEW]
    notes = warnings(results, summaries)
    if notes:
        blocks.append(Notice("Warnings:", tuple(notes)))
    blocks.append(
        Paragraph(
            "Recovery verdicts use T_rec below the common threshold L (1 + rho) + delta "
            f"(rho = {criterion.rho:g}, delta = {criterion.delta_mm:g} mm): the first "
            f"{criterion.window}-trial window after the drift whose median e3 is at most it. "
            "L, the common level, is the best adapting learner's pre-drift e3 (or 1 mm when "
            "lower), the same for every learner of a seed; ties are broken by the mean e3 "
            "after the drift. Tables give the median over seeds and its interval; references "
            "(the oracle) are not scored."
        )
    )
    for scenario in results.scenarios():
        learners = [who for who in results.learners(scenario) if not tables.is_reference(who)]
        drifts = scenario_drifts(results, scenario)
        blocks.append(Heading(3, scenario))
        if not drifts:
            blocks.append(Paragraph(_stationary_sentence(observations, summaries, scenario)))
            continue
        sentences = [
            drift_sentence(observations, summaries, scenario, name, criterion)
            for name, drift in drifts
            if drift.get("kind") != "random_walk"
        ]
        blocks.append(BulletList(tuple(sentences)))
        gain = "actuator_gain" in perturbation_kinds(results, scenario)
        blocks.append(_matrix(summaries, scenario, learners, drifts, gain))
    return blocks
