"""Deliberate, realistic bugs that the learning-quality guard must catch.

Each ``Break`` is an exact edit of the source (the text must occur exactly once, so an edit
that no longer applies fails loudly instead of testing nothing) and the learners it can
affect. ``python -m tests.quality breaks`` applies each to a copy of HEAD's tree, runs
the guard there on those learners and writes what it found to the manual
(``docs/measurements/quality-breaks.md``).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from tests.quality.guard import ROOT

NESTED = ("nested", "nested-frozen")


@dataclass(frozen=True)
class Break:
    """One deliberate bug.

    Attributes:
        name: short name.
        description: what it does, as a user would see the bug.
        learners: the labels whose cells it can change.
        edits: (file, text, replacement) triples; each text occurs exactly once.
    """

    name: str
    description: str
    learners: tuple[str, ...]
    edits: tuple[tuple[str, str, str], ...]


BREAKS = (
    Break(
        "root-chops",
        "every confirmed change chops the whole tree down to its root (no local chop, and no "
        "refresh that keeps the partition)",
        NESTED,
        (
            (
                "learners/nested_tree.py",
                "return self.respond(ancestors[-1], max(onset, raised))",
                "return self.chop(0, max(onset, raised))",
            ),
            (
                "learners/nested_core.py",
                "self.respond(alarm_node, self.detectors.onset(alarm_node))",
                "self.chop(0, self.detectors.onset(alarm_node))",
            ),
        ),
    ),
    Break(
        "no-chop",
        "the chop switched off (the default of `chop` flipped)",
        NESTED,
        (("learners/nested.py", "chop: bool = True,", "chop: bool = False,"),),
    ),
    Break(
        "lwpr-no-forgetting",
        "LWPR's forgetting dropped (lambda 1 - 1e-9 from the start: 1 itself is refused)",
        ("lwpr",),
        (
            ("learners/lwpr.py", "init_lambda: float = 0.999,", "init_lambda: float = 1 - 1e-9,"),
            (
                "learners/lwpr.py",
                "final_lambda: float = 0.99999,",
                "final_lambda: float = 1 - 1e-9,",
            ),
        ),
    ),
    Break(
        "kohonen-rate-halved",
        "the Kohonen net's output learning rates halved",
        ("kohonen",),
        (
            (
                "learners/kohonen.py",
                "output_rate_initial: float = 0.5,",
                "output_rate_initial: float = 0.25,",
            ),
            (
                "learners/kohonen.py",
                "output_rate_final: float = 0.2,",
                "output_rate_final: float = 0.1,",
            ),
        ),
    ),
    Break(
        "adjustment-sign",
        "the input adjustment's sign flipped: the virtual target's image x mirrored",
        ("nested", "mlp", "kohonen"),
        (
            (
                "testbed/samples.py",
                "(pose_i.x * s_i - x_j * s_j) / depth",
                "(x_j * s_j - pose_i.x * s_i) / depth",
            ),
        ),
    ),
    Break(
        "quorum-of-one",
        "the detector's quorum dropped to one alarm (a chop on the no-drift control)",
        NESTED,
        (("learners/nested.py", "detector_quorum: int = 3,", "detector_quorum: int = 1,"),),
    ),
    Break(
        "stale-alarms-count",
        "alarms raised before the change, or whose node no longer errs, count towards a quorum",
        NESTED,
        (
            (
                "learners/change_detection.py",
                "and state[LATEST] > parameters[DELTA]\n        and state[RAISED] >= since",
                "and True",
            ),
        ),
    ),
    Break(
        "nested-split-coarse",
        "the nested network's split threshold ten times higher (a coarser tree)",
        NESTED,
        (
            (
                "learners/nested.py",
                "split_threshold_relative: float = 1e-3,",
                "split_threshold_relative: float = 1e-2,",
            ),
        ),
    ),
    Break(
        "mlp-window-halved",
        "the MLP trains on half its sliding window",
        ("mlp",),
        (("learners/mlp.py", "window: int = 1000,", "window: int = 500,"),),
    ),
)


def apply(directory: Path, edits) -> None:
    """Apply the edits to the copy in ``directory``."""
    for file, text, replacement in edits:
        path = directory / file
        source = path.read_text()
        if source.count(text) != 1:
            raise ValueError(f"{file}: {text!r} occurs {source.count(text)} times, not once")
        path.write_text(source.replace(text, replacement))


def copy_tree(target: Path) -> None:
    """HEAD's tree (the committed source, reference and suites) exported to ``target``."""
    target.mkdir(parents=True)
    archive = subprocess.run(["git", "archive", "HEAD"], cwd=ROOT, capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(target)], input=archive.stdout, check=True)


def run_break(item: Break, workers: int | None) -> list[str]:
    """The guard's findings on a copy of the source with ``item`` applied."""
    with tempfile.TemporaryDirectory(prefix=f"quality-{item.name}-") as scratch:
        copy = Path(scratch) / "src"
        copy_tree(copy)
        apply(copy, item.edits)
        report = Path(scratch) / "findings.json"
        command = [sys.executable, "-m", "tests.quality", "check", "--out",
                   str(Path(scratch) / "results"), "--json", str(report),
                   "--learners", *item.learners]  # fmt: skip
        if workers:
            command += ["--workers", str(workers)]
        done = subprocess.run(command, cwd=copy, capture_output=True, text=True)
        if not report.exists():
            raise RuntimeError(f"break {item.name}: the guard did not run:\n{done.stderr}")
        return json.loads(report.read_text())["findings"]
