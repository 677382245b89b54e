"""python -m cceea.report: one self-contained HTML page whose tables are cceea.analysis.summary's, read back as a person
(and a browser) would see them."""

from __future__ import annotations

import base64
import html
import io
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest
import yaml
from PIL import Image

from cceea import train
from cceea.analysis.report import build_report, main
from cceea.analysis.summary import Episodes, folder_table, summarize, summarize_sweep, sweep_table
from cceea.running.config import inactive_keys
from cceea.sweep import runner as sweep_runner
from cceea.sweep.__main__ import main as sweep_main
from cceea.sweep.folder import parse_assignment, read_sweep_folder
from tests.configs import TINY

ROOT = Path(__file__).resolve().parents[1]


class Page(HTMLParser):
    """The tables (by class: rows of cell texts, and each row's class) and the image sources of a page."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.tables: dict[str, list[list[str]]] = {}
        self.row_classes: dict[str, list[str]] = {}
        self.images: list[str] = []
        self.urls: list[str] = []
        self.scripts = 0
        self._table: str | None = None
        self._cell: list[str] | None = None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for name in ("src", "href"):
            if name in a:
                self.urls.append(a[name])
        if tag == "script":
            self.scripts += 1
        elif tag == "img":
            self.images.append(a["src"])
        elif tag == "table":
            self._table = a.get("class") or ""
            self.tables.setdefault(self._table, [])
            self.row_classes.setdefault(self._table, [])
        elif tag == "tr" and self._table is not None:
            self.tables[self._table].append([])
            self.row_classes[self._table].append(a.get("class") or "")
        elif tag in ("td", "th") and self._table is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.tables[self._table][-1].append("".join(self._cell))
            self._cell = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def check_self_contained(page: Page) -> None:
    """Every image is an embedded PNG that decodes; nothing is fetched from elsewhere; no script is needed."""
    assert page.images, "no figure"
    for src in page.images:
        assert src.startswith("data:image/png;base64,"), src[:60]
        data = base64.b64decode(src.split(",", 1)[1], validate=True)
        with Image.open(io.BytesIO(data)) as im:
            im.load()
            assert im.format == "PNG" and im.width > 100 and im.height > 100
    assert page.scripts == 0
    assert all(u.startswith(("data:", "#")) for u in page.urls), [u for u in page.urls if not u.startswith("data:")]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """A real 2 x 2 sweep of 3 seeds on quick.yaml's world (4 generations), one job of which fails."""
    tmp = tmp_path_factory.mktemp("report")
    path = tmp / "sweep.yaml"
    path.write_text(yaml.safe_dump({"name": "t", "base": str(ROOT / "runs" / "quick.yaml"), "seeds": 3,
                                    "set": {"generations": 4, "parallel.workers": 1},
                                    "grid": {"reward.selector": ["uniform", "dmcs"], "domain.types": [2, 3]}}))
    real = sweep_runner.run_job

    def flaky(folder: str, k: int) -> int:  # runs in the forked job process
        if folder.endswith("types-3_selector-uniform") and k == 1:
            raise ValueError("synthetic failure")
        return real(folder, k)

    mp = pytest.MonkeyPatch()
    mp.setattr(sweep_runner, "run_job", flaky)
    try:
        assert sweep_main([str(path), "--out", str(tmp / "out"), "--jobs", "2", "--quiet"]) == 1
    finally:
        mp.undo()
    return tmp / "out"


def test_sweep_report_tables_are_the_summary_and_images_decode(sweep, tmp_path, capsys):
    out = tmp_path / "report.html"
    assert main([str(sweep), "--out", str(out), "--baseline", "reward.selector=uniform"]) == 0
    assert "wrote" in capsys.readouterr().out
    page = Page(out.read_text())
    check_self_contained(page)
    s = read_sweep_folder(sweep, warn=lambda line: None)
    baseline = parse_assignment(s, "reward.selector=uniform")
    head, cells = sweep_table(summarize_sweep(s, s.primary_keys, baseline), s.primary_keys, baseline)
    assert page.tables["summary"] == [head, *cells]
    assert any("P(improvement)" in h for h in head) and any(c[-4] for c in cells)  # a ratio was computed
    # the failed job is listed with its one-line error
    failed = [r for r, c in zip(page.tables[""], page.row_classes[""], strict=True) if c == "failed"]
    assert failed == [["types-3_selector-uniform", "1", "ValueError: synthetic failure"]]
    index = page.tables["index"]
    assert len(index) == 1 + 12 and sum(r.count("failed") for r in index) == 1
    # options that change nothing in any run are marked so, with the reason
    config = dict(zip((r[0] for r in page.tables["config"][1:]), page.row_classes["config"][1:], strict=True))
    everywhere = set.intersection(*({i.split(" (")[0] for i in inactive_keys(r.config)} for r in s.runs))
    for key in everywhere:
        marked = [k for k in config if k == key or k.startswith(key + ".")]
        assert marked and all(config[k] == "inactive" for k in marked), key
    assert config["reward.selector"] == "varies"
    # provenance of the sweep and every run, with the commit
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True).stdout
    prov = page.tables["provenance"]
    assert len(prov) == 1 + 1 + 4 and all(r[1] == commit.strip()[:10] for r in prov[1:])
    # curves, G against types (it varies), posteriors of the two dmcs runs, the champion's still
    assert len(page.images) == 5


def test_sweep_report_passes_horizon_and_against_through(sweep):
    s = read_sweep_folder(sweep, warn=lambda line: None)
    by = ["reward.selector"]
    against = [parse_assignment(s, "reward.selector=dmcs", "--against")]
    horizon = Episodes(30)
    page = Page(build_report([sweep], by=by, against=["reward.selector=dmcs"], horizon=horizon))
    head, cells = sweep_table(summarize_sweep(s, by, None, None, horizon, against), by, None, against, horizon)
    assert page.tables["summary"] == [head, *cells] and "first 30 episodes" in head[3]


def test_run_folders_report(tmp_path):
    # one seed: no interval, still a page
    a = train(TINY, seeds=1, overrides=["reward.selector=uniform"], out=tmp_path / "one", progress=False).out
    b = train(TINY, seeds=2, overrides=["reward.shaping=dpp", "reward.selector=dmcs", "domain.types=3"],
              out=tmp_path / "two", progress=False).out
    page = Page(build_report([a, b], last=1))
    check_self_contained(page)
    head, cells = folder_table([summarize(a, 1), summarize(b, 1)], 1)
    # summary's cells; a one-seed run says "1 seed" where a spread would be, in both
    assert all(cells[0][i].endswith(" (1 seed)") and " ± " in cells[1][i] for i in (4, 5))
    assert page.tables["summary"] == [head, *cells]
    assert head[head.index("normalised G") + 1] == "fraction of planner" and all(c[5] for c in cells)
    assert [r[3] for r in page.tables["index"][1:]] == ["done"] * 3
    # curves, G against types (2 and 3), b's posterior, the champion's still
    assert len(page.images) == 4


def test_a_treatments_options_are_shown_as_the_treatments(sweep):
    """In a sweep over reward.selector, DMCS's options are DMCS's (in force in its runs), not greyed."""
    page = Page(build_report([sweep], baseline="reward.selector=uniform"))
    rows = {r[0]: (r, c) for r, c in zip(page.tables["config"][1:], page.row_classes["config"][1:], strict=True)}
    (key, value, note), cls = rows["reward.dmcs.alpha"]
    assert cls == "treatment" and value == "1.0", (cls, note)
    assert note.startswith("option of the treatment reward.selector=dmcs (in force in 2 of 4 runs")
    assert rows["reward.dmcs_joint.alpha"][1] == "inactive"  # no run uses dmcs_joint
    # named by the grid key the reason names ("selector uniform learns nothing"), never by the runs' names
    assert rows["reward.credit"][0][2].startswith("option of the treatment reward.selector=dmcs ")


def test_sweep_curves_name_the_learner_the_runs_share(sweep):
    from cceea.analysis.plot import plot_sweep_curves

    title = plot_sweep_curves(sweep).axes[0].get_title()
    assert title.startswith(f"{sweep.name} (ga): ") and title.endswith("95% bootstrap band"), title


def test_how_to_read_names_the_baseline_the_resamples_and_the_tests(sweep):
    page = build_report([sweep], baseline="reward.selector=uniform")
    section = page.split('id="how-to-read"', 1)[1].split("</div>", 1)[0]
    for needle in ("ratio to reward.selector=uniform", "the group with reward.selector=uniform and the same values",
                   "10,000 resamples", "95% confidence", "two-sided permutation test", "two-sided Welch",
                   "Few seeds:"):
        assert needle in section, needle


def test_learners_that_differ_are_compared_against_episodes(tmp_path):
    a = train(TINY, out=tmp_path / "ga", progress=False).out
    b = train(TINY, overrides=["learner.name=cma"], out=tmp_path / "cma", progress=False).out
    assert "Learning curves against episodes" in build_report([a, b])
    assert "Learning curves against generations" in build_report([a])


@pytest.mark.parametrize(("args", "needle"), [
    (["{tmp}/nothing"], "no such folder"),
    (["{run}", "--baseline", "reward.selector=uniform"], "only for a sweep folder"),
    (["{run}", "--horizon", "99"], "--horizon 99"),
    (["{run}", "--horizon", "2", "--horizon-episodes", "5"], "give one horizon"),
    (["{run}", "--bogus"], "unrecognized arguments"),
    (["{sweep}", "{run}"], "give it alone"),
    (["{sweep}", "--baseline", "reward.selector=nope"], "reward.selector has values"),
    (["{sweep}", "--by", "domain.nope"], "not a grid key"),
])
def test_bad_input_is_one_line_and_status_2(sweep, tmp_path, capsys, args, needle):
    run = train(TINY, out=tmp_path / "run", progress=False).out
    argv = [a.format(tmp=tmp_path, run=run, sweep=sweep) for a in args]
    assert main([*argv, "--out", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and err.count("\n") == 1 and needle in err, err
    assert not (tmp_path / "r.html").exists()


def _chromium() -> str | None:
    return next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome") if shutil.which(n)), None)


#: Measures the page as a browser lays it out and appends the numbers as JSON in <pre id="measured">; added to
#: a copy of the page only (the report itself holds no script).
MEASURE = """<script>
window.addEventListener("load", () => {
  const lines = (el) => { const r = document.createRange(); r.selectNodeContents(el);
    return new Set([...r.getClientRects()].filter(x => x.width > 0).map(x => Math.round(x.top))).size; };
  const summary = document.querySelector("table.summary");
  const out = {
    viewport: document.documentElement.clientWidth, page_width: document.documentElement.scrollWidth,
    summary_right: summary.getBoundingClientRect().right,
    cells_right: Math.max(...[...summary.querySelectorAll("td")].map(c => c.getBoundingClientRect().right)),
    headers: Object.fromEntries([...summary.querySelectorAll("th")].map(h => [h.textContent, lines(h)])),
    images: [...document.images].map(i => [i.complete, i.naturalWidth, i.getBoundingClientRect().right]),
  };
  const pre = document.createElement("pre"); pre.id = "measured"; pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def _layout(browser: str, page: Path, width: int) -> dict:
    """The measurements of MEASURE for ``page`` in a ``width`` px wide window."""
    import json

    measured = page.with_name(f"measured_{page.name}")
    measured.write_text(page.read_text().replace("</body>", MEASURE + "</body>"))
    proc = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                           f"--window-size={width},1000", "--virtual-time-budget=10000", "--dump-dom",
                           measured.as_uri()], capture_output=True, text=True, timeout=120)
    found = re.search(r'<pre id="measured">(.*?)</pre>', proc.stdout)
    assert proc.returncode == 0 and found, proc.stderr[-2000:]
    return json.loads(html.unescape(found.group(1)))


def test_the_page_renders_in_a_browser(sweep, tmp_path):
    browser = _chromium()
    if browser is None:
        pytest.skip("no chromium binary on PATH (apt-get install chromium): the browser rendering is not checked")
    out = tmp_path / "report.html"
    assert main([str(sweep), "--out", str(out), "--baseline", "reward.selector=uniform"]) == 0
    for width in (1400, 800):
        shot = tmp_path / f"shot{width}.png"
        proc = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                               f"--window-size={width},1600", f"--screenshot={shot}", out.as_uri()],
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0 and shot.is_file(), proc.stderr[-2000:]
        with Image.open(shot) as im:
            rgb = im.convert("RGB")
            assert rgb.size == (width, 1600)
            assert len(rgb.getcolors(maxcolors=1 << 20)) > 50, "the page is blank"
            # the summary table sits below the title; its band must hold text and rules, not one colour
            band = rgb.crop((20, 290, width - 20, 480))
            colours = band.getcolors(maxcolors=1 << 20)
            assert colours is not None and len(colours) > 20, "the summary table is not visible"
            dark = sum(n for n, (r, g, b) in colours if r + g + b < 200)
            assert dark > 500, "no text in the table region"
        layout = _layout(browser, out, width)
        view = layout["viewport"]
        assert view == width and layout["page_width"] <= view, layout  # the page never scrolls sideways
        # every column of the summary, the comparison columns included, is in view without scrolling
        assert layout["summary_right"] <= view and layout["cells_right"] <= view, layout
        assert len(layout["images"]) == 5 and all(done and w > 100 and right <= view
                                                  for done, w, right in layout["images"]), layout["images"]
        if width == 1400:  # the header row is shown as a row: no header breaks inside a word
            assert layout["headers"]["P(improvement)"] == 1, layout["headers"]


# ---------------------------------------------------------------------------------------------- cceea COMMAND


@pytest.mark.parametrize("command", ["run", "sweep", "summary", "plot", "report", "plan", "bench"])
def test_console_command_dispatches_with_the_same_flags_and_status(command, capsys):
    from cceea.cli import COMMANDS
    from cceea.cli import main as cceea

    module = __import__(COMMANDS[command][0], fromlist=["main"])
    python_m = "python -m " + COMMANDS[command][0].removesuffix(".__main__").removesuffix(".cli")
    assert cceea([command, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: cceea {command} ")  # named as it was called (the usage lines wrap to the name)
    assert module.main(["--help"]) == 0
    direct = capsys.readouterr().out
    assert direct.startswith(f"usage: {python_m} ") and direct.split("\n\n", 1)[1] == out.split("\n\n", 1)[1]
    assert cceea([command, "--no-such-flag"]) == 2
    err = capsys.readouterr().err
    assert module.main(["--no-such-flag"]) == 2 and "error" in err
    assert capsys.readouterr().err.replace(python_m, f"cceea {command}") == err


def test_console_command_unknown_or_missing_is_one_line_and_status_2(capsys):
    from cceea.cli import main as cceea

    for argv in (["frobnicate"], []):
        assert cceea(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("error:") and err.count("\n") == 1 and "run, sweep, summary, plot, report" in err
    assert cceea(["--help"]) == 0 and "report" in capsys.readouterr().out


def test_console_command_runs_a_report(sweep, tmp_path, capsys):
    from cceea.cli import main as cceea

    assert cceea(["report", str(sweep), "--out", str(tmp_path / "r.html")]) == 0
    assert (tmp_path / "r.html").stat().st_size > 10_000
    assert cceea(["summary", str(sweep), "--csv"]) == 0 and "g_mean" in capsys.readouterr().out


def test_the_console_script_is_declared_and_runs_as_a_process(tmp_path):
    import configparser
    import os
    import sys

    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg")
    assert cfg["options.entry_points"]["console_scripts"].split() == ["cceea", "=", "cceea.cli:main"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run([sys.executable, "-m", "cceea.cli", "report", str(tmp_path / "nothing")],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "no such folder" in proc.stderr


def test_a_sweep_of_many_groups_pools_its_curves_by_the_key_of_most_values():
    from cceea.analysis.report import MAX_LINES, _curve_keys
    from cceea.sweep.folder import SweepFolder, SweepRun

    runs = [SweepRun(Path(f"r{i}"), {}, {"domain.world_size": 10 + i // 2, "reward.selector": ["a", "b"][i % 2]})
            for i in range(2 * (MAX_LINES + 1))]
    sweep = SweepFolder(Path("s"), runs, ["domain.world_size", "reward.selector"],
                        ["domain.world_size", "reward.selector"])
    assert _curve_keys(sweep, None) == (["reward.selector"], ["domain.world_size"])
    assert _curve_keys(sweep, ["reward.selector"]) == (["reward.selector"], [])
    few = SweepFolder(Path("s"), runs[:4], sweep.grid_keys, sweep.primary_keys)
    assert _curve_keys(few, None) == (["domain.world_size", "reward.selector"], [])
