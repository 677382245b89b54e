"""Every command line parses with the one parser of cceea.cli_args: a bad option is one ``error:`` line, status 2."""

from __future__ import annotations

import importlib

import pytest

#: Every module with a ``main(argv)`` command line.
COMMANDS = (
    "cceea.run",
    "cceea.sweep.__main__",
    "cceea.analysis.summary",
    "cceea.analysis.plot",
    "cceea.analysis.report",
    "cceea.analysis.planner_reference",
    "cceea.bench.cli",
    "cceea.bench.best_cost",
    "cceea.bench.pg",
    "cceea.bench.learners",
    "cceea.sweep.bench",
)


@pytest.mark.parametrize("module", COMMANDS)
def test_an_unknown_option_is_one_error_line_and_status_2(module, capsys):
    main = importlib.import_module(module).main
    try:
        code = main(["--no-such-option-anywhere"])
    except SystemExit as exc:  # argparse's exit, the status it carries
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and err.startswith("error: "), err
    assert err.rstrip().endswith("--help)"), err  # names what is wrong (the option, or a missing argument)


def test_sweep_bench_keeps_its_own_count_check(capsys):
    from cceea.sweep.bench import main

    assert main(["--runs", "0"]) == 2
    assert capsys.readouterr().err == "error: --runs must be at least 1, got 0\n"
