"""``python -m cceea.plot``: curves, posteriors, scalability and rollouts of results folders
(:mod:`cceea.analysis.plot`)."""

from cceea.analysis.plot import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())
