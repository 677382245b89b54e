"""The results folder: atomic writes, the per-seed CSVs and checkpoints, and reading them back.

Layout of ``results/<name>/``::

    config.yaml                the resolved config (every key, defaults filled in)
    summary.json               one entry per seed: final and best champion G, generations, wall time
    seed_<k>/progress.csv      one row per generation (see cceea.metrics.PROGRESS_METRICS)
    seed_<k>/posterior.csv     generation, rover, type, mean (selectors with a posterior: dmcs)
    seed_<k>/target_posterior.csv  rover, type, probability: the oracle's proposal on the test worlds
    seed_<k>/checkpoint.pkl    everything needed to resume the seed bit-identically

Every file is written to a temporary name in the same folder and renamed over the old one, so a killed run
leaves either the old file or the new one, never a torn one. Floats are written with ``repr``, which reads
back to the same bits. Only the ``seconds`` column depends on the machine.
"""

from __future__ import annotations

import csv
import json
import os
import pickle
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cceea.metrics import PROGRESS_FIELDS

__all__ = ["write_atomic", "write_progress", "write_posterior", "write_target_posterior", "save_checkpoint",
           "load_checkpoint", "read_progress", "read_posterior", "read_target_posterior", "seed_dir",
           "write_config", "write_summary"]


def write_atomic(path: Path, data: bytes | str, durable: bool = True) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    The rename alone means a killed process leaves the old file or the new one. ``durable`` also fsyncs
    the data first, which only a power cut needs and which costs milliseconds: checkpoints use it, the
    per-generation progress file does not.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
            f.flush()
            if durable:
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def seed_dir(out: Path, k: int) -> Path:
    return Path(out) / f"seed_{k}"


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float | np.floating):
        return repr(float(v))
    return str(v)


PROGRESS_HEADER = ",".join(PROGRESS_FIELDS) + "\n"


def progress_line(row: dict[str, Any]) -> str:
    """One ``progress.csv`` line (with its newline) for a progress row."""
    return ",".join(_cell(row[f]) for f in PROGRESS_FIELDS) + "\n"


def write_progress(path: Path, rows: list[dict[str, Any]], lines: list[str] | None = None) -> None:
    """Write ``progress.csv`` for ``rows``; ``lines`` may hold the already formatted lines of a prefix of
    them (it is extended in place), so a long run does not format every row every generation."""
    lines = [] if lines is None else lines
    lines.extend(progress_line(row) for row in rows[len(lines):])
    write_atomic(path, PROGRESS_HEADER + "".join(lines), durable=False)


def write_posterior(path: Path, posteriors: list[np.ndarray], lines: list[str] | None = None) -> None:
    """Write ``posterior.csv`` (generation, rover, type, mean); ``lines`` caches the formatted text of the
    generations already written (one string per generation, extended in place)."""
    lines = [] if lines is None else lines
    for g in range(len(lines), len(posteriors)):
        p = posteriors[g]
        lines.append("".join(f"{g},{r},{t},{float(p[r, t])!r}\n"
                             for r in range(p.shape[0]) for t in range(p.shape[1])))
    write_atomic(path, "generation,rover,type,mean\n" + "".join(lines))


def write_target_posterior(path: Path, target: np.ndarray) -> None:
    lines = ["rover,type,probability"]
    for r in range(target.shape[0]):
        for t in range(target.shape[1]):
            lines.append(f"{r},{t},{float(target[r, t])!r}")
    write_atomic(path, "\n".join(lines) + "\n")


def read_target_posterior(path: Path) -> np.ndarray | None:
    """``target_posterior.csv`` as an array (rovers, types), or None when the file is missing or empty."""
    path = Path(path)
    if not path.is_file():
        return None
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        return None
    r, t = data[:, 0].astype(int), data[:, 1].astype(int)
    out = np.zeros((r.max() + 1, t.max() + 1))
    out[r, t] = data[:, 2]
    return out


def write_config(out: Path, cfg: dict, notes: list[str] | None = None) -> None:
    """Write the resolved config as ``config.yaml``; each of ``notes`` becomes a comment line at the top."""
    header = "".join(f"# {line}\n" for line in notes or [])
    write_atomic(Path(out) / "config.yaml", header + yaml.safe_dump(cfg, sort_keys=False))


def write_summary(out: Path, summary: dict) -> None:
    write_atomic(Path(out) / "summary.json", json.dumps(summary, indent=2) + "\n")


def save_checkpoint(path: Path, state: dict) -> None:
    write_atomic(path, pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))


def load_checkpoint(path: Path) -> dict:
    with open(path, "rb") as f:
        return pickle.load(f)


def read_progress(path: Path) -> dict[str, np.ndarray]:
    """``progress.csv`` as columns of floats (NaN where a generation was not scored on the test worlds)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) if r[k] != "" else np.nan for r in rows]) for k in PROGRESS_FIELDS}


def read_posterior(path: Path) -> np.ndarray:
    """``posterior.csv`` as an array (generations, rovers, types)."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        return np.zeros((0, 0, 0))
    g, r, t = (data[:, i].astype(int) for i in range(3))
    out = np.zeros((g.max() + 1, r.max() + 1, t.max() + 1))
    out[g, r, t] = data[:, 3]
    return out
