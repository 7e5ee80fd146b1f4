"""Ranking the learners across scenarios: Friedman test, Nemenyi post-hoc, and the
critical-difference diagram (Demsar 2006, "Statistical comparisons of classifiers over
multiple data sets", JMLR 7).

A *case* is one scenario-drift: each drift of a scenario (scored by the recovery regret,
or for a random walk by the tracking excess), or a scenario without drifts (scored by its
mean e3). A learner's score in a case is its median over seeds; lower is better. Within a
case the learners are ranked 1 (best) .. k, ties sharing their average rank. The Friedman
test asks whether the mean ranks differ at all; the Nemenyi critical difference

    CD = q_alpha(k) sqrt(k (k + 1) / (6 N)),
    q_alpha(k) = studentized_range(1 - alpha; k, df = inf) / sqrt(2),

is the smallest difference of mean ranks that is significant at level alpha over N cases.
The diagram joins learners whose mean ranks differ by less than CD. Only learners scored
in every case are ranked (the oracle, a reference, never is), and only with at least 3
learners and 3 cases; otherwise there is no ranking section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure
from scipy import stats

from reports.load import Results
from reports.render import Block, FigureBlock, Heading, Paragraph, Table
from reports.tables import METRICS, Observation, is_reference

MIN_LEARNERS = 3
MIN_CASES = 3
ALPHA = 0.05


@dataclass(frozen=True)
class Case:
    """One scenario-drift and the metric that scores it."""

    scenario: str
    drift: str  # "" for a scenario without drifts
    metric: str

    @property
    def label(self) -> str:
        return f"{self.scenario}: {self.drift}" if self.drift else self.scenario


@dataclass(frozen=True)
class Ranking:
    """Scores, ranks and tests of the learners over the cases.

    Attributes:
        learners: the ranked learners (columns).
        cases: the cases (rows).
        scores: cases x learners, median over seeds (lower is better).
        ranks: cases x learners, 1 = best, ties averaged.
        mean_ranks: per learner.
        friedman_statistic, friedman_p: scipy's Friedman chi-square test (NaN when every
            case ties all learners).
        critical_difference: the Nemenyi CD at ``alpha``.
        alpha: significance level.
        excluded: learners left out because some case has no score for them.
    """

    learners: tuple[str, ...]
    cases: tuple[Case, ...]
    scores: np.ndarray
    ranks: np.ndarray
    mean_ranks: np.ndarray
    friedman_statistic: float
    friedman_p: float
    critical_difference: float
    alpha: float
    excluded: tuple[str, ...]


def nemenyi_critical_difference(k: int, n: int, alpha: float = ALPHA) -> float:
    """CD of the Nemenyi test for ``k`` learners over ``n`` cases."""
    q = stats.studentized_range.ppf(1.0 - alpha, k, np.inf) / math.sqrt(2.0)
    return float(q * math.sqrt(k * (k + 1) / (6.0 * n)))


def cases_of(results: Results, observations: list[Observation]) -> list[Case]:
    """The scenario-drift cases, in suite order."""
    drift_metrics = ("recovery_regret", "tracking_excess")
    cases = []
    for scenario in results.scenarios():
        drifts = dict.fromkeys(
            (o.drift, o.metric)
            for o in observations
            if o.scenario == scenario and o.drift and o.metric in drift_metrics
        )
        if drifts:
            cases += [Case(scenario, drift, metric) for drift, metric in drifts]
        else:
            cases.append(Case(scenario, "", "mean_e3"))
    return cases


def score_matrix(
    observations: list[Observation], cases: list[Case], learners: list[str]
) -> np.ndarray:
    """cases x learners: the median over seeds of each case's metric (NaN when absent)."""
    values: dict[tuple, list[float]] = {}
    for o in observations:
        values.setdefault((o.scenario, o.drift, o.metric, o.learner), []).append(o.value)
    scores = np.full((len(cases), len(learners)), math.nan)
    for row, case in enumerate(cases):
        for column, learner in enumerate(learners):
            seeds = values.get((case.scenario, case.drift, case.metric, learner))
            if seeds:
                scores[row, column] = float(np.median(seeds))
    return scores


def rank_learners(
    results: Results, observations: list[Observation], alpha: float = ALPHA
) -> Ranking | None:
    """The Friedman-Nemenyi ranking, or None with fewer than 3 learners or 3 cases."""
    candidates = [who for who in results.learners() if not is_reference(who)]
    cases = cases_of(results, observations)
    scores = score_matrix(observations, cases, candidates)
    complete = ~np.isnan(scores).any(axis=0)
    learners = [who for who, ok in zip(candidates, complete, strict=True) if ok]
    excluded = tuple(who for who, ok in zip(candidates, complete, strict=True) if not ok)
    if len(learners) < MIN_LEARNERS or len(cases) < MIN_CASES:
        return None
    return rank_scores(scores[:, complete], learners, cases, alpha, excluded)


def rank_scores(
    scores: np.ndarray,
    learners: list[str],
    cases: list[Case],
    alpha: float = ALPHA,
    excluded: tuple[str, ...] = (),
) -> Ranking:
    """Ranks, Friedman test and Nemenyi CD of a complete cases x learners score matrix."""
    scores = np.asarray(scores, dtype=float)
    ranks = np.vstack([stats.rankdata(row) for row in scores])
    if np.all(ranks == ranks[:, :1]):
        statistic = p = math.nan  # every case ties every learner: nothing to test
    else:
        statistic, p = stats.friedmanchisquare(*scores.T)
    return Ranking(
        tuple(learners),
        tuple(cases),
        scores,
        ranks,
        ranks.mean(axis=0),
        float(statistic),
        float(p),
        nemenyi_critical_difference(len(learners), len(cases), alpha),
        alpha,
        excluded,
    )


def cliques(mean_ranks: np.ndarray, cd: float) -> list[tuple[int, int]]:
    """Maximal runs (first, last) of learners, in rank order, whose mean ranks span < CD;
    a learner alone is not a clique. Indices refer to the sorted order."""
    ordered = np.sort(mean_ranks)
    spans = []
    for first in range(len(ordered)):
        last = first
        while last + 1 < len(ordered) and ordered[last + 1] - ordered[first] < cd:
            last += 1
        if last > first and not any(a <= first and last <= b for a, b in spans):
            spans.append((first, last))
    return spans


def draw_critical_difference(ranking: Ranking) -> Figure:
    """Demsar's diagram: the mean-rank axis (1 = best, left), each learner's mean rank,
    the CD bar, and thick lines joining learners not significantly different."""
    k = len(ranking.learners)
    order = np.argsort(ranking.mean_ranks, kind="stable")
    ranks = ranking.mean_ranks[order]
    names = [ranking.learners[i] for i in order]
    half = (k + 1) // 2
    figure = Figure(figsize=(7.0, 1.6 + 0.3 * half), layout="constrained")
    axis = figure.subplots()
    axis.set_xlim(0.5, k + 0.5)
    top = 0.0
    bottom = -(half + 1.2)
    axis.set_ylim(bottom, 1.6)
    axis.set_axis_off()
    axis.hlines(top, 1, k, color="black", linewidth=1)
    for tick in range(1, k + 1):
        axis.vlines(tick, top, top + 0.15, color="black", linewidth=1)
        axis.text(tick, top + 0.25, str(tick), ha="center", va="bottom", fontsize=9)
    for position, (rank, name) in enumerate(zip(ranks, names, strict=True)):
        left = position < half
        row = -(position if left else k - 1 - position) - 0.7
        end = 0.6 if left else k + 0.4
        axis.plot([rank, rank, end], [top, row, row], color="0.2", linewidth=0.9)
        axis.text(
            end + (-0.05 if left else 0.05), row, f"{name} ({rank:.2f})",
            ha="right" if left else "left", va="center", fontsize=9,
        )  # fmt: skip
    cd = ranking.critical_difference
    axis.plot([1, 1 + cd], [1.2, 1.2], color="black", linewidth=2)
    axis.text(1 + cd / 2, 1.3, f"CD = {cd:.2f}", ha="center", va="bottom", fontsize=9)
    for line, (first, last) in enumerate(cliques(ranking.mean_ranks, cd)):
        y = -0.25 - 0.18 * line
        axis.plot([ranks[first] - 0.03, ranks[last] + 0.03], [y, y], color="black", linewidth=3)
    p = ranking.friedman_p
    axis.set_title(
        f"Mean rank over {len(ranking.cases)} scenario-drift cases (Friedman p = "
        f"{'-' if math.isnan(p) else f'{p:.3g}'}; Nemenyi alpha = {ranking.alpha:g})",
        fontsize=9,
    )
    return figure


def ranking_section(
    results: Results, observations: list[Observation], figures_directory
) -> list[Block]:
    """The report's "Ranking across scenarios" section ([] when there is no ranking).

    ``figures_directory``: where the diagram is written (PNG and SVG); None: no diagram.
    """
    from reports.figures import FigureFile, save_figure

    ranking = rank_learners(results, observations)
    if ranking is None:
        return []
    order = np.argsort(ranking.mean_ranks, kind="stable")
    blocks: list[Block] = [
        Heading(2, "Ranking across scenarios", "ranking"),
        Paragraph(
            f"{len(ranking.learners)} learners ranked in each of {len(ranking.cases)} "
            "scenario-drift cases by their median over seeds (a drift by its recovery "
            "regret, a random walk by its tracking excess, a scenario without drifts by its "
            "mean e3; 1 = lowest); Friedman test over the cases and Nemenyi critical "
            f"difference at alpha = {ranking.alpha:g} (Demsar 2006). Friedman chi-square = "
            f"{ranking.friedman_statistic:.3g}, p = {ranking.friedman_p:.3g}; CD = "
            f"{ranking.critical_difference:.3g} ranks: learners whose mean ranks differ by "
            "less are not significantly different."
        ),
    ]
    if ranking.excluded:
        blocks.append(
            Paragraph(
                f"Not ranked (no score in some case): {', '.join(ranking.excluded)}.",
                "warning",
            )
        )
    if figures_directory is not None:
        png, svg = save_figure(
            draw_critical_difference(ranking), figures_directory, "critical_difference"
        )
        blocks.append(
            FigureBlock(
                FigureFile(
                    "critical_difference",
                    "Critical-difference diagram",
                    "Mean rank of each learner over the scenario-drift cases (lower is "
                    "better); thick bars join learners not significantly different "
                    "(Nemenyi).",
                    png,
                    svg,
                    "",
                )
            )
        )
    headers = ("case", "metric", *(ranking.learners[i] for i in order))
    rows = [
        (
            case.label,
            f"{case.metric} ({METRICS[case.metric].unit})",
            *(f"{ranking.scores[r, i]:.3g} (rank {ranking.ranks[r, i]:g})" for i in order),
        )
        for r, case in enumerate(ranking.cases)
    ]
    rows.append(("mean rank", "", *(f"{ranking.mean_ranks[i]:.2f}" for i in order)))
    blocks.append(Table(headers, tuple(rows), "Median over seeds per case, and its rank"))
    return blocks
