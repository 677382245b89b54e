"""Per-generation callbacks of :func:`cceea.train`: what happens to a generation's progress row.

A callback is a :class:`Callback` (override any of its three hooks) or a plain function
``fn(row, run)``, which is called after every generation. ``train`` runs its own callbacks first, the
results-folder writers below, then the caller's, in order:

>>> from cceea import train
>>> best = []
>>> train("runs/quick.yaml", callbacks=[lambda row, run: best.append(row["fitness_max"])])  # doctest: +SKIP

:class:`TensorBoardWriter` (``pip install -e '.[tensorboard]'``, or ``--tensorboard`` on the command line)
writes every progress metric as a scalar, one TensorBoard run per seed.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cceea.loop.metrics import PROGRESS_METRICS
from cceea.running.results import (
    CHECKPOINT,
    HistoryColumns,
    checkpoint_meta,
    save_checkpoint,
    write_posterior,
    write_progress,
)

if TYPE_CHECKING:
    from cceea.loop.coevolution import Coevolution

__all__ = ["MissingExtra", "Callback", "ProgressCSV", "Checkpointer", "ProgressBar", "TensorBoardWriter",
           "as_callbacks"]


class MissingExtra(RuntimeError):
    """An optional dependency is not installed; the message says which extra installs it."""


class Callback:
    """Hooks around one seed's training; each does nothing unless overridden."""

    def on_seed_start(self, run: Coevolution, folder: Path) -> None:
        """Before the first generation of a seed (also when it resumes); ``folder`` is ``seed_<k>/``."""

    def on_generation(self, row: dict[str, Any], run: Coevolution) -> None:
        """After each generation, with its progress row (:data:`cceea.loop.metrics.PROGRESS_METRICS`).

        A callback of the caller gets its own copy of the row: editing it changes no result file."""

    def on_seed_end(self, run: Coevolution) -> None:
        """After the seed's last generation, or when training stops early (an error, Ctrl-C)."""


class _FunctionCallback(Callback):
    def __init__(self, fn: Callable[[dict[str, Any], Coevolution], Any]):
        self.fn = fn

    def on_generation(self, row: dict[str, Any], run: Coevolution) -> None:
        self.fn(row, run)


def as_callbacks(items: Iterable[Callback | Callable] | Callback | Callable | None) -> list[Callback]:
    """Callbacks from a list of :class:`Callback` objects and plain ``fn(row, run)`` functions, or from one
    of them alone; TypeError, naming what is allowed, for anything else."""
    if items is None:
        return []
    if isinstance(items, Callback) or callable(items):
        items = [items]
    if isinstance(items, str | bytes | dict) or not isinstance(items, Iterable):
        raise TypeError("callbacks: expected a cceea.running.callbacks.Callback, a function (row, run) or a list of "
                        f"them, "
                        f"got {type(items).__name__} {items!r}"[:200])
    out: list[Callback] = []
    for item in items:
        if isinstance(item, Callback):
            out.append(item)
        elif callable(item):
            out.append(_FunctionCallback(item))
        else:
            raise TypeError("callbacks: expected a cceea.running.callbacks.Callback or a function (row, run), "
                            f"got {item!r}")
    return out


def checkpoint_due(run: Coevolution, every: int) -> bool:
    """Whether the generation just finished is a checkpoint's: every ``every`` generations, and the last."""
    return run.generation % every == 0 or run.done


class ProgressCSV(Callback):
    """Writes ``progress.csv`` as generations finish (rows formatted once, the file replaced atomically).

    It is rewritten at most every ``every_seconds`` of wall time, and always at a checkpoint generation and at
    the seed's end (also when training stops early), so the file never lags the checkpoint a resume starts
    from and holds every row once the seed is over. Rewriting a long run's whole file every generation cost
    more than a `pg` update itself (about 4 ms at 8000 rows on this project's VM); at most once a second it
    costs nothing measurable, and a reader of a running seed sees rows at most a second old.
    """

    def __init__(self, every_seconds: float = 1.0):
        self.every_seconds = float(every_seconds)

    def on_seed_start(self, run: Coevolution, folder: Path) -> None:
        self.path = folder / "progress.csv"
        self.lines: list[str] = []
        self.checkpoint_every = run.cfg["checkpoint_every"]
        self.last = -math.inf
        self.written = len(run.history)  # a resumed seed's rows are on file already

    def on_generation(self, row: dict[str, Any], run: Coevolution) -> None:
        now = time.monotonic()
        if now - self.last >= self.every_seconds or checkpoint_due(run, self.checkpoint_every):
            self._write(run, now)

    def on_seed_end(self, run: Coevolution) -> None:
        if len(run.history) != self.written:
            self._write(run, time.monotonic())

    def _write(self, run: Coevolution, now: float) -> None:
        write_progress(self.path, run.history, self.lines)
        self.last, self.written = now, len(run.history)


class Checkpointer(Callback):
    """Saves ``checkpoint.npz`` (and ``posterior.csv``) every ``checkpoint_every`` generations and at the end.

    The checkpoint records the run it belongs to (:func:`cceea.running.results.checkpoint_meta`), so a resume can
    refuse one from another run."""

    def on_seed_start(self, run: Coevolution, folder: Path) -> None:
        self.folder = folder
        self.every = run.cfg["checkpoint_every"]
        self.posterior_lines: list[str] = []
        self.meta = checkpoint_meta(run)
        self.history_columns = HistoryColumns()  # the rows converted so far: each checkpoint adds only its own

    def on_generation(self, row: dict[str, Any], run: Coevolution) -> None:
        if checkpoint_due(run, self.every):
            save_checkpoint(self.folder / CHECKPOINT, run.state_dict(), self.meta, self.history_columns)
            if run.posteriors:
                write_posterior(self.folder / "posterior.csv", run.posteriors, self.posterior_lines)


class ProgressBar(Callback):
    """A tqdm bar per seed on stderr labelled ``label`` (``seed 3 (2/4)``), showing the latest champion G."""

    def __init__(self, label: str):
        self.label = label

    def on_seed_start(self, run: Coevolution, folder: Path) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=run.cfg["generations"], initial=run.generation, desc=self.label,
                        unit="gen", dynamic_ncols=True, file=sys.stderr)
        self.latest = next((r["champion_g"] for r in reversed(run.history) if r["champion_g"] is not None), None)

    def on_generation(self, row: dict[str, Any], run: Coevolution) -> None:
        if row["champion_g"] is not None:
            self.latest = row["champion_g"]
        self.bar.set_postfix_str(f"champion G {self.latest:.3f}" if self.latest is not None else "", refresh=False)
        self.bar.update(1)

    def on_seed_end(self, run: Coevolution) -> None:
        self.bar.close()


def _check_writable_folder(folder: Path, what: str) -> None:
    """Create ``folder`` and write a probe file in it (root ignores permissions, not a read-only file system);
    ConfigError, one line, when either fails, before any seed trains."""
    import tempfile

    from cceea.running.config import ConfigError

    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except (FileExistsError, NotADirectoryError):
        raise ConfigError(f"{what} {str(folder)!r} cannot be created: a part of its path is a file") from None
    except OSError as exc:
        raise ConfigError(f"{what} {str(folder)!r} cannot be written: {exc.strerror or exc}") from None


class TensorBoardWriter(Callback):
    """Every numeric progress metric as a TensorBoard scalar, under ``logdir/seed_<seed>``.

    Needs tensorboardX (``pip install -e '.[tensorboard]'``); view with ``tensorboard --logdir LOGDIR``.
    """

    def __init__(self, logdir: str | Path):
        try:
            import tensorboardX  # noqa: F401
        except ImportError:
            raise MissingExtra("the TensorBoard writer needs tensorboardX: pip install -e '.[tensorboard]'") from None
        self.logdir = Path(logdir)
        _check_writable_folder(self.logdir, "TensorBoard log folder")
        self.writer = None

    def on_seed_start(self, run: Coevolution, folder: Path) -> None:
        from tensorboardX import SummaryWriter

        self.writer = SummaryWriter(logdir=str(self.logdir / f"seed_{run.seed}"))

    def on_generation(self, row: dict[str, Any], run: Coevolution) -> None:
        for m in PROGRESS_METRICS:
            value = row[m.name]
            if m.name != "generation" and value is not None:
                self.writer.add_scalar(m.name, value, global_step=row["generation"])

    def on_seed_end(self, run: Coevolution) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None
