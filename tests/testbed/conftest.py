"""Fixtures of the runner, store and CLI tests (helpers are in ``run_helpers``)."""

from __future__ import annotations

import subprocess

import pytest

from tests.testbed.run_helpers import REPO_ROOT, kill_session, start_run


@pytest.fixture(scope="module", autouse=True)
def helpers_importable():
    """The repository root on sys.path, so suites can name the helper learners by import
    path here and in spawned workers (which start with the parent's sys.path)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.syspath_prepend(str(REPO_ROOT))
        yield


@pytest.fixture
def cli():
    """Start ``testbed run`` in a subprocess: ``cli(suite, out, *options, env=...)``.

    Runs still alive at teardown (a failed test), and any process left in their sessions,
    are killed, so no gated run outlives its test.
    """
    started: list[subprocess.Popen] = []

    def start(*args, **kwargs):
        process = start_run(*args, **kwargs)
        started.append(process)
        return process

    yield start
    for process in started:
        kill_session(process)
