"""Keep numba's on-disk cache of this package's kernels consistent with their sources.

numba's ``cache=True`` checks only the file that defines a function: ``play_teams`` (dynamics.py) compiles
``team_rewards_into`` (rover.py) into itself, and its cache stays valid when only rover.py changes, so a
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
    """SHA-256 over the names and bytes of every ``*.py`` file directly in ``package``."""
    h = hashlib.sha256()
    for path in sorted(package.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def drop_stale_cache(package: Path) -> bool:
    """Delete ``package/__pycache__``'s numba cache files if the sources changed since they were written.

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
        for path in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            path.unlink(missing_ok=True)
            dropped = True
        tmp = cache / f"{_MARKER}.{os.getpid()}"
        tmp.write_text(digest + "\n")
        tmp.replace(marker)  # atomic, so a concurrent import reads a whole digest or none
    except OSError:
        pass
    return dropped


drop_stale_cache(Path(__file__).parent)
