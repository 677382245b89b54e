"""The selectors that do not learn: `standard` (original D++), `uniform` (the paper's baseline), `best`
(the exhaustive search over draws, run inside the team kernel) and `oracle` (knows the world's
requirements; the target a DMCS posterior should approach)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .base import CategoricalProposer, FixedProposer, OptionError, Proposer, Selector, check_poi_need

__all__ = ["StandardSelector", "UniformSelector", "BestSelector", "OracleSelector", "oracle_proposals"]


class StandardSelector(Selector):
    """Standard D++ counterfactuals: `n` copies of the rover's own type."""

    name = "standard"

    def _build_proposer(self) -> Proposer:
        return FixedProposer(self.rover_types, self.n_types)

    def posterior_means(self) -> np.ndarray:
        """(N, K) one-hot rows at each rover's own type."""
        return np.eye(self.n_types)[self.rover_types]


class UniformSelector(Selector):
    """Each partner type i.i.d. uniform over the distinct types present in the team."""

    name = "uniform"

    def __init__(self, rover_types: Any, n_types: int, **kwargs: Any):
        super().__init__(rover_types, n_types, **kwargs)
        present = np.zeros(self.n_types)
        present[np.unique(self.rover_types)] = 1.0
        self._probs = np.tile(present / present.sum(), (self.n_rovers, 1))

    def _build_proposer(self) -> Proposer:
        return CategoricalProposer(self._probs)

    def posterior_means(self) -> np.ndarray:
        """(N, K): every row uniform over the types present in the team."""
        return self._probs.copy()


class BestSelector(UniformSelector):
    """The exhaustive limit (docs/design.md#selectors): per rover evaluation, every ordered draw of N_A - 1 types
    from the types present in the team is tried inside the team kernel and the draw with the largest
    Algorithm 1 reward kept (ties: the first in lexicographic order). It learns nothing and reports no
    evidence; above 10^4 draws per evaluation the config is refused. Its `posterior_means` are the
    candidates, uniform over the types present."""

    name = "best"
    exhaustive = True


def parse_type_distribution(value: Any, n_types: int) -> np.ndarray:
    """Parse the oracle's `type_distribution` keyword: 'uniform' or a non-negative K-vector with a
    positive sum (normalised here)."""
    if isinstance(value, str):
        if value == "uniform":
            return np.full(n_types, 1.0 / n_types)
        raise OptionError(
            f"type_distribution: unknown value {value!r}; allowed: 'uniform' or a length-{n_types} vector"
        )
    try:
        q = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise OptionError(
            f"type_distribution: expected 'uniform' or a length-{n_types} vector, got {value!r}"
        ) from None
    if q.shape != (n_types,):
        raise OptionError(
            f"type_distribution: expected a length-{n_types} vector (one weight per type), "
            f"got shape {q.shape}"
        )
    if not np.all(np.isfinite(q)) or np.any(q < 0) or q.sum() <= 0:
        raise OptionError(
            f"type_distribution: weights must be finite, non-negative and not all 0, got {q.tolist()}"
        )
    return q / q.sum()


def oracle_proposals(poi_need: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(K, K) table: row t is the oracle's proposal for a rover of type t.

    Row t is proportional to `sum_i (need_i - e_t)` over the POIs i with `need_it >= 1` (what those
    POIs still need besides this rover), and is `q` when no POI needs type t or that sum is 0.
    """
    need = np.asarray(poi_need, dtype=np.float64)
    k = need.shape[1]
    mask = (need >= 1).astype(np.float64)  # (P, K): POI i needs type t
    # sum over POIs needing t of need_i, minus one rover of type t per such POI
    w = mask.T @ need - np.diag(mask.sum(axis=0))
    totals = w.sum(axis=1)
    table = np.tile(q, (k, 1))
    ok = totals > 0
    table[ok] = w[ok] / totals[ok, None]
    return table


class OracleSelector(Selector):
    """Proposes, for a rover of type t, types in proportion to what the POIs needing type t still
    need besides one rover of type t (docs/design.md#selectors), or `q` (the keyword `type_distribution`, the
    world's q; uniform when None) when no POI needs type t. It proposes from a world's requirements, so it
    refuses to propose before the first `begin_generation(poi_need)` (or a loaded state); its
    `posterior_means` read `q` until then."""

    name = "oracle"

    def __init__(self, rover_types: Any, n_types: int, *, type_distribution: Any = None, **kwargs: Any):
        super().__init__(rover_types, n_types, **kwargs)
        self.q = parse_type_distribution("uniform" if type_distribution is None else type_distribution,
                                         self.n_types)
        self._proposal = np.tile(self.q, (self.n_rovers, 1))
        self._knows_world = False

    def begin_generation(self, poi_need: Any) -> None:
        """Recompute the proposals from this generation's (P, K) requirement matrix."""
        need = check_poi_need(poi_need, self.n_types)
        self._proposal = oracle_proposals(need, self.q)[self.rover_types]
        self._knows_world = True
        self._cached = None

    def _build_proposer(self) -> Proposer:
        if not self._knows_world:
            raise ValueError("oracle: call begin_generation(poi_need) with the world's requirements before "
                              "drawing partners (it proposes from them)")
        return CategoricalProposer(self._proposal)

    def posterior_means(self) -> np.ndarray:
        """(N, K): the current proposal of every rover."""
        return self._proposal.copy()

    def _extra_state(self) -> dict:
        return {"proposal": self._proposal.copy()}

    def _load_extra_state(self, d: dict) -> None:
        proposal = np.asarray(d["proposal"], dtype=np.float64)
        if proposal.shape != (self.n_rovers, self.n_types):
            raise ValueError(f"load_state_dict: proposal has shape {proposal.shape}")
        self._proposal = proposal.copy()
        self._knows_world = True
