"""The results folder: atomic writes, the per-seed CSVs and checkpoints, and reading them back.

Layout of ``results/<name>/``::

    config.yaml                the resolved config (every key, defaults filled in)
    summary.json               one entry per seed: final and best champion G, generations, wall time
    seed_<k>/progress.csv      one row per generation (see cceea.loop.metrics.PROGRESS_METRICS)
    seed_<k>/posterior.csv     generation, rover, type, mean (selectors with a posterior: dmcs)
    seed_<k>/target_posterior.csv  rover, type, probability: the oracle's proposal on the test worlds
    seed_<k>/checkpoint.npz    everything needed to resume the seed bit-identically (see below)
    .lock, .seed_<k>.lock      lock files: which processes are using the folder (see :func:`lock_folder`)

Every file is written to a temporary name in the same folder and renamed over the old one, so a killed run
leaves either the old file or the new one, never a torn one. Floats are written with ``repr``, which reads
back to the same bits. Only the ``seconds`` column depends on the machine. Files get the usual permissions
(``0666`` less the umask), as ``open`` would give them.

A checkpoint is an uncompressed ``.npz`` (numpy's zip of ``.npy`` arrays, read with ``allow_pickle=False``,
so reading one never runs code): the arrays of the state (populations, champion, posteriors, the
selector's arrays) plus one member ``__meta__`` holding UTF-8 JSON: the plain values of the state
(generation, progress rows, the selector's scalars, with references to the arrays) and what the run was:
the resolved config, the project version and the facts the config and seed derive (rover types, the
type distribution q, a SHA-256 fingerprint of the test worlds). Resuming compares all of them with the run
being resumed. Older ``checkpoint.pkl`` files (pickles) are still read, with a warning: unpickling a file
runs whatever code it names, so only resume folders you trust.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import io
import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cceea.loop.metrics import PROGRESS_FIELDS
from cceea.running.compat import (
    LATER_PROGRESS_FIELDS,
    LEGACY_CHECKPOINT,
    OLDER_CHECKPOINT_VERSIONS,
    read_pickle_checkpoint,
)
from cceea.running.config import ConfigError

__all__ = ["write_atomic", "make_out_folder",
           "remove_stale_temporaries", "write_progress", "write_posterior", "write_target_posterior",
           "save_checkpoint", "HistoryColumns", "load_checkpoint", "read_checkpoint", "checkpoint_meta",
           "checkpoint_path",
           "CHECKPOINT", "project_version", "LEGACY_CHECKPOINT", "CheckpointError", "FolderBusy", "FolderUnwritable",
           "lock_folder", "read_progress", "read_posterior", "read_target_posterior", "read_summary",
           "read_run_config", "read_text", "check_results_folder", "check_sweep_runs", "ResultFileError", "seed_dir",
           "write_config", "write_summary", "worlds_fingerprint"]

#: The checkpoint file of a seed folder (older versions' pickle, still read on resume: compat.LEGACY_CHECKPOINT).
CHECKPOINT = "checkpoint.npz"
_FORMAT = "cceea-checkpoint"
_FORMAT_VERSION = 2
_META = "__meta__"


class CheckpointError(ConfigError):
    """A checkpoint that cannot be read, or that belongs to another run (one line naming the file)."""


class FolderBusy(ConfigError):
    """Another process holds the results folder (or the seed) this run needs."""


class FolderUnwritable(ConfigError):
    """The results folder cannot be written (a read-only file system, a full disk, no permission)."""


def _umask() -> int:
    """The process umask, read without changing it where Linux allows (os.umask is set-and-return)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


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
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; a results file is shared like any other
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
            f.flush()
            if durable:
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):  # on a full or failing disk the old file stays and the copy goes
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename is None:
            exc.filename = str(path)  # a failed write() names no file; the caller's message should
        raise


def make_out_folder(out: Path, option: str = "--out") -> None:
    """Make the folder the file ``out`` is written in when it is missing and its own folder exists: one
    missing folder is made, a deeper missing path (more likely a typo) is refused. FolderUnwritable, one line
    naming ``option``, for that, for a part of the path that is a file, or a folder that cannot be made."""
    parent = Path(out).absolute().parent
    if any(p.exists() and not p.is_dir() for p in (parent, parent.parent)):
        raise FolderUnwritable(f"{option} {str(out)!r}: its folder cannot be created, a part of its path is a file")
    if not parent.parent.is_dir():
        raise FolderUnwritable(f"{option} {str(out)!r}: the folder {str(parent.parent)!r} does not exist (only the "
                               "last folder of the path is made; make the others first)")
    try:
        parent.mkdir(exist_ok=True)
    except OSError as exc:
        raise FolderUnwritable(f"{option} {str(out)!r}: its folder cannot be created: {exc.strerror or exc}") from None


def remove_stale_temporaries(folder: Path, names: tuple[str, ...] | None = None) -> list[Path]:
    """Delete the ``.<name>.*.tmp`` files :func:`write_atomic` leaves in ``folder`` when its process is killed
    mid-write (only those of the files ``names``, when given); the caller must hold the folder (no other writer
    can be using them). Links and folders are left alone. Returns what was removed."""
    removed = []
    patterns = [f".{name}.*.tmp" for name in names] if names is not None else [".*.tmp"]
    for tmp in (t for pattern in patterns for t in Path(folder).glob(pattern)):
        if tmp.is_file() and not tmp.is_symlink():
            with contextlib.suppress(OSError):
                tmp.unlink()
                removed.append(tmp)
    return removed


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
    # a row kept from before a later column existed has no value there: an empty cell
    return ",".join(_cell(row.get(f) if f in LATER_PROGRESS_FIELDS else row[f]) for f in PROGRESS_FIELDS) + "\n"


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
    """``target_posterior.csv`` as an array (rovers, types), or None when the file is missing or has no rows.

    ResultFileError, naming the file and the line, for a damaged file."""
    path = Path(path)
    if not path.is_file():
        return None
    data = _index_table(path, ("rover", "type"), "probability")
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


# ---------------------------------------------------------------------------------------------- locks


def _lock(path: Path, exclusive: bool, stack: contextlib.ExitStack, what: str) -> None:
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise FolderUnwritable(f"{what} cannot be written ({exc.strerror or exc}); a run writes its progress and "
                               "checkpoints there: copy the folder somewhere writable and use the copy") from None
    try:
        fcntl.flock(fd, (fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH) | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise FolderBusy(f"{what} is in use by another process (a run or sweep job writing there); wait for it "
                         "to finish or choose another folder") from None
    stack.callback(os.close, fd)  # closing the descriptor releases the lock


@contextlib.contextmanager
def lock_folder(out: Path, only_seeds: list[int] | None = None) -> Iterator[None]:
    """Hold the results folder ``out`` (which must exist) for the duration of the block.

    A whole run takes an exclusive lock on ``out/.lock``. A job of a sweep (``only_seeds``) takes a shared
    lock on ``out/.lock`` and an exclusive one on each ``out/.seed_<k>.lock`` (beside the seed folder, so
    that holds exactly the files a whole run writes): jobs on different seeds of one run
    proceed together, while a whole run and a job, or two jobs of one seed, exclude each other. Locks are
    ``flock`` locks, so the kernel drops them when the process dies. FolderBusy when one is held.
    """
    out = Path(out)
    with contextlib.ExitStack() as stack:
        _lock(out / ".lock", only_seeds is None, stack, f"results folder {str(out)!r}")
        for k in only_seeds or []:
            _lock(out / f".seed_{k}.lock", True, stack, f"seed folder {str(seed_dir(out, k))!r}")
        yield


# ---------------------------------------------------------------------------------------------- checkpoints


def checkpoint_path(seed_folder: Path) -> Path | None:
    """The checkpoint of a seed folder: ``checkpoint.npz``, else an older ``checkpoint.pkl``, else None."""
    for name in (CHECKPOINT, LEGACY_CHECKPOINT):
        p = Path(seed_folder) / name
        if p.is_file():
            return p
    return None


def project_version() -> str | None:
    from importlib import metadata

    try:
        return metadata.version("cceea")
    except metadata.PackageNotFoundError:
        return None


def worlds_fingerprint(worlds: list) -> str:
    """SHA-256 of the arrays and sizes of ``worlds``: equal exactly when the worlds are."""
    h = hashlib.sha256()
    for w in worlds:
        for a in (w.rover_types, w.start, w.poi_xy, w.poi_value, w.poi_radius, w.poi_need):
            a = np.ascontiguousarray(a)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        h.update(repr((float(w.world_size), int(w.steps), float(w.dmax))).encode())
    return h.hexdigest()


def checkpoint_meta(run: Any) -> dict[str, Any]:
    """What a checkpoint records about its run (a :class:`cceea.loop.coevolution.Coevolution`): the resolved config,
    the project version, the seed and the facts derived from them (rover types, q, the test worlds)."""
    return {
        "version": project_version(),
        "config": run.cfg,
        "seed": int(run.seed),
        "derived": {
            "rover_types": [int(t) for t in run.rover_types],
            "q": [float(x) for x in run.q],
            "test_worlds": worlds_fingerprint(run.test_worlds),
        },
    }


def _encode(obj: Any, arrays: dict[str, np.ndarray], where: str) -> Any:
    """``obj`` as JSON-able values, each numpy array replaced by a reference to a member of ``arrays``."""
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind not in "biuf":
            raise TypeError(f"checkpoint: {where} is an array of dtype {obj.dtype}; only numbers are stored")
        key = f"a{len(arrays)}"
        arrays[key] = obj
        return {"__array__": key}
    if isinstance(obj, dict):
        if not all(isinstance(k, str) for k in obj):
            raise TypeError(f"checkpoint: {where} has a key that is not a string")
        return {k: _encode(v, arrays, f"{where}.{k}") for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_encode(v, arrays, f"{where}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, np.generic):
        return obj.item()
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    raise TypeError(f"checkpoint: {where} is a {type(obj).__name__}; only numbers, strings, lists, mappings "
                    "and numpy arrays are stored")


def _decode(obj: Any, arrays: dict[str, np.ndarray]) -> Any:
    if isinstance(obj, dict):
        if set(obj) == {"__array__"}:
            return arrays[obj["__array__"]]
        return {k: _decode(v, arrays) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_decode(v, arrays) for v in obj]
    return obj


_COLUMNS = "__columns__"


def _is_int_cell(v: Any) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_)


def _is_float_cell(v: Any) -> bool:
    return v is None or isinstance(v, float | np.floating)


class _Column:
    """One progress column as it grows: its values in an int64 array while every one is an int, and in a
    float64 array with a mask of the None cells while every one is a float or None (capacity doubling, so a
    row costs a few scalar stores)."""

    def __init__(self) -> None:
        self.n = 0
        self.ints: np.ndarray | None = np.empty(64, dtype=np.int64)
        self.floats: np.ndarray | None = np.empty(64)
        self.missing = np.empty(64, dtype=bool)

    def append(self, v: Any) -> bool:
        """Take in ``v``; False when the column is now neither ints nor floats."""
        if self.ints is not None and not _is_int_cell(v):
            self.ints = None
        if self.floats is not None and not _is_float_cell(v):
            self.floats = None
        if self.ints is None and self.floats is None:
            return False
        if self.n == self.missing.shape[0]:
            grow = 2 * self.n
            self.ints = None if self.ints is None else np.resize(self.ints, grow)
            self.floats = None if self.floats is None else np.resize(self.floats, grow)
            self.missing = np.resize(self.missing, grow)
        if self.ints is not None:
            self.ints[self.n] = v
        if self.floats is not None:
            self.floats[self.n] = math.nan if v is None else float(v)
            self.missing[self.n] = v is None
        self.n += 1
        return True


class HistoryColumns:
    """The progress rows a run has checkpointed so far, already split into columns: the cache that keeps a
    long run's checkpoints from converting every row again each time. Without it an 8000-update `pg` run at
    ``checkpoint_every: 10`` spent longer writing its checkpoints than training (docs/guide/performance.md).

    :func:`save_checkpoint` extends it with the rows added since it last saw the history. The rows must not
    change once appended, as for :func:`write_progress`'s formatted lines; a history that is not the one seen
    (shorter, or its last seen row another object) is converted again from its first row."""

    def __init__(self) -> None:
        self._reset()

    def _reset(self) -> None:
        self.rows = 0  # rows taken in
        self.last: Any = None  # the last row taken in (the object itself: a different list is noticed)
        self.keys: list | None = None
        self.regular = True  # every row a mapping with the first row's keys in order, each column one kind
        self.cols: list[_Column] = []

    def extend(self, history: list) -> None:
        """Take in the rows of ``history`` beyond those already taken (all of them if it is another history)."""
        if self.rows > len(history) or (self.rows and history[self.rows - 1] is not self.last):
            self._reset()
        for row in history[self.rows:]:
            self._take(row)
        self.rows = len(history)
        self.last = history[-1] if history else None

    def _take(self, row: Any) -> None:
        if not self.regular:
            return
        if self.keys is None and isinstance(row, dict):
            self.keys = list(row)
            self.cols = [_Column() for _ in self.keys]
        if not isinstance(row, dict) or list(row) != self.keys:
            self.regular = False
            return
        for col, key in zip(self.cols, self.keys, strict=True):
            if not col.append(row[key]):
                self.regular = False
                return

    def columns(self, history: list) -> dict | list:
        """What :func:`_history_columns` gives for ``history``, the rows taken in (call :meth:`extend` first)."""
        if not history or not self.regular:
            return history
        columns: dict[str, Any] = {_COLUMNS: list(self.keys), "ints": [], "floats": [], "none": []}
        for col in self.cols:
            if col.ints is not None:  # an int column, as _history_columns decides it: ints before floats
                columns["ints"].append(col.ints[:col.n].copy())
                columns["floats"].append(None)
                columns["none"].append(None)
            else:
                columns["ints"].append(None)
                columns["floats"].append(col.floats[:col.n].copy())
                columns["none"].append(col.missing[:col.n].copy())
        return columns


def _history_columns(history: list, cache: HistoryColumns | None = None) -> dict | list:
    """The progress rows as one array per column, with a mask of the None cells of a float column: a run
    checkpoints its whole history every few generations, and as a JSON list of mappings that cost a tenth of
    a second at 8000 rows. Rows of different keys, or values other than ints, floats and None, stay a list
    (:func:`_encode` stores it as JSON). :func:`_history_rows` reads the columns back to the same rows.
    ``cache`` (a :class:`HistoryColumns` kept between checkpoints of one run) converts only the new rows."""
    cache = HistoryColumns() if cache is None else cache
    cache.extend(history)
    return cache.columns(history)


def _history_rows(history: Any) -> Any:
    """The progress rows of :func:`_history_columns`'s columns (anything else as it is)."""
    if not (isinstance(history, dict) and _COLUMNS in history):
        return history
    keys = history[_COLUMNS]
    cells = []
    for ints, floats, none in zip(history["ints"], history["floats"], history["none"], strict=True):
        if ints is not None:
            cells.append(np.asarray(ints).tolist())
        else:
            values = np.asarray(floats).tolist()
            cells.append([None if gap else v for v, gap in zip(values, np.asarray(none).tolist(), strict=True)])
    lengths = {len(c) for c in cells}
    if len(keys) != len(cells) or len(lengths) > 1:
        raise TypeError("progress columns of different lengths")
    return [dict(zip(keys, row, strict=True)) for row in zip(*cells, strict=True)]


def save_checkpoint(path: Path, state: dict, meta: dict | None = None,
                    history_columns: HistoryColumns | None = None) -> None:
    """Write ``state`` (a :meth:`Coevolution.state_dict`) and ``meta`` (:func:`checkpoint_meta`) to ``path``
    as one ``.npz``, atomically and durably. ``history_columns``: the run's :class:`HistoryColumns`, kept
    between its checkpoints, so that only the rows added since the last one are converted."""
    state = dict(state)
    posteriors = state.get("posteriors") or []
    # one (G, N, K) array instead of one member per generation
    state["posteriors"] = np.stack(posteriors) if posteriors else []
    state["history"] = _history_columns(state.get("history", []), history_columns)
    arrays: dict[str, np.ndarray] = {}
    doc = {"format": _FORMAT, "format_version": _FORMAT_VERSION, "meta": meta,
           "state": _encode(state, arrays, "state")}
    arrays[_META] = np.frombuffer(json.dumps(doc).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    write_atomic(path, buf.getvalue())


def _unreadable(path: Path, why: str) -> CheckpointError:
    return CheckpointError(f"checkpoint {str(path)!r} cannot be used: {why}; move the file away to restart that "
                           "seed from generation 0")


def _check_state(path: Path, state: Any) -> dict:
    """The checkpoint's state when it has the shape a Coevolution state has, else CheckpointError."""
    if not isinstance(state, dict):
        raise _unreadable(path, f"it holds a {type(state).__name__}, not a cceea checkpoint")
    # the learner's own state; a checkpoint written before learners had one holds the GA's populations
    need = {"seed": int, "generation": int, "history": list, "posteriors": list,
            **({"learner": dict} if "learner" in state else {"populations": np.ndarray})}
    for key, kind in need.items():
        if key not in state:
            raise _unreadable(path, f"it has no {key!r} (not a cceea checkpoint?)")
        if not isinstance(state[key], kind) or isinstance(state[key], bool):
            raise _unreadable(path, f"{key!r} is a {type(state[key]).__name__}, expected {kind.__name__}")
    # a learner's own state is checked by the learner when it loads it (its declared arrays); only the GA-alone
    # format of checkpoints written before learners had a state of their own is checked here
    pops = state["populations"] if "learner" not in state else None
    if pops is not None and (not isinstance(pops, np.ndarray) or pops.ndim != 3 or pops.dtype != np.float64):
        raise _unreadable(path, "its populations are not a 3-d float64 array")
    if not 0 <= state["generation"] == len(state["history"]):
        raise _unreadable(path, f"generation {state['generation']} does not match its {len(state['history'])} "
                          "progress rows")
    if not all(isinstance(r, dict) for r in state["history"]):
        raise _unreadable(path, "its progress rows are not mappings")
    best = state.get("best")
    if best is not None and (not isinstance(best, np.ndarray) or best.ndim != 2
                             or (pops is not None and best.shape != pops[:, 0, :].shape)):
        raise _unreadable(path, "its champion team does not match its populations")
    selector = state.get("selector")
    if selector is not None and not isinstance(selector, dict):
        raise _unreadable(path, "its selector state is not a mapping")
    if selector is not None and "generation" in selector and (
            isinstance(selector["generation"], bool) or not isinstance(selector["generation"], int)):
        raise _unreadable(path, f"its selector's generation is {selector['generation']!r}, expected a whole number")
    return state


def read_checkpoint(path: Path) -> tuple[dict, dict | None]:
    """``(state, meta)`` of a checkpoint written by :func:`save_checkpoint` (``meta`` is None for an older
    ``checkpoint.pkl``). CheckpointError, one line, for a missing, empty, truncated, corrupt or foreign
    file."""
    path = Path(path)
    if not path.is_file():
        raise _unreadable(path, "there is no such file")
    if path.suffix == ".pkl":
        return _check_state(path, read_pickle_checkpoint(path, _unreadable)), None
    if path.stat().st_size == 0:
        raise _unreadable(path, "the file is empty")
    try:
        with np.load(path, allow_pickle=False) as z:
            if _META not in z.files:
                raise _unreadable(path, "it is not a cceea checkpoint (no __meta__ member)")
            doc = json.loads(z[_META].tobytes().decode())
            arrays = {k: z[k] for k in z.files if k != _META}
    except CheckpointError:
        raise
    except Exception as exc:  # numpy, zipfile and json raise a dozen kinds for a torn or foreign file
        raise _unreadable(path, f"it is not a readable .npz ({type(exc).__name__}: {str(exc)[:80]})") from None
    if not isinstance(doc, dict) or doc.get("format") != _FORMAT:
        raise _unreadable(path, "it is not a cceea checkpoint")
    readable = (*OLDER_CHECKPOINT_VERSIONS, _FORMAT_VERSION)
    if doc.get("format_version") not in readable:
        raise _unreadable(path, f"format version {doc.get('format_version')!r}; this cceea reads "
                          f"{', '.join(map(str, readable))}")
    try:
        state = _decode(doc["state"], arrays)
        if isinstance(state, dict):
            state["history"] = _history_rows(state.get("history"))
    except (KeyError, TypeError, ValueError):
        raise _unreadable(path, "it refers to arrays it does not hold") from None
    if isinstance(state, dict) and isinstance(state.get("posteriors"), np.ndarray):
        state["posteriors"] = list(state["posteriors"])
    meta = doc.get("meta")
    return _check_state(path, state), meta if isinstance(meta, dict) else None


def load_checkpoint(path: Path) -> dict:
    """The state of a checkpoint (see :func:`read_checkpoint`)."""
    return read_checkpoint(path)[0]


class ResultFileError(ConfigError):
    """A result file (``progress.csv``, ``posterior.csv``, ``summary.json``, ...) that cannot be read: one line
    naming the file, the line and what was expected there."""


def _damaged(path: Path, where: str, why: str,
             remedy: str = "restore it, or move its seed folder away") -> ResultFileError:
    return ResultFileError(f"{str(path)!r}{where}: {why}; the file is damaged ({remedy})")


def read_text(path: Path) -> str:
    """The UTF-8 text of a result file, or ResultFileError naming the file and the line of the first bad byte."""
    path = Path(path)
    if path.is_dir():
        raise ResultFileError(f"{str(path)!r}: is a folder, expected a file")
    if path.exists() and not path.is_file() and path.resolve() != Path(os.devnull):
        raise ResultFileError(f"{str(path)!r}: is not a regular file (a device or a pipe?), expected a file")
    try:
        raw = path.read_bytes()
    except IsADirectoryError:
        raise ResultFileError(f"{str(path)!r}: is a folder, expected a file") from None
    except OSError as exc:
        raise ResultFileError(f"{str(path)!r}: cannot be read: {exc.strerror or exc}") from None
    try:
        return raw.decode("utf-8").removeprefix("\ufeff")  # a file saved by a spreadsheet may start with a BOM
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise _damaged(path, f" line {line}", f"byte {raw[exc.start]:#04x} is not UTF-8 text") from None


def _table(path: Path, need: tuple[str, ...],
           expected: str | None = None) -> tuple[list[str], list[tuple[int, list[str]]]]:
    """The header and the ``(line number, cells)`` rows of a comma-separated result file whose header holds every
    column of ``need``; ResultFileError for a missing column, a ragged row or a NUL byte. ``expected`` is the
    header the messages name (default: ``need``)."""
    expected = ",".join(need) if expected is None else expected
    lines = read_text(path).split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    lines = [line.removesuffix("\r") for line in lines]
    if not lines:
        raise _damaged(path, "", f"it is empty, expected the header {expected}")
    header = lines[0].split(",")
    missing = [c for c in need if c not in header]
    if missing:
        raise _damaged(path, " line 1", f"the header has no column {missing[0]!r} (expected {expected})")
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        if "\0" in line:
            raise _damaged(path, f" line {n}", "it holds a NUL byte")
        cells = line.split(",")
        if len(cells) != len(header):
            raise _damaged(path, f" line {n}", f"{len(cells)} values, the header has {len(header)}")
        rows.append((n, cells))
    return header, rows


def _number(path: Path, n: int, column: str, cell: str, empty_ok: bool) -> float:
    """One cell as a float (NaN for an empty cell where allowed); ResultFileError for text or an infinity."""
    if cell == "" and empty_ok:
        return np.nan
    try:
        v = float(cell)
    except ValueError:
        v = None
    if v is None or math.isinf(v):
        allowed = "a number or empty" if empty_ok else "a number"
        raise _damaged(path, f" line {n}", f"{column} is {cell[:40]!r}, expected {allowed}")
    return v


def _index(path: Path, n: int, column: str, cell: str, bound: int) -> int:
    """One index cell: an integer from 0 to ``bound - 1`` (a file of R rows indexes fewer than R things)."""
    v = _number(path, n, column, cell, empty_ok=False)
    if not (v == int(v) and 0 <= v < bound):
        raise _damaged(path, f" line {n}", f"{column} is {cell[:40]!r}, expected a whole number from 0 to {bound - 1}")
    return int(v)


def _index_table(path: Path, indices: tuple[str, ...], value: str) -> np.ndarray:
    """A file of index columns and one value column (posterior.csv, target_posterior.csv) as a float array
    (rows, len(indices) + 1), each index checked to be a whole number below the number of rows."""
    header, rows = _table(path, (*indices, value))
    at = [header.index(c) for c in (*indices, value)]
    out = np.empty((len(rows), len(at)))
    for i, (n, cells) in enumerate(rows):
        for j, c in enumerate(indices):
            out[i, j] = _index(path, n, c, cells[at[j]], len(rows))
        out[i, -1] = _number(path, n, value, cells[at[-1]], empty_ok=False)
    return out


def read_progress(path: Path) -> dict[str, np.ndarray]:
    """``progress.csv`` as columns of floats (NaN where a generation was not scored on the test worlds).

    ResultFileError, naming the file and the line, for a file that is not UTF-8, has a missing column, a
    ragged row or a cell that is not a number, or whose generations are not 0, 1, 2, ... in order."""
    path = Path(path)
    later = " and ".join(LATER_PROGRESS_FIELDS)
    header, rows = _table(path, tuple(f for f in PROGRESS_FIELDS if f not in LATER_PROGRESS_FIELDS),
                          f"{','.join(PROGRESS_FIELDS)}; files written before {later} existed lack those two")
    present = [f for f in PROGRESS_FIELDS if f in header]
    at = {f: header.index(f) for f in present}
    cols: dict[str, list[float]] = {f: [] for f in present}
    for expected, (n, cells) in enumerate(rows):
        g = _number(path, n, "generation", cells[at["generation"]], empty_ok=False)
        if g != expected:
            raise _damaged(path, f" line {n}", f"generation is {cells[at['generation']][:40]!r}, expected {expected} "
                           "(one row per generation, in order from 0)")
        for f in present:
            cols[f].append(_number(path, n, f, cells[at[f]], empty_ok=f != "generation"))
    out = {f: np.array(v, dtype=float) for f, v in cols.items()}
    # a file written before a later column existed: NaN there, in the registry's order
    return {f: out.get(f, np.full(len(rows), np.nan)) for f in PROGRESS_FIELDS}


def read_posterior(path: Path) -> np.ndarray:
    """``posterior.csv`` as an array (generations, rovers, types); ResultFileError, naming the file and the
    line, for a damaged file."""
    data = _index_table(Path(path), ("generation", "rover", "type"), "mean")
    if data.size == 0:
        return np.zeros((0, 0, 0))
    g, r, t = (data[:, i].astype(int) for i in range(3))
    out = np.zeros((g.max() + 1, r.max() + 1, t.max() + 1))
    out[g, r, t] = data[:, 3]
    return out


def read_summary(out: Path) -> dict:
    """``summary.json`` of a results folder (an empty mapping when there is none); ResultFileError naming the
    file and the line for one that is truncated, not UTF-8 or not a JSON object."""
    path = Path(out) / "summary.json"
    if not path.exists():
        return {}
    try:
        doc = json.loads(read_text(path))
    except json.JSONDecodeError as exc:
        raise _damaged(path, f" line {exc.lineno}", f"not valid JSON ({exc.msg})",
                       "--resume the run to rewrite it") from None
    if not isinstance(doc, dict):
        raise _damaged(path, "", f"it holds a JSON {type(doc).__name__}, expected an object")
    return doc


def _key_line(text: str, dotted: str) -> int | None:
    """The line (from 1) of the dotted key ``dotted`` in YAML ``text``, None when it is not written there."""
    try:
        node = yaml.compose(text)
    except yaml.YAMLError:
        return None
    line = None
    for part in dotted.split("."):
        if not isinstance(node, yaml.MappingNode):
            return line
        match = next(((k, v) for k, v in node.value if getattr(k, "value", None) == part), None)
        if match is None:
            return line
        line, node = match[0].start_mark.line + 1, match[1]
    return line


def read_run_config(out: Path) -> dict:
    """The resolved ``config.yaml`` of a results folder; ConfigError naming the file, and the line of the key
    when it is a bad value (``generations: abc``)."""
    from cceea.running.config import load_yaml, resolve_config

    path = Path(out) / "config.yaml"
    if path.exists() and not path.is_file():
        raise ResultFileError(f"{str(path)!r}: is not a regular file, expected the run's config.yaml")
    data = load_yaml(path)  # names the file for a missing, non-UTF-8 or non-YAML one
    if not data:  # every run writes its whole resolved config: an empty one would read as all defaults
        raise ResultFileError(f"{str(path)!r}: it is empty; a results folder's config.yaml holds the run's whole "
                              "config (restore it)")
    try:
        return resolve_config(data)
    except ConfigError as exc:
        key = str(exc).split(":", 1)[0].split(" ", 1)[0]
        line = _key_line(path.read_text(encoding="utf-8"), key)
        raise ResultFileError(f"{str(path)!r}{f' line {line}' if line else ''}: {exc}") from None


def check_sweep_runs(sweep: Path) -> None:
    """Read every run's ``config.yaml`` of a sweep folder, so a damaged one is one line naming the file and
    the line (ConfigError) before the sweep is grouped."""
    for path in sorted(Path(sweep).glob("*/config.yaml")):
        read_run_config(path.parent)


def check_results_folder(out: Path) -> None:
    """Read a results folder's ``config.yaml`` and ``summary.json`` once, so a damaged one is one line naming
    the file and the line (ConfigError) before anything else reads the folder."""
    read_run_config(out)
    read_summary(out)
