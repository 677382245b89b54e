"""The Python examples of the README and of the user guide (docs/guide/*.md) run as written."""

from __future__ import annotations

import re
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The documents whose ```python blocks are examples a reader runs: the README, then the guide's pages.
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs" / "guide").glob("*.md"))]


def python_blocks(path: Path) -> list[str]:
    """The ```python blocks of one markdown file, in order."""
    return re.findall(r"^```python\n(.*?)^```", path.read_text(encoding="utf-8"), flags=re.S | re.M)


BLOCKS = [(path.relative_to(ROOT).as_posix(), index, block)
          for path in DOCUMENTS for index, block in enumerate(python_blocks(path))]


def test_the_documents_have_examples():
    assert len(BLOCKS) >= 7
    assert {name for name, _, _ in BLOCKS} >= {"docs/guide/quickstart.md", "docs/guide/extending.md",
                                               "docs/guide/pettingzoo.md", "docs/guide/planner.md"}


def test_every_fenced_python_block_is_collected():
    """A block fenced ```py or ```Python would be skipped silently: the documents use ```python only."""
    odd = [f"{path.relative_to(ROOT)}: {fence}" for path in DOCUMENTS
           for fence in re.findall(r"^```([A-Za-z0-9]+)$", path.read_text(encoding="utf-8"), flags=re.M)
           if fence.lower() in ("py", "python", "python3", "pycon") and fence != "python"]
    assert not odd, odd


@pytest.mark.parametrize("name, index, block", BLOCKS, ids=[f"{name}-{index}" for name, index, _ in BLOCKS])
def test_example_runs(name, index, block, tmp_path, monkeypatch):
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
        exec(compile(block, f"{name} python block {index}", "exec"), module.__dict__)
    finally:
        SELECTORS.clear()
        SELECTORS.update(registered)
        LEARNERS.clear()
        LEARNERS.update(learners)
