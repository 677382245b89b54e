"""cma: DEAP's CMA-ES computed in a fixed order of arithmetic, the same run on every CPU.

The numba eigendecomposition against LAPACK's, every kernel against its own Python source, one update and
DEAP's parameters against DEAP's ``Strategy``, and a run on this CPU's kernels against the same run on an
AVX2 machine's kernels (numpy's SIMD dispatch, OpenBLAS's core type and numba's target all set to Haswell).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from deap import base, cma

from cceea.learners import _cma_kernels as kernels
from cceea.learners import make_learner
from cceea.learners.cma import deap_parameters
from tests.test_ccea import progress_without_seconds

ROOT = Path(__file__).resolve().parents[1]


def random_spd(n: int, seed: int) -> np.ndarray:
    """A symmetric positive definite (n, n) matrix with well separated eigenvalues (condition about 10)."""
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    a = (q * np.linspace(1.0, 10.0, n)) @ q.T
    return (a + a.T) / 2


def align_signs(vectors: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``vectors`` with each column's sign flipped to agree with the same column of ``reference``."""
    return vectors * np.where((vectors * reference).sum(axis=0) < 0, -1.0, 1.0)


# ------------------------------------------------------------------ the eigendecomposition


@pytest.mark.parametrize("n", [1, 2, 3, 8, 40, 192])
def test_symmetric_eigh_matches_lapack_on_random_spd_matrices(n):
    for seed in range(3):
        a = random_spd(n, seed)
        values, vectors, failed = kernels.symmetric_eigh(a)
        lapack_values, lapack_vectors = np.linalg.eigh(a)
        assert failed == 0
        np.testing.assert_allclose(values, lapack_values, rtol=1e-10, atol=0)
        np.testing.assert_allclose(vectors, align_signs(lapack_vectors, vectors), rtol=0, atol=1e-9)
        np.testing.assert_allclose((vectors * values) @ vectors.T, a, rtol=0, atol=1e-12 * np.abs(a).max())
        np.testing.assert_allclose(vectors.T @ vectors, np.identity(n), rtol=0, atol=1e-12)


def test_symmetric_eigh_sorts_ascending_and_fixes_each_sign_by_the_largest_component():
    values, vectors, _ = kernels.symmetric_eigh(random_spd(30, 7))
    assert np.all(np.diff(values) > 0)
    big = np.argmax(np.abs(vectors), axis=0)  # the first index of the largest |component|
    assert np.all(vectors[big, np.arange(30)] > 0)


def test_symmetric_eigh_handles_repeated_eigenvalues_and_reads_the_lower_triangle():
    values, vectors, _ = kernels.symmetric_eigh(np.identity(5))
    np.testing.assert_array_equal(values, np.ones(5))
    np.testing.assert_array_equal(vectors, np.identity(5))
    repeated = random_spd(6, 1)
    q = np.linalg.eigh(repeated)[1]
    repeated = (q * np.array([1.0, 1.0, 2.0, 2.0, 2.0, 5.0])) @ q.T
    values, vectors, _ = kernels.symmetric_eigh(repeated)
    np.testing.assert_allclose(values, [1, 1, 2, 2, 2, 5], rtol=1e-12)
    np.testing.assert_allclose((vectors * values) @ vectors.T, repeated, atol=1e-12)
    np.testing.assert_allclose(vectors.T @ vectors, np.identity(6), atol=1e-12)
    lower = np.tril(random_spd(8, 2)) + np.triu(np.full((8, 8), 100.0), 1)  # garbage above the diagonal
    np.testing.assert_allclose(kernels.symmetric_eigh(lower)[0], np.linalg.eigh(lower)[0], rtol=1e-10)


def test_symmetric_eigh_ends_on_a_matrix_with_nan():
    a = random_spd(6, 3)
    a[4, 2] = a[2, 4] = np.nan
    values, vectors, _ = kernels.symmetric_eigh(a)
    assert np.isnan(values).any()


def test_root_eigenvalues_is_deaps_square_root_and_lifts_rounding_noise_below_zero():
    values = np.array([-1e-20, 0.0, 1e-30, 0.25, 4.0])
    np.testing.assert_array_equal(kernels.root_eigenvalues(values),
                                  [2.0 ** -25, 2.0 ** -25, 1e-15, 0.5, 2.0])  # 2^-25 = sqrt(2^-52 * 4)
    assert np.isnan(kernels.root_eigenvalues(np.array([np.nan, 1.0]))[0])


# ------------------------------------------------------------------ compiled = interpreted, bit for bit


def _update_inputs(n_genes: int = 7, lambda_: int = 10, seed: int = 0) -> tuple:
    rng = np.random.default_rng(seed)
    params = deap_parameters(n_genes, lambda_)
    c = random_spd(n_genes, seed) / 5
    values, b, _ = kernels.symmetric_eigh(c)
    x = rng.standard_normal((lambda_, n_genes))
    order = np.argsort(-rng.standard_normal(lambda_), kind="stable")
    return (x, order, params.weights, params.as_array(), rng.standard_normal(n_genes), 0.7,
            rng.standard_normal(n_genes) / 3, rng.standard_normal(n_genes) / 3, c, b,
            kernels.root_eigenvalues(values), np.int64(4))


def _kernel_cases() -> list[tuple]:
    rng = np.random.default_rng(5)
    x, order, weights, params, centroid, sigma, pc, ps, c, b, diag_d, count = _update_inputs()
    tri_w = random_spd(9, 4)
    d, e = np.empty(9), np.empty(9)
    kernels.tridiagonalize(tri_w, d, e)
    return [
        ("hypot", (3.0, -4.0)),
        ("hypot", (1e-300, 1e300)),
        ("tridiagonalize", (random_spd(9, 4), np.empty(9), np.empty(9))),
        ("tridiagonal_ql", (tri_w, d, e)),
        ("symmetric_eigh", (random_spd(11, 6),)),
        ("root_eigenvalues", (np.sort(rng.standard_normal(6)),)),
        ("recombine", (x, order, weights)),
        ("whitened_step", (b, diag_d, rng.standard_normal(7))),
        ("vector_norm", (rng.standard_normal(13),)),
        ("covariance_step", (c, 0.9, 0.01, pc, 0.05, weights, x, order, centroid, sigma)),
        ("cma_update", (x, order, weights, params, centroid, sigma, pc, ps, c, b, diag_d, count)),
    ]


def _results(value) -> list:
    """A kernel's results as a list (a tuple's items, or the one value)."""
    return list(value) if isinstance(value, tuple) else [value]


def _copies(args: tuple) -> tuple:
    return tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args)


@pytest.mark.parametrize(("name", "args"), _kernel_cases(), ids=[case[0] for case in _kernel_cases()])
def test_each_cma_kernel_equals_its_python_source_bit_for_bit(name, args):
    """No reassociation, no fused multiply-add: the compiled kernel gives exactly what Python's IEEE
    arithmetic gives for the same source (inputs and in-place outputs alike)."""
    kernel = getattr(kernels, name)
    compiled_args, python_args = _copies(args), _copies(args)
    compiled = kernel(*compiled_args)
    interpreted = kernel.py_func(*python_args)
    for got, want in zip(_results(compiled) + list(compiled_args), _results(interpreted) + list(python_args),
                         strict=True):
        np.testing.assert_array_equal(got, want)


# ------------------------------------------------------------------ against DEAP


class _Fitness(base.Fitness):
    weights = (1.0,)  # maximise


class _Individual(np.ndarray):
    """A candidate as DEAP's strategy reads it: an array with a ``fitness``."""


def _population(x: np.ndarray, fitness: np.ndarray) -> list:
    out = []
    for row, f in zip(x, fitness, strict=True):
        ind = np.array(row, dtype=np.float64).view(_Individual)
        ind.fitness = _Fitness((float(f),))
        out.append(ind)
    return out


def _deap_state(strategy: cma.Strategy, generation: int) -> dict:
    return {"learner": "cma", "generation": generation, "sigma": np.array([strategy.sigma]),
            "update_count": np.array([strategy.update_count]),
            **{k: getattr(strategy, k)[None].astype(np.float64) for k in ("centroid", "pc", "ps", "diagD", "C", "B")}}


@pytest.mark.parametrize(("weights", "lambda_"), [("superlinear", None), ("linear", 9), ("equal", 6)])
def test_deap_parameters_equal_deaps_computeparams(weights, lambda_):
    for dim in (1, 3, 20, 192):
        lam = lambda_ or int(4 + 3 * np.log(dim))
        strategy = cma.Strategy(centroid=np.zeros(dim), sigma=1.0, lambda_=max(lam, 2), weights=weights)
        ours = deap_parameters(dim, max(lam, 2), weights)
        np.testing.assert_allclose(ours.weights, strategy.weights, rtol=1e-15, atol=0)
        for key in ("mu", "mueff", "cc", "cs", "ccov1", "ccovmu", "damps"):
            assert getattr(ours, key) == pytest.approx(getattr(strategy, key), rel=1e-15, abs=0), key
        assert ours.chi_n == strategy.chiN


@pytest.mark.parametrize(("weights", "lambda_", "ties"), [("superlinear", 12, False), ("superlinear", 12, True),
                                                          ("linear", 9, True), ("equal", 6, False)])
def test_one_update_equals_deaps_strategy_update(weights, lambda_, ties):
    """From one state (DEAP's after a few updates of its own), both update on the same population: the
    quantities that do not depend on the eigenvectors' signs agree to 1e-10, the eigenvectors up to sign.
    With ``ties`` (fitness rounded to a few levels) the stable ranking must keep DEAP's order of equals."""
    dim = 10
    rng = np.random.default_rng(11)
    strategy = cma.Strategy(centroid=rng.standard_normal(dim), sigma=0.5, lambda_=lambda_, weights=weights)

    def draw() -> tuple[np.ndarray, np.ndarray]:
        z = rng.standard_normal((lambda_, dim))
        x = strategy.centroid + strategy.sigma * z @ strategy.BD.T
        f = -((x - 0.5) ** 2).sum(axis=1)
        return x, (np.round(f / 4) if ties else f)

    for _ in range(4):
        strategy.update(_population(*draw()))
    ours = make_learner("cma", 1, dim, seed=0, popsize=lambda_, weights=weights)
    ours.load_state_dict(_deap_state(strategy, 4))
    x, fitness = draw()
    if ties:
        assert len(np.unique(fitness)) < lambda_
    strategy.update(_population(x, fitness))
    ours.tell(x[None], fitness[None], np.random.default_rng(0))
    got = ours.state_dict()
    for key in ("centroid", "pc", "ps", "C", "diagD"):
        np.testing.assert_allclose(got[key][0], getattr(strategy, key), rtol=1e-10, atol=1e-12, err_msg=key)
    assert got["sigma"][0] == pytest.approx(strategy.sigma, rel=1e-10)
    assert got["update_count"][0] == strategy.update_count == 5
    np.testing.assert_allclose(got["B"][0], align_signs(strategy.B, got["B"][0]), rtol=0, atol=1e-9)


def test_the_ranking_keeps_equal_fitness_in_candidate_order_as_deap():
    """Two candidates with the best fitness: DEAP's stable sort keeps the first before the second, and so
    the first gets the larger weight; swapping them changes the centroid."""
    dim, lambda_ = 4, 6
    x = np.random.default_rng(2).standard_normal((lambda_, dim))
    fitness = np.array([0.0, 3.0, 1.0, 3.0, 2.0, -1.0])
    strategy = cma.Strategy(centroid=np.zeros(dim), sigma=1.0, lambda_=lambda_)
    strategy.update(_population(x, fitness))
    ours = make_learner("cma", 1, dim, seed=0, popsize=lambda_)
    ours.tell(x[None], fitness[None], np.random.default_rng(0))
    np.testing.assert_allclose(ours.center()[0], strategy.centroid, rtol=1e-13)
    w = deap_parameters(dim, lambda_).weights
    np.testing.assert_allclose(ours.center()[0], w @ x[[1, 3, 4]], rtol=1e-13)
    assert not np.allclose(ours.center()[0], w @ x[[3, 1, 4]])


# ------------------------------------------------------------------ across CPUs

# What an AVX2 machine runs: numpy without its AVX-512 kernels, OpenBLAS's Haswell kernels, numba compiled for
# Haswell (into a cache of its own, so this machine's cached kernels are not reused).
AVX2_MACHINE = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL", "NUMBA_CPU_NAME": "haswell",
                "OPENBLAS_CORETYPE": "Haswell"}


def _run_quick_cma(out: Path, extra_env: dict[str, str]) -> list[str]:
    command = [sys.executable, "-m", "cceea.run", "runs/quick.yaml", "--quiet", "--set", "learner.name=cma",
               "--set", "generations=10", "--set", "parallel.backend=serial", "--set", "parallel.workers=1",
               "--out", str(out)]
    done = subprocess.run(command, cwd=ROOT, env={**os.environ, **extra_env}, capture_output=True, text=True,
                          timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    return progress_without_seconds(out)


@pytest.mark.slow
def test_a_cma_run_is_the_same_with_an_avx2_machines_kernels(tmp_path, request):
    """The quick run (runs/quick.yaml) with cma, serial: every column of progress.csv but ``seconds`` is the same on
    this CPU's kernels and on an AVX2 machine's (DEAP's numpy update differed from generation 1 on)."""
    cache = getattr(request.config, "cache", None)  # None with -p no:cacheprovider
    numba_cache = cache.mkdir("numba-haswell") if cache is not None else tmp_path / "numba-haswell"
    here = _run_quick_cma(tmp_path / "here", {})
    avx2 = _run_quick_cma(tmp_path / "avx2", {**AVX2_MACHINE, "NUMBA_CACHE_DIR": str(numba_cache)})
    assert len(here) == 11  # the header and generations 0-9
    assert avx2 == here
