"""The project's documents resolve in a clone: every citation of docs/design.md names an anchor it has, and the
README, REPRODUCTION, the design and the user guide (docs/guide/*.md) link only to files inside the repository,
and to headings those files have."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DESIGN = ROOT / "docs" / "design.md"
SOURCES = ("cceea", "cfselectors", "domains", "tests", "examples", "runs", "docs")
_CITATION = re.compile(r"docs/design\.md((?:#[a-z0-9-]+)(?:,? ?(?:and |to )?#[a-z0-9-]+)*)")


def _texts() -> list[Path]:
    files = [ROOT / "README.md", ROOT / "REPRODUCTION.md"]
    for top in SOURCES:
        files += [p for p in sorted((ROOT / top).rglob("*")) if p.suffix in (".py", ".md", ".ipynb", ".yaml", ".sh")]
    return [p for p in files if p.is_file()]


def anchors() -> set[str]:
    """The explicit anchors of docs/design.md (``<a id="...">``)."""
    return set(re.findall(r'<a id="([a-z0-9-]+)"></a>', DESIGN.read_text(encoding="utf-8")))


def test_design_has_the_sections_the_code_cites():
    assert {"layout", "world", "sensor", "rewards", "kernel-contract", "algorithm-1", "selectors", "coevolution",
            "evaluation-map", "sweeps", "measuring", "learners", "planner", "decisions"} <= anchors()


def test_every_citation_names_an_anchor_of_the_design():
    known = anchors()
    bad = []
    for path in _texts():
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for m in _CITATION.finditer(line):
                bad += [f"{path.relative_to(ROOT)}:{n}: #{a}" for a in re.findall(r"#([a-z0-9-]+)", m.group(1))
                        if a not in known]
    assert not bad, "citations of docs/design.md with no such anchor: " + "; ".join(bad)


def test_no_citation_of_a_file_a_clone_does_not_have():
    stale = [f"{p.relative_to(ROOT)}:{n}" for p in _texts() if p != Path(__file__).resolve()
             for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if "DESIGN.md" in line]
    assert not stale, stale


def _documents() -> list[Path]:
    """The documents a reader follows links in: the README, REPRODUCTION, the design and the guide's pages."""
    return [ROOT / "README.md", ROOT / "REPRODUCTION.md", DESIGN, *sorted((ROOT / "docs" / "guide").glob("*.md"))]


def _without_code(text: str) -> str:
    """``text`` with its fenced code blocks and inline code removed: a link or heading there is not one."""
    return re.sub(r"`[^`\n]*`", "", re.sub(r"^```.*?^```", "", text, flags=re.S | re.M))


def heading_anchors(path: Path) -> set[str]:
    """The anchors of a markdown file's headings that GitHub and mkdocs both give, and its explicit ``<a id>``s."""
    text = path.read_text(encoding="utf-8")
    found = set(re.findall(r'<a id="([^"]+)"></a>', text))
    for heading in re.findall(r"^#{1,6} (.+?)\s*$", re.sub(r"^```.*?^```", "", text, flags=re.S | re.M), flags=re.M):
        words = heading.replace("`", "").strip().lower()
        github = re.sub(r"[^\w\- ]", "", words).replace(" ", "-")
        mkdocs = re.sub(r"[-\s]+", "-", re.sub(r"[^\w\s-]", "", words).strip())
        if github == mkdocs:
            found.add(github)
    return found


def test_documents_link_inside_the_repository():
    assert len(_documents()) > 3 + 10  # the guide's pages are there
    bad = []
    for path in _documents():
        name = path.relative_to(ROOT).as_posix()
        text = path.read_text(encoding="utf-8")
        assert "../shared" not in text, name
        for target, anchor in re.findall(r"\]\(([^)#\s]*)(?:#([^)\s]*))?\)", _without_code(text)):
            if re.match(r"[a-z]+://", target):
                continue
            resolved = (path.parent / target).resolve() if target else path
            if not (resolved.is_relative_to(ROOT) and resolved.exists()):
                bad.append(f"{name}: link to {target}")
            elif anchor and resolved.suffix == ".md" and anchor not in heading_anchors(resolved):
                bad.append(f"{name}: link to {target}#{anchor}, a heading {resolved.name} does not have")
    assert not bad, "\n".join(bad)


def test_heading_anchors_are_the_ones_github_and_mkdocs_give(tmp_path):
    path = tmp_path / "page.md"
    path.write_text("# Policy gradient (`pg`)\n\n## Throughput, scaling and the 2-worker speedup (2026-12-20)\n\n"
                    "## A - B\n```\n# not a heading\n```\n", encoding="utf-8")
    # "A - B" is a---b on GitHub and a-b in mkdocs: a link to it would break in one of them
    assert heading_anchors(path) == {"policy-gradient-pg", "throughput-scaling-and-the-2-worker-speedup-2026-12-20"}


#: What ties a comment to the project's history instead of saying what is true: an issue number, a date,
#: "today", "the issue's case".
_HISTORY = re.compile(r"\bissue ?#?\d+|\bissues? \d+|\b20\d\d-\d\d-\d\d\b|\btoday\b|\bthe issue's\b|\bitems? \d+\b",
                      re.IGNORECASE)


def test_code_says_what_is_true_without_its_history():
    """No issue numbers, dates or "today" in the code's comments and docstrings, nor in file names."""
    found = []
    for top in ("cceea", "cfselectors", "domains", "tests"):
        for p in sorted((ROOT / top).rglob("*.py")):
            if p == Path(__file__).resolve():
                continue
            if re.search(r"issue\d", p.name):
                found.append(str(p.relative_to(ROOT)))
            for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
                if _HISTORY.search(line):
                    found.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()[:80]}")
    assert not found, "\n".join(found)
