"""Dirichlet-multinomial counterfactual selection (DMCS): one Dirichlet posterior per rover over the
K partner types, learnt from stepping-stone feedback (DESIGN.md section 5).

Cost, measured on the development machine (2 shared cores; N = 18 rovers, K = 3 types, 2 partners):
- `inference: exact`: one posterior draw of p for the whole team plus its partners (`sample_team`) takes
  about 19 us (25-28 us under load), of which ~10 us is numpy's array-shaped Gamma draw; one
  `sample(i, n)` about 13 us. Drawing from a stored NUTS trace costs about the same (~23 us).
- `inference: nuts`: one refresh with the defaults (draws 1000, tune 1000, chains 3, cores 1) takes
  about 5.5 s with rate evidence (pm.Potential) and 7.5-9 s with count evidence (pm.Multinomial; the
  more concentrated posterior needs longer trajectories), ~0.6 s of it pymc's per-call setup: some
  3 * 10^5 exact draws. The first refresh in a process adds the pymc import and model build (~12 s in
  all with a warm pytensor compile cache; a cold cache adds 20-40 s of C compilation per model kind).
"""

from __future__ import annotations

import numbers
import os
import pathlib
from typing import Any

import numpy as np

from .base import (
    CategoricalProposer,
    DirichletProposer,
    OptionError,
    Proposer,
    Selector,
    TraceProposer,
)

__all__ = ["DMCSSelector", "load_posterior", "parse_alpha", "DEFAULTS", "NUTS_ONLY"]

DEFAULTS: dict[str, Any] = {
    "alpha": 1.0,
    "evidence": "rate",
    "discount": 1.0,
    "weight": 1.0,
    "inference": "exact",
    "estimate": "sample",
    "draws": 1000,
    "chains": 3,
    "tune": 1000,
    "refresh_every": 1,
}
NUTS_ONLY = ("draws", "chains", "tune", "refresh_every")
_CHOICES = {
    "evidence": ("rate", "count"),
    "inference": ("exact", "nuts"),
    "estimate": ("sample", "mean"),
}


def load_posterior(path: str | os.PathLike) -> np.ndarray:
    """Read a concentration saved by `save_posterior` (a .npy file holding a positive finite (N, K) or
    (K,) array) and return it as float64."""
    arr = np.load(pathlib.Path(path), allow_pickle=False)
    arr = np.asarray(arr, dtype=np.float64)
    if arr.ndim not in (1, 2) or arr.size == 0:
        raise ValueError(f"{path}: a saved posterior must be a (N, K) or (K,) array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{path}: a saved posterior must hold positive finite concentrations")
    return arr


def parse_alpha(value: Any, n_rovers: int, n_types: int) -> np.ndarray:
    """Turn the `alpha` option into an (N, K) prior concentration: a positive scalar (symmetric), a
    K-vector (the same prior for every rover), an (N, K) array, or a path to a saved posterior."""
    allowed = f"a positive scalar, a length-{n_types} vector, a ({n_rovers}, {n_types}) array or a .npy path"
    if isinstance(value, str | os.PathLike):
        try:
            arr = load_posterior(value)
        except (OSError, ValueError) as exc:
            raise OptionError(f"alpha: cannot use saved posterior {str(value)!r} as prior: {exc}") from None
        source = f"saved posterior {str(value)!r} has"
    else:
        if isinstance(value, bool | np.bool_):
            raise OptionError(f"alpha: got {value!r}; allowed: {allowed}")
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise OptionError(f"alpha: got {value!r}; allowed: {allowed}") from None
        source = "got"
    if arr.shape not in ((), (n_types,), (n_rovers, n_types)):
        raise OptionError(f"alpha: {source} shape {arr.shape}; allowed: {allowed}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        shown = arr.tolist() if arr.size <= 12 else f"array with min {arr.min()}"
        raise OptionError(f"alpha: concentrations must be positive and finite, got {shown}")
    return np.array(np.broadcast_to(arr, (n_rovers, n_types)), dtype=np.float64)


def _choice(option: str, value: Any) -> str:
    allowed = _CHOICES[option]
    if not isinstance(value, str) or value not in allowed:
        raise OptionError(f"{option}: unknown value {value!r}; allowed: {', '.join(allowed)}")
    return value


def _positive_int(option: str, value: Any) -> int:
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral) or value < 1:
        raise OptionError(f"{option}: must be a positive integer, got {value!r}")
    return int(value)


def _real(option: str, value: Any) -> float:
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise OptionError(f"{option}: must be a number, got {value!r}")
    return float(value)


class DMCSSelector(Selector):
    """DMCS: for rover i, p ~ Dirichlet(alpha_i + E_i), then partners i.i.d. Categorical(p).

    Options (None means the default): `alpha` (1.0), `evidence` 'rate' | 'count', `discount` in (0, 1],
    `weight` > 0, `inference` 'exact' | 'nuts', `estimate` 'sample' | 'mean', and for NUTS only `draws`
    (1000), `chains` (3), `tune` (1000), `refresh_every` (1). `seed` seeds the NUTS refreshes only: the
    r-th refresh uses `SeedSequence(seed, spawn_key=(r,))`.

    Each `update(s, t)` does `E <- discount * E + weight * f(s, t)` with `f = s / max(t, 1)` (rate) or
    `f = s` (count). With NUTS the stored trace is refreshed lazily, when a proposal is first needed
    and again after every `refresh_every`-th update (at generations that are multiples of it). The
    module docstring gives the measured cost of an exact draw and of a NUTS refresh.
    """

    name = "dmcs"
    has_posterior = True

    def __init__(
        self,
        rover_types: Any,
        n_types: int,
        *,
        alpha: Any = None,
        evidence: str | None = None,
        discount: float | None = None,
        weight: float | None = None,
        inference: str | None = None,
        estimate: str | None = None,
        draws: int | None = None,
        chains: int | None = None,
        tune: int | None = None,
        refresh_every: int | None = None,
        seed: int = 0,
    ):
        super().__init__(rover_types, n_types)
        given = {"draws": draws, "chains": chains, "tune": tune, "refresh_every": refresh_every}
        self.inference = _choice("inference", DEFAULTS["inference"] if inference is None else inference)
        extra = [k for k, v in given.items() if v is not None]
        if self.inference != "nuts" and extra:
            raise OptionError(
                f"{', '.join(extra)}: only used with inference 'nuts' (got "
                f"{', '.join(f'{k}={given[k]!r}' for k in extra)} with inference '{self.inference}')"
            )
        self.alpha = parse_alpha(DEFAULTS["alpha"] if alpha is None else alpha, self.n_rovers, self.n_types)
        self.evidence_mode = _choice("evidence", DEFAULTS["evidence"] if evidence is None else evidence)
        self.estimate = _choice("estimate", DEFAULTS["estimate"] if estimate is None else estimate)
        self.discount = _real("discount", DEFAULTS["discount"] if discount is None else discount)
        if not 0.0 < self.discount <= 1.0:
            raise OptionError(f"discount: must lie in (0, 1], got {discount!r}")
        self.weight = _real("weight", DEFAULTS["weight"] if weight is None else weight)
        if not (np.isfinite(self.weight) and self.weight > 0):
            raise OptionError(f"weight: must be a positive finite number, got {weight!r}")
        nuts = {k: _positive_int(k, DEFAULTS[k] if v is None else v) for k, v in given.items()}
        self.draws, self.chains = nuts["draws"], nuts["chains"]
        self.tune, self.refresh_every = nuts["tune"], nuts["refresh_every"]
        if isinstance(seed, bool | np.bool_) or not isinstance(seed, numbers.Integral) or seed < 0:
            raise OptionError(f"seed: must be a non-negative integer, got {seed!r}")
        self.seed = int(seed)

        self.evidence = np.zeros((self.n_rovers, self.n_types))
        # NUTS state: the stored trace, the refresh epoch it belongs to, and how many refreshes ran
        self._trace: np.ndarray | None = None
        self._trace_epoch: int | None = None
        self._trace_kind: str | None = None
        self.n_refreshes = 0
        self._sampler = None  # NutsPosterior, built on first use

    # -- posterior -----------------------------------------------------------------------------------
    @property
    def concentration(self) -> np.ndarray:
        """(N, K) concentration of the exact posterior, alpha + E."""
        return self.alpha + self.evidence

    def _absorb(self, successes: np.ndarray, trials: np.ndarray) -> None:
        f = successes / np.maximum(trials, 1.0) if self.evidence_mode == "rate" else successes
        self.evidence = self.discount * self.evidence + self.weight * f
        if self.inference == "exact":  # a NUTS proposal changes only when the trace is refreshed
            self._cached = None

    def _epoch(self) -> int:
        return self.generation // self.refresh_every

    def _ensure_trace(self) -> np.ndarray:
        if self._trace is None or self._trace_epoch != self._epoch():
            self.refresh()
        assert self._trace is not None
        return self._trace

    def refresh(self) -> None:
        """Run NUTS now on the current evidence and store the trace (inference 'nuts' only)."""
        if self.inference != "nuts":
            raise TypeError("refresh: only meaningful with inference 'nuts'")
        if self._sampler is None:
            from ._nuts import NutsPosterior  # pymc is imported only down this path

            # all-zero evidence (before the first update) uses the model kind the evidence mode will need
            empty = "potential" if self.evidence_mode == "rate" else "multinomial"
            self._sampler = NutsPosterior(
                self.alpha, draws=self.draws, chains=self.chains, tune=self.tune, empty=empty
            )
        ss = np.random.SeedSequence(self.seed, spawn_key=(self.n_refreshes,))
        trace, kind = self._sampler.sample(self.evidence, int(ss.generate_state(1, dtype=np.uint32)[0]))
        self._trace, self._trace_kind = trace, kind
        self._trace_epoch = self._epoch()
        self.n_refreshes += 1
        self._cached = None

    def _build_proposer(self) -> Proposer:
        if self.inference == "exact":
            if self.estimate == "sample":
                return DirichletProposer(self.concentration)
            return CategoricalProposer(self.posterior_means())
        trace = self._ensure_trace()
        if self.estimate == "sample":
            return TraceProposer(trace)
        return CategoricalProposer(trace.mean(axis=1))

    def _proposer(self) -> Proposer:
        # a stale NUTS trace must be refreshed even if a proposer is cached
        if self.inference == "nuts" and (self._trace is None or self._trace_epoch != self._epoch()):
            self._cached = None
        return super()._proposer()

    def posterior_means(self) -> np.ndarray:
        """(N, K): exact: (alpha + E) / sum(alpha + E); nuts: the mean of the stored trace (which may
        run a refresh first)."""
        if self.inference == "nuts":
            return self._ensure_trace().mean(axis=1)
        c = self.concentration
        return c / c.sum(axis=1, keepdims=True)

    def save_posterior(self, path: str | os.PathLike) -> pathlib.Path:
        """Write the (N, K) concentration alpha + E to a .npy file (numpy appends '.npy' when missing);
        return the path written. Pass it later as `alpha=path` to use it as a prior."""
        path = pathlib.Path(path)
        if path.suffix != ".npy":
            path = path.with_name(path.name + ".npy")
        np.save(path, self.concentration)
        return path

    # -- checkpointing -------------------------------------------------------------------------------
    def _extra_state(self) -> dict:
        return {
            "evidence": self.evidence.copy(),
            "alpha": self.alpha.copy(),
            "n_refreshes": self.n_refreshes,
            "trace": None if self._trace is None else self._trace.copy(),
            "trace_epoch": self._trace_epoch,
            "trace_kind": self._trace_kind,
        }

    def _load_extra_state(self, d: dict) -> None:
        shape = (self.n_rovers, self.n_types)
        evidence = np.asarray(d["evidence"], dtype=np.float64)
        if evidence.shape != shape:
            raise ValueError(f"load_state_dict: evidence has shape {evidence.shape}, expected {shape}")
        trace = d.get("trace")
        if trace is not None:
            trace = np.asarray(trace, dtype=np.float64)
            if trace.ndim != 3 or trace.shape[0] != self.n_rovers or trace.shape[2] != self.n_types:
                raise ValueError(f"load_state_dict: trace has shape {trace.shape}, expected (N, S, K)")
            trace = trace.copy()
        self.evidence = evidence.copy()
        self.n_refreshes = int(d.get("n_refreshes", 0))
        self._trace = trace
        self._trace_epoch = None if d.get("trace_epoch") is None else int(d["trace_epoch"])
        self._trace_kind = d.get("trace_kind")

    def __getstate__(self) -> dict:
        # the compiled pymc models are not picklable; they are rebuilt on the next refresh
        state = self.__dict__.copy()
        state["_sampler"] = None
        return state

    def __repr__(self) -> str:
        return (
            f"DMCSSelector(n_rovers={self.n_rovers}, n_types={self.n_types}, "
            f"evidence='{self.evidence_mode}', inference='{self.inference}', estimate='{self.estimate}', "
            f"generation={self.generation})"
        )
