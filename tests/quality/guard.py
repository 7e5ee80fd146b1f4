"""The learning-quality guard: what each learner achieves on the quality suite, against a
stored reference (docs/development/quality.md).

A *figure* is one number per cell (a T_rec, an error, a count); the guard compares the mean
of a figure over the suite's seeds with the reference's mean, within a tolerance derived
from the spread of the reference's own seeds::

    tolerance = max(floor, relative x |reference|, K x sd x sqrt(2 / S))

``sd`` is the sample standard deviation of the figure over the reference's S seeds.  A
change of the code that is neutral for quality still moves every seed's value, as if the
seeds were drawn anew; the difference of two means of S such draws has a standard deviation
of ``sd sqrt(2 / S)``, so K = 2 flags a difference that seed-to-seed luck alone reaches in
about 5 % of neutral changes (two-sided; 2.5 % on the side that fails a "lower is better"
figure).  The floors keep a figure whose seeds happened to agree (sd = 0) from failing on
the smallest change it can make (a T_rec moves in whole trials; a count of chops by one per
seed).  The no-drift control's chops have no floor: a chop there is a false alarm.

Two senses:

* "lower" (T_rec, errors): worse = above the reference by more than the tolerance (fails);
  better by more than the tolerance is reported too, also as a failure, so that the
  improvement is banked by regenerating the reference instead of hiding a later regression.
* "equal" (chops, root chops, model size): a change either way beyond the tolerance fails.

The common recovery level of each scenario and seed (``reports.metrics.common_level``) is
taken from the reference, not recomputed: otherwise one learner's better pre-drift error
would move every other learner's T_rec (common).

Same source, same packages, same numbers: when the reference was made from the same source
files, package versions and processor model as the checked run, every figure must equal it
bit for bit (``exact``): that holds the suite's determinism and the stored file's
provenance.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import math
import subprocess
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
#: The quality suite's two files: the nested network with 8 seeds, the peers with 3.
SUITES = (HERE / "nested.yaml", HERE / "peers.yaml")
REFERENCE = HERE / "reference.json"
PAGE = ROOT / "docs" / "development" / "quality.md"
#: The source whose change can change a figure (hashed for the exact comparison).
SOURCE_PACKAGES = ("learners", "plants", "scenarios", "testbed", "reports")
#: Packages whose versions can change a figure.
VERSIONED = ("numpy", "scipy", "drake", "numba", "xcsf", "river")
#: Standard errors of a neutral change that a difference of means may reach.
K = 2.0
#: How the reference is regenerated (written into the file and the page).
COMMAND = "make quality-reference"
#: The recovery window W of the report's default criterion, trials.
WINDOW = 25


@dataclass(frozen=True)
class Figure:
    """One figure of a cell.

    Attributes:
        name: key in the reference file.
        unit: display unit.
        description: what it is.
        sense: "lower" (lower is better) or "equal" (any change is news).
        floor: smallest tolerance, in the figure's unit.
        relative: smallest tolerance as a fraction of the reference's mean.
    """

    name: str
    unit: str
    description: str
    sense: str
    floor: float
    relative: float = 0.0


FIGURES = (
    Figure("t_rec_common", "trials", "T_rec to the reference's common level", "lower", 3.0),
    Figure("t_rec_own", "trials", "T_rec to the learner's own pre-drift level", "lower", 3.0),
    Figure(
        "pre_drift_e3", "mm", "median e3 over the W trials before the drift", "lower", 0.02, 0.05
    ),
    Figure("post_drift_e3", "mm", "mean e3 from the drift to the end", "lower", 0.02, 0.05),
    Figure("final_e3", "mm", "median e3 over the last 100 trials", "lower", 0.02, 0.05),
    Figure("chops", "per cell", "chop-down events", "equal", 0.5),
    Figure("root_chops", "per cell", "chops of the whole tree (depth 0)", "equal", 0.5),
    Figure("size", "nodes", "nodes, receptive fields or classifiers at the end", "equal", 1.0, 0.1),
)
BY_NAME = {figure.name: figure for figure in FIGURES}
#: The no-drift control: its chops are false alarms, so any chop fails.
CONTROL = "no-drift"


# -- measuring a run -------------------------------------------------------------------


def control_onset() -> int:
    """The trial at which the drift scenarios change the plant (one for all of them): the
    control's "pre-drift" and "post-drift" figures are taken at the same trial."""
    from scenarios import load_suite

    onsets = {
        int(drift["onset"])
        for suite in map(load_suite, SUITES)
        for scenario in suite.scenarios
        for drift in scenario.drifts(suite.trials)
    }
    if len(onsets) != 1:
        raise ValueError(f"the quality suite's drifts must share one onset, got {sorted(onsets)}")
    return onsets.pop()


def common_levels(cells, onset: int) -> dict[str, dict[str, float]]:
    """{scenario: {seed: L}}: the common level of each scenario and seed, metres
    (``reports.tables.common_levels``'s rule, at the control's onset for the control)."""
    from reports import metrics
    from reports.tables import is_reference

    baselines = defaultdict(lambda: defaultdict(list))
    for cell in cells:
        if not is_reference(cell.learner):
            drift = _onset(cell, onset)
            baselines[cell.scenario][str(cell.seed)].append(
                metrics.baseline(metrics.e3_curve(cell), drift, WINDOW)
            )
    return {
        scenario: {seed: metrics.common_level(values) for seed, values in sorted(seeds.items())}
        for scenario, seeds in sorted(baselines.items())
    }


def _onset(cell, control: int) -> int:
    return int(cell.drifts[0]["onset"]) if cell.drifts else control


def cell_figures(cell, onset: int, level: float) -> dict[str, tuple[float, bool]]:
    """{figure: (value, censored)} of one cell; a figure the learner lacks is left out."""
    from reports import metrics

    e3 = metrics.e3_curve(cell)
    drift = _onset(cell, onset)
    recovery = metrics.recovery(
        e3, onset=drift, tau=drift, horizon=e3.size, level=level,
        criterion=metrics.RecoveryCriterion(WINDOW),
    )  # fmt: skip
    out = {
        "pre_drift_e3": (1000.0 * metrics.baseline(e3, drift, WINDOW), False),
        "post_drift_e3": (1000.0 * metrics.mean_e3(e3, drift, e3.size), False),
        "final_e3": (1000.0 * metrics.final_e3(e3), False),
    }
    if cell.drifts and recovery is not None:
        out["t_rec_own"] = (float(recovery.trials), recovery.censored)
        if recovery.common is not None:
            out["t_rec_common"] = (float(recovery.common.trials), recovery.common.censored)
    chops = [e for trial in cell.trials for e in trial.events if metrics.is_chop(e)]
    if metrics.learner_chops(cell):
        out["chops"] = (float(len(chops)), False)
        out["root_chops"] = (float(sum(e.get("depth") == 0 for e in chops)), False)
    size = cell.trials[-1].stats.get("n_nodes") if cell.trials else None
    if size is not None and cell.learner != "oracle":
        out["size"] = (float(size), False)
    return out


def run(out: Path, learners=None, workers: int | None = None, quiet: bool = True) -> list:
    """Run the quality suite's cells (only ``learners``' labels, if given) into ``out``, one
    results directory per suite file; return the cells. A cell already stored there is
    reused (the runner's resume)."""
    import dataclasses

    from reports.load import load_results
    from scenarios import load_suite
    from testbed.runner import run_suite

    cells = []
    for path in SUITES:
        suite = load_suite(path)
        chosen = [spec for spec in suite.learners if learners is None or spec.label in learners]
        if not chosen:
            continue
        suite = dataclasses.replace(suite, learners=chosen)
        summary = run_suite(suite, Path(out) / suite.name, workers=workers, quiet=quiet)
        if summary.failed:
            raise RuntimeError(f"quality cells failed: {', '.join(summary.failed)}")
        cells += load_results(Path(out) / suite.name).cells
    return cells


def measure(cells, levels: dict | None = None) -> dict:
    """{scenario: {learner: {figure: {"seeds": [...], "censored": [...]}}}} of a run's
    cells, with the common levels ``levels`` ({scenario: {seed: L}}; default: the run's
    own)."""
    onset = control_onset()
    levels = levels or common_levels(cells, onset)
    found: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(dict)))
    for cell in sorted(cells, key=lambda c: (c.scenario, c.learner, c.seed)):
        level = levels.get(cell.scenario, {}).get(str(cell.seed), math.nan)
        for name, (value, censored) in cell_figures(cell, onset, level).items():
            entry = found[cell.scenario][cell.learner].setdefault(
                name, {"seeds": [], "censored": []}
            )
            entry["seeds"].append(value)
            entry["censored"].append(censored)
    return json.loads(json.dumps(found))


# -- the reference ---------------------------------------------------------------------


def tolerance(figure: Figure, values, scenario: str) -> float:
    """The tolerance of a figure's mean over seeds (the module docstring's formula)."""
    values = np.asarray(values, dtype=float)
    mean = float(values.mean())
    spread = float(values.std(ddof=1)) * math.sqrt(2.0 / values.size) if values.size > 1 else 0.0
    floor = figure.floor
    if scenario == CONTROL and figure.name in ("chops", "root_chops"):
        floor = 0.0
    return max(floor, figure.relative * abs(mean), K * spread)


def source_hash() -> str:
    """SHA-256 of the packages' Python source and the suite file (sorted by path)."""
    digest = hashlib.sha256()
    paths = sorted(p for package in SOURCE_PACKAGES for p in (ROOT / package).rglob("*.py"))
    for path in [*paths, *SUITES]:
        digest.update(str(path.relative_to(ROOT)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def suites_hash() -> str:
    """SHA-256 of the suite files alone (``make test`` checks the stored one against it)."""
    digest = hashlib.sha256()
    for path in SUITES:
        digest.update(path.read_bytes())
    return digest.hexdigest()


def versions() -> dict[str, str]:
    """The installed versions of the packages that can change a figure, and the processor
    (numpy's and numba's kernels may round differently on another instruction set)."""
    found = {"machine": _processor()}
    for name in VERSIONED:
        try:
            found[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def _processor() -> str:
    """The machine, the processor's model name and a hash of its feature flags (numba
    compiles for the host's features, so two models of one name may round differently)."""
    import platform

    model, flags = "", ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name") and not model:
                model = line.split(":", 1)[1].strip()
            elif line.startswith("flags") and not flags:
                flags = " ".join(sorted(line.split(":", 1)[1].split()))
    except OSError:
        pass
    features = hashlib.sha256(flags.encode()).hexdigest()[:12] if flags else "unknown"
    return f"{platform.machine() or 'unknown'} {model or 'unknown'} (features {features})"


def git_commit() -> str:
    """HEAD's commit, with "+uncommitted" when the source differs from it."""

    def git(*args):
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True).stdout

    commit = git("rev-parse", "HEAD").strip() or "unknown"
    suites = [str(path.relative_to(ROOT)) for path in SUITES]
    dirty = git("status", "--porcelain", "--", *SOURCE_PACKAGES, *suites)
    return commit + ("+uncommitted" if dirty.strip() else "")


def build_reference(cells) -> dict:
    """The reference file's content from the cells of the whole quality suite."""
    levels = common_levels(cells, control_onset())
    measured = measure(cells, levels)
    for scenario, learners in measured.items():
        for figures in learners.values():
            for name, entry in figures.items():
                entry["mean"] = float(np.mean(entry["seeds"]))
                entry["tolerance"] = tolerance(BY_NAME[name], entry["seeds"], scenario)
    return {
        "command": COMMAND,
        "commit": git_commit(),
        "source_sha256": source_hash(),
        "suites_sha256": suites_hash(),
        "versions": versions(),
        "k": K,
        "window": WINDOW,
        "levels": levels,
        "figures": measured,
    }


def load_reference(path: Path = REFERENCE) -> dict:
    return json.loads(path.read_text())


# -- comparing -------------------------------------------------------------------------


@dataclass(frozen=True)
class Finding:
    """A figure outside its reference's tolerance.

    Attributes:
        kind: "worse", "better", "changed" (an "equal" figure), "differs" (an exact run
            that is not bit-identical), "missing" or "unexpected".
    """

    kind: str
    scenario: str
    learner: str
    figure: str
    reference: float = math.nan
    value: float = math.nan
    tolerance: float = math.nan

    def __str__(self) -> str:
        where = f"{self.learner} on {self.scenario}"
        if self.kind in ("missing", "unexpected"):
            return f"{where}: {self.figure} is {self.kind} (regenerate with {COMMAND})"
        unit = BY_NAME[self.figure].unit if self.figure in BY_NAME else ""
        text = (
            f"{where}: {self.figure} {self.kind}: {self.value:.4g} {unit} against the "
            f"reference's {self.reference:.4g} {unit}"
        )
        if self.kind == "differs":
            return text + " (same source and packages: the run must be bit-identical)"
        text += f" (tolerance {self.tolerance:.3g})"
        if self.kind == "better":
            text += f": an improvement to bank with {COMMAND}"
        return text


def compare(measured: dict, reference: dict, exact: bool = False) -> list[Finding]:
    """Every figure of ``measured`` (``measure``'s form) outside the reference's tolerance,
    and figures one has and the other lacks. ``exact``: any difference at all is a finding."""
    findings = []
    expected = reference["figures"]
    for scenario in sorted(set(expected) | set(measured)):
        learners = set(expected.get(scenario, {})) | set(measured.get(scenario, {}))
        for learner in sorted(learners):
            want = expected.get(scenario, {}).get(learner, {})
            got = measured.get(scenario, {}).get(learner, {})
            for name in sorted(set(want) | set(got)):
                if name not in got:
                    findings.append(Finding("missing", scenario, learner, name))
                elif name not in want:
                    findings.append(Finding("unexpected", scenario, learner, name))
                else:
                    finding = _compare_one(scenario, learner, name, got[name], want[name], exact)
                    if finding is not None:
                        findings.append(finding)
    return findings


def _compare_one(scenario, learner, name, got, want, exact) -> Finding | None:
    value, ref, tol = float(np.mean(got["seeds"])), want["mean"], want["tolerance"]
    if exact:
        same = got["seeds"] == want["seeds"] and got["censored"] == want["censored"]
        return None if same else Finding("differs", scenario, learner, name, ref, value, 0.0)
    margin = tol + 1e-9 * max(1.0, abs(ref))  # rounding is no change
    if BY_NAME[name].sense == "equal":
        kind = "changed" if abs(value - ref) > margin else None
    else:
        kind = "worse" if value > ref + margin else "better" if value < ref - margin else None
    return None if kind is None else Finding(kind, scenario, learner, name, ref, value, tol)


def is_exact(reference: dict) -> bool:
    """True when the reference was made from this source and these package versions."""
    return reference["source_sha256"] == source_hash() and reference["versions"] == versions()
