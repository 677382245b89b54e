"""``python -m cceea.plan``: the planner reference on a config's test worlds
(:mod:`cceea.analysis.planner_reference`)."""

from cceea.analysis.planner_reference import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())
