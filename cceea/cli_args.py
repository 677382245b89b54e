"""Argument parsing shared by every command line (run, sweep, summary, plot, report, plan, the benchmarks and
the sweep benchmark): a bad option is one ``error:`` line and exit status 2, and a command called through
``cceea COMMAND`` names itself so (``cceea run --help``, ``error: ... (see cceea run --help)``), not
``python -m cceea.run``."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["OneLineParser", "int_at_least", "whole_number", "run_with_count", "invoked_as", "program_name"]

_INVOKED_AS: dict[str, str] = {}  # "python -m cceea.run" -> "cceea run", while cceea.cli runs that command


@contextlib.contextmanager
def invoked_as(module_prog: str, name: str) -> Iterator[None]:
    """While the block runs, a parser whose ``prog`` is ``module_prog`` calls itself ``name``."""
    _INVOKED_AS[module_prog] = name
    try:
        yield
    finally:
        _INVOKED_AS.pop(module_prog, None)


def program_name(prog: str) -> str:
    """The name a command's parser shows: ``prog``, or the ``cceea COMMAND`` it was invoked by."""
    return _INVOKED_AS.get(prog, prog)


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one ``error: ... (see PROG --help)`` line and exit status 2."""

    def __init__(self, *args: Any, prog: str | None = None, **kwargs: Any):
        super().__init__(*args, prog=program_name(prog) if prog is not None else None, **kwargs)

    def error(self, message: str) -> None:
        print(f"error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def _integer(text: str) -> int | None:
    """``text`` as an integer, written as ``--set`` reads one (``12``, ``1e3``, ``1_000``), or None."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        v = float(text)
    except ValueError:
        return None
    return int(v) if v.is_integer() else None


def whole_number(text: str) -> int:
    """An argparse type: an integer, also written as a whole float (``1e3``) as config values may be."""
    v = _integer(text)
    if v is None:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}")
    return v


def run_with_count(prog: str, description: str, flag: str, default: int, help_text: str,
                   argv: list[str] | None, body: Callable[[int], None]) -> int:
    """Parse the command line of a command whose one option ``flag`` is a positive count and run
    ``body(count)``; returns the exit status (0, or 2 after one ``error:`` line; 0 after ``--help``)."""
    parser = OneLineParser(prog=prog, description=description)
    parser.add_argument(flag, type=int_at_least(1, "positive"), default=default, help=help_text)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a bad option (2, its one line printed)
        return int(exc.code or 0)
    body(getattr(args, flag.lstrip("-").replace("-", "_")))
    return 0


def int_at_least(lo: int, what: str) -> Callable[[str], int]:
    """An argparse type: an integer >= ``lo`` (:func:`whole_number`); ``what`` names it in the error
    ("positive")."""

    def parse(text: str) -> int:
        v = _integer(text)
        if v is None:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {text!r}")
        if v < lo:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {v}")
        return v

    return parse
