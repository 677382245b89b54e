"""mkdocs hook: links from the site's pages to the repository's files outside docs/.

The home page and the reproduction page include ../README.md and ../REPRODUCTION.md, whose links are written
for a clone (``REPRODUCTION.md``, ``runs/quick.yaml``, ``cceea/run.py``); the include plugin rewrites them
relative to the including page (``../runs/quick.yaml``), which is outside the site. Here, after the include
plugin, every relative link of a page that leaves docs/ is resolved in the repository:

- README.md and REPRODUCTION.md become the pages that show them (index.md, reproduction.md);
- any other existing file of the repository (a config, a script, a module) is copied into the site under
  ``source/`` with its path, and the link points at that copy;
- a link to nothing is left as it is, so mkdocs reports it and ``--strict`` fails.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

#: Repository files the site shows as pages (the pages that include them).
SHOWN_AS = {"README.md": "index.md", "REPRODUCTION.md": "reproduction.md"}
#: Where copies of the other repository files go inside the site.
COPIES = "source"

# a markdown link or image target: ](target#fragment "title")
_LINK = re.compile(r"(\]\()([^)\s#]+)(#[^)\s]*)?((?:\s+\"[^\"]*\")?\))")
_FENCE = re.compile(r"^(```|~~~)")


def _rewrite(target: str, page_dir: Path, docs_dir: Path, files: Files, config: Any) -> str:
    if re.match(r"[a-zA-Z][a-zA-Z0-9+.-]*:", target) or target.startswith("/"):
        return target
    resolved = Path(os.path.normpath(page_dir / target))
    repo = docs_dir.parent
    if resolved.is_relative_to(docs_dir) or not resolved.is_relative_to(repo):
        return target  # a page or file of the site (mkdocs checks it), or not ours to change
    rel = resolved.relative_to(repo).as_posix()
    if rel in SHOWN_AS:
        site_path = docs_dir / SHOWN_AS[rel]
    elif resolved.is_file():
        uri = f"{COPIES}/{rel}"
        if files.get_file_from_path(uri) is None:
            # copied with the static files, which mkdocs writes after every page's markdown is read
            files.append(File.generated(config, uri, abs_src_path=str(resolved)))
        site_path = docs_dir / uri
    else:
        return target  # broken: left for mkdocs to report
    return Path(os.path.relpath(site_path, page_dir)).as_posix()


def on_page_markdown(markdown: str, page: Any, config: Any, files: Files) -> str:
    """Point the page's links to repository files outside docs/ at the site's page or copy of each."""
    docs_dir = Path(config["docs_dir"]).resolve()
    page_dir = (docs_dir / page.file.src_uri).parent
    out, fenced = [], False
    for line in markdown.splitlines(keepends=True):
        if _FENCE.match(line.lstrip()):
            fenced = not fenced
        if not fenced:
            line = _LINK.sub(lambda m: m.group(1) + _rewrite(m.group(2), page_dir, docs_dir, files, config)
                             + (m.group(3) or "") + m.group(4), line)
        out.append(line)
    return "".join(out)
