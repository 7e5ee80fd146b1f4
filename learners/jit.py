"""numba's ``njit`` with an on-disk cache that is never stale and works read-only too.

``cache=True`` makes numba write compiled machine code to disk and load it in later
processes. numba keys a cached kernel on its own source file only, not on the modules
whose functions and constants it compiles in (the detector of ``learners.change_detection``
and the constants of ``learners.shrinkage`` are compiled into the nested network's
kernels), so an edit there would load stale code. This module therefore points numba,
before it is imported, at a cache directory named by a hash of the kernel sources
(``kernel_sources``): every module of this package that imports it, and every module of
the package those import, transitively, as their import statements say (no hand-kept
list). The directory is ``learners/__pycache__/numba-<hash>`` when writable, else a
per-user temporary directory, under ``NUMBA_CACHE_DIR`` when that is set. If none is
writable numba compiles in memory on every run (slower start, same results). Each edit of
the kernels makes a new directory, so when one is made the oldest of its siblings are
removed, keeping the ``KEEP_STALE`` most recently written (another branch's, say).

Compiling the kernels takes tens of seconds (the README's River example ran 18 s with an
empty cache, 3.5 s with a warm one, on 2 cores), so the first time a process compiles one
of this package's kernels, rather than loading it from the cache, it prints one line saying
so to stderr (``COMPILE_NOTE``). Loading from the cache says nothing.
"""

from __future__ import annotations

import ast
import hashlib
import os
import re
import shutil
import sys
import tempfile
from pathlib import Path

PACKAGE = Path(__file__).parent

#: Cache directories of other kernel sources kept when a new one is made.
KEEP_STALE = 3
_CACHE_NAME = re.compile(r"numba-[0-9a-f]{16}")


def _imported_modules(path: Path, package: str) -> set[str]:
    """Names of the modules of ``package`` that the module at ``path`` imports."""
    found = set()
    for node in ast.walk(ast.parse(path.read_bytes(), filename=str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # a relative import, within the package
                base = f"{package}.{base}" if base else package
            # ``from learners import jit`` imports a module, ``from learners.jit import
            # njit`` one too: the imported name may be a module, so both are taken.
            names = [base, *(f"{base}.{alias.name}" for alias in node.names)]
        else:
            continue
        for name in names:
            head, _, rest = name.partition(".")
            if head == package and rest:
                found.add(rest.split(".")[0])
    return found


def kernel_sources(package: Path = PACKAGE) -> list[Path]:
    """The package's modules that compile kernels (they import this module) and every
    module of the package they import, transitively; sorted by name."""
    modules = {path.stem: path for path in package.glob("*.py")}
    imports = {
        stem: _imported_modules(path, package.name) & set(modules) for stem, path in modules.items()
    }
    wanted = {stem for stem, used in imports.items() if "jit" in used} | {"jit"}
    pending = list(wanted)
    while pending:
        for used in imports[pending.pop()] - wanted:
            wanted.add(used)
            pending.append(used)
    wanted.discard("__init__")  # run on import, but nothing in it is compiled in
    return [modules[stem] for stem in sorted(wanted)]


def cache_key(package: Path = PACKAGE) -> str:
    """Hash of the kernel sources' names and contents (it names the cache directory)."""
    digest = hashlib.sha256()
    for path in kernel_sources(package):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def _writable(directory: Path) -> bool:
    try:
        directory.mkdir(parents=True, exist_ok=True)
        probe = directory / f".probe-{os.getpid()}"
        probe.touch()
        probe.unlink()
    except OSError:
        return False
    return True


def prune_stale_caches(parent: Path, current: str, keep: int = KEEP_STALE) -> list[Path]:
    """Remove the cache directories in ``parent`` other than ``current`` and the ``keep``
    most recently written; return what was removed. Only names this module makes are
    touched; one that another process removes first, or that cannot be removed, is skipped."""
    others = []
    for path in parent.iterdir():
        if _CACHE_NAME.fullmatch(path.name) and path.name != current:
            try:
                others.append((path.stat().st_mtime, path))
            except OSError:  # removed meanwhile by another process
                continue
    others.sort(reverse=True)
    removed = []
    for _, path in others[keep:]:
        shutil.rmtree(path, ignore_errors=True)
        if not path.exists():
            removed.append(path)
    return removed


def _choose_cache_dir() -> None:
    here = PACKAGE
    leaf = f"numba-{cache_key(here)}"
    user = os.getuid() if hasattr(os, "getuid") else "user"
    given = os.environ.get("NUMBA_CACHE_DIR")
    candidates = [Path(given) / leaf] if given else []
    candidates += [
        here / "__pycache__" / leaf,
        Path(tempfile.gettempdir()) / f"oscar-{user}" / leaf,
    ]
    for directory in candidates:
        new = not directory.exists()
        if _writable(directory):
            if new:
                prune_stale_caches(directory.parent, leaf)
            os.environ["NUMBA_CACHE_DIR"] = str(directory)
            # numba reads the variable when it is first imported; if something imported
            # it before this module, its setting is updated (else kernels compiled after
            # would be cached next to their sources, keyed on their own file alone).
            config = sys.modules.get("numba.core.config")
            if config is not None:
                config.CACHE_DIR = str(directory)
            return


_choose_cache_dir()

from numba import njit  # noqa: E402
from numba.core import event  # noqa: E402
from numba.extending import register_jitable  # noqa: E402

__all__ = ["njit", "register_jitable"]

#: Printed to stderr, once per process, when a kernel of this package is compiled.
COMPILE_NOTE = (
    "oscar-testbed: compiling the learners' numba kernels, once after an install or an edit "
    "(tens of seconds; later runs load them from the cache)"
)


class _CompileNote(event.Listener):
    """Prints ``COMPILE_NOTE`` on the first compilation of one of this package's kernels.

    numba sends the ``numba:compile`` event only when it compiles, not when it loads a
    kernel from the disk cache."""

    said = False

    def on_start(self, event_: event.Event) -> None:
        if self.said:
            return
        function = getattr(event_.data["dispatcher"], "py_func", None)
        source = getattr(getattr(function, "__code__", None), "co_filename", "")
        if source and Path(source).resolve().parent == PACKAGE.resolve():
            self.said = True
            print(COMPILE_NOTE, file=sys.stderr, flush=True)

    def on_end(self, event_: event.Event) -> None:
        pass


event.register("numba:compile", _CompileNote())
