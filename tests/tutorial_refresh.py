"""``python -m tests.tutorial_refresh``: execute docs/tutorial.ipynb and store its outputs in it, in place.

The notebook is kept with its outputs (the documentation site shows them, figures included) and
``tests/test_tutorial.py`` re-executes it and compares. Run this from the repository root after changing the
notebook or anything that changes what it prints. It executes the notebook in a temporary folder (so no
``results/`` is left behind), with this tree's packages, and writes it back normalised as the test normalises
(:func:`normalise`): nothing else is changed.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "docs" / "tutorial.ipynb"
#: The notebook metadata stored, whatever the executing kernel reports (its Python's version, say).
METADATA = {"kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
            "language_info": {"name": "python"}}
#: Seconds one cell may take: the first execution in a fresh checkout compiles the numba kernels.
CELL_TIMEOUT = 600
REFRESH = "python -m tests.tutorial_refresh"


def execute(nb, folder: str | Path):
    """Execute notebook ``nb`` (an nbformat node, changed in place and returned) with ``folder`` as the
    kernel's working folder, importing this tree's packages (the kernel is a child process)."""
    import nbclient

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    # the kernel's own log at ERROR: ipykernel warns on every start that its local TCP channel is unencrypted
    client = nbclient.NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3", record_timing=False,
                                     extra_arguments=["--IPKernelApp.log_level=ERROR"],
                                     resources={"metadata": {"path": str(folder)}})
    client.execute(env=env)
    return normalise(nb)


def normalise(nb):
    """``nb`` with what varies between executions and says nothing about the outputs made fixed: the notebook
    metadata (the kernel's version) set to :data:`METADATA`, each cell's execution metadata dropped, and
    consecutive stream outputs of one name (how the kernel happened to flush them) joined into one."""
    nb.metadata = dict(METADATA)
    for cell in nb.cells:
        cell.metadata.pop("execution", None)
        if cell.cell_type != "code":
            continue
        joined = []
        for out in cell.outputs:
            if (out.output_type == "stream" and joined and joined[-1].output_type == "stream"
                    and joined[-1].name == out.name):
                joined[-1].text += out.text
            else:
                joined.append(out)
        cell.outputs = joined
    return nb


def main() -> int:
    """Execute the notebook and write it back in place; returns the exit status."""
    import nbformat
    from nbclient.exceptions import CellExecutionError

    nb = nbformat.read(NOTEBOOK, as_version=4)
    started = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix="cceea_tutorial_") as folder:
            execute(nb, folder)
    except CellExecutionError as exc:
        print(f"error: {NOTEBOOK.relative_to(ROOT)} was left as it was: a cell raised {exc.ename}: {exc.evalue}",
              file=sys.stderr)
        return 1
    nbformat.write(nb, NOTEBOOK)
    print(f"wrote {NOTEBOOK.relative_to(ROOT)} ({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
