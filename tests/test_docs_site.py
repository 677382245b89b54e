"""The documentation site (mkdocs.yml): built in strict mode, then opened in headless Chromium from a local server:
every page of the nav renders with its heading in the site's layout, the API reference shows rendered
docstrings, the tutorial shows its stored figures, and the site's own search finds "DMCS"."""

from __future__ import annotations

import functools
import html
import importlib.util
import inspect
import json
import os
import re
import subprocess
import sys
import threading
import time
import urllib.parse
import urllib.request
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest

from tests.test_report import _chromium

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
NOTEBOOK = DOCS / "tutorial.ipynb"

#: The page the probe holds open on the site's search, with its query in the URL as material reads it.
SEARCH_URL = "?q=DMCS"
#: A query no page contains: the search must say so (a search that lists everything fails the test).
NONSENSE_URL = "?q=qqzzxxnotaword"

#: Loads each page in an iframe of one browser session and writes, for each, the DOM the browser built (after
#: the page's scripts ran) and its images as laid out. Waiting is a request the test's server answers after
#: a real delay: headless Chromium's virtual time stops while a request is open, so the search's web worker
#: (real time) gets to build its index and answer.
PROBE = """<!doctype html><html><head><meta charset="utf-8"><title>probe</title></head><body>
<iframe id="page" width="1280" height="900"></iframe><pre id="probe">waiting</pre>
<script>
const URLS = %s;
const hold = (ms) => fetch("/__hold?ms=" + ms, {cache: "no-store"});
const frame = document.getElementById("page");
(async () => {
  const out = {};
  for (const url of URLS) {
    await new Promise((done) => { frame.onload = done; frame.src = url; });
    const searching = url.includes("?q=");
    let doc = frame.contentDocument;
    for (let i = 0; i < (searching ? 150 : 2); i++) {
      await hold(100);
      doc = frame.contentDocument;
      const meta = doc.querySelector(".md-search-result__meta");
      if (searching && meta && /match/i.test(meta.textContent)) break;
    }
    const results = [...doc.querySelectorAll(".md-search-result__item")];
    out[url] = {
      status: doc.title, dom: doc.documentElement.outerHTML,
      images: [...doc.images].map((im) => [im.src.slice(0, 40), im.complete, im.naturalWidth]),
      search_meta: (doc.querySelector(".md-search-result__meta") || {}).textContent || null,
      search_results: results.map((r) => [(r.querySelector("h1, h2") || r).textContent.trim(),
                                           (r.querySelector("a") || {}).href || null]),
    };
  }
  document.getElementById("probe").textContent = JSON.stringify(out);
})();
</script></body></html>"""


class SiteHandler(SimpleHTTPRequestHandler):
    """The built site as files, plus ``/__hold?ms=N``, which answers after N real milliseconds."""

    def do_GET(self) -> None:  # noqa: N802 (http.server's name)
        url = urllib.parse.urlsplit(self.path)
        if url.path == "/__hold":
            time.sleep(min(float(urllib.parse.parse_qs(url.query).get("ms", ["100"])[0]), 2000) / 1000)
            self.send_response(204)
            self.end_headers()
            return
        super().do_GET()

    def log_message(self, *args: Any) -> None:
        pass


class QuietServer(ThreadingHTTPServer):
    """Says nothing when the browser drops a connection (an iframe that moves on to the next page)."""

    def handle_error(self, request: Any, client_address: Any) -> None:
        if not isinstance(sys.exc_info()[1], ConnectionError):
            super().handle_error(request, client_address)


def nav_pages() -> list[str]:
    """The source files of the nav of mkdocs.yml, in order (docs/-relative)."""
    from mkdocs.config import load_config

    def walk(items: list) -> list[str]:
        out: list[str] = []
        for item in items:
            value = next(iter(item.values())) if isinstance(item, dict) else item
            out += walk(value) if isinstance(value, list) else [value]
        return out

    return walk(load_config(str(ROOT / "mkdocs.yml"))["nav"])


def page_url(src: str) -> str:
    """The site URL of a docs/ file under mkdocs' directory URLs (guide/install.md -> guide/install/)."""
    path = Path(src).with_suffix("")
    return "" if str(path) == "index" else (str(path.parent) + "/" if path.name == "index" else f"{path}/")


def _plain(markdown: str) -> str:
    """A markdown heading's text as a browser shows it (links, code marks and emphasis dropped)."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", markdown)
    return re.sub(r"[`*_]", "", text).strip()


def expected_title(src: str) -> str | None:
    """The first level-1 heading of a page's source: of the file it includes, or of the notebook's first
    markdown cell that has one."""
    path = DOCS / src
    if path.suffix == ".ipynb":
        cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
        lines = [line for c in cells if c["cell_type"] == "markdown" for line in "".join(c["source"]).splitlines()]
    else:
        text = path.read_text(encoding="utf-8")
        included = re.search(r"{%\s*include-markdown\s+\"([^\"]+)\"", text)
        if included:
            text = (path.parent / included.group(1)).read_text(encoding="utf-8")
        lines = text.splitlines()
    return next((_plain(line[2:]) for line in lines if line.startswith("# ")), None)


def _texts(dom: str, tag: str) -> list[str]:
    """The texts of every ``tag`` element of a DOM (markup and the permalink sign dropped)."""
    found = re.findall(rf"<{tag}\b[^>]*>(.*?)</{tag}>", dom, re.S)
    return [html.unescape(re.sub(r"<[^>]+>", "", t)).replace("¶", "").strip() for t in found]


def notebook_images() -> int:
    """The number of stored image outputs of the tutorial notebook."""
    cells = json.loads(NOTEBOOK.read_text(encoding="utf-8"))["cells"]
    return sum(1 for c in cells for o in c.get("outputs", []) if any(k.startswith("image/") for k in o.get("data", {})))


@pytest.fixture(scope="session")
def site(tmp_path_factory) -> Path:
    """The site built by ``python -m mkdocs build --strict`` into a temporary folder."""
    if importlib.util.find_spec("mkdocs") is None:
        pytest.skip("mkdocs is not installed (python -m pip install -e '.[docs]'): the documentation site is "
                    "not checked")
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert proc.returncode == 0, "mkdocs build --strict failed:\n" + proc.stderr[-4000:]
    return out


@pytest.fixture(scope="session")
def server(site):
    """The base URL of a local HTTP server of the built site (on a free port, in a thread)."""
    httpd = QuietServer(("127.0.0.1", 0), functools.partial(SiteHandler, directory=str(site)))
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()
    httpd.server_close()


@pytest.fixture(scope="session")
def rendered(site, server) -> dict[str, dict[str, Any]]:
    """For every nav page and the two searches, what headless Chromium built (see PROBE), by URL."""
    browser = _chromium()
    if browser is None:
        pytest.skip("no chromium binary on PATH (apt-get install chromium): the site's pages are not opened")
    urls = [page_url(src) for src in nav_pages()] + [SEARCH_URL, NONSENSE_URL]
    (site / "__probe.html").write_text(PROBE % json.dumps(["/" + u for u in urls]), encoding="utf-8")
    proc = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=600000",
                           "--dump-dom", server + "__probe.html"], capture_output=True, text=True, timeout=500)
    found = re.search(r'<pre id="probe">(.*?)</pre>', proc.stdout, re.S)
    assert proc.returncode == 0 and found and found.group(1) != "waiting", proc.stderr[-2000:]
    return {url.lstrip("/"): value for url, value in json.loads(html.unescape(found.group(1))).items()}


def test_every_page_of_the_nav_renders(server, rendered):
    pages = nav_pages()
    assert len(pages) >= 16 + 5, pages  # home, the guide, tutorial, reproduction, design and the reference
    problems = []
    for src in pages:
        url = page_url(src)
        with urllib.request.urlopen(server + url) as response:  # a missing page raises HTTPError 404
            assert response.status == 200, url
        page = rendered[url]
        dom, title = page["dom"], expected_title(src)
        if title is None:
            problems.append(f"{src}: its source has no '# ' heading")
        elif title not in _texts(dom, "h1"):
            problems.append(f"{src}: no h1 {title!r} in the page (h1s: {_texts(dom, 'h1')})")
        for part in ("md-header", "md-sidebar--primary", "md-content", "md-search__input", "md-footer"):
            if f'class="{part}' not in dom and f" {part}" not in dom:
                problems.append(f"{src}: no {part} (the material layout)")
        if "404" in page["status"] or "Error response" in dom:
            problems.append(f"{src}: {page['status']}")
        problems += [f"{src}: image {src_!r} did not load" for src_, done, width in page["images"]
                     if not (done and width > 0)]
    assert not problems, "\n".join(problems)


def test_the_api_reference_renders_the_docstrings(rendered):
    from cfselectors import make_selector

    dom = rendered[page_url("reference/cfselectors.md")]["dom"]
    start = dom.index('id="cfselectors.registry.make_selector"')
    block = dom[start:dom.index('class="doc doc-heading"', start + 50)]
    signature = html.unescape(re.sub(r"<[^>]+>", "", block[:block.index("doc-contents")]))
    assert re.search(r"make_selector\s*\(", signature) and re.search(r"->\s*Selector", signature), signature
    section = re.search(r'doc-section-title">Parameters:</span>.*?</table>', block, re.S)
    assert section, "make_selector's reference has no Parameters section"
    table = section.group(0)
    names = [n.strip() for n in _texts(table, "code")]
    for name, parameter in inspect.signature(make_selector).parameters.items():
        shown = f"**{name}" if parameter.kind is inspect.Parameter.VAR_KEYWORD else name
        assert shown in names, f"make_selector's parameter {shown} is not in its Parameters table: {names}"
    first_line = inspect.getdoc(make_selector).splitlines()[0]
    words = re.sub(r"`", "", first_line)
    assert words in html.unescape(re.sub(r"<[^>]+>", "", block)), "the docstring's summary line is not shown"


def test_the_tutorial_shows_its_stored_figures(rendered):
    stored = notebook_images()
    if stored == 0:
        pytest.skip("docs/tutorial.ipynb is stored without outputs: its figures are not checked")
    page = rendered[page_url("tutorial.ipynb")]
    shown = [(done, width) for src, done, width in page["images"] if src.startswith("data:image/")]
    assert len(shown) >= stored and all(done and width > 0 for done, width in shown), page["images"]


def test_search_finds_dmcs(server, rendered):
    page = rendered[SEARCH_URL]
    assert page["search_meta"] and re.match(r"\d+ matching documents?", page["search_meta"]), page["search_meta"]
    assert page["search_results"], "the search lists no results"
    for title, href in page["search_results"]:  # each result opens a page of the site that holds the word
        assert href and href.startswith(server) and "__probe" not in href, (title, href)
        with urllib.request.urlopen(href.split("#")[0]) as response:
            assert response.status == 200 and "dmcs" in response.read().decode().lower(), (title, href)
    # the same search box with a word no page holds: it says so, so the results above are the query's
    assert rendered[NONSENSE_URL]["search_meta"] == "No matching documents", rendered[NONSENSE_URL]["search_meta"]
    assert not rendered[NONSENSE_URL]["search_results"]
