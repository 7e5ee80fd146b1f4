"""A realistic synthetic results directory, written through the real records.

Used by the report tests (and by hand: ``python tests/reports/synthetic_results.py DIR``) until
and besides real runs. The curves are made up but shaped like the seed paper's: e3 falls
from centimetres to a learner-specific floor, jumps at each drift and recovers at a
learner-specific rate; the frozen baseline never recovers; the oracle sits near zero.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from testbed.records import PRECISION, CellResult, TrialRecord, cell_id


@dataclass(frozen=True)
class LearnerShape:
    """How a synthetic learner behaves (errors in metres, times in trials)."""

    floor: float  # e3 it converges to
    learn_tau: float  # trials to learn (e-folding)
    recover_tau: float  # trials to recover after a drift (inf: never)
    contraction: float  # error ratio per feedback step
    cpu_per_trial: float  # learner CPU seconds
    nodes_growth: float  # nodes added per trial (0: no nodes stat)
    chops: bool = False


SHAPES = {
    "nested": LearnerShape(0.9e-3, 40, 12, 0.25, 0.002, 0.3, chops=True),
    "nested-ff": LearnerShape(1.0e-3, 45, 15, 0.25, 0.12, 0.25, chops=True),
    "kohonen": LearnerShape(4.0e-3, 250, 60, 0.4, 0.004, 0.0),
    "mlp": LearnerShape(6.0e-3, 12, 8, 0.6, 0.03, 0.0),
    "oracle": LearnerShape(0.02e-3, 0.1, 0.1, 0.01, 0.0005, 0.0),
    "frozen-nested": LearnerShape(0.9e-3, 40, math.inf, 0.25, 0.001, 0.3),
}

SCENARIOS = {
    "stationary": [],
    "link-wear-step": [{"label": "link wear x1.05", "kind": "step", "onset": 150, "end": 150}],
    "camera-ramp": [{"label": "camera tilt 3 deg", "kind": "ramp", "onset": 100, "end": 160}],
    "joint-offset-cycle": [
        {"label": "joint offset A->B", "kind": "cycle", "onset": 100, "end": 100},
        {"label": "joint offset B->A", "kind": "cycle", "onset": 200, "end": 200},
    ],
}


#: The tests' run: a stationary scenario, a step and a ramp; the nested network, the MLP,
#: the oracle and the frozen baseline; one cell missing and one failed.
SCENARIOS_UNDER_TEST = ("stationary", "link-wear-step", "camera-ramp")
LEARNERS_UNDER_TEST = ("nested", "mlp", "oracle", "frozen-nested")
MISSING = "camera-ramp__mlp__2"
FAILED = "stationary__nested__1"


def _e3(shape: LearnerShape, drifts: list[dict], n_trials: int, rng) -> np.ndarray:
    """Per-trial e3, metres."""
    t = np.arange(n_trials, dtype=float)
    start = 0.04
    curve = shape.floor + (start - shape.floor) * np.exp(-t / shape.learn_tau)
    for drift in drifts:
        onset, end = drift["onset"], drift["end"]
        jump = 0.012
        level = np.clip((t - onset + 1) / max(1, end - onset + 1), 0, 1)
        since = np.clip(t - end, 0, None)
        if math.isinf(shape.recover_tau):
            decay = np.ones_like(t)
        else:
            decay = np.exp(-since / shape.recover_tau)
        # Ramps are partly tracked while they happen, so the excess there is smaller.
        tracked = 0.5 if end > onset else 1.0
        bump = jump * level * decay * np.where(t < end, tracked, 1.0)
        curve = curve + np.where(t >= onset, bump, 0.0)
    noise = rng.lognormal(0.0, 0.35, n_trials)
    return curve * noise


def _trial(index, e3, shape, total, chop, rng, n_nodes, with_stats) -> TrialRecord:
    contraction = shape.contraction
    errors = [e3 / contraction**2, e3 / contraction]
    while len(errors) < 21 and errors[-1] > 0.5e-3:
        errors.append(errors[-1] * contraction)
    errors = [float(e) for e in errors]
    moves = next((k + 1 for k, e in enumerate(errors) if e <= PRECISION), None)
    learned = int(rng.integers(3, 12))
    stats = {}
    if with_stats:
        stats = {
            "n_nodes": float(n_nodes),
            "n_samples": float(total + learned),
            "memory_bytes": float(2000 * n_nodes + 64 * (total + learned)),
        }
        if shape.chops:
            stats["n_chops"] = 0.0
            stats["nodes_depth_0"] = 1.0
            stats["nodes_depth_3"] = float(max(0, n_nodes // 3))
    events = []
    if chop:
        events.append({"sample": total, "depth": 1, "nodes_removed": 5, "samples_dropped": 40})
    return TrialRecord(
        trial=index,
        errors=errors,
        moves_to_precision=moves,
        sensed_success=moves is not None,
        lost_steps=0,
        failure=None,
        samples_learned=learned,
        total_samples=total + learned,
        learner_cpu_s=float(shape.cpu_per_trial * rng.uniform(0.8, 1.2)),
        stats=stats,
        events=events,
        parameters={"link_scale": 1.0},
    )


def make_cell(suite, scenario, learner, seed, n_trials, drifts=None) -> CellResult:
    """One synthetic cell of a known learner shape."""
    shape = SHAPES[learner]
    drifts = SCENARIOS[scenario] if drifts is None else drifts
    rng = np.random.default_rng([seed, len(scenario), len(learner)])
    e3 = _e3(shape, drifts, n_trials, rng)
    chop_trials = set()
    if shape.chops:
        for drift in drifts:
            chop_trials.add(drift["end"] + int(rng.integers(1, 8)))
        chop_trials |= {int(t) for t in np.flatnonzero(rng.random(n_trials) < 0.003)}
    total, trials = 200, []
    for index in range(n_trials):
        n_nodes = 1 + int(shape.nodes_growth * index)
        record = _trial(
            index,
            float(e3[index]),
            shape,
            total,
            index in chop_trials,
            rng,
            n_nodes,
            with_stats=learner != "oracle",
        )
        total = record.total_samples
        trials.append(record)
    return CellResult(
        suite=suite,
        scenario=scenario,
        learner=learner,
        seed=seed,
        config_hash=f"hash-{scenario}-{learner}-{seed}",
        config={"scenario": scenario, "learner": learner, "seed": seed},
        babbling_samples=200,
        drifts=drifts,
        trials=trials,
        wall_s=1.0,
    )


def _snapshot(path: Path, offset: float) -> None:
    """A tiny wrist-camera-like image: grey table, red disc off centre by ``offset``."""
    import matplotlib.image

    size = 48
    y, x = np.mgrid[0:size, 0:size]
    image = np.full((size, size, 3), 0.55)
    disc = (x - size / 2 - offset) ** 2 + (y - size / 2 + offset / 2) ** 2 <= 36
    image[disc] = (0.85, 0.1, 0.1)
    path.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(path, image)


def write_results(
    directory: Path,
    *,
    suite: str = "quick",
    scenarios: tuple[str, ...] = tuple(SCENARIOS),
    learners: tuple[str, ...] = tuple(SHAPES),
    seeds: int = 3,
    n_trials: int = 300,
    skip: tuple[str, ...] = (),
    fail: tuple[str, ...] = (),
    snapshots: bool = True,
) -> Path:
    """Write a results directory; ``skip`` cells are expected but absent, ``fail`` failed."""
    directory = Path(directory)
    (directory / "cells").mkdir(parents=True, exist_ok=True)
    expected = []
    for scenario in scenarios:
        for learner in learners:
            for seed in range(seeds):
                identifier = cell_id(scenario, learner, seed)
                expected.append(identifier)
                if identifier in skip:
                    continue
                if identifier in fail:
                    (directory / "failures").mkdir(exist_ok=True)
                    failure = {
                        "cell_id": identifier,
                        "scenario": scenario,
                        "learner": learner,
                        "seed": seed,
                        "traceback": "Traceback (most recent call last):\nRuntimeError: boom",
                    }
                    (directory / "failures" / f"{identifier}.json").write_text(json.dumps(failure))
                    continue
                cell = make_cell(suite, scenario, learner, seed, n_trials)
                if snapshots and seed == 0:
                    for k, drift in enumerate(cell.drifts):
                        for when, trial, offset in (
                            ("before", drift["onset"] - 1, 0.0),
                            ("after", drift["end"] + 1, 8.0),
                        ):
                            relative = f"images/{identifier}/{when}-drift-{k + 1}.png"
                            _snapshot(directory / relative, offset * (k + 1) / 2)
                            cell.snapshots.append(
                                {"trial": trial, "label": f"{when} drift {k + 1}", "file": relative}
                            )
                (directory / "cells" / f"{identifier}.json").write_text(cell.to_json())
    manifest = {
        "suite": suite,
        "suite_hash": "synthetic",
        "suite_definition": f"name: {suite}\n# synthetic results for the report tests\n",
        "cells": expected,
        "versions": {"numpy": np.__version__},
        "git_revision": None,
        "started": "2026-01-01T00:00:00+00:00",
        "finished": None if skip else "2026-01-01T00:10:00+00:00",
        "host": "synthetic",
    }
    (directory / "manifest.json").write_text(json.dumps(manifest, indent=2))
    return directory


def write_paper_results(directory: Path, *, seeds: int = 3, n_trials: int = 600) -> Path:
    """A synthetic `paper` suite: one stationary scenario, the seed's four learners."""
    return write_results(
        directory,
        suite="paper",
        scenarios=("stationary",),
        learners=("nested", "nested-ff", "kohonen", "mlp", "oracle"),
        seeds=seeds,
        n_trials=n_trials,
    )


if __name__ == "__main__":
    target = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/synthetic-results")
    if len(sys.argv) > 2 and sys.argv[2] == "paper":
        write_paper_results(target)
    else:
        write_results(target, skip=("camera-ramp__mlp__2",), fail=("stationary__kohonen__1",))
    print(target)
