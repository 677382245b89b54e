"""docs/tutorial.ipynb: public API only, stored with its outputs, and those outputs current."""

from __future__ import annotations

from pathlib import Path

import pytest

from cceea import ConfigError, config_file
from cceea.analysis.summary import main as summary_main
from cceea.analysis.summary import markdown_table, summarize_sweep, sweep_table
from cceea.running import config as config_module
from cceea.sweep import read_sweep_folder

ROOT = Path(__file__).resolve().parents[1]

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

