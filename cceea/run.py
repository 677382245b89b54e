"""Command line: ``python -m cceea.run CONFIG.yaml [--set key=value ...] [--seeds N] [--workers N]
[--out DIR] [--resume DIR]``.

A thin layer over :func:`cceea.running.api.train`. Bad input (a config key, a value, a file) prints one line
``error: ...`` and exits with status 2; a worker that dies exits with status 1; Ctrl-C exits with 130 and
keeps the last checkpoint for ``--resume``.
"""

from __future__ import annotations

import argparse
import os
import sys

from cceea.cli_args import OneLineParser, whole_number

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="python -m cceea.run", description="Train rover teams by cooperative coevolution with "
                "G, D or D++ (with a counterfactual-partner selector such as DMCS).")
    p.add_argument("config", nargs="?", help="YAML config (optional with --resume, which reads the saved one)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config key, dotted, e.g. --set domain.types=5 (repeatable)")
    p.add_argument("--seeds", type=whole_number, help="number of seeds (seed, seed+1, ...)")
    p.add_argument("--workers", type=whole_number, help="evaluation workers; more than 1 uses the multiprocess pool")
    p.add_argument("--out", help="results folder (default results/<name>)")
    p.add_argument("--resume", metavar="DIR", help="continue the run in DIR from its last checkpoints")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary line (notes about the config "
                   "and errors are still printed)")
    p.add_argument("--tensorboard", metavar="LOGDIR", help="also write every progress metric as TensorBoard scalars "
                   "under LOGDIR/seed_<seed> (needs the tensorboard extra)")
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help (0) or a bad option (2, message already printed)
        return int(exc.code or 0)
    from cceea.loop.workers import WorkerCrashed
    from cceea.running.api import TrainingInterrupted, train
    from cceea.running.callbacks import MissingExtra
    from cceea.running.config import ConfigError
    from domains.rover import InputError

    if args.config is None and args.resume is None:
        print("error: give a CONFIG.yaml to start a run, or --resume DIR to continue one", file=sys.stderr)
        return 2
    if args.config is not None and args.resume is not None:
        print("error: give either CONFIG.yaml or --resume DIR, not both (a resumed run keeps its saved "
              "config; change generations or parallel.* with --set)", file=sys.stderr)
        return 2
    for name in ("seeds", "workers"):
        v = getattr(args, name)
        if v is not None and v < 1:
            print(f"error: --{name} must be at least 1, got {v}", file=sys.stderr)
            return 2
    if args.tensorboard is not None and (not args.tensorboard.strip() or os.path.isfile(args.tensorboard)):
        print(f"error: --tensorboard {args.tensorboard!r}: expected a folder for the TensorBoard logs",
              file=sys.stderr)
        return 2
    try:
        callbacks = []
        if args.tensorboard is not None:
            from cceea.running.callbacks import TensorBoardWriter

            callbacks.append(TensorBoardWriter(args.tensorboard))
        train(args.config, overrides=args.overrides, seeds=args.seeds, workers=args.workers, out=args.out,
              resume=args.resume, progress=not args.quiet, callbacks=callbacks, notes=True)
    except (ConfigError, InputError, MissingExtra) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except WorkerCrashed as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        print(exc.message() if isinstance(exc, TrainingInterrupted) else "interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
