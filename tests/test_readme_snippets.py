"""Every snippet of the README runs as written.

The README's fenced blocks are run in order in a fresh directory that holds a link to the
repository's ``examples/`` (the tour runs from the repository root, where ``examples/`` is),
with the environment's ``testbed`` first on ``PATH``: ``sh`` blocks with bash (``set -e``, so
any failing command fails the test), ``python`` blocks with this interpreter. The fast test
leaves out the commands that run suites (``testbed run``, ``testbed compare``, ``make``,
installs) and the Python that reads their results; the slow test runs the whole tour.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from reports.metrics import RecoveryCriterion
from reports.tidy import tidy_tables

REPOSITORY = Path(__file__).resolve().parent.parent
README = (REPOSITORY / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"^```(\w+)\n(.*?)^```", README, flags=re.DOTALL | re.MULTILINE)
#: Commands a user runs but a test cannot (make builds .venv; installs need the network) or
#: that run suites (the slow test runs those).
NEVER = re.compile(r"^\s*(make |python -m venv|pip |\.venv/bin/pip )")
EXPENSIVE = re.compile(r"^\s*(PYTHONPATH=\S+ )?testbed (run|compare|report|replay)\b")


def _environment() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    return env


def _shell(code: str, *, runs: bool) -> str:
    lines = [line for line in code.splitlines() if not NEVER.match(line)]
    if not runs:
        lines = [line for line in lines if not EXPENSIVE.match(line)]
    return "set -euo pipefail\n" + "\n".join(lines) + "\n"


def _needs_a_run(code: str) -> bool:
    return "results/" in code


def _tour(directory: Path, *, runs: bool) -> list[str]:
    """Run the README's blocks in order in ``directory``; what each printed."""
    (directory / "examples").symlink_to(REPOSITORY / "examples")
    outputs = []
    for language, code in BLOCKS:
        if language == "sh":
            command = ["bash", "-c", _shell(code, runs=runs)]
        elif language == "python":
            if _needs_a_run(code) and not runs:
                continue
            command = [sys.executable, "-c", code]
        else:
            continue
        done = subprocess.run(
            command, cwd=directory, env=_environment(), capture_output=True, text=True,
            timeout=1800,
        )  # fmt: skip
        assert done.returncode == 0, f"README block failed:\n{code}\n{done.stdout}\n{done.stderr}"
        outputs.append(done.stdout)
    return outputs


def test_the_readme_is_a_short_front_door():
    lines = README.splitlines()
    assert len(lines) <= 260, f"{len(lines)} lines"
    assert "make demo" in README and "make test" in README and "make docs" in README
    for word in ("/tmp", "session", "DESIGN"):
        assert word not in README, word
    assert (REPOSITORY / "docs/images/report-first-screen.png").stat().st_size > 10_000


def test_the_readme_learner_is_the_example_file_verbatim():
    example = (REPOSITORY / "examples" / "my_learner.py").read_text(encoding="utf-8")
    quoted = [code for language, code in BLOCKS if language == "python" and "class " in code]
    assert quoted == [example]


def test_the_readme_snippets_run_without_the_suite_runs(tmp_path):
    outputs = _tour(tmp_path, runs=False)
    printed = "".join(outputs)
    assert "valid suite 'my-study'" in printed
    assert "valid suite 'my-learner'" in printed
    assert "testbed " in printed  # --version
    assert (tmp_path / "my-study-b.yaml").read_text().count("anneal_samples: 1000") == 1
    # The own-learner suite leaves room to measure recovery: at least 4 windows of W trials
    # after its drift (at trial 150 of 200, no learner's median recovered before the end).
    for name in ("my-learner", "my-study"):
        suite = yaml.safe_load((tmp_path / f"{name}.yaml").read_text())
        (scenario,) = suite["scenarios"]
        last = max(int(drift["schedule"]["at"]) for drift in scenario["perturbations"]
                   if "at" in drift["schedule"])  # fmt: skip
        assert suite["trials"] - last >= 4 * RecoveryCriterion().window, name


@pytest.mark.slow
def test_the_whole_readme_tour_runs(tmp_path):
    _tour(tmp_path, runs=True)
    assert (tmp_path / "results/my-study/report/report.html").stat().st_size > 10_000
    assert (tmp_path / "results/my-learner/report/report.html").exists()
    observations = tidy_tables(tmp_path / "results/my-learner").observations
    recovery = observations[
        (observations.learner == "nested") & (observations.metric == "t_rec_common")
    ]
    assert len(recovery) == 2 and not recovery.censored.any()  # the README says it recovers
    assert (tmp_path / "results/my-study-b/comparison/comparison.html").exists()


#: A kernel of another package compiled first (no note), then one of the learners'.
_COMPILE = """
import numpy as np
from numba import njit

@njit(cache=False)
def elsewhere(x):
    return x + 1.0

elsewhere(1.0)
from learners import kohonen_core

print(kohonen_core._winner(np.zeros(2), np.ones((3, 2))))
"""


def test_compiling_the_kernels_is_announced_once_and_loading_them_is_not(tmp_path):
    """The README's River example compiles the nested network's kernels on first use (18 s
    when written) and said nothing meanwhile: the first compilation of a learners kernel in a
    process prints learners.jit.COMPILE_NOTE once to stderr; a run that loads the kernels
    from the disk cache prints nothing."""
    from learners.jit import COMPILE_NOTE

    env = {**_environment(), "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    command = [sys.executable, "-c", _COMPILE]
    options = {"cwd": REPOSITORY, "env": env, "capture_output": True, "text": True}
    runs = [subprocess.run(command, timeout=300, check=True, **options) for _ in range(2)]
    assert [run.stdout for run in runs] == ["0\n", "0\n"]
    assert runs[0].stderr.splitlines().count(COMPILE_NOTE) == 1, runs[0].stderr
    assert COMPILE_NOTE not in runs[1].stderr, runs[1].stderr  # loaded from the cache
