"""Keep numba's on-disk cache of this package's kernels consistent with their sources.

numba's ``cache=True`` checks only the file that defines a function: ``play_teams`` (rover/teams.py) compiles
``first_paying_prefix`` (rover/rewards.py) into itself, and its cache stays valid when only rewards.py changes, so a
``git pull`` that edits one kernel file can leave another running the old code with no error. On import
(``domains/__init__.py`` imports this module first), :func:`drop_stale_cache` compares a digest of every
source file of the package with the one recorded beside the cache, and deletes the cache files when they
differ; the next call recompiles. Only numba's default cache location (``__pycache__`` beside the sources)
is handled; with ``NUMBA_CACHE_DIR`` set, clear that folder after changing a kernel.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["sources_digest", "drop_stale_cache"]

_MARKER = "kernel_sources.sha256"


def sources_digest(package: Path) -> str:
    """SHA-256 over the relative names and bytes of every ``*.py`` file in ``package`` and its subpackages."""
    h = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        h.update(path.relative_to(package).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def drop_stale_cache(package: Path) -> bool:
    """Delete the numba cache files of ``package`` and its subpackages if the sources changed since they were
    written (one digest over the whole tree: a kernel in one subpackage compiles in kernels of another).

    Returns whether files were deleted. Never raises for a read-only or missing cache folder: numba then
    compiles in memory as it would anyway.
    """
    cache = package / "__pycache__"
    digest = sources_digest(package)
    marker = cache / _MARKER
    try:
        if marker.read_text().strip() == digest:
            return False
    except OSError:
        pass
    dropped = False
    try:
        cache.mkdir(exist_ok=True)
        caches = [cache, *(p / "__pycache__" for p in package.rglob("*") if p.is_dir() and p.name != "__pycache__")]
        for path in [f for c in caches for f in (*c.glob("*.nbi"), *c.glob("*.nbc"))]:
            path.unlink(missing_ok=True)
            dropped = True
        tmp = cache / f"{_MARKER}.{os.getpid()}"
        tmp.write_text(digest + "\n")
        tmp.replace(marker)  # atomic, so a concurrent import reads a whole digest or none
    except OSError:
        pass
    return dropped


drop_stale_cache(Path(__file__).parent)
