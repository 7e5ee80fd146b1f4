"""The wheel: it builds, holds everything a run needs, and works installed on its own.

``python -m build`` makes the sdist and, from it, the wheel (so the sdist is checked too).
The wheel must hold every package, every shipped suite, the licence and the ``testbed``
entry point. Then it is installed without dependencies into a fresh virtual environment
whose only other packages are this environment's third-party ones (a ``.pth`` file; the
project itself is importable only from the wheel), and outside the repository ``testbed
--version``, ``testbed list``, ``testbed validate quick`` and a fast-camera run of a copy of
the shipped ``quick`` suite (one seed) must work, importing the installed copy.
"""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import zipfile
from importlib.metadata import version
from pathlib import Path

import pytest

REPOSITORY = Path(__file__).resolve().parents[2]
PACKAGES = ("testbed", "plants", "learners", "scenarios", "reports")


def _run(command: list[str], cwd: Path, env=None, timeout: float = 900) -> str:
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip
    assert done.returncode == 0, f"{command}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done.stdout


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    command = [sys.executable, "-m", "build", "--outdir", str(out), str(REPOSITORY)]
    done = subprocess.run(command, cwd=REPOSITORY, capture_output=True, text=True, timeout=900)
    printed = done.stdout + done.stderr
    assert done.returncode == 0, f"{command}:\n{printed[-6000:]}"
    # setuptools deprecates the table form of project.license (PEP 639): the build is clean.
    assert "deprecated" not in printed.lower(), printed
    (built,) = out.glob("*.whl")
    return built


@pytest.mark.slow
def test_the_wheel_holds_the_packages_suites_licence_and_entry_point(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    for package in PACKAGES:
        assert f"{package}/__init__.py" in names, package
    shipped = sorted(p.name for p in (REPOSITORY / "scenarios" / "suites").glob("*.yaml"))
    assert shipped and all(f"scenarios/suites/{name}" in names for name in shipped)
    assert any(name.endswith("/LICENSE") for name in names)
    metadata = next(n for n in names if n.endswith(".dist-info/METADATA"))
    fields = zipfile.ZipFile(wheel).read(metadata).decode().splitlines()
    assert "License-Expression: BSD-3-Clause" in fields and "License-File: LICENSE" in fields
    entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    assert "testbed = testbed.cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()
    assert not any(name.startswith(("tests/", "docs/", "benchmarks/")) for name in names)


@pytest.mark.slow
def test_the_installed_wheel_lists_validates_and_runs_a_copy_of_a_shipped_suite(wheel, tmp_path):
    environment = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", str(environment)], tmp_path)
    python = environment / "bin" / "python"
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                     tmp_path).strip())  # fmt: skip
    # Third-party packages from this environment (drake, numpy, ...), after the venv's own.
    (site / "dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    _run([str(python), "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", str(wheel)],
         tmp_path)  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    testbed = str(environment / "bin" / "testbed")
    work = tmp_path / "work"
    work.mkdir()

    location = _run([str(python), "-c", "import scenarios; print(scenarios.__file__)"], work, env)
    assert Path(location.strip()).is_relative_to(site), location
    assert _run([testbed, "--version"], work, env).split() == ["testbed", version("oscar-testbed")]
    listing = _run([testbed, "list"], work, env)
    assert "quick" in listing and "link_wear" in listing and "nested" in listing
    assert "valid suite 'quick'" in _run([testbed, "validate", "quick"], work, env)

    suites = Path(location.strip()).parent / "suites"
    copy = work / "quick-copy.yaml"
    text = (suites / "quick.yaml").read_text(encoding="utf-8")
    assert "seeds: 2\n" in text
    copy.write_text(text.replace("seeds: 2\n", "seeds: 1\n"), encoding="utf-8")
    printed = _run([testbed, "run", str(copy), "--fast-camera", "--workers", "1", "--quiet",
                    "--out", str(work / "results")], work, env)  # fmt: skip
    assert "6 cells computed" in printed and "0 failed" in printed
    assert (work / "results" / "report" / "report.html").stat().st_size > 10_000


def test_the_citation_gives_the_packages_version():
    citation = (REPOSITORY / "CITATION.cff").read_text(encoding="utf-8")
    assert f"\nversion: {version('oscar-testbed')}\n" in citation
    assert "The locally linear Nested Network for robot manipulation" in citation
