"""The report's figures, drawn from the loaded records and the computed tables.

Every ``draw_*`` function returns a matplotlib Figure (nothing global, no pyplot state
kept); ``build_figures`` draws them all and writes each as PNG and SVG. Every legend entry
carries the number of seeds it summarises ("nested (n=5)").
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import matplotlib.colors
import matplotlib.image
import numpy as np
from matplotlib import colormaps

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
#: Lowest e3 drawn on log axes, mm: the oracle's near-zero errors would squash the rest.
E3_FLOOR_MM = 0.01
PNG_DPI = 110


@dataclass(frozen=True)
class FigureFile:
    """A written figure: ``name`` (file stem), where it is, and what it shows."""

    name: str
    title: str
    caption: str
    png: Path
    svg: Path
    section: str  # scenario name, or "" for figures over all scenarios


def safe_name(text: str) -> str:
    """File-name-safe version of a scenario name."""
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in text)


def learner_colors(learners: list[str]) -> dict[str, str]:
    """One stable colour per learner (tab10 order); references are black."""
    palette = colormaps["tab10"].colors
    colors, index = {}, 0
    for learner in learners:
        if is_reference(learner):
            colors[learner] = "black"
        else:
            colors[learner] = matplotlib.colors.to_hex(palette[index % len(palette)])
            index += 1
    return colors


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


def draw_learning_curves(
    scenario: str, curves: dict[str, list[np.ndarray]], drifts: list[dict], colors: dict
) -> Figure:
    """e3 (mm) per trial: per learner the median over seeds (of a running median over
    SMOOTHING trials per seed) with the IQR band; references as a dashed line."""
    figure = Figure(figsize=(10, 4.2), layout="constrained")
    axis = figure.subplots()
    for learner, series in curves.items():
        smoothed = [metrics.rolling_centered_median(s * MM, SMOOTHING) for s in series]
        median, q1, q3 = _band(_stack(smoothed))
        trials = np.arange(median.size)
        median = np.maximum(median, E3_FLOOR_MM)
        if is_reference(learner):
            axis.plot(
                trials, median, color="black", ls="--", lw=1.2, label=_label(learner, len(series))
            )
            continue
        color = colors[learner]
        axis.plot(trials, median, color=color, lw=1.4, label=_label(learner, len(series)))
        if len(series) > 1:
            low, high = np.maximum(q1, E3_FLOOR_MM), np.maximum(q3, E3_FLOOR_MM)
            axis.fill_between(trials, low, high, color=color, alpha=0.2, lw=0)
    _shade_drifts(axis, drifts)
    axis.set_yscale("log")
    axis.set_xlabel("trial")
    axis.set_ylabel("e3: grasp error after 3 moves (mm)")
    axis.set_title(f"{scenario}: learning curves")
    axis.axhline(1.0, color="0.6", lw=0.8, ls=":")
    axis.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axis.grid(True, which="major", alpha=0.3)
    return figure


def draw_recovery(
    scenarios: list[str],
    observations: list[Observation],
    summaries: list[SummaryRow],
    drifts_of: dict[str, list[str]],
    learners_of: dict[str, list[str]],
    colors: dict,
) -> Figure:
    """T_rec (trials) per learner and drift: seeds as dots (censored: hollow triangles at
    their lower bound), the median as a diamond with its bootstrap 95 % CI."""
    n = len(scenarios)
    columns = min(n, 2)
    rows = math.ceil(n / columns)
    figure = Figure(figsize=(6.0 * columns, 3.8 * rows), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False)
    for axis in axes.flat[n:]:
        axis.set_visible(False)
    for axis, scenario in zip(axes.flat, scenarios, strict=False):
        drifts, learners = drifts_of[scenario], learners_of[scenario]
        values = [o for o in observations if o.scenario == scenario and o.metric == "t_rec_trials"]
        top = max((o.value for o in values), default=1.0)
        top = top * 1.15 + 2.0
        width = 0.8 / max(1, len(learners))
        for j, learner in enumerate(learners):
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
                        mfc="none" if o.censored else colors[learner],
                        mec=colors[learner],
                        ls="none",
                        alpha=0.7,
                    )
                summary = lookup(summaries, scenario, learner, "t_rec_trials", drift)
                if summary is None or summary.n == 0:
                    continue
                median = summary.median if math.isfinite(summary.median) else top
                low = summary.ci_low if math.isfinite(summary.ci_low) else median
                high = summary.ci_high if math.isfinite(summary.ci_high) else top
                if math.isnan(summary.ci_low):
                    low = high = median
                axis.errorbar(
                    x,
                    median,
                    yerr=[[max(0.0, median - low)], [max(0.0, high - median)]],
                    marker="D",
                    ms=7,
                    color=colors[learner],
                    mec="black",
                    capsize=3,
                    label=_label(learner, summary.n) if i == 0 else None,
                )
                if not math.isfinite(summary.median):
                    axis.annotate(
                        "n.r.",
                        (x, top),
                        xytext=(0, 7),
                        textcoords="offset points",
                        fontsize=7,
                        ha="center",
                        va="bottom",
                    )
        axis.set_xticks(range(len(drifts)), drifts, fontsize=8)
        axis.set_ylim(-1, top * 1.12)
        axis.set_ylabel("T_rec (trials)")
        axis.set_title(scenario, fontsize=10)
        axis.grid(True, axis="y", alpha=0.3)
        if not axis.get_legend_handles_labels()[0]:
            axis.text(0.5, 0.5, "no recovery measured", transform=axis.transAxes, ha="center")
            continue
        axis.legend(
            fontsize=7,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.1),
            ncols=min(3, len(learners)),
            frameon=False,
        )
    figure.suptitle(
        "Recovery time after each drift: median and bootstrap 95 % CI (diamonds), seeds "
        "(dots; hollow ^ = not recovered, at its lower bound; n.r. = median not reached)",
        fontsize=10,
    )
    return figure


def draw_moves(
    scenarios: list[str], moves_of: dict[str, dict[str, list[np.ndarray]]], colors: dict
) -> Figure:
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
                color=colors[learner],
                ls="--" if is_reference(learner) else "-",
                label=_label(learner, len(series)),
            )
        axis.set_xlabel("moves (1 ballistic + feedback steps)")
        axis.set_ylabel("trials at 1 mm (%)")
        axis.set_xlim(1, metrics.MAX_MOVES)
        axis.xaxis.set_major_locator(MaxNLocator(integer=True))
        axis.set_ylim(0, 102)
        axis.set_title(scenario, fontsize=10)
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=7, loc="lower right")
    figure.suptitle("Moves to 1 mm: cumulative share of trials, all trials pooled over seeds")
    return figure


def draw_cpu(
    scenario: str,
    cpu: dict[str, list[np.ndarray]],
    curves: dict[str, list[np.ndarray]],
    colors: dict,
) -> Figure:
    """Left: cumulative learner CPU seconds per trial. Right: e3 against cumulative CPU
    (the seed's Fig. 4 bottom row). Medians over seeds; IQR band on the left."""
    figure = Figure(figsize=(11.5, 3.8), layout="constrained")
    left, right = figure.subplots(1, 2)
    for learner, series in cpu.items():
        color, style = colors[learner], "--" if is_reference(learner) else "-"
        median, q1, q3 = _band(_stack(series))
        trials = np.arange(median.size)
        left.plot(trials, median, color=color, ls=style, label=_label(learner, len(series)))
        if len(series) > 1:
            left.fill_between(trials, q1, q3, color=color, alpha=0.2, lw=0)
        smoothed = [metrics.rolling_centered_median(s * MM, SMOOTHING) for s in curves[learner]]
        e3_median = np.maximum(_band(_stack(smoothed))[0], E3_FLOOR_MM)
        length = min(e3_median.size, median.size)
        positive = median[:length] > 0
        right.plot(
            median[:length][positive],
            e3_median[:length][positive],
            color=color,
            ls=style,
            label=_label(learner, len(series)),
        )
    left.set_yscale("log")
    left.set_xlabel("trial")
    left.set_ylabel("cumulative learner CPU (s)")
    right.set_xscale("log")
    right.set_yscale("log")
    right.set_xlabel("cumulative learner CPU (s)")
    right.set_ylabel("e3 (mm)")
    for axis in (left, right):
        axis.grid(True, which="major", alpha=0.3)
    right.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    figure.suptitle(f"{scenario}: learner CPU time")
    return figure


def draw_nodes_memory(
    scenario: str,
    memory: dict[str, list[np.ndarray]],
    nodes: dict[str, list[np.ndarray]],
    drifts: list[dict],
    colors: dict,
) -> Figure:
    """Left: learner memory (KiB) per trial; right: nodes per trial (the seed's Fig. 5).
    Medians over seeds with IQR bands."""
    figure = Figure(figsize=(11.5, 3.8), layout="constrained")
    left, right = figure.subplots(1, 2)
    for axis, data, ylabel in ((left, memory, "memory (KiB)"), (right, nodes, "nodes")):
        for learner, series in data.items():
            median, q1, q3 = _band(_stack(series))
            trials = np.arange(median.size)
            color, style = colors[learner], "--" if is_reference(learner) else "-"
            axis.plot(trials, median, color=color, ls=style, label=_label(learner, len(series)))
            if len(series) > 1:
                axis.fill_between(trials, q1, q3, color=color, alpha=0.2, lw=0)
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
    right.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    figure.suptitle(f"{scenario}: learner memory and nodes")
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


def build_figures(
    results: Results,
    observations: list[Observation],
    summaries: list[SummaryRow],
    directory: Path,
) -> tuple[list[FigureFile], list[str]]:
    """Draw and write every figure; returns the figures and notes on what was skipped."""
    notes: list[str] = []
    files: list[FigureFile] = []
    colors = learner_colors(results.learners())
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
            draw_learning_curves(scenario, curves, drifts, colors),
            f"curves_{name}",
            f"{scenario}: e3 learning curves",
            f"e3 per trial, running median over {SMOOTHING} trials per seed, then median "
            f"and IQR over seeds; drifts dashed (steps) or shaded (ramps); the 1 mm goal "
            f"dotted; values below {E3_FLOOR_MM:g} mm (the oracle) drawn at {E3_FLOOR_MM:g} "
            f"mm. Seeds: {seeds}.",
            scenario,
        )
        cpu = {who: [metrics.cumulative_cpu(c) for c in cs] for who, cs in cells.items()}
        write(
            draw_cpu(scenario, cpu, curves, colors),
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
                draw_nodes_memory(scenario, memory, nodes, drifts, colors),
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
            draw_recovery(with_drifts, observations, summaries, drifts_of, learners_of, colors),
            "recovery",
            "Recovery time per learner and scenario",
            "T_rec in trials after each drift's end; small markers are seeds (hollow "
            "triangles: not recovered, drawn at their lower bound), diamonds the median with "
            "its bootstrap 95 % CI; n per learner in the legend.",
            "",
        )
    write(
        draw_moves(scenarios, moves_of, colors),
        "moves_to_1mm",
        "Moves to 1 mm",
        "Share of trials reaching 1 mm within k moves, all trials pooled over seeds "
        "(n per learner in the legend); the value at 21 moves is the success rate.",
        "",
    )
    return files, notes
