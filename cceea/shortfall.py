"""``python -m cceea.shortfall``: where a team's normalised G is lost (:mod:`cceea.analysis.shortfall`)."""

from cceea.analysis.shortfall import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())
