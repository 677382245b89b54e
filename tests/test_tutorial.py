"""docs/tutorial.ipynb: public API only, stored with its outputs, and those outputs current.

The notebook is re-executed (twice, from a folder that is not the repository's) and every text output is
compared with the stored one; figures are compared by count and kind only (their PNG bytes vary between
matplotlib builds). A change that changes what the tutorial prints is refreshed with
``python -m tests.tutorial_refresh``.
"""

from __future__ import annotations

import ast
import copy
import difflib
import importlib

import pytest

from cceea import ConfigError, config_file
from cceea.analysis.summary import main as summary_main
from cceea.analysis.summary import markdown_table, summarize_sweep, sweep_table
from cceea.running import config as config_module
from cceea.sweep import read_sweep_folder
from tests.tutorial_refresh import NOTEBOOK, REFRESH, ROOT, execute, normalise

#: The project modules the tutorial may import from, each through its ``__all__``: what the packages document
#: as their API (``cceea``'s and ``cceea.sweep``'s docstrings, ``cceea.analysis``'s modules, ``cfselectors``).
PUBLIC_MODULES = ("cceea", "cceea.sweep", "cceea.analysis.summary", "cceea.analysis.plot", "cceea.analysis.report",
                  "cceea.analysis.stats", "cfselectors", "cfselectors.testing")
PROJECT_PACKAGES = ("cceea", "cfselectors", "domains")
TEXT_PREFIX = "text/"


def _nbformat():
    pytest.importorskip("nbclient", reason="nbclient is not installed (pip install '.[test]'): the tutorial "
                        "notebook is not executed")
    pytest.importorskip("ipykernel", reason="ipykernel is not installed: the tutorial notebook is not executed")
    import nbformat

    return nbformat


# ---------------------------------------------------------------------------------------------- comparing


def text_outputs(cell) -> list[str]:
    """Each output of a code cell as text: its kind, then its stream text or its text/* representations (an
    image output keeps its text/plain, ``<Figure size ... with 1 Axes>``)."""
    texts = []
    for out in cell.outputs:
        if out.output_type == "stream":
            texts.append(f"[{out.name}]\n{out.text}")
        elif out.output_type == "error":
            texts.append(f"[error] {out.ename}: {out.evalue}")
        else:
            for mime in sorted(m for m in out.data if m.startswith(TEXT_PREFIX)):
                texts.append(f"[{out.output_type} {mime}]\n{out.data[mime]}")
    return texts


def image_kinds(cell) -> list[list[str]]:
    """The image types of each output of a code cell that shows one (``[["image/png"], ...]``)."""
    return [sorted(m for m in out.get("data", {}) if m.startswith("image/")) for out in cell.outputs
            if any(m.startswith("image/") for m in out.get("data", {}))]


def differences(stored, fresh) -> list[str]:
    """One message per code cell whose text outputs (a unified diff, stored against fresh) or image outputs
    (their count and kind) differ between the two notebooks; cells are numbered from 0, markdown ones included,
    with the cell's ``In [n]`` beside."""
    if len(stored.cells) != len(fresh.cells):
        return [f"the notebooks have {len(stored.cells)} and {len(fresh.cells)} cells"]
    found = []
    for i, (old, new) in enumerate(zip(stored.cells, fresh.cells, strict=True)):
        if old.cell_type != "code":
            continue
        where = f"cell {i} (In [{old.execution_count}])"
        before, after = "\n".join(text_outputs(old)), "\n".join(text_outputs(new))
        if before != after:
            diff = difflib.unified_diff(before.splitlines(), after.splitlines(), "stored", "executed", lineterm="")
            found.append(f"{where}: its text outputs differ:\n" + "\n".join(diff))
        if image_kinds(old) != image_kinds(new):
            found.append(f"{where}: stored images {image_kinds(old)}, executed {image_kinds(new)}")
    return found


def read_stored():
    return _nbformat().read(NOTEBOOK, as_version=4)


# ---------------------------------------------------------------------------------------------- the notebook


def test_the_tutorial_imports_only_public_names():
    """Every project name it imports is in the ``__all__`` of a public module, and no ``main`` (the CLI)."""
    nb = read_stored()
    wrong = []
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        code = "\n".join(line for line in cell.source.splitlines() if not line.lstrip().startswith("%"))
        for node in ast.walk(ast.parse(code)):
            if isinstance(node, ast.Import):
                pairs = [(a.name, None) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                pairs = [(node.module, a.name) for a in node.names]
            else:
                continue
            for module, name in pairs:
                if module.split(".")[0] not in PROJECT_PACKAGES:
                    continue
                if module not in PUBLIC_MODULES:
                    wrong.append(f"cell {i}: {module} is not a public module")
                elif name is not None and (name == "main" or name not in importlib.import_module(module).__all__):
                    wrong.append(f"cell {i}: {module}.{name} is not public API")
    assert not wrong, wrong


def test_the_stored_notebook_has_its_outputs():
    nb = read_stored()
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count for c in code), f"execute and store it: {REFRESH}"
    assert not [o for c in code for o in c.outputs if o.output_type == "error"]
    assert sum(map(len, map(image_kinds, code))) == 3  # curves, posterior, rollout
    assert normalise(copy.deepcopy(nb)) == nb, f"stored without normalising: {REFRESH}"


@pytest.mark.slow
def test_the_tutorial_runs_twice_from_any_folder_and_prints_what_is_stored(tmp_path):
    from tests.test_report import Page, check_self_contained

    stored = read_stored()
    results = tmp_path / "results" / "tutorial"
    for attempt in range(2):  # the second run finds the first one's results folder and replaces it
        fresh = execute(copy.deepcopy(stored), tmp_path)
        found = differences(stored, fresh)
        assert not found, (f"run {attempt + 1}: the tutorial's outputs are not the stored ones (if the change is "
                           f"meant, refresh them with {REFRESH}):\n" + "\n".join(found))
        assert sorted(p.name for p in results.iterdir()) == ["complement", "quick", "sweep", "sweep.html"]
        check_self_contained(Page((results / "sweep.html").read_text()))


def test_a_changed_output_is_reported_with_its_cell_and_a_diff():
    stored = read_stored()
    edited = copy.deepcopy(stored)
    i, cell = next((i, c) for i, c in enumerate(edited.cells)
                   if c.cell_type == "code" and any(o.output_type == "stream" for o in c.outputs))
    stream = next(o for o in cell.outputs if o.output_type == "stream")
    first = stream.text.splitlines()[0]
    stream.text = stream.text.replace(first, first + " (edited)", 1)
    j, figure = next((j, c) for j, c in enumerate(edited.cells) if c.cell_type == "code" and image_kinds(c))
    for out in figure.outputs:
        out.get("data", {}).pop("image/png", None)
    assert differences(stored, stored) == []
    found = differences(stored, edited)
    assert len(found) == 2
    assert found[0].startswith(f"cell {i} (In [{cell.execution_count}]): its text outputs differ")
    assert f"-{first}\n+{first} (edited)" in found[0]
    assert found[1] == f"cell {j} (In [{figure.execution_count}]): stored images [['image/png']], executed []"


def test_normalising_joins_the_streams_a_kernel_flushed_apart():
    nbformat = _nbformat()
    nb = nbformat.v4.new_notebook(metadata={"language_info": {"name": "python", "version": "3.99"}})
    nb.cells = [nbformat.v4.new_code_cell("print(1); print(2)", outputs=[
        nbformat.v4.new_output("stream", name="stdout", text="1\n"),
        nbformat.v4.new_output("stream", name="stdout", text="2\n"),
        nbformat.v4.new_output("stream", name="stderr", text="w\n")])]
    nb.cells[0].metadata["execution"] = {"iopub.status.busy": "2026-12-20T00:00:00Z"}
    normalise(nb)
    assert [(o.name, o.text) for o in nb.cells[0].outputs] == [("stdout", "1\n2\n"), ("stderr", "w\n")]
    assert nb.cells[0].metadata == {} and "version" not in nb.metadata["language_info"]


# ---------------------------------------------------------------------------------------------- its public API


def test_config_file_finds_the_repositorys_configs_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no runs/ here
    assert config_file("quick") == config_file("quick.yaml") == (ROOT / "runs" / "quick.yaml").resolve()
    assert config_file("paper/fig2_sparse").name == "fig2_sparse.yaml"
    assert config_file("study/fig3_selectors.yaml").parent.name == "study"


@pytest.mark.parametrize("name, says", [
    ("quik", "runs/ has no 'quik' (did you mean 'quick'?); it holds heterogeneous, "),
    ("../setup.cfg", "runs/ has no '../setup.cfg'"),  # a file, but not one of runs/
    ("paper", "runs/ has no 'paper'"),  # a folder
    ("quick\0", "runs/ has no 'quick\\x00'"),
    ("", "expected the name of a file of runs/"),
    (3, "expected the name of a file of runs/"),
])
def test_config_file_refuses_what_is_not_a_file_of_runs(name, says):
    with pytest.raises(ConfigError) as exc:
        config_file(name)
    assert says in str(exc.value) and "\n" not in str(exc.value)


def test_config_file_says_how_to_install_when_runs_is_not_beside_the_packages(tmp_path, monkeypatch):
    monkeypatch.setattr(config_module, "RUNS_DIR", tmp_path / "runs")
    with pytest.raises(ConfigError, match=r"no runs/ folder beside it .* pip install -e \."):
        config_file("quick")


def test_markdown_table_is_the_table_the_summary_command_prints(tmp_path, capsys):
    from tests.sweeps import make_sweep

    sweep = make_sweep(tmp_path / "sweep")
    assert summary_main([str(sweep), "--baseline", "reward.selector=uniform"]) == 0
    printed = capsys.readouterr().out
    folder = read_sweep_folder(sweep)
    baseline = ("reward.selector", "uniform")
    rows = summarize_sweep(folder, baseline=baseline)
    assert markdown_table(*sweep_table(rows, folder.primary_keys, baseline)) == printed
    assert printed.count("\n") == 2 + len(rows)
    assert markdown_table(["a|b"], [["x\ny"]]) == "| a\\|b |\n| --- |\n| x y |\n"

