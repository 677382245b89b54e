"""The README's Python examples run as written."""

from __future__ import annotations

import re
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)


def test_readme_has_examples():
    assert len(BLOCKS) >= 3


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_example_runs(index, tmp_path, monkeypatch):
    from cceea.learners import LEARNERS
    from cfselectors import SELECTORS

    (tmp_path / "runs").symlink_to(ROOT / "runs")
    monkeypatch.chdir(tmp_path)  # results/ of the examples land here, not in the checkout
    registered = dict(SELECTORS)  # an example may register a selector or a learner: put the registries back
    learners = dict(LEARNERS)
    # The block runs as an importable module, as a script or notebook would, so its classes pickle.
    module = types.ModuleType("__readme__")
    monkeypatch.setitem(sys.modules, "__readme__", module)
    try:
        exec(compile(BLOCKS[index], f"README.md python block {index}", "exec"), module.__dict__)
    finally:
        SELECTORS.clear()
        SELECTORS.update(registered)
        LEARNERS.clear()
        LEARNERS.update(learners)
