"""A run is a pure function of its config and seed on every CPU (docs/guide/selectors.md, "Same numbers on every CPU").

Every learner, and the GA with ``best``, ``dmcs``, ``dmcs_joint`` and ``kernel.precision: fast``, trains a short run
twice in subprocesses: once with every vector kernel this machine has, and once as the oldest x86-64 CPU the
libraries still support would run it: numpy's run-time dispatched SIMD kernels off (``NPY_DISABLE_CPU_FEATURES``),
numba compiling for a generic x86-64 (``NUMBA_CPU_NAME``, into a cache folder of its own) and OpenBLAS's Nehalem
kernels (``OPENBLAS_CORETYPE``). Every column of ``progress.csv`` but ``seconds`` must agree, and agree with the
reference files in ``tests/data/cpu_reference/``, made on an AVX-512 machine.
"""

from __future__ import annotations

import csv
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.cpu_cases import CASES

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = Path(__file__).parent / "data" / "cpu_reference"

pytestmark = pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"),
                                reason="the old-CPU variant names x86-64 features")


def _dispatched_features() -> list[str]:
    """numpy's dispatch targets this CPU has (the ones the old-CPU variant switches off)."""
    from numpy._core import _multiarray_umath as umath

    return [f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)]


def _rows(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        return [c for c in reader.fieldnames or [] if c != "seconds"], list(reader)


def first_difference(a: Path, b: Path) -> str | None:
    """Where two ``progress.csv`` files first differ (every column but ``seconds``), or None."""
    (cols_a, rows_a), (cols_b, rows_b) = _rows(a), _rows(b)
    if cols_a != cols_b:
        return f"columns {cols_a} vs {cols_b}"
    if len(rows_a) != len(rows_b):
        return f"{len(rows_a)} rows vs {len(rows_b)}"
    for i, (x, y) in enumerate(zip(rows_a, rows_b, strict=True)):
        for c in cols_a:
            if x[c] != y[c]:
                return f"row {i}, column {c}: {x[c]} vs {y[c]}"
    return None


def _train_all(out: Path, env: dict[str, str]) -> None:
    proc = subprocess.run([sys.executable, "-m", "tests.cpu_cases", str(out)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=1500)
    assert proc.returncode == 0, proc.stderr[-3000:]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(native folder, old-CPU folder): every case trained under both."""
    base = tmp_path_factory.mktemp("cpu")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NPY_", "NUMBA_CPU", "OPENBLAS_CORETYPE"))}
    old = {**env, "NPY_DISABLE_CPU_FEATURES": " ".join(_dispatched_features()), "NUMBA_CPU_NAME": "generic",
           "NUMBA_CACHE_DIR": str(base / "numba_generic"), "OPENBLAS_CORETYPE": "Nehalem"}
    _train_all(base / "native", env)
    _train_all(base / "old", old)
    return base / "native", base / "old"


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_a_run_is_the_same_on_an_older_cpu(runs, case):
    native, old = runs
    assert first_difference(native / case / "seed_0" / "progress.csv", old / case / "seed_0" / "progress.csv") is None


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_a_run_matches_its_reference_file(runs, case):
    native, _ = runs
    ref = REFERENCE / f"{case}_progress.csv"
    assert first_difference(ref, native / case / "seed_0" / "progress.csv") is None


def test_first_difference_names_the_row_and_column(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("generation,g_mean,seconds\n0,1.5,0.1\n1,2.0,0.2\n")
    b.write_text("generation,g_mean,seconds\n0,1.5,9.0\n1,2.0000000000000004,0.2\n")
    assert first_difference(a, a) is None
    assert first_difference(a, b) == "row 1, column g_mean: 2.0 vs 2.0000000000000004"


def test_exp_elementwise_gives_the_same_bits_without_numpys_simd_kernels():
    """The learners' ``exp`` on arrays (``np.exp`` gives other bits on an AVX-512 machine with its dispatched
    kernels off): the same bits either way, and within an ulp of ``np.exp``."""
    if not _dispatched_features():
        pytest.skip("numpy dispatches no SIMD kernels on this CPU")
    script = ("import numpy as np, sys\nfrom domains.fastexp import exp_elementwise\n"
              "x = np.random.default_rng(0).normal(0, 3, 4096)\nsys.stdout.write(exp_elementwise(x).tobytes().hex())\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith("NPY_")}
    outs = [subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=e, capture_output=True, text=True,
                           check=True).stdout
            for e in (env, {**env, "NPY_DISABLE_CPU_FEATURES": " ".join(_dispatched_features())})]
    assert outs[0] == outs[1]
    x = np.random.default_rng(0).normal(0, 3, 4096)
    np.testing.assert_allclose(np.frombuffer(bytes.fromhex(outs[0])), np.exp(x), rtol=4e-16, atol=0)


def test_the_element_by_element_functions_answer_as_numpy_does_at_the_edges():
    """Same shapes as numpy (0-d, non-contiguous, empty) and numpy's inf, -inf and nan where ``math`` would raise."""
    from cfselectors.base import libm_exp, libm_log
    from domains.fastexp import exp_elementwise

    edges = np.array([1000.0, -1000.0, 0.0, -1.0, -2.0, np.nan, np.inf, -np.inf])
    with np.errstate(all="ignore"):
        for ours, theirs in [(exp_elementwise, np.exp), (libm_exp, np.exp), (libm_log, np.log)]:
            np.testing.assert_array_equal(ours(edges), theirs(edges))
    grid = np.arange(12.0).reshape(3, 4)[:, ::2]
    for f in (exp_elementwise, libm_exp):
        assert f(np.float64(1.0)).shape == () and f(np.zeros((0, 3))).shape == (0, 3)
        np.testing.assert_allclose(f(grid), np.exp(grid), rtol=4e-16, atol=0)
