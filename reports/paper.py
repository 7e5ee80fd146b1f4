"""The seed paper's claims set beside the measured values (for the `paper` suite).

Each claim of ``seed/nested-network-paper.txt`` becomes one ``Claim``: what the seed says,
what this run measured (median over seeds, with the bootstrap 95 % CI where it means
something), and a plain verdict: "agrees", "disagrees" or "not measured". The tolerances
that turn a number into a verdict are stated in each claim's ``criterion`` so a reader can
disagree with them.

The comparison uses one scenario: the first one without drifts (the seed's experiments are
stationary), else the first scenario, using only the trials before its first drift.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reports import metrics
from reports.load import Results
from reports.statistics import Summary, paired_comparison, summarize
from reports.tables import CPU_COMPARISON_TRIALS, MM
from testbed.records import CellResult

#: Suite labels of the seed's four learners.
NESTED, NESTED_FF, KOHONEN, MLP = "nested", "nested-ff", "kohonen", "mlp"
#: Trials at the end of the compared range over which "final" e3 and success are taken.
FINAL_TRIALS = 100
#: Trials at the start over which "early" e3 is taken (the MLP's fast learning).
EARLY_TRIALS = 50
#: The Kohonen net's level in the seed: "a precision of around 0.5 cm with two steps", mm.
KOHONEN_LEVEL_MM = 5.0
#: Default maximum tree depth (DESIGN section 5), when the cell's config does not say.
DEFAULT_MAX_DEPTH = 6


@dataclass(frozen=True)
class Claim:
    """One seed claim beside the measurement.

    Attributes:
        topic: short name.
        seed: what the seed paper says (quoted or closely paraphrased).
        measured: the measured value(s), as text with numbers and seeds.
        verdict: "agrees", "disagrees" or "not measured".
        criterion: how the verdict was decided.
    """

    topic: str
    seed: str
    measured: str
    verdict: str
    criterion: str


def _e3_range(cell: CellResult, stop: int) -> np.ndarray:
    return metrics.e3_curve(cell)[:stop]


def _format(summary: Summary, unit: str = "", digits: int = 3) -> str:
    if summary.n == 0:
        return "n/a"

    def number(value: float) -> str:
        if math.isinf(value):
            return "not reached"
        return f"{value:.{digits}g}"

    text = f"{number(summary.median)}{unit}"
    if summary.n >= 2 and not math.isnan(summary.ci_low):
        text += f" [95 % CI {number(summary.ci_low)}, {number(summary.ci_high)}]"
    return text + f" (n={summary.n})"


def _trials_to_level(e3: np.ndarray, level: float, window: int) -> tuple[int, bool]:
    """First t at which the median e3 over [t, t + window) is <= level; censored if never."""
    medians = metrics.forward_rolling_median(e3, 0, e3.size, window)
    hits = np.flatnonzero(medians <= level)
    return (int(hits[0]), False) if hits.size else (int(medians.size), True)


def _configured_max_depth(cell: CellResult) -> int:
    """``max_depth`` from the cell's config (searched recursively), else the default."""
    stack = [cell.config]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            value = item.get("max_depth")
            if isinstance(value, int):
                return value
            stack.extend(item.values())
    return DEFAULT_MAX_DEPTH


def choose_scenario(results: Results) -> tuple[str, int]:
    """(scenario, trials to compare): the first drift-free scenario and all its trials, else
    the first scenario up to its first drift's onset."""
    for scenario in results.scenarios():
        cells = [c for c in results.cells if c.scenario == scenario]
        if all(not c.drifts for c in cells):
            return scenario, max(len(c.trials) for c in cells)
    scenario = results.scenarios()[0]
    cells = [c for c in results.cells if c.scenario == scenario]
    return scenario, min(int(d["onset"]) for c in cells for d in c.drifts)


def paper_claims(results: Results, window: int = 25) -> tuple[str, int, list[Claim]]:
    """The seed's claims beside this run; returns (scenario, trials compared, claims)."""
    scenario, stop = choose_scenario(results)
    by_learner = {
        learner: {c.seed: c for c in results.cells_of(scenario, learner)}
        for learner in results.learners(scenario)
    }

    def paired(a: str, b: str) -> list[tuple[CellResult, CellResult]]:
        if a not in by_learner or b not in by_learner:
            return []
        seeds = sorted(set(by_learner[a]) & set(by_learner[b]))
        return [(by_learner[a][s], by_learner[b][s]) for s in seeds]

    def absent(*learners: str) -> str:
        missing = [learner for learner in learners if learner not in by_learner]
        return f"learner(s) {', '.join(missing)} not in the results" if missing else ""

    claims = [
        _cpu_claim(paired(NESTED_FF, NESTED), stop, absent(NESTED, NESTED_FF)),
        _similar_e3_claim(paired(NESTED_FF, NESTED), stop, absent(NESTED, NESTED_FF)),
        _kohonen_claim(paired(KOHONEN, NESTED), stop, window, absent(NESTED, KOHONEN)),
        _mlp_claim(paired(MLP, NESTED), stop, absent(NESTED, MLP)),
        _precision_claim(by_learner, stop),
        _depth_claim(by_learner.get(NESTED, {}), absent(NESTED)),
        _nodes_claim(by_learner, absent(NESTED_FF)),
    ]
    return scenario, stop, claims


def _not_measured(topic: str, seed: str, why: str, criterion: str) -> Claim:
    return Claim(topic, seed, f"not measured: {why}", "not measured", criterion)


def _cpu_claim(pairs, stop: int, why: str) -> Claim:
    topic = "CPU: nested linear vs nested feed-forward"
    seed = (
        "the linear method is superior [in processor time], being around 60 times as fast "
        "for the first 500 learning iterations (Fig. 4, bottom row)"
    )
    criterion = "agrees when the median ratio of learner CPU (ff / linear) is within 30x-120x"
    if not pairs:
        return _not_measured(topic, seed, why or "no paired seeds", criterion)
    trials = min(CPU_COMPARISON_TRIALS, stop)
    ratios = []
    for ff, linear in pairs:
        ff_cpu = sum(t.learner_cpu_s for t in ff.trials[:trials])
        linear_cpu = sum(t.learner_cpu_s for t in linear.trials[:trials])
        ratios.append(ff_cpu / linear_cpu if linear_cpu > 0 else math.nan)
    summary = summarize(ratios)
    measured = f"ff / linear learner CPU over the first {trials} trials: {_format(summary, 'x')}"
    if trials < CPU_COMPARISON_TRIALS:
        measured += f"; only {trials} trials were run, not {CPU_COMPARISON_TRIALS}"
    if math.isnan(summary.median):
        return Claim(topic, seed, measured, "not measured", criterion)
    verdict = "agrees" if 30.0 <= summary.median <= 120.0 else "disagrees"
    if verdict == "disagrees":
        direction = "faster" if summary.median > 120 else "less of a speed-up"
        measured += f" - {direction} than the seed's 60x"
    return Claim(topic, seed, measured, verdict, criterion)


def _final_e3(cell: CellResult, stop: int) -> float:
    e3 = _e3_range(cell, stop)[-FINAL_TRIALS:]
    finite = e3[np.isfinite(e3)]
    return MM * float(np.median(finite)) if finite.size else math.nan


def _similar_e3_claim(pairs, stop: int, why: str) -> Claim:
    topic = "e3: nested linear vs nested feed-forward"
    seed = (
        "the nested feed-forward network and the nested linear network perform similarly "
        "well when compared on the iteration number (Fig. 4, top row)"
    )
    criterion = (
        f"median e3 over the last {FINAL_TRIALS} compared trials; agrees when the median "
        "ratio ff / linear is within 2/3-1.5"
    )
    if not pairs:
        return _not_measured(topic, seed, why or "no paired seeds", criterion)
    ff = [_final_e3(a, stop) for a, _ in pairs]
    linear = [_final_e3(b, stop) for _, b in pairs]
    ratios = summarize(np.array(ff) / np.array(linear))
    test = paired_comparison(ff, linear)
    measured = (
        f"final e3 linear {_format(summarize(linear), ' mm')}, ff {_format(summarize(ff), ' mm')}"
        f"; ratio ff / linear {_format(ratios)}"
    )
    if not math.isnan(test.p_value):
        measured += f"; Wilcoxon p = {test.p_value:.3g}"
    verdict = "agrees" if 2 / 3 <= ratios.median <= 1.5 else "disagrees"
    return Claim(topic, seed, measured, verdict, criterion)


def _kohonen_claim(pairs, stop: int, window: int, why: str) -> Claim:
    topic = "Kohonen net learns slower"
    seed = (
        "the [Kohonen] network reaches a precision of around 0.5 cm with two steps towards "
        "the target, but needs many learning steps to get this result (Fig. 6)"
    )
    criterion = (
        f"trials until the median e3 over {window} trials is <= {KOHONEN_LEVEL_MM:g} mm "
        "(censored: never); agrees when the Kohonen net's median is larger than the nested "
        "network's"
    )
    if not pairs:
        return _not_measured(topic, seed, why or "no paired seeds", criterion)
    level = KOHONEN_LEVEL_MM / MM
    kohonen = [_trials_to_level(_e3_range(k, stop), level, window) for k, _ in pairs]
    nested = [_trials_to_level(_e3_range(n, stop), level, window) for _, n in pairs]
    k_summary = summarize([v for v, _ in kohonen], [c for _, c in kohonen])
    n_summary = summarize([v for v, _ in nested], [c for _, c in nested])
    final = summarize([_final_e3(k, stop) for k, _ in pairs])
    measured = (
        f"trials to {KOHONEN_LEVEL_MM:g} mm: Kohonen {_format(k_summary)}, nested "
        f"{_format(n_summary)}; Kohonen final e3 {_format(final, ' mm')}"
    )
    verdict = "agrees" if k_summary.median > n_summary.median else "disagrees"
    return Claim(topic, seed, measured, verdict, criterion)


def _mlp_claim(pairs, stop: int, why: str) -> Claim:
    topic = "single MLP: fast but coarse"
    seed = (
        "the feed-forward network approach exhibits fast learning but will get a lower "
        "accuracy (Fig. 7)"
    )
    criterion = (
        f"fast: median e3 over the first {EARLY_TRIALS} trials below the nested network's; "
        f"coarse: median e3 over the last {FINAL_TRIALS} compared trials above it; agrees "
        "when both hold"
    )
    if not pairs:
        return _not_measured(topic, seed, why or "no paired seeds", criterion)

    def early(cell: CellResult) -> float:
        e3 = _e3_range(cell, stop)[:EARLY_TRIALS]
        finite = e3[np.isfinite(e3)]
        return MM * float(np.median(finite)) if finite.size else math.nan

    early_mlp = summarize([early(m) for m, _ in pairs])
    early_nested = summarize([early(n) for _, n in pairs])
    final_mlp = summarize([_final_e3(m, stop) for m, _ in pairs])
    final_nested = summarize([_final_e3(n, stop) for _, n in pairs])
    fast = early_mlp.median < early_nested.median
    coarse = final_mlp.median > final_nested.median
    measured = (
        f"early e3 MLP {_format(early_mlp, ' mm')} vs nested {_format(early_nested, ' mm')} "
        f"({'faster' if fast else 'not faster'}); final e3 MLP {_format(final_mlp, ' mm')} "
        f"vs nested {_format(final_nested, ' mm')} ({'coarser' if coarse else 'not coarser'})"
    )
    return Claim(topic, seed, measured, "agrees" if fast and coarse else "disagrees", criterion)


def _precision_claim(by_learner: dict, stop: int) -> Claim:
    topic = "1 mm within 20 feedback steps"
    seed = (
        "the robot has to reach its target position within a precision of 1 mm; a maximum "
        "of 20 feedback steps is allowed"
    )
    criterion = (
        f"share of the last {FINAL_TRIALS} compared trials that reached 1 mm within 21 "
        "moves; agrees when the nested network's median is >= 90 %"
    )
    if NESTED not in by_learner:
        return _not_measured(topic, seed, f"learner {NESTED} not in the results", criterion)
    parts, nested_rate = [], math.nan
    for learner in (NESTED, NESTED_FF, KOHONEN, MLP):
        if learner not in by_learner:
            continue
        rates, moves = [], []
        for cell in by_learner[learner].values():
            last = metrics.moves_to_precision(cell)[:stop][-FINAL_TRIALS:]
            rates.append(100.0 * metrics.success_rate(last))
            finite = last[np.isfinite(last)]
            moves.append(float(np.median(finite)) if finite.size else math.nan)
        rate = summarize(rates)
        if learner == NESTED:
            nested_rate = rate.median
        parts.append(
            f"{learner}: {_format(rate, ' %')}, median moves {_format(summarize(moves), '')}"
        )
    verdict = "agrees" if nested_rate >= 90.0 else "disagrees"
    return Claim(topic, seed, "; ".join(parts), verdict, criterion)


def _depth_claim(nested: dict, why: str) -> Claim:
    topic = "tree depth"
    seed = (
        "maximum depth set to six, higher than the maximum depth the tree would reach in a "
        "typical run; this proves to be sufficient"
    )
    criterion = "agrees when the deepest level holding nodes is below the configured cap"
    if not nested:
        return _not_measured(topic, seed, why, criterion)
    cells = list(nested.values())
    depths = [metrics.max_depth(cell) for cell in cells]
    cap = _configured_max_depth(cells[0])
    summary = summarize(depths)
    if summary.n == 0:
        return _not_measured(topic, seed, "the learner reports no depth stats", criterion)
    deepest = float(np.nanmax(depths))
    measured = (
        f"deepest level that held nodes during the run: {_format(summary)}, at most "
        f"{deepest:g}; cap {cap}"
    )
    return Claim(topic, seed, measured, "agrees" if deepest < cap else "disagrees", criterion)


def _peak(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else math.nan


def _nodes_claim(by_learner: dict, why: str) -> Claim:
    topic = "node counts (Fig. 5)"
    seed = (
        "the nested feed-forward method trains a large number (approximately 100) of "
        "feed-forward networks; Fig. 5 plots memory and nodes of both nested methods"
    )
    criterion = "agrees when the nested-ff network's median final node count is within 50-200"
    if NESTED_FF not in by_learner:
        return _not_measured(topic, seed, why, criterion)
    parts, ff_nodes = [], math.nan
    for learner in (NESTED, NESTED_FF):
        cells = list(by_learner.get(learner, {}).values())
        if not cells:
            continue
        nodes = summarize([metrics.stat_series(c, "n_nodes")[-1] for c in cells])
        peak = summarize([_peak(metrics.stat_series(c, "n_nodes")) for c in cells])
        memory = summarize([metrics.stat_series(c, "memory_bytes")[-1] / 1024.0 for c in cells])
        if learner == NESTED_FF:
            ff_nodes = nodes.median
        parts.append(
            f"{learner}: final {_format(nodes, ' nodes')} (peak {_format(peak, '')}), "
            f"{_format(memory, ' KiB')}"
        )
    if math.isnan(ff_nodes):
        return _not_measured(topic, seed, "nested-ff reports no n_nodes", criterion)
    verdict = "agrees" if 50 <= ff_nodes <= 200 else "disagrees"
    return Claim(topic, seed, "; ".join(parts), verdict, criterion)
