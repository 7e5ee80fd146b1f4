"""The report's first figure: who recovers, at a glance, above the Summary's verdicts.

One panel per scenario: per learner the median e3 over seeds against the trial, the interval
of that median shaded, the drifts marked, and after each drift the common threshold that
decides recovery, L (1 + rho) + delta, with a marker where each learner's median T_rec puts
its recovery. The figure's text alternative (``overview_alt_text``) says the same in words:
per scenario and drift the threshold and which learners reach it, how soon.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from reports import metrics
from reports.figures import (
    E3_RESOLUTION_MM,
    SMOOTHING,
    AlignedDrift,
    FigureFile,
    _has_positive,
    _is_noise,
    _line_kwargs,
    _log_scale_or_note,
    _noise_note,
    _shade_drifts,
    _stack,
    aligned_panels,
    save_figure,
)
from reports.formatting import millimetres, number
from reports.load import Results
from reports.statistics import CONFIDENCE, median_interval_order
from reports.tables import MM, SummaryRow, drift_names, is_reference

#: File stem of the figure; the Summary shows it, the "All scenarios" section does not.
OVERVIEW = "overview"
#: Width of the figure (inches): 1056 CSS pixels as SVG (72 pt an inch, 96 px an inch),
#: inside the report's 1150 px column, so it reads at 1400 px without scrolling sideways.
WIDTH_IN = 11.0
#: Height of one row of panels (inches).
ROW_HEIGHT_IN = 2.9
#: Panels in a row.
MAX_COLUMNS = 3


@dataclass(frozen=True)
class OverviewPanel:
    """One scenario: e3 per trial (metres) of each learner's seeds, its drifts (by onset),
    the trials in a run, and per recoverable drift its threshold and median T_rec."""

    scenario: str
    curves: dict[str, list[np.ndarray]]
    drifts: list[dict]
    n_trials: int
    recoveries: list[AlignedDrift]


def median_interval_band(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(median, low, high) per column of seeds x trials: the median over the seeds with a
    value and the distribution-free interval of that median, the order statistics the
    tables use (``median_interval_order``: the range over seeds below 6 seeds). NaN where
    no seed has a value; low and high NaN where fewer than 2 have one."""
    matrix = np.asarray(matrix, dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN trials stay NaN
        median = np.nanmedian(matrix, axis=0)
    ordered = np.sort(matrix, axis=0)  # NaN sorts last
    counts = np.isfinite(matrix).sum(axis=0)
    low = np.full(matrix.shape[1], math.nan)
    high = np.full(matrix.shape[1], math.nan)
    for n in np.unique(counts[counts >= 2]):
        columns = counts == n
        k = median_interval_order(int(n))[0]
        low[columns] = ordered[k - 1, columns]
        high[columns] = ordered[n - k, columns]
    return median, low, high


def _seed_counts(panels: list[OverviewPanel]) -> dict[str, list[int]]:
    counts: dict[str, list[int]] = {}
    for panel in panels:
        for learner, series in panel.curves.items():
            counts.setdefault(learner, []).append(len(series))
    return counts


def _legend_label(learner: str, counts: list[int]) -> str:
    low, high = min(counts), max(counts)
    seeds = f"n={low}" if low == high else f"n={low}-{high}"
    return f"{learner} ({seeds}{', reference' if is_reference(learner) else ''})"


def draw_overview(panels: list[OverviewPanel]) -> Figure:
    """The figure: one log-scale e3 panel per scenario, ``MAX_COLUMNS`` to a row, one
    legend for all (learners with their seeds, the threshold, the recovery marker)."""
    columns = min(len(panels), MAX_COLUMNS)
    rows = math.ceil(len(panels) / columns)
    figure = Figure(figsize=(WIDTH_IN, ROW_HEIGHT_IN * rows + 0.8), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False)
    for axis in axes.flat[len(panels) :]:
        axis.set_visible(False)
    counts = _seed_counts(panels)
    handles: dict[str, object] = {}
    for index, (axis, panel) in enumerate(zip(axes.flat, panels, strict=False)):
        noise, drawn = [], False
        for learner, series in panel.curves.items():
            smoothed = [metrics.rolling_centered_median(s * MM, SMOOTHING) for s in series]
            if _is_noise(smoothed):
                noise.append(learner)
                continue
            median, low, high = median_interval_band(_stack(smoothed))
            if not np.isfinite(median).any():
                continue  # no trial with a move: nothing to draw or to list
            drawn = drawn or _has_positive(median)
            trials = np.arange(median.size)
            kwargs = _line_kwargs(learner, median.size)
            (line,) = axis.plot(trials, median, lw=1.4, **kwargs)
            handles.setdefault(_legend_label(learner, counts[learner]), line)
            if len(series) > 1 and not is_reference(learner):
                axis.fill_between(trials, low, high, color=kwargs["color"], alpha=0.18, lw=0)
        # A drift after the last trial is left out: its label would lie off the axes.
        _shade_drifts(axis, [d for d in panel.drifts if int(d["onset"]) < panel.n_trials])
        threshold_drawn = False
        for drift in panel.recoveries:
            if not math.isfinite(drift.threshold_mm):
                continue
            threshold_drawn = True
            axis.hlines(drift.threshold_mm, drift.tau, drift.horizon - 1, color="0.1", lw=1.2,
                        ls=(0, (3, 2)), zorder=4)  # fmt: skip
            axis.annotate(
                f"threshold {millimetres(drift.threshold_mm)} mm",
                (drift.horizon - 1, drift.threshold_mm),
                xytext=(-2, 2),
                textcoords="offset points",
                ha="right",
                va="bottom",
                fontsize=7.5,
                color="0.1",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85},
                zorder=6,
            )
            for learner, t_rec in drift.t_rec.items():
                if is_reference(learner) or not math.isfinite(t_rec):
                    continue
                axis.plot(drift.tau + t_rec, drift.threshold_mm, marker="v", ms=8, ls="none",
                          color=_line_kwargs(learner, 1)["color"], mec="black", mew=0.8,
                          zorder=5)  # fmt: skip
        _noise_note(axis, noise)
        _log_scale_or_note(axis, drawn or threshold_drawn, noise)
        axis.set_xlim(0, max(1, panel.n_trials - 1))
        axis.set_title(panel.scenario, fontsize=9.5)
        axis.set_xlabel("trial", fontsize=8.5)
        if index % columns == 0:
            axis.set_ylabel("e3, grasp error (mm)", fontsize=8.5)
        axis.tick_params(labelsize=8)
        axis.grid(True, which="major", alpha=0.3)
    if any(drift.recoveries for drift in panels):
        handles["common threshold L (1 + rho) + delta"] = Line2D(
            [], [], color="0.1", lw=1.2, ls=(0, (3, 2))
        )
        handles["median T_rec: recovered"] = Line2D(
            [], [], marker="v", ms=8, ls="none", color="0.6", mec="black", mew=0.8
        )
    if handles:
        figure.legend(list(handles.values()), list(handles), loc="outside lower center",
                      ncols=min(len(handles), 6), fontsize=8, frameon=False)  # fmt: skip
    figure.suptitle(
        "Median e3 per trial: who gets back below the common threshold after each drift",
        fontsize=10,
    )
    return figure


def _recovery_words(drift: AlignedDrift, learners: list[str]) -> str:
    """Who reaches a drift's threshold, fastest first, and who does not, in words."""
    measured = [who for who in learners if who in drift.t_rec and not is_reference(who)]
    reached = sorted((w for w in measured if math.isfinite(drift.t_rec[w])),
                     key=lambda w: drift.t_rec[w])  # fmt: skip
    parts = [f"{who} {number(drift.t_rec[who])}" for who in reached]
    text = f"median T_rec (trials after the drift's end) {', '.join(parts)}" if parts else ""
    missed = [who for who in measured if who not in reached]
    if missed:
        whose = (
            f"the median of {missed[0]} does"
            if len(missed) == 1
            else f"the medians of {', '.join(missed[:-1])} and {missed[-1]} do"
        )
        text += (", while " if text else "") + f"{whose} not get back below it"
    return text or "no recovery measured"


def overview_alt_text(panels: list[OverviewPanel]) -> str:
    """The figure in words: per scenario its drifts, each drift's threshold, and who
    recovers to it (median T_rec, trials after the drift's end) and who does not."""
    sentences = [
        f"Line chart, one panel per scenario ({len(panels)}): median e3 over seeds per trial "
        "for each learner, log scale, with the interval over seeds shaded."
    ]
    for panel in panels:
        learners = list(panel.curves)
        by_name = {drift.name: drift for drift in panel.recoveries}
        noise = [
            who
            for who, series in panel.curves.items()
            if _is_noise([metrics.rolling_centered_median(s * MM, SMOOTHING) for s in series])
        ]
        inside = [
            (drift, name)
            for drift, name in zip(panel.drifts, drift_names(panel.drifts), strict=True)
            if int(drift["onset"]) < panel.n_trials
        ]
        parts = [] if inside else ["no drift"]
        for drift, name in inside:
            recovery = by_name.get(name)
            if recovery is None:
                parts.append(f"{name} from trial {drift['onset']} (tracked, no threshold)")
            elif not math.isfinite(recovery.threshold_mm):
                parts.append(f"{name} at trial {drift['onset']}: no common threshold")
            else:
                parts.append(
                    f"{name} at trial {drift['onset']}, common threshold "
                    f"{millimetres(recovery.threshold_mm)} mm: "
                    + _recovery_words(recovery, learners)
                )
        if noise:
            parts.append(f"{', '.join(noise)} below {E3_RESOLUTION_MM:g} mm throughout, not drawn")
        sentences.append(f"{panel.scenario}: " + "; ".join(parts) + ".")
    return " ".join(sentences)


def _band_words(panels: list[OverviewPanel]) -> str:
    """What the shaded band is for the fewest seeds drawn."""
    fewest = min((len(s) for p in panels for w, s in p.curves.items() if len(s) > 1
                  and not is_reference(w)), default=0)  # fmt: skip
    if fewest < 2:
        return "no band: one seed"
    coverage = median_interval_order(fewest)[1]
    if coverage < CONFIDENCE:
        return (
            f"the range over seeds (with {fewest} seeds it covers the median with "
            f"probability {100 * coverage:.0f} %)"
        )
    return f"the distribution-free {100 * CONFIDENCE:.0f} % interval of the median"


def overview_panels(
    results: Results, summaries: list[SummaryRow], criterion: metrics.RecoveryCriterion
) -> list[OverviewPanel]:
    """One panel per scenario, in suite order, from the records and the summaries."""
    panels = []
    for scenario in results.scenarios():
        learners = results.learners(scenario)
        cells = {learner: results.cells_of(scenario, learner) for learner in learners}
        curves = {who: [metrics.e3_curve(c) for c in cs] for who, cs in cells.items()}
        n_trials = max(c.size for cs in curves.values() for c in cs)
        drifts = sorted(cells[learners[0]][0].drifts, key=lambda d: int(d["onset"]))
        recoveries = aligned_panels(summaries, scenario, learners, drifts, n_trials, criterion)
        panels.append(OverviewPanel(scenario, curves, drifts, n_trials, recoveries))
    return panels


def build_overview(
    results: Results,
    summaries: list[SummaryRow],
    directory: Path,
    criterion: metrics.RecoveryCriterion,
) -> FigureFile:
    """Draw the overview of every scenario and write it as ``overview.png`` and ``.svg``."""
    panels = overview_panels(results, summaries, criterion)
    png, svg = save_figure(draw_overview(panels), directory, OVERVIEW)
    caption = (
        f"Median over seeds of e3 per trial (each seed smoothed by a running median over "
        f"{SMOOTHING} trials; log scale); shaded: {_band_words(panels)}. Drifts dashed "
        "(steps) or shaded (ramps). The dashed line after a drift is the threshold that "
        f"decides recovery, L (1 + rho) + delta (rho = {criterion.rho:g}, delta = "
        f"{criterion.delta_mm:g} mm; L the common level, median over seeds); a triangle "
        "marks a learner's median T_rec, the start of the first "
        f"{criterion.window}-trial window whose median e3 is at or below it (none: not "
        "reached; references get none)."
    )
    return FigureFile(
        OVERVIEW,
        "Who recovers: median e3 against trials, per scenario",
        caption,
        png,
        svg,
        "",
        overview_alt_text(panels),
    )
