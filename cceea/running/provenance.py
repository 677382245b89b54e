"""Provenance: what made a results folder, written beside it as ``provenance.json``.

It records the project version, the git commit of the code that ran and whether its tree had uncommitted
changes, Python and the versions of the packages that decide the numbers, the machine (CPU model, cores,
host), the command line and working directory, and the start and end times (UTC, ISO 8601). A run writes
it when it starts (``ended`` null) and again when it ends, so a killed run still says what it was.
"""

from __future__ import annotations

import functools
import json
import os
import platform
import shlex
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

__all__ = ["PACKAGES", "collect", "now", "write_provenance"]

#: Packages whose versions are recorded (those absent are recorded as null).
PACKAGES = ("numpy", "numba", "deap", "pymc", "scipy", "multiprocess", "pyyaml", "tqdm", "ray", "submitit")

_ROOT = Path(__file__).resolve().parents[1]


def now() -> str:
    """The current UTC time, ISO 8601 with seconds."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(_ROOT), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout if out.returncode == 0 else None


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _version(name: str) -> str | None:
    from importlib import metadata

    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


@functools.lru_cache(maxsize=1)
def _static() -> dict[str, Any]:
    # Cached: git and /proc are read once per process, so a sweep's many folders cost one lookup.
    commit = _git("rev-parse", "HEAD")
    # tracked files only: a virtualenv, caches or the docs' command outputs beside the checkout change no code
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {
        "project": "cceea",
        "version": _version("cceea"),
        "git_commit": commit.strip() if commit else None,
        "git_dirty": bool(status.strip()) if status is not None else None,
        "source": str(_ROOT),
        "python": platform.python_version(),
        "packages": {name: _version(name) for name in PACKAGES},
        "machine": {"cpu": _cpu_model(), "cores": os.cpu_count(), "host": platform.node(),
                    "platform": platform.platform()},
    }


def collect(started: str, ended: str | None = None, command: list[str] | None = None) -> dict[str, Any]:
    """The provenance record of a folder whose work began at ``started`` (and ended at ``ended``)."""
    return {**_static(), "command": shlex.join(command if command is not None else _command_line()),
            "cwd": os.getcwd(), "started": started, "ended": ended}


def _command_line() -> list[str]:
    # ``python -m cceea.sweep x`` leaves the module's file path in argv[0]; write it back as typed.
    argv = list(sys.argv) or [""]
    first = Path(argv[0])
    if first.suffix == ".py" and first.resolve().is_relative_to(_ROOT):
        # the module's dotted name is its path from the folder that holds the package (cceea/run.py: cceea.run)
        module = ".".join(first.resolve().relative_to(_ROOT.parent).with_suffix("").parts)
        return ["python", "-m", module.removesuffix(".__main__"), *argv[1:]]
    return argv


def write_provenance(folder: str | Path, started: str, ended: str | None = None,
                     command: list[str] | None = None) -> dict[str, Any]:
    """Write ``folder/provenance.json`` (atomically) and return what was written."""
    from cceea.running.results import write_atomic

    record = collect(started, ended, command)
    write_atomic(Path(folder) / "provenance.json", json.dumps(record, indent=2) + "\n", durable=False)
    return record
