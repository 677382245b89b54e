"""The ``cceea`` console command: ``cceea run|sweep|summary|plot|report|plan|shortfall|bench ...``.

Each subcommand is the ``main(argv)`` of a ``python -m cceea.X`` module, called with the rest of the command
line, so its flags, output and exit status are those of the module (``cceea summary results/selectors`` is
``python -m cceea.summary results/selectors``). A new ``python -m`` command becomes a subcommand by one line
in :data:`COMMANDS`.
"""

from __future__ import annotations

import importlib
import os
import sys

__all__ = ["COMMANDS", "main"]

#: subcommand -> (module whose ``main(argv)`` runs it, one line of help)
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("cceea.run", "train one config (python -m cceea.run)"),
    "sweep": ("cceea.sweep.__main__", "run a sweep file's grid of runs and seeds, or a config's --grid "
              "(python -m cceea.sweep)"),
    "summary": ("cceea.summary", "tables of results or sweep folders (python -m cceea.summary)"),
    "plot": ("cceea.plot", "curves, posteriors, scalability, rollouts (python -m cceea.plot)"),
    "report": ("cceea.report", "one self-contained HTML page of runs or a sweep "
               "(python -m cceea.report)"),
    "plan": ("cceea.plan", "the planner reference on a config's test worlds "
             "(python -m cceea.plan)"),
    "shortfall": ("cceea.shortfall", "where the champions' normalised G is lost, POI by POI "
                  "(python -m cceea.shortfall)"),
    "bench": ("cceea.bench.cli", "timings of kernels, generations and learners (python -m cceea.bench)"),
}


def _usage() -> str:
    width = max(map(len, COMMANDS))
    lines = ["usage: cceea COMMAND [ARGS ...]", "", "commands:"]
    lines += [f"  {name:<{width}}  {text}" for name, (_, text) in COMMANDS.items()]
    lines += ["", "cceea COMMAND --help shows a command's options; cceea --version the installed version."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run ``cceea COMMAND ARGS``; returns the command's exit status (2, after one ``error:`` line, for an
    unknown or missing command)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        print(f"error: give a command, one of {', '.join(COMMANDS)} (see cceea --help)", file=sys.stderr)
        return 2
    if argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    if argv[0] in ("-V", "--version"):
        print(f"cceea {_version()}")
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        from cfselectors.base import did_you_mean

        print(f"error: unknown command {name!r}{did_you_mean(name, COMMANDS)}; choose one of "
              f"{', '.join(COMMANDS)} (see cceea --help)", file=sys.stderr)
        return 2
    from cceea.cli_args import invoked_as

    module_name = COMMANDS[name][0]
    module = importlib.import_module(module_name)
    python_m = "python -m " + module_name.removesuffix(".__main__").removesuffix(".cli")
    try:
        with invoked_as(python_m, f"cceea {name}"):  # its --help and errors say "cceea run", not "python -m"
            code = module.main(rest)
        sys.stdout.flush()
    except BrokenPipeError:  # a reader that stops early (| head) ends the output quietly, as python -m does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return int(code or 0)


def _version() -> str:
    """The installed distribution's version (the source tree's setup.cfg when cceea is not installed)."""
    from cceea.running.results import project_version

    return project_version() or "(not installed: run pip install -e . in the repository)"


if __name__ == "__main__":
    sys.exit(main())
