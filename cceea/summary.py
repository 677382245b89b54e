"""``python -m cceea.summary``: tables of results or sweep folders (:mod:`cceea.analysis.summary`)."""

from cceea.analysis.summary import main, main_piped

__all__ = ["main", "main_piped"]

if __name__ == "__main__":
    raise SystemExit(main_piped())
