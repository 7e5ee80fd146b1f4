"""The report's figures, drawn from the loaded records and the computed tables.

Every ``draw_*`` function returns a matplotlib Figure (nothing global, no pyplot state
kept); ``build_figures`` draws them all and writes each as PNG and SVG. Every legend entry
carries the number of seeds it summarises ("nested (n=5)").
"""

from __future__ import annotations

import math
import warnings
import zlib
from dataclasses import dataclass
from pathlib import Path

import matplotlib.image
import numpy as np

# Figures are built on matplotlib.figure.Figure directly, not pyplot: no global figure
# state, no backend switch forced on whoever imports this module, and headless by nature.
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from reports import metrics
from reports.load import Results
from reports.tables import (
    MM,
    Observation,
    SummaryRow,
    drift_names,
    is_reference,
    lookup,
)

#: Width of the centred running median drawn on learning curves, trials (display only).
SMOOTHING = 11
#: e3 below this (mm) is numerical noise (the oracle's): not drawn on log axes, where it
#: would squash every learner into the top decade; a note says so instead.
E3_RESOLUTION_MM = 1e-3
PNG_DPI = 110
#: Most drifts drawn in one drift-aligned figure (the rest are in the tables).
MAX_ALIGNED_DRIFTS = 6
#: Up to this many seeds, each seed is also drawn as a thin line.
THIN_LINE_SEEDS = 5


@dataclass(frozen=True)
class Style:
    """How one learner is drawn: colour, line style and marker."""

    color: str
    linestyle: object
    marker: str


#: Okabe and Ito's colour-blind-safe palette (2008), black and grey aside.
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442")
LINESTYLES = ("-", "--", "-.", ":", (0, (5, 1.5)), (0, (3, 1, 1, 1, 1, 1)))
MARKERS = ("o", "s", "D", "^", "v", "P", "X", "*")
#: Fixed styles of the shipped learner labels, so a label looks the same in every figure
#: of every suite; other labels get a style derived from a hash of the label itself.
KNOWN_STYLES = {
    "nested": Style("#0072B2", "-", "o"),
    "mlp": Style("#E69F00", "--", "s"),
    "kohonen": Style("#009E73", "-.", "D"),
    "nested-ff": Style("#CC79A7", (0, (5, 1.5)), "^"),
    "river-hatr": Style("#56B4E9", (0, (3, 1, 1, 1, 1, 1)), "v"),
    "nested-frozen": Style("#7F7F7F", ":", "X"),
    "oracle": Style("#000000", "--", ""),
}


@dataclass(frozen=True)
class FigureFile:
    """A written figure: ``name`` (file stem), where it is, and what it shows.

    ``alt`` is the figure's text alternative (what it shows, in words, for a reader who
    cannot see it); without one, the title stands in.
    """

    name: str
    title: str
    caption: str
    png: Path
    svg: Path
    section: str  # scenario name, or "" for figures over all scenarios
    alt: str = ""

    @property
    def alt_text(self) -> str:
        """``alt``, or the title when there is none."""
        return self.alt or self.title


def safe_name(text: str) -> str:
    """File-name-safe version of a scenario name."""
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in text)


def learner_style(learner: str) -> Style:
    """The style of a learner label: fixed for the shipped labels; references black and
    dashed; frozen baselines grey and dotted; any other label a (colour, line style,
    marker) chosen by a hash of the label, so it never depends on the other learners."""
    if learner in KNOWN_STYLES:
        return KNOWN_STYLES[learner]
    code = zlib.crc32(learner.encode("utf-8"))
    marker = MARKERS[code % len(MARKERS)]
    if is_reference(learner):
        return Style("#000000", "--", "")
    if "frozen" in learner.lower():
        return Style("#7F7F7F", ":", marker)
    code //= len(MARKERS)
    color = PALETTE[code % len(PALETTE)]
    return Style(color, LINESTYLES[(code // len(PALETTE)) % len(LINESTYLES)], marker)


def learner_colors(learners: list[str]) -> dict[str, str]:
    """{label: colour} from ``learner_style``."""
    return {learner: learner_style(learner).color for learner in learners}


def _line_kwargs(learner: str, n_points: int) -> dict:
    style = learner_style(learner)
    return {
        "color": style.color,
        "ls": style.linestyle,
        "marker": style.marker or None,
        "markevery": max(1, n_points // 10),
        "ms": 4,
    }


def _is_noise(series_mm: list[np.ndarray]) -> bool:
    """True when every finite value is below E3_RESOLUTION_MM (the oracle's e3)."""
    finite = [s[np.isfinite(s)] for s in series_mm]
    values = np.concatenate(finite) if finite else np.empty(0)
    return values.size > 0 and bool(np.all(values < E3_RESOLUTION_MM))


def _noise_note(axis, learners: list[str]) -> None:
    if learners:
        axis.text(
            0.01,
            0.01,
            f"{', '.join(learners)}: e3 < {E3_RESOLUTION_MM:g} mm on every trial (not drawn)",
            transform=axis.transAxes,
            fontsize=7,
            color="0.25",
            va="bottom",
        )


#: Said on an e3 panel that has nothing to draw (no trial of any learner has a finite e3).
NO_FINITE_E3 = "no finite e3 to draw: every trial failed (see the failed trials in the tables)"


def _has_positive(values) -> bool:
    """Whether ``values`` hold a finite value > 0 (something a log axis can show)."""
    array = np.asarray(values, dtype=float)
    return bool(np.any(np.isfinite(array) & (array > 0)))


def _log_scale_or_note(axis, drawn: bool, noise: list[str] = ()) -> None:
    """A log y axis when something positive was drawn; otherwise the axis stays linear
    (matplotlib cannot draw a log axis without positive data) and, unless the learners
    left out are below the e3 resolution (``_noise_note`` says so), says why it is empty."""
    if drawn:
        axis.set_yscale("log")
    elif not noise:
        axis.text(0.5, 0.5, NO_FINITE_E3, transform=axis.transAxes, ha="center", va="center",
                  fontsize=8, color="0.25", wrap=True)  # fmt: skip


def _stack(series: list[np.ndarray]) -> np.ndarray:
    """Seeds x trials, NaN-padded to the longest run."""
    length = max((s.size for s in series), default=0)
    matrix = np.full((len(series), length), math.nan)
    for row, values in enumerate(series):
        matrix[row, : values.size] = values
    return matrix


def _band(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(median, q1, q3) over seeds per trial, NaN where no seed has a value."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN trials stay NaN
        return tuple(np.nanpercentile(matrix, q, axis=0) for q in (50, 25, 75))


def _label(learner: str, n: int) -> str:
    suffix = ", reference" if is_reference(learner) else ""
    return f"{learner} (n={n}{suffix})"


def _shade_drifts(axis, drifts: list[dict]) -> None:
    """Steps and switches as dashed lines, ramps and random walks as shaded spans."""
    for drift, name in zip(drifts, drift_names(drifts), strict=True):
        onset, end = int(drift["onset"]), metrics.drift_end(drift)
        if end > onset:
            hatch = "//" if drift.get("kind") == "random_walk" else None
            axis.axvspan(onset, end, color="0.5", alpha=0.15, hatch=hatch, lw=0)
        else:
            axis.axvline(onset, color="0.35", ls="--", lw=1)
        axis.annotate(
            name,
            xy=(onset, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(2, -2),
            textcoords="offset points",
            va="top",
            fontsize=7,
            color="0.3",
            rotation=90,
        )


def _legend(axis, **kwargs) -> None:
    """A legend of the axis's labelled lines, or none when nothing labelled was drawn (every
    learner's curve empty or noise): matplotlib would warn that it found no artists."""
    if axis.get_legend_handles_labels()[0]:
        axis.legend(**kwargs)


def draw_learning_curves(
    scenario: str, curves: dict[str, list[np.ndarray]], drifts: list[dict]
) -> Figure:
    """e3 (mm) per trial: per learner the median over seeds (of a running median over
    SMOOTHING trials per seed) with the IQR band; references as a dashed line, or a note
    when their e3 is numerical noise."""
    figure = Figure(figsize=(10, 4.2), layout="constrained")
    axis = figure.subplots()
    noise, drawn = [], False
    for learner, series in curves.items():
        smoothed = [metrics.rolling_centered_median(s * MM, SMOOTHING) for s in series]
        if _is_noise(smoothed):
            noise.append(learner)
            continue
        median, q1, q3 = _band(_stack(smoothed))
        drawn = drawn or _has_positive(median)
        trials = np.arange(median.size)
        kwargs = _line_kwargs(learner, median.size)
        axis.plot(trials, median, lw=1.4, label=_label(learner, len(series)), **kwargs)
        if len(series) > 1 and not is_reference(learner):
            axis.fill_between(trials, q1, q3, color=kwargs["color"], alpha=0.15, lw=0)
    _shade_drifts(axis, drifts)
    _noise_note(axis, noise)
    _log_scale_or_note(axis, drawn or bool(noise))  # the 1 mm line keeps a log axis valid
    axis.set_xlabel("trial")
    axis.set_ylabel("e3: grasp error after 3 moves (mm)")
    axis.set_title(f"{scenario}: learning curves")
    axis.axhline(1.0, color="0.6", lw=0.8, ls=":")
    _legend(axis, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axis.grid(True, which="major", alpha=0.3)
    return figure


@dataclass(frozen=True)
class AlignedDrift:
    """What a drift-aligned panel needs: the drift, its horizon, the common threshold (mm,
    median over seeds) and each learner's median T_rec (common), trials after tau."""

    name: str
    onset: int
    tau: int
    horizon: int
    threshold_mm: float
    t_rec: dict[str, float]


def draw_aligned(
    scenario: str, curves: dict[str, list[np.ndarray]], panels: list[AlignedDrift], window: int
) -> Figure:
    """e3 (mm) against trials since each drift's onset, from -W to the horizon: median
    over seeds of a running median per seed, individual seeds as thin lines when few;
    the common threshold dashed, each learner's median T_rec (common) as a tick."""
    columns = min(len(panels), 3)
    rows = math.ceil(len(panels) / columns)
    figure = Figure(figsize=(max(6.5, 4.6 * columns), 3.4 * rows + 0.6), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False)
    for axis in axes.flat[len(panels) :]:
        axis.set_visible(False)
    for axis, panel in zip(axes.flat, panels, strict=False):
        start = max(0, panel.onset - window)
        noise, drawn = [], False
        for learner, series in curves.items():
            smoothed = [
                metrics.rolling_centered_median(s[start : panel.horizon] * MM, 5) for s in series
            ]
            if _is_noise(smoothed):
                noise.append(learner)
                continue
            median = _band(_stack(smoothed))[0]
            drawn = drawn or _has_positive(median)
            since = np.arange(median.size) + start - panel.onset
            kwargs = _line_kwargs(learner, median.size)
            if len(series) <= THIN_LINE_SEEDS and not is_reference(learner):
                for seed_curve in smoothed:
                    axis.plot(
                        since[: seed_curve.size],
                        seed_curve,
                        color=kwargs["color"],
                        ls=kwargs["ls"],
                        lw=0.5,
                        alpha=0.35,
                    )
            axis.plot(since, median, lw=1.5, label=_label(learner, len(series)), **kwargs)
            t_rec = panel.t_rec.get(learner, math.nan)
            if math.isfinite(t_rec):
                axis.axvline(
                    panel.tau - panel.onset + t_rec,
                    color=kwargs["color"],
                    ls=kwargs["ls"],
                    lw=1.0,
                    alpha=0.9,
                )
        if math.isfinite(panel.threshold_mm):
            axis.axhline(panel.threshold_mm, color="0.2", lw=1.0, ls=(0, (2, 2)))
            axis.annotate(
                "common threshold",
                (1.0, panel.threshold_mm),
                xycoords=("axes fraction", "data"),
                xytext=(-2, 2),
                textcoords="offset points",
                ha="right",
                va="bottom",
                fontsize=7,
            )
        axis.axvline(0, color="0.35", lw=1)
        if panel.tau > panel.onset:
            axis.axvspan(0, panel.tau - panel.onset, color="0.5", alpha=0.15, lw=0)
        _noise_note(axis, noise)
        _log_scale_or_note(axis, drawn or _has_positive(panel.threshold_mm), noise)
        axis.set_xlim(start - panel.onset, panel.horizon - panel.onset)
        axis.set_xlabel("trials since onset")
        axis.set_ylabel("e3 (mm)")
        axis.set_title(panel.name, fontsize=9)
        axis.grid(True, which="major", alpha=0.3)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    if handles:
        figure.legend(
            handles, labels, loc="outside lower center", ncols=min(4, len(labels)), fontsize=8
        )
    figure.suptitle(f"{scenario}: e3 around each drift", fontsize=10)
    return figure


def _censored_arrow(axis, x: float, bound: float, color: str) -> None:
    """A censored median: an arrow up from its censoring bound, labelled, not a number."""
    axis.annotate(
        "",
        xy=(x, bound * 1.18 + 1.5),
        xytext=(x, bound),
        arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.5},
    )
    axis.annotate(
        "n.r.",
        (x, bound * 1.18 + 1.5),
        xytext=(0, 2),
        textcoords="offset points",
        fontsize=7,
        ha="center",
        va="bottom",
    )


def draw_recovery(
    scenarios: list[str],
    observations: list[Observation],
    summaries: list[SummaryRow],
    drifts_of: dict[str, list[str]],
    learners_of: dict[str, list[str]],
) -> Figure:
    """T_rec (common threshold, trials) per learner and drift: seeds as dots (censored: hollow
    triangles at their censoring bound), the median as a diamond with its interval; a
    censored median as an arrow up from its bound."""
    n = len(scenarios)
    columns = min(n, 2)
    rows = math.ceil(n / columns)
    figure = Figure(figsize=(6.4 * columns, 4.0 * rows), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False)
    for axis in axes.flat[n:]:
        axis.set_visible(False)
    for axis, scenario in zip(axes.flat, scenarios, strict=False):
        drifts = drifts_of[scenario]
        learners = [who for who in learners_of[scenario] if not is_reference(who)]
        values = [o for o in observations if o.scenario == scenario and o.metric == "t_rec_common"]
        top = max((o.value for o in values), default=1.0) * 1.3 + 3.0
        width = 0.8 / max(1, len(learners))
        for j, learner in enumerate(learners):
            style = learner_style(learner)
            for i, drift in enumerate(drifts):
                x = i - 0.4 + width * (j + 0.5)
                seeds = [o for o in values if o.learner == learner and o.drift == drift]
                jitter = np.linspace(-width * 0.25, width * 0.25, max(1, len(seeds)))
                for offset, o in zip(jitter, seeds, strict=False):
                    axis.plot(
                        x + offset,
                        o.value,
                        marker="^" if o.censored else "o",
                        ms=5 if o.censored else 3,
                        mfc="none" if o.censored else style.color,
                        mec=style.color,
                        ls="none",
                        alpha=0.7,
                    )
                summary = lookup(summaries, scenario, learner, "t_rec_common", drift)
                if summary is None or summary.n == 0:
                    continue
                label = _label(learner, summary.n) if i == 0 else None
                if not math.isfinite(summary.median):
                    bound = max(o.value for o in seeds if o.censored)
                    axis.plot(
                        x,
                        bound,
                        marker=style.marker or "D",
                        ms=7,
                        color=style.color,
                        mec="black",
                        ls="none",
                        label=label,
                    )
                    _censored_arrow(axis, x, bound, style.color)
                    continue
                low = summary.ci_low if math.isfinite(summary.ci_low) else summary.median
                high = summary.ci_high if math.isfinite(summary.ci_high) else summary.median
                axis.errorbar(
                    x,
                    summary.median,
                    yerr=[[max(0.0, summary.median - low)], [max(0.0, high - summary.median)]],
                    marker=style.marker or "D",
                    ms=7,
                    color=style.color,
                    mec="black",
                    capsize=3,
                    label=label,
                )
                if not math.isfinite(summary.ci_high):
                    _censored_arrow(axis, x, summary.median, style.color)
        axis.set_xticks(range(len(drifts)), drifts, fontsize=8)
        axis.set_ylim(-1, top * 1.12)
        axis.set_ylabel("T_rec below the common threshold (trials)")
        axis.set_title(scenario, fontsize=10)
        axis.grid(True, axis="y", alpha=0.3)
        if not axis.get_legend_handles_labels()[0]:
            axis.text(0.5, 0.5, "no recovery measured", transform=axis.transAxes, ha="center")
            continue
        axis.legend(
            fontsize=7,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.12),
            ncols=min(3, len(learners)),
            frameon=False,
        )
    figure.suptitle("Recovery time below the common threshold", fontsize=10)
    return figure


def draw_moves(scenarios: list[str], moves_of: dict[str, dict[str, list[np.ndarray]]]) -> Figure:
    """Per scenario, the share of trials (pooled over seeds) that reached 1 mm within k
    moves, k = 1..21: the distribution of moves to 1 mm; its end is the success rate."""
    n = len(scenarios)
    columns = min(n, 3)
    rows = math.ceil(n / columns)
    figure = Figure(figsize=(4.3 * columns, 3.4 * rows), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False)
    for axis in axes.flat[n:]:
        axis.set_visible(False)
    ks = np.arange(1, metrics.MAX_MOVES + 1)
    for axis, scenario in zip(axes.flat, scenarios, strict=False):
        for learner, series in moves_of[scenario].items():
            pooled = np.concatenate(series) if series else np.empty(0)
            if pooled.size == 0:
                continue
            share = [100.0 * np.mean(np.isfinite(pooled) & (pooled <= k)) for k in ks]
            axis.step(
                ks,
                share,
                where="post",
                label=_label(learner, len(series)),
                **_line_kwargs(learner, len(ks)),
            )
        axis.set_xlabel("moves (1 ballistic + feedback steps)")
        axis.set_ylabel("trials at 1 mm (%)")
        axis.set_xlim(1, metrics.MAX_MOVES)
        axis.xaxis.set_major_locator(MaxNLocator(integer=True))
        axis.set_ylim(0, 102)
        axis.set_title(scenario, fontsize=10)
        axis.grid(True, alpha=0.3)
        _legend(axis, fontsize=7, loc="lower right")
    figure.suptitle("Moves to 1 mm: cumulative share of trials, pooled over seeds", fontsize=10)
    return figure


def draw_cpu(
    scenario: str, cpu: dict[str, list[np.ndarray]], curves: dict[str, list[np.ndarray]]
) -> Figure:
    """Left: cumulative learner CPU seconds per trial. Right: e3 against cumulative CPU
    (the seed's Fig. 4 bottom row). Medians over seeds; IQR band on the left."""
    figure = Figure(figsize=(11.5, 3.8), layout="constrained")
    left, right = figure.subplots(1, 2)
    cpu_drawn = e3_drawn = False
    noise = []
    for learner, series in cpu.items():
        median, q1, q3 = _band(_stack(series))
        cpu_drawn = cpu_drawn or _has_positive(median)
        trials = np.arange(median.size)
        kwargs = _line_kwargs(learner, median.size)
        left.plot(trials, median, label=_label(learner, len(series)), **kwargs)
        if len(series) > 1:
            left.fill_between(trials, q1, q3, color=kwargs["color"], alpha=0.15, lw=0)
        smoothed = [metrics.rolling_centered_median(s * MM, SMOOTHING) for s in curves[learner]]
        if _is_noise(smoothed):
            noise.append(learner)
            continue
        e3_median = _band(_stack(smoothed))[0]
        length = min(e3_median.size, median.size)
        positive = median[:length] > 0
        e3_drawn = e3_drawn or _has_positive(e3_median[:length][positive])
        right.plot(
            median[:length][positive],
            e3_median[:length][positive],
            label=_label(learner, len(series)),
            **kwargs,
        )
    if cpu_drawn:
        left.set_yscale("log")
    left.set_xlabel("trial")
    left.set_ylabel("cumulative learner CPU (s)")
    if e3_drawn:
        right.set_xscale("log")
    _log_scale_or_note(right, e3_drawn, noise)
    right.set_xlabel("cumulative learner CPU (s)")
    right.set_ylabel("e3 (mm)")
    for axis in (left, right):
        axis.grid(True, which="major", alpha=0.3)
    _legend(left, fontsize=8, loc="lower right")
    figure.suptitle(f"{scenario}: learner CPU time", fontsize=10)
    return figure


def draw_nodes_memory(
    scenario: str,
    memory: dict[str, list[np.ndarray]],
    nodes: dict[str, list[np.ndarray]],
    drifts: list[dict],
) -> Figure:
    """Left: learner memory (KiB) per trial; right: nodes per trial (the seed's Fig. 5).
    Medians over seeds with IQR bands."""
    figure = Figure(figsize=(11.5, 3.8), layout="constrained")
    left, right = figure.subplots(1, 2)
    for axis, data, ylabel in ((left, memory, "memory (KiB)"), (right, nodes, "nodes")):
        for learner, series in data.items():
            median, q1, q3 = _band(_stack(series))
            trials = np.arange(median.size)
            kwargs = _line_kwargs(learner, median.size)
            axis.plot(trials, median, label=_label(learner, len(series)), **kwargs)
            if len(series) > 1:
                axis.fill_between(trials, q1, q3, color=kwargs["color"], alpha=0.15, lw=0)
        _shade_drifts(axis, drifts)
        axis.set_xlabel("trial")
        axis.set_ylabel(ylabel)
        finals = [np.nanmax(s) for series in data.values() for s in series if np.isfinite(s).any()]
        positive = [v for v in finals if v > 0]
        if positive and max(positive) > 20 * min(positive):
            # A Kohonen lattice's fixed 1024 neurons beside a tree of tens of nodes: only a
            # log axis shows both (zero counts, e.g. the oracle's, drop out of it).
            axis.set_yscale("log")
        axis.grid(True, alpha=0.3)
    _legend(right, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    figure.suptitle(f"{scenario}: learner memory and nodes", fontsize=10)
    return figure


def draw_snapshots(scenario: str, images: list[tuple[str, np.ndarray]], source: str) -> Figure:
    """Wrist-camera images of one cell side by side, titled with their labels."""
    n = len(images)
    columns = min(n, 4)
    rows = math.ceil(n / columns)
    figure = Figure(figsize=(2.6 * columns, 2.8 * rows), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False)
    for axis in axes.flat:
        axis.set_axis_off()
    for axis, (title, image) in zip(axes.flat, images, strict=False):
        axis.imshow(image, interpolation="nearest")
        axis.set_title(title, fontsize=8)
    figure.suptitle(f"{scenario}: wrist camera ({source})", fontsize=10)
    return figure


def save_figure(figure: Figure, directory: Path, name: str) -> tuple[Path, Path]:
    """Write ``name``.png and ``name``.svg into ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    png, svg = directory / f"{name}.png", directory / f"{name}.svg"
    figure.savefig(png, dpi=PNG_DPI)
    figure.savefig(svg)
    return png, svg


def _snapshot_images(results: Results, scenario: str) -> tuple[list, str, list[str]]:
    """Images of the first cell of a scenario that has snapshots (suite order)."""
    problems = []
    for cell in results.cells:
        if cell.scenario != scenario or not cell.snapshots:
            continue
        images = []
        for snapshot in sorted(cell.snapshots, key=lambda s: s.get("trial", 0)):
            path = results.directory / str(snapshot.get("file", ""))
            try:
                image = matplotlib.image.imread(path)
            except (OSError, ValueError, SyntaxError) as error:
                problems.append(f"{path.name}: {error}")
                continue
            label = snapshot.get("label", "")
            images.append((f"{label}\n(trial {snapshot.get('trial', '?')})", image))
        if images:
            return images, f"{cell.learner}, seed {cell.seed}", problems
    return [], "", problems


def aligned_panels(
    summaries: list[SummaryRow],
    scenario: str,
    learners: list[str],
    drifts: list[dict],
    n_trials: int,
    criterion: metrics.RecoveryCriterion,
) -> list[AlignedDrift]:
    """Per drift that can be recovered from (no random walk) and starts inside the run:
    its span, horizon, the common threshold L (1 + rho) + delta (mm, from the median L over
    seeds: the threshold is increasing and affine in L, so this is the median threshold) and
    each learner's median T_rec (common)."""
    panels = []
    for drift, name, horizon in zip(
        drifts, drift_names(drifts), metrics.horizons(drifts, n_trials), strict=True
    ):
        onset = int(drift["onset"])
        if drift.get("kind") == "random_walk" or onset >= n_trials:
            continue
        level = next(
            (
                s
                for who in learners
                if (s := lookup(summaries, scenario, who, "common_level", name))
            ),
            None,
        )
        t_rec = {}
        for who in learners:
            summary = lookup(summaries, scenario, who, "t_rec_common", name)
            if summary is not None:
                t_rec[who] = summary.median
        threshold = math.nan
        if level is not None and math.isfinite(level.median):
            threshold = MM * criterion.threshold(level.median / MM)
        panels.append(
            AlignedDrift(name, onset, metrics.drift_end(drift), horizon, threshold, t_rec)
        )
    return panels


def build_figures(
    results: Results,
    observations: list[Observation],
    summaries: list[SummaryRow],
    directory: Path,
    criterion: metrics.RecoveryCriterion | None = None,
) -> tuple[list[FigureFile], list[str]]:
    """Draw and write every figure; returns the figures and notes on what was skipped.
    ``criterion`` draws the common thresholds (the drift-aligned curves start W trials
    before each onset)."""
    criterion = criterion or metrics.RecoveryCriterion()
    window = criterion.window
    notes: list[str] = []
    files: list[FigureFile] = []
    scenarios = results.scenarios()

    def write(figure, name, title, caption, section):
        png, svg = save_figure(figure, directory, name)
        files.append(FigureFile(name, title, caption, png, svg, section))

    drifts_of, learners_of, moves_of = {}, {}, {}
    for scenario in scenarios:
        learners = results.learners(scenario)
        cells = {learner: results.cells_of(scenario, learner) for learner in learners}
        drifts = sorted(cells[learners[0]][0].drifts, key=lambda d: int(d["onset"]))
        curves = {who: [metrics.e3_curve(c) for c in cs] for who, cs in cells.items()}
        seeds = ", ".join(f"{who} n={len(cs)}" for who, cs in cells.items())
        name = safe_name(scenario)
        write(
            draw_learning_curves(scenario, curves, drifts),
            f"curves_{name}",
            f"{scenario}: e3 learning curves",
            f"e3 per trial, running median over {SMOOTHING} trials per seed, then median "
            f"and IQR over seeds; drifts dashed (steps) or shaded (ramps); the 1 mm goal "
            f"dotted; a learner whose e3 stays below {E3_RESOLUTION_MM:g} mm (the oracle) is "
            f"named, not drawn. Seeds: {seeds}.",
            scenario,
        )
        n_trials = max(c.size for cs in curves.values() for c in cs)
        panels = aligned_panels(summaries, scenario, learners, drifts, n_trials, criterion)
        if panels:
            shown = panels[:MAX_ALIGNED_DRIFTS]
            write(
                draw_aligned(scenario, curves, shown, window),
                f"aligned_{name}",
                f"{scenario}: e3 around each drift",
                f"e3 against trials since the onset, from {window} trials before it to the "
                "horizon (ramps shaded): median over seeds of a 5-trial running median per "
                f"seed, each seed a thin line when there are at most {THIN_LINE_SEEDS}; the "
                "dashed line is the common threshold L (1 + rho) + delta, vertical lines in a "
                "learner's colour its median T_rec to it (none: not reached)."
                + (
                    f" First {MAX_ALIGNED_DRIFTS} of {len(panels)} drifts shown."
                    if len(panels) > MAX_ALIGNED_DRIFTS
                    else ""
                )
                + f" Seeds: {seeds}.",
                scenario,
            )
        cpu = {who: [metrics.cumulative_cpu(c) for c in cs] for who, cs in cells.items()}
        write(
            draw_cpu(scenario, cpu, curves),
            f"cpu_{name}",
            f"{scenario}: cumulative learner CPU",
            f"Learner CPU seconds (predict + learn), median and IQR over seeds. Seeds: {seeds}.",
            scenario,
        )
        memory, nodes = {}, {}
        for learner, cs in cells.items():
            mem = [metrics.stat_series(c, "memory_bytes") / 1024.0 for c in cs]
            count = [metrics.stat_series(c, "n_nodes") for c in cs]
            if any(np.isfinite(m).any() for m in mem):
                memory[learner] = mem
            if any(np.isfinite(m).any() for m in count):
                nodes[learner] = count
        if memory or nodes:
            absent = [who for who in learners if who not in nodes]
            write(
                draw_nodes_memory(scenario, memory, nodes, drifts),
                f"nodes_memory_{name}",
                f"{scenario}: memory and nodes",
                "learner stats after each trial, median and IQR over seeds"
                + (f"; no node count reported by: {', '.join(absent)}" if absent else "")
                + f". Seeds: {seeds}.",
                scenario,
            )
        images, source, problems = _snapshot_images(results, scenario)
        notes.extend(f"{scenario}: unreadable snapshot {p}" for p in problems)
        if images:
            write(
                draw_snapshots(scenario, images, source),
                f"camera_{name}",
                f"{scenario}: wrist camera before and after drifts",
                f"Snapshots saved by the runner for {source}.",
                scenario,
            )
        elif drifts:
            notes.append(f"{scenario}: no wrist-camera snapshots in the results")
        moves_of[scenario] = {
            who: [metrics.moves_to_precision(c) for c in cs] for who, cs in cells.items()
        }
        n_trials = max(len(c.trials) for cs in cells.values() for c in cs)
        names = [
            n
            for n, d in zip(drift_names(drifts), drifts, strict=True)
            if d.get("kind") != "random_walk" and int(d["onset"]) < n_trials
        ]
        if names:
            drifts_of[scenario], learners_of[scenario] = names, learners
    with_drifts = [s for s in scenarios if s in drifts_of]
    if with_drifts:
        write(
            draw_recovery(with_drifts, observations, summaries, drifts_of, learners_of),
            "recovery",
            "Recovery time below the common threshold, per learner and drift",
            "T_rec below the common threshold L (1 + rho) + delta, in trials after each drift's "
            "end; small markers are seeds "
            "(hollow triangles: not recovered, drawn at their censoring bound), large markers "
            "the median with its interval (the range over seeds below 6 seeds); an arrow up "
            "from the bound marks a median or interval end that was not reached; n per "
            "learner in the legend.",
            "",
        )
    write(
        draw_moves(scenarios, moves_of),
        "moves_to_1mm",
        "Moves to 1 mm",
        "Share of trials reaching 1 mm within k moves, all trials pooled over seeds "
        "(n per learner in the legend); the value at 21 moves is the success rate.",
        "",
    )
    return files, notes
