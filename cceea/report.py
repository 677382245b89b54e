"""``python -m cceea.report``: one self-contained HTML page of runs or a sweep (:mod:`cceea.analysis.report`)."""

from cceea.analysis.report import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())
