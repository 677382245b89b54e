"""The plain-text table each section prints: figure, median, min..max, unit, n, target, note."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["Table", "fmt", "verdict"]


def fmt(v: float | None) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    a = abs(v)
    if a >= 100:
        return f"{v:.0f}"
    if a >= 10:
        return f"{v:.1f}"
    if a >= 1:
        return f"{v:.2f}"
    return f"{v:.3f}"


class Table:
    """Rows of one section: figure, median, min..max, unit, n, target, note; printed with aligned columns."""

    HEAD = ("figure", "median", "min..max", "unit", "n", "target", "note")

    def __init__(self, title: str):
        self.title = title
        self.rows: list[tuple[str, ...]] = []

    def stat(self, label: str, st: dict[str, Any], target: str = "", note: str = "") -> None:
        spread = f"{fmt(st['min'])}..{fmt(st['max'])}"
        self.rows.append((label, fmt(st["median"]), spread, st["unit"], str(st["reps"]), target, note))

    def value(self, label: str, v: float | None, unit: str, target: str = "", note: str = "", n: str = "") -> None:
        self.rows.append((label, fmt(v), "", unit, n, target, note))

    def note(self, label: str, note: str) -> None:
        self.rows.append((label, "", "", "", "", "", note))

    def render(self) -> str:
        widths = [max(len(r[i]) for r in (self.HEAD, *self.rows)) for i in range(len(self.HEAD))]
        right = {1, 2, 4}

        def line(r: tuple[str, ...]) -> str:
            cells = [c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths, strict=True))]
            return "  ".join(cells).rstrip()

        rule = "-" * len(line(self.HEAD))
        return "\n".join([self.title, rule, line(self.HEAD), rule, *map(line, self.rows), ""])


def verdict(flag: bool) -> str:
    return "met" if flag else "MISSED"
