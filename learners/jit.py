"""numba's ``njit`` with an on-disk cache that works from a read-only checkout too.

``cache=True`` makes numba write the compiled machine code next to the source file
(``__pycache__``) and load it in later processes. When that directory is not writable (an
installed package, a read-only CI checkout) and ``NUMBA_CACHE_DIR`` is unset, this module
points numba at a per-user temporary directory instead, before numba is imported; if even
that fails numba compiles in memory on every run (slower start, same results).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _writable(directory: Path) -> bool:
    try:
        directory.mkdir(parents=True, exist_ok=True)
        probe = directory / f".probe-{os.getpid()}"
        probe.touch()
        probe.unlink()
    except OSError:
        return False
    return True


def _choose_cache_dir() -> None:
    if os.environ.get("NUMBA_CACHE_DIR") or _writable(Path(__file__).parent / "__pycache__"):
        return
    user = os.getuid() if hasattr(os, "getuid") else "user"
    fallback = Path(tempfile.gettempdir()) / f"oscar-testbed-numba-{user}"
    if _writable(fallback):
        os.environ["NUMBA_CACHE_DIR"] = str(fallback)


_choose_cache_dir()

from numba import njit  # noqa: E402

__all__ = ["njit"]
