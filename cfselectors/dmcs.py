"""Dirichlet-multinomial counterfactual selection (DMCS): one Dirichlet posterior per rover over the
K partner types, learnt from stepping-stone feedback (docs/design.md#selectors).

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

import os
import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np

from .base import (
    CategoricalProposer,
    DirichletProposer,
    Option,
    OptionError,
    Proposer,
    Selector,
    TraceProposer,
    check_choice,
    check_positive_int,
    check_real,
    declare_options,
)

__all__ = ["DirichletPosteriorSelector", "DMCSSelector", "OPTIONS", "load_posterior", "parse_alpha", "refresh_seed"]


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


def _check_alpha(name: str, value: Any, n_rovers: int, n_types: int) -> float | list | str:
    """alpha as plain YAML-safe Python: a float, a (nested) list of floats, or a path string."""
    parse_alpha(value, n_rovers, n_types)
    if isinstance(value, str | os.PathLike):
        return os.fspath(value)
    arr = np.asarray(value, dtype=np.float64)
    return float(arr) if arr.ndim == 0 else arr.tolist()


def _check_discount(name: str, value: Any, n_rovers: int, n_types: int) -> float:
    v = check_real(name, value)
    if not 0.0 < v <= 1.0:
        raise OptionError(f"{name}: must lie in (0, 1], got {value!r}")
    return v


def _check_weight(name: str, value: Any, n_rovers: int, n_types: int) -> float:
    v = check_real(name, value)
    if not (np.isfinite(v) and v > 0):
        raise OptionError(f"{name}: must be a positive finite number, got {value!r}")
    return v


def _with_nuts(resolved: Mapping[str, Any]) -> bool:
    return resolved.get("inference") == "nuts"


OPTIONS = declare_options(
    Option("alpha", 1.0, _check_alpha,
           "prior concentration: a positive scalar, a K-list, an (N, K) list or the path of a saved posterior"),
    Option("evidence", "rate", check_choice("rate", "count"),
           "feedback per generation: rate (successes / max(trials, 1)) or count (successes)"),
    Option("discount", 1.0, _check_discount, "E <- discount * E + weight * f: in (0, 1]"),
    Option("weight", 1.0, _check_weight, "E <- discount * E + weight * f: positive"),
    Option("inference", "exact", check_choice("exact", "nuts"), "exact (numpy Dirichlet) or nuts (pymc)"),
    Option("estimate", "sample", check_choice("sample", "mean"),
           "sample p from the posterior for each proposal, or use its mean"),
    Option("draws", 1000, check_positive_int, "NUTS draws per chain", active=_with_nuts),
    Option("chains", 3, check_positive_int, "NUTS chains", active=_with_nuts),
    Option("tune", 1000, check_positive_int, "NUTS tuning steps per chain", active=_with_nuts),
    Option("refresh_every", 1, check_positive_int, "generations between NUTS refreshes", active=_with_nuts),
)


def refresh_seed(seed: int | np.random.SeedSequence, refresh: int) -> int:
    """The pymc seed of NUTS refresh number `refresh`: from `SeedSequence(seed, spawn_key=(refresh,))`
    for an int seed (the original scheme), or from the given sequence with `(refresh,)` appended to its
    spawn key, so a caller can give the refreshes a stream of their own."""
    if isinstance(seed, np.random.SeedSequence):
        ss = np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, refresh), pool_size=seed.pool_size)
    else:
        ss = np.random.SeedSequence(seed, spawn_key=(refresh,))
    return int(ss.generate_state(1, dtype=np.uint32)[0])


class DirichletPosteriorSelector(Selector):
    """What `dmcs` and `dmcs_joint` share: one Dirichlet posterior per rover over some categories (dmcs: the
    K types; dmcs_joint: the multisets of partner types), learnt from per-category evidence, sampled exactly
    or with pymc's NUTS.

    It owns the options (`OPTIONS`), the evidence rule `E <- discount * E + weight * f` (:meth:`_fold`), the
    NUTS trace and its refresh schedule (refreshed lazily, when a proposal is first needed and again after
    every `refresh_every`-th update), the trace's checkpoint state, and pickling without the compiled
    sampler. A subclass gives `_nuts_prior` (the prior concentration NUTS samples with), may narrow
    `_nuts_ready`, and builds its proposers from :meth:`_current_trace` or its exact concentration.
    """

    has_posterior = True
    options = OPTIONS
    #: The message of :meth:`refresh` when there is nothing to refresh.
    _not_refreshable = "refresh: only meaningful with inference 'nuts'"

    def __init__(self, rover_types: Any, n_types: int, **kwargs: Any):
        super().__init__(rover_types, n_types, **kwargs)
        o = self.options
        self.evidence_mode, self.inference, self.estimate = o["evidence"], o["inference"], o["estimate"]
        self.discount, self.weight = o["discount"], o["weight"]
        self.draws, self.chains, self.tune, self.refresh_every = o["draws"], o["chains"], o["tune"], o["refresh_every"]
        # NUTS state: the stored trace, the refresh epoch it belongs to, and how many refreshes ran
        self._trace: np.ndarray | None = None
        self._trace_epoch: int | None = None
        self._trace_kind: str | None = None
        self.n_refreshes = 0
        self._sampler = None  # NutsPosterior, built on first use

    # -- subclass hooks ------------------------------------------------------------------------------
    def _nuts_prior(self) -> np.ndarray:
        """(N, C) prior concentration of the posterior NUTS samples."""
        raise NotImplementedError

    def _nuts_ready(self) -> bool:
        """Whether proposals come from a NUTS trace now."""
        return self.inference == "nuts"

    # -- evidence ------------------------------------------------------------------------------------
    def _fold(self, evidence: np.ndarray, successes: np.ndarray, trials: np.ndarray) -> np.ndarray:
        """One generation's evidence folded in: ``discount * E + weight * f`` with the evidence mode's f."""
        f = successes / np.maximum(trials, 1.0) if self.evidence_mode == "rate" else successes
        if self.inference == "exact":  # a NUTS proposal changes only when the trace is refreshed
            self._cached = None
        return self.discount * evidence + self.weight * f

    # -- NUTS ----------------------------------------------------------------------------------------
    def _epoch(self) -> int:
        return self.generation // self.refresh_every

    def _stale(self) -> bool:
        return self._nuts_ready() and (self._trace is None or self._trace_epoch != self._epoch())

    def _current_trace(self) -> np.ndarray:
        """The NUTS trace (N, S, C) of the current refresh epoch, refreshing it first when stale."""
        if self._stale():
            self.refresh()
        assert self._trace is not None
        return self._trace

    def refresh(self) -> None:
        """Run NUTS now on the current evidence and store the trace."""
        if not self._nuts_ready():
            raise TypeError(self._not_refreshable)
        if self._sampler is None:
            from ._nuts import NutsPosterior  # pymc is imported only down this path

            # all-zero evidence (before the first update) uses the model kind the evidence mode will need
            empty = "potential" if self.evidence_mode == "rate" else "multinomial"
            self._sampler = NutsPosterior(self._nuts_prior(), draws=self.draws, chains=self.chains, tune=self.tune,
                                          empty=empty)
        self._trace, self._trace_kind = self._sampler.sample(self.evidence, refresh_seed(self.seed, self.n_refreshes))
        self._trace_epoch = self._epoch()
        self.n_refreshes += 1
        self._cached = None

    def _proposer(self) -> Proposer:
        # a stale NUTS trace must be refreshed even if a proposer is cached
        if self._stale():
            self._cached = None
        return super()._proposer()

    # -- checkpointing -------------------------------------------------------------------------------
    def _trace_state(self) -> dict:
        return {
            "n_refreshes": self.n_refreshes,
            "trace": None if self._trace is None else self._trace.copy(),
            "trace_epoch": self._trace_epoch,
            "trace_kind": self._trace_kind,
        }

    def _load_trace_state(self, d: dict, n_categories: int | None) -> None:
        trace = d.get("trace")
        if trace is not None:
            trace = np.asarray(trace, dtype=np.float64)
            if trace.ndim != 3 or trace.shape[0] != self.n_rovers or (
                    n_categories is not None and trace.shape[2] != n_categories):
                raise ValueError(f"load_state_dict: trace has shape {trace.shape}, expected (N, S, C) with "
                                 f"N = {self.n_rovers}" + (f", C = {n_categories}" if n_categories else ""))
            trace = trace.copy()
        self.n_refreshes = int(d.get("n_refreshes", 0))
        self._trace = trace
        self._trace_epoch = None if d.get("trace_epoch") is None else int(d["trace_epoch"])
        self._trace_kind = d.get("trace_kind")

    def __getstate__(self) -> dict:
        # the compiled pymc models are not picklable; they are rebuilt on the next refresh
        state = self.__dict__.copy()
        state["_sampler"] = None
        return state


class DMCSSelector(DirichletPosteriorSelector):
    """DMCS: for rover i, p ~ Dirichlet(alpha_i + E_i), then partners i.i.d. Categorical(p).

    Options (declared in `OPTIONS`; None means the default): `alpha` (1.0), `evidence` 'rate' | 'count',
    `discount` in (0, 1], `weight` > 0, `inference` 'exact' | 'nuts', `estimate` 'sample' | 'mean', and,
    in force with inference 'nuts' only (accepted and ignored otherwise), `draws` (1000), `chains` (3),
    `tune` (1000), `refresh_every` (1). `seed` seeds the NUTS refreshes only (see `refresh_seed`).

    Each `update(s, t)` does `E <- discount * E + weight * f` with `f = s / max(t, 1)` (rate) or
    `f = s` (count). With NUTS the stored trace is refreshed lazily, when a proposal is first needed
    and again after every `refresh_every`-th update (at generations that are multiples of it). The
    module docstring gives the measured cost of an exact draw and of a NUTS refresh.
    """

    name = "dmcs"

    def __init__(self, rover_types: Any, n_types: int, **kwargs: Any):
        super().__init__(rover_types, n_types, **kwargs)
        self.alpha = parse_alpha(self.options["alpha"], self.n_rovers, self.n_types)
        self.evidence = np.zeros((self.n_rovers, self.n_types))

    # -- posterior -----------------------------------------------------------------------------------
    @property
    def concentration(self) -> np.ndarray:
        """(N, K) concentration of the exact posterior, alpha + E."""
        return self.alpha + self.evidence

    def _absorb(self, successes: np.ndarray, trials: np.ndarray) -> None:
        self.evidence = self._fold(self.evidence, successes, trials)

    def _nuts_prior(self) -> np.ndarray:
        return self.alpha

    def _build_proposer(self) -> Proposer:
        if self.inference == "exact":
            if self.estimate == "sample":
                return DirichletProposer(self.concentration)
            return CategoricalProposer(self.posterior_means())
        trace = self._current_trace()
        if self.estimate == "sample":
            return TraceProposer(trace)
        return CategoricalProposer(trace.mean(axis=1))

    def posterior_means(self) -> np.ndarray:
        """(N, K): exact: (alpha + E) / sum(alpha + E); nuts: the mean of the stored trace (which may
        run a refresh first)."""
        if self.inference == "nuts":
            return self._current_trace().mean(axis=1)
        c = self.concentration
        return c / c.sum(axis=1, keepdims=True)

    def save_posterior(self, path: str | os.PathLike) -> pathlib.Path:
        """Write the (N, K) concentration alpha + E to a .npy file (numpy appends '.npy' when missing);
        return the path written. Pass it later as `alpha=path` to use it as a prior."""
        if not isinstance(path, str | os.PathLike) or not os.fspath(path):
            raise TypeError(f"save_posterior: path must be a file path (str or os.PathLike), got {path!r}")
        path = pathlib.Path(path)
        if path.is_dir():
            raise IsADirectoryError(f"save_posterior: path {str(path)!r} is a directory; give a file name such "
                                    "as posterior.npy")
        if path.suffix != ".npy":
            path = path.with_name(path.name + ".npy")
        if not path.parent.is_dir():
            raise FileNotFoundError(f"save_posterior: the folder of {str(path)!r} does not exist")
        np.save(path, self.concentration)
        return path

    # -- checkpointing -------------------------------------------------------------------------------
    def _extra_state(self) -> dict:
        return {"evidence": self.evidence.copy(), "alpha": self.alpha.copy(), **self._trace_state()}

    def _load_extra_state(self, d: dict) -> None:
        shape = (self.n_rovers, self.n_types)
        evidence = np.asarray(d["evidence"], dtype=np.float64)
        if evidence.shape != shape:
            raise ValueError(f"load_state_dict: evidence has shape {evidence.shape}, expected {shape}")
        self._load_trace_state(d, self.n_types)
        self.evidence = evidence.copy()

    def __repr__(self) -> str:
        return (
            f"DMCSSelector(n_rovers={self.n_rovers}, n_types={self.n_types}, "
            f"evidence='{self.evidence_mode}', inference='{self.inference}', estimate='{self.estimate}', "
            f"generation={self.generation})"
        )
