"""`dmcs_joint`: one Dirichlet posterior per rover over the multisets of partner types (docs/design.md#selectors).

Where `dmcs` learns which single types to imagine, `dmcs_joint` learns which *combinations*: its categories
are the multisets of n = N_A - 1 partner types (C(K + n - 1, n) of them, lexicographic order of the sorted
types), so it can learn that a rover's stepping stones need types 4 and 7 together, which a posterior over
single types cannot express. A proposal is one multiset drawn from the posterior (p ~ Dirichlet(alpha + E),
then a multiset ~ Categorical(p)), its partners in a uniformly random order: Algorithm 1 reads prefixes of
the draw, and a random order makes each prefix an unbiased sub-draw of the multiset.

Evidence per multiset, from the draws (`update(successes, trials, draws=PartnerDraws)`): each draw of
multiset M is one trial of M, and its success is the fraction of its partners credited under
`reward.credit` (1 when the whole multiset was needed; 1/2 when one of two partners paid alone under
`prefix`, or was not needed under `marginal`). Then, as dmcs does per type: `E_M <- discount * E_M +
weight * f`, with `f = s_M / max(t_M, 1)` (rate) or `f = s_M` (count). The options are dmcs's
(`cfselectors.dmcs.OPTIONS`), with the prior read over multisets: a scalar alpha is a symmetric prior of
alpha per multiset; a K-vector, an (N, K) array or a saved dmcs posterior `a` becomes
`alpha_M = sum(a) * Multinomial(M | n, a / sum(a))` (the prior mean is n i.i.d. draws from the type prior,
with its strength). `inference: nuts` samples the same posterior with pymc (`cfselectors._nuts`, whose
model is over any number of categories); proposals before the first update are drawn from the prior exactly.

The multiset size is learnt from the first draws it is given and fixed afterwards; `posterior_means` (N, K)
is the marginal share of each type among the partners of a proposal (size 2 before any update), and draws
of another size (only the conformance kit asks) come from the prior.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from .base import (
    CategoricalProposer,
    DirichletProposer,
    PartnerDraws,
    Proposer,
    TraceProposer,
    _check_draw_args,
    _check_n,
    libm_exp,
    libm_log,
)
from .dmcs import DirichletPosteriorSelector, parse_alpha

__all__ = ["DMCSJointSelector", "MultisetProposer", "multisets", "joint_prior", "MAX_MULTISETS"]

#: The most multisets a joint posterior may have (per rover).
MAX_MULTISETS = 100_000

#: Multiset size assumed by `posterior_means` before the first update (coupling 3).
DEFAULT_SIZE = 2


def multisets(n_types: int, size: int) -> np.ndarray:
    """Every multiset of ``size`` types from ``n_types``, as sorted rows in lexicographic order: (C, size)."""
    count = math.comb(n_types + size - 1, size)
    if count > MAX_MULTISETS:
        raise ValueError(f"dmcs_joint: {count} multisets of {size} partners over {n_types} types exceed the limit "
                         f"of {MAX_MULTISETS}; use fewer types or a lower coupling")
    rows = list(itertools.combinations_with_replacement(range(n_types), size))
    return np.array(rows, dtype=np.int64).reshape(len(rows), size)


def _codes(sorted_rows: np.ndarray, n_types: int) -> np.ndarray:
    """Base-K code of sorted type rows (last axis); increasing along `multisets`' order."""
    code = np.zeros(sorted_rows.shape[:-1], dtype=np.int64)
    for j in range(sorted_rows.shape[-1]):
        code = code * n_types + sorted_rows[..., j]
    return code


def joint_prior(scalar: float | None, alpha_types: np.ndarray, size: int) -> np.ndarray:
    """Prior concentration (N, C) over the multisets of ``size``: ``scalar`` per multiset, or, when it is
    None, ``sum(a) * Multinomial(M | size, a / sum(a))`` from the per-type prior ``alpha_types`` (N, K)."""
    n_rovers, n_types = alpha_types.shape
    ms = multisets(n_types, size)
    if scalar is not None:
        return np.full((n_rovers, len(ms)), float(scalar))
    counts = (ms[:, :, None] == np.arange(n_types)).sum(axis=1)  # (C, K)
    log_coef = math.lgamma(size + 1) - np.array([sum(math.lgamma(c + 1) for c in row) for row in counts])
    total = alpha_types.sum(axis=1, keepdims=True)
    logp = libm_log(alpha_types / total)  # (N, K)
    # sum_k counts[c, k] logp[n, k] as a product and a row sum (a fixed order), not BLAS's CPU-chosen one
    pmf = libm_exp(log_coef[None, :] + (logp[:, None, :] * counts[None, :, :]).sum(axis=2))
    return np.maximum(total * pmf, 1e-300)


class MultisetProposer(Proposer):
    """Draws one multiset per rover from ``inner`` (a proposer over the C multisets of ``size`` as
    categories), its partners in a uniformly random order. Other sizes draw from ``prior_of(size)``."""

    uses_rng = True

    def __init__(self, n_types: int, size: int, inner: Proposer, scalar: float | None, alpha_types: np.ndarray,
                 estimate: str):
        self.n_types = int(n_types)
        self.size = int(size)
        self.inner = inner
        self.n_rovers = inner.n_rovers
        self.multisets = multisets(self.n_types, self.size)
        self.scalar = scalar
        self.alpha_types = np.array(alpha_types, dtype=np.float64, copy=True)
        self.alpha_types.setflags(write=False)
        self.estimate = estimate

    def _for(self, m: int) -> tuple[Proposer, np.ndarray]:
        if m == self.size:
            return self.inner, self.multisets
        conc = joint_prior(self.scalar, self.alpha_types, m)
        inner = (DirichletProposer(conc) if self.estimate == "sample"
                 else CategoricalProposer(conc / conc.sum(axis=1, keepdims=True)))
        return inner, multisets(self.n_types, m)

    def sample(self, rover: int, n: int, rng: np.random.Generator) -> np.ndarray:
        i, m = _check_draw_args(rover, n, self.n_rovers)
        if m == 0:
            return np.zeros(0, dtype=np.int64)
        inner, ms = self._for(m)
        row = ms[inner.sample(i, 1, rng)[0]]
        return row[np.argsort(rng.random(m), kind="stable")]

    def sample_team(self, n: int, rng: np.random.Generator) -> np.ndarray:
        m = _check_n(n)
        if m == 0:
            return np.zeros((self.n_rovers, 0), dtype=np.int64)
        inner, ms = self._for(m)
        rows = ms[inner.sample_team(1, rng)[:, 0]]
        order = np.argsort(rng.random((self.n_rovers, m)), axis=1, kind="stable")
        return np.take_along_axis(rows, order, axis=1)


class DMCSJointSelector(DirichletPosteriorSelector):
    """dmcs over multisets of partner types (module docstring): learns from `update(..., draws=...)`."""

    name = "dmcs_joint"
    needs_draws = True
    _not_refreshable = "refresh: only meaningful with inference 'nuts', once the multiset size is known"

    def __init__(self, rover_types: Any, n_types: int, **kwargs: Any):
        super().__init__(rover_types, n_types, **kwargs)
        o = self.options
        self.alpha_types = parse_alpha(o["alpha"], self.n_rovers, self.n_types)
        self.scalar = float(o["alpha"]) if isinstance(o["alpha"], float) else None
        self.size: int | None = None  # multiset size, from the first draws
        self.evidence: np.ndarray | None = None  # (N, C) once the size is known

    # -- posterior -----------------------------------------------------------------------------------
    def prior(self, size: int) -> np.ndarray:
        """(N, C) prior concentration over the multisets of ``size``."""
        return joint_prior(self.scalar, self.alpha_types, size)

    @property
    def concentration(self) -> np.ndarray:
        """(N, C) exact posterior concentration over the multisets of the learnt size (prior before)."""
        size = self.size or DEFAULT_SIZE
        prior = self.prior(size)
        return prior if self.evidence is None else prior + self.evidence

    def _absorb_draws(self, successes: np.ndarray, trials: np.ndarray, draws: PartnerDraws) -> None:
        n = draws.partners.shape[2]
        if n == 0:  # no partners (coupling 1): nothing to learn from
            return
        if self.size is not None and n != self.size:
            raise ValueError(f"update: draws of {n} partners, but this dmcs_joint learnt multisets of {self.size}")
        ms = multisets(self.n_types, n)  # may raise (too many multisets) before any state changes
        if self.size is None:
            self.size, self.evidence = n, np.zeros((self.n_rovers, len(ms)))
        s = np.zeros((self.n_rovers, len(ms)))
        t = np.zeros((self.n_rovers, len(ms)))
        if n and draws.partners.shape[0]:
            index = np.searchsorted(_codes(ms, self.n_types), _codes(np.sort(draws.partners, axis=2), self.n_types))
            rover = np.broadcast_to(np.arange(self.n_rovers), index.shape)
            np.add.at(s, (rover, index), draws.credited.sum(axis=2) / n)
            np.add.at(t, (rover, index), 1.0)
        self.evidence = self._fold(self.evidence, s, t)

    def _nuts_prior(self) -> np.ndarray:
        return self.prior(self.size)

    def _nuts_ready(self) -> bool:
        return self.inference == "nuts" and self.size is not None

    def _build_proposer(self) -> Proposer:
        size = self.size or DEFAULT_SIZE
        if self._nuts_ready():
            trace = self._current_trace()
            inner = TraceProposer(trace) if self.estimate == "sample" else CategoricalProposer(trace.mean(axis=1))
        else:
            conc = self.concentration
            inner = (DirichletProposer(conc) if self.estimate == "sample"
                     else CategoricalProposer(conc / conc.sum(axis=1, keepdims=True)))
        return MultisetProposer(self.n_types, size, inner, self.scalar, self.alpha_types, self.estimate)

    def multiset_means(self) -> np.ndarray:
        """(N, C) posterior mean over the multisets of the learnt size (`multisets(K, size)` order)."""
        if self._nuts_ready():
            return self._current_trace().mean(axis=1)
        c = self.concentration
        return c / c.sum(axis=1, keepdims=True)

    def posterior_means(self) -> np.ndarray:
        """(N, K): each type's expected share of a proposal's partners."""
        size = self.size or DEFAULT_SIZE
        ms = multisets(self.n_types, size)
        share = (ms[:, :, None] == np.arange(self.n_types)).sum(axis=1) / size  # (C, K)
        means = (self.multiset_means()[:, :, None] * share[None, :, :]).sum(axis=1)  # not BLAS: a fixed order
        return means / means.sum(axis=1, keepdims=True)

    # -- checkpointing -------------------------------------------------------------------------------
    def _extra_state(self) -> dict:
        return {"size": self.size, "evidence": None if self.evidence is None else self.evidence.copy(),
                **self._trace_state()}

    def _load_extra_state(self, d: dict) -> None:
        size = d.get("size")
        evidence = d.get("evidence")
        if (size is None) != (evidence is None):
            raise ValueError("load_state_dict: size and evidence must be given together")
        n_categories = None
        if size is not None:
            evidence = np.asarray(evidence, dtype=np.float64)
            n_categories = math.comb(self.n_types + int(size) - 1, int(size))
            shape = (self.n_rovers, n_categories)
            if evidence.shape != shape:
                raise ValueError(f"load_state_dict: evidence has shape {evidence.shape}, expected {shape}")
            evidence = evidence.copy()
        self._load_trace_state(d, n_categories)
        self.size = None if size is None else int(size)
        self.evidence = evidence
