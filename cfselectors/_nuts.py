"""pymc NUTS sampling of the DMCS posterior (the paper's inference). This module imports pymc only
inside `NutsPosterior` methods, so importing `cfselectors` never loads pymc; worker processes only
ever see the numpy trace this produces.

Model (one for all rovers): `p ~ Dirichlet(alpha)` with `alpha` (N, K), and the multinomial
log-likelihood of the evidence E (N, K): `pm.Multinomial(n=E.sum(1), p=p, observed=E)` when E is
integral, else `sum(E * log p)` as a `pm.Potential` (rate or discounted evidence is not a count; both
give the same posterior, Dirichlet(alpha + E)). All-zero evidence takes the kind the selector's evidence
mode will need: a fixed rule, so a resumed run picks the same model. E is a `pm.Data` container, so each
model is built and compiled once and the evidence swapped between refreshes; one model per kind is kept.
"""

from __future__ import annotations

import contextlib
import logging
import warnings
from collections.abc import Iterator

import numpy as np

__all__ = ["NutsPosterior", "evidence_kind"]


def evidence_kind(evidence: np.ndarray, empty: str = "multinomial") -> str:
    """'multinomial' when every evidence entry is a whole number, else 'potential'; `empty` for all-zero
    evidence, where both give the prior (so a rate run need not compile a model it uses only once)."""
    if not np.any(evidence):
        return empty
    return "multinomial" if np.all(evidence == np.rint(evidence)) else "potential"


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence pymc's per-call INFO chatter ("Initializing NUTS...", "Sequential sampling...") and the
    pytensor BLAS notice, restoring the previous logging levels afterwards."""
    loggers = [logging.getLogger(name) for name in ("pymc", "pytensor")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*could not link to a BLAS.*")
            warnings.filterwarnings("ignore", category=FutureWarning)
            yield
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


class NutsPosterior:
    """Draws `chains * draws` NUTS samples of p (N, K) from Dirichlet(alpha) x multinomial(E).

    Not picklable on purpose (it holds compiled pymc models); the selector drops it when pickled and
    rebuilds it lazily.
    """

    def __init__(self, alpha: np.ndarray, *, draws: int, chains: int, tune: int, empty: str = "multinomial"):
        self.alpha = np.array(alpha, dtype=np.float64, copy=True)
        self.empty = empty
        self.draws, self.chains, self.tune = int(draws), int(chains), int(tune)
        self._models: dict[str, object] = {}

    def _model(self, kind: str):
        if kind not in self._models:
            with _quiet():
                import pymc as pm
                from pytensor.tensor.xlogx import xlogy0

                n_rovers, n_types = self.alpha.shape
                with pm.Model() as model:
                    if kind == "multinomial":
                        e = pm.Data("evidence", np.zeros((n_rovers, n_types), dtype=np.int64))
                        p = pm.Dirichlet("p", a=self.alpha)
                        pm.Multinomial("counts", n=e.sum(axis=1), p=p, observed=e)
                    else:
                        e = pm.Data("evidence", np.zeros((n_rovers, n_types), dtype=np.float64))
                        p = pm.Dirichlet("p", a=self.alpha)
                        # xlogy0 gives 0 (not nan) where E == 0 and p underflows to 0
                        pm.Potential("loglik", xlogy0(e, p).sum())
            self._models[kind] = model
        return self._models[kind]

    def sample(self, evidence: np.ndarray, random_seed: int) -> tuple[np.ndarray, str]:
        """Run NUTS on the posterior given `evidence` (N, K); return the trace of p as a float64 array
        (N, chains*draws, K) and the likelihood kind used."""
        kind = evidence_kind(evidence, self.empty)
        model = self._model(kind)
        value = np.rint(evidence).astype(np.int64) if kind == "multinomial" else evidence.astype(np.float64)
        with _quiet():
            import pymc as pm

            pm.set_data({"evidence": value}, model=model)
            trace = pm.sample(
                draws=self.draws,
                tune=self.tune,
                chains=self.chains,
                cores=1,
                random_seed=int(random_seed),
                progressbar=False,
                compute_convergence_checks=False,
                return_inferencedata=False,
                quiet=True,
                model=model,
            )
            values = np.asarray(trace.get_values("p", combine=True), dtype=np.float64)  # (S, N, K)
        return np.ascontiguousarray(np.moveaxis(values, 0, 1)), kind
