"""The error type of a bad config, at the bottom of the import graph so that every module may raise it.

:mod:`cceea.running.config` re-exports it (``from cceea.running.config import ConfigError``), as do the errors
derived from
it (:class:`cceea.running.results.CheckpointError`, :class:`cceea.running.results.FolderBusy`, ...).
"""

from __future__ import annotations

__all__ = ["ConfigError"]


class ConfigError(ValueError):
    """A config problem, reported as one line naming the key."""
