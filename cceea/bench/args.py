"""Argument parsing shared by the command lines (the benchmarks, summary, report): a bad option is one
``error:`` line and exit status 2."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

__all__ = ["OneLineParser", "int_at_least"]


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one ``error: ... (see PROG --help)`` line and exit status 2."""

    def error(self, message: str) -> None:
        print(f"error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def int_at_least(lo: int, what: str) -> Callable[[str], int]:
    """An argparse type: an integer >= ``lo``; ``what`` names it in the error ("positive")."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {v}")
        return v

    return parse
