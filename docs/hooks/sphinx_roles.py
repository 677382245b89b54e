"""griffe extension: the docstrings' Sphinx roles (:func:`train`, :mod:`~cceea.bench.floor`) as code.

The code's docstrings cite objects with Sphinx roles, which Markdown would show with their colons and
backticks; here each becomes an inline code span of the name (the last part for a ``~`` name), as Sphinx
shows it.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

_ROLE = re.compile(r":(?:func|class|mod|meth|data|attr|exc|obj|const|py:\w+):`(~?)([^`]+)`")


def _as_code(match: re.Match) -> str:
    name = match.group(2)
    return f"`{name.rsplit('.', 1)[-1] if match.group(1) else name}`"


def _rewrite(obj: griffe.Object) -> None:
    if obj.docstring is not None:
        obj.docstring.value = _ROLE.sub(_as_code, obj.docstring.value)
    for member in obj.members.values():
        if not member.is_alias:  # an alias shows its target's docstring, rewritten where the target lives
            _rewrite(member)


class SphinxRoles(griffe.Extension):
    """Rewrites the Sphinx roles of every docstring of a loaded package into code spans."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:
        """Rewrite the docstrings of ``pkg``, its modules and their members."""
        _rewrite(pkg)
