"""The selector conformance kit (cfselectors.testing.check_selector) over every registered selector, a
user selector defined here (outside the packages) and registered at runtime, and broken toys it must catch."""

from __future__ import annotations

import numpy as np
import pytest

from cfselectors import (
    SELECTOR_NAMES,
    Option,
    Selector,
    declare_options,
    make_selector,
    register_selector,
    unregister_selector,
)
from cfselectors import _nuts as nuts_module
from cfselectors.base import CategoricalProposer, Proposer, check_choice
from cfselectors.testing import check_selector


@pytest.mark.parametrize("name", tuple(SELECTOR_NAMES))
def test_every_registered_selector_conforms(name):
    check_selector(name)


@pytest.mark.parametrize("options", [{"estimate": "mean"}, {"evidence": "count", "alpha": 0.05}])
def test_dmcs_variants_conform(options):
    check_selector("dmcs", options=options)


@pytest.mark.parametrize("options", [{"estimate": "mean"}, {"evidence": "count", "alpha": 0.05},
                                     {"alpha": [3.0, 1.0, 0.5, 2.0]}])
def test_dmcs_joint_variants_conform(options):
    if isinstance(options.get("alpha"), list):  # a K-vector prior: cut to each kit team's K
        check_selector(lambda types, k, **kw: make_selector("dmcs_joint", types, k, **kw, alpha=options["alpha"][:k]))
        return
    check_selector("dmcs_joint", options=options)


def test_dmcs_with_a_nuts_trace_conforms(monkeypatch):
    class FakeNuts:
        """Exact Dirichlet draws standing in for pymc (the trace path without the minutes of NUTS)."""

        def __init__(self, alpha, *, draws, chains, tune, empty):
            self.alpha, self.size = alpha, draws * chains

        def sample(self, evidence, random_seed):
            g = np.random.default_rng(random_seed).standard_gamma(
                (self.alpha + evidence)[:, None, :], size=(evidence.shape[0], self.size, evidence.shape[1]))
            return g / g.sum(-1, keepdims=True), "potential"

    monkeypatch.setattr(nuts_module, "NutsPosterior", FakeNuts)
    check_selector("dmcs", options={"inference": "nuts", "draws": 400, "chains": 1})


# ---------------------------------------------------------------------------------------------------
# a user's selector, defined outside cfselectors and cceea


class Tally(Selector):
    """Proposes types in proportion to 1 + the stepping stones each type produced (or, with
    `prior: flat`, uniformly until the first success)."""

    name = "tally"
    options = declare_options(
        Option("prior", "one", check_choice("one", "half"), "pseudo-count per type: one (1.0) or half (0.5)"),
    )

    def __init__(self, rover_types, n_types, **kwargs):
        super().__init__(rover_types, n_types, **kwargs)
        self.counts = np.full((self.n_rovers, self.n_types), 1.0 if self.options["prior"] == "one" else 0.5)

    def _absorb(self, successes, trials):
        self.counts = self.counts + successes
        self._cached = None

    def _build_proposer(self) -> Proposer:
        return CategoricalProposer(self.counts)

    def posterior_means(self):
        return self.counts / self.counts.sum(axis=1, keepdims=True)

    def _extra_state(self):
        return {"counts": self.counts.copy()}

    def _load_extra_state(self, d):
        self.counts = np.asarray(d["counts"], dtype=np.float64).copy()


def test_a_user_selector_registers_and_conforms():
    check_selector(Tally)  # before registering: a class works too
    register_selector("tally", Tally)
    try:
        assert "tally" in SELECTOR_NAMES
        check_selector("tally", options={"prior": "half"})
        sel = make_selector("tally", [0, 1], 2, prior="half")
        assert sel.options == {"prior": "half"}
    finally:
        unregister_selector("tally")


# ---------------------------------------------------------------------------------------------------
# broken toys: each breaks one property, and the kit must name it


class _Rows(Proposer):
    """Deterministic proposer from a table: sample_team rows and sample(i) from separate functions."""

    uses_rng = False

    def __init__(self, team_row, single_row, n_rovers, n_types):
        self.team_row, self.single_row, self.n_rovers, self.n_types = team_row, single_row, n_rovers, n_types

    def sample(self, rover, n, rng):
        if not 0 <= rover < self.n_rovers:
            raise IndexError(rover)
        if n < 0:
            raise ValueError("n")
        return np.full(n, self.single_row(rover), dtype=np.int64)

    def sample_team(self, n, rng):
        if n < 0:
            raise ValueError("n")
        return np.array([[self.team_row(i)] * n for i in range(self.n_rovers)], dtype=np.int64).reshape(
            self.n_rovers, n)


class OutOfRange(Tally):
    name = "out_of_range"

    def _build_proposer(self):
        k = self.n_types
        return _Rows(lambda i: k, lambda i: k, self.n_rovers, k)


class RowsDisagree(Tally):
    name = "rows_disagree"

    def _build_proposer(self):
        types = self.rover_types
        return _Rows(lambda i: 0, lambda i: int(types[i]), self.n_rovers, self.n_types)


class _Live(CategoricalProposer):
    """Reads its owner's counts at every draw instead of holding a frozen copy."""

    def __init__(self, owner):
        super().__init__(owner.counts)
        self.owner = owner

    def sample_team(self, n, rng):
        return CategoricalProposer(self.owner.counts).sample_team(n, rng)

    def sample(self, rover, n, rng):
        return CategoricalProposer(self.owner.counts).sample(rover, n, rng)


class LiveSnapshot(Tally):
    """The snapshot reads the selector's live counts, so it changes after updates."""

    name = "live_snapshot"

    def _build_proposer(self):
        return _Live(self)


class BadMeans(Tally):
    name = "bad_means"

    def posterior_means(self):
        return self.counts  # not normalised


class ForgetfulState(Tally):
    name = "forgetful_state"

    def _extra_state(self):
        return {}

    def _load_extra_state(self, d):
        pass


class LyingUsesRng(Tally):
    """Says its draws ignore the generator, but they do not."""

    name = "lying_uses_rng"

    def _build_proposer(self):
        class Lying(CategoricalProposer):
            uses_rng = False

        return Lying(self.counts)


class SilentBadUpdate(Tally):
    """Accepts any feedback: overrides update without the shape checks."""

    name = "silent_bad_update"

    def update(self, successes, trials):
        self.generation += 1


class BadDefault(Tally):
    name = "bad_default"
    options = declare_options(Option("prior", "flat", check_choice("one", "half"), "pseudo-count per type"))


@pytest.mark.parametrize(
    "toy,prop",
    [
        (OutOfRange, "draw shapes: sample_team(1, rng) holds types"),
        (RowsDisagree, "snapshot"),  # the per-team and per-rover draws differ, seen first as differing draws
        (LiveSnapshot, "snapshot is read-only"),
        (BadMeans, "posterior_means: posterior_means() rows must sum to 1"),
        (ForgetfulState, "state_dict round trip"),
        (LyingUsesRng, "uses_rng: uses_rng is False but sample_team advanced the generator"),
        (SilentBadUpdate, "update: update with successes of shape (N, K+1): expected ValueError"),
        (BadDefault, "declared options: the default of 'prior' fails its own check"),
    ],
    ids=lambda v: v.__name__ if isinstance(v, type) else "",
)
def test_the_kit_catches_a_broken_selector(toy, prop):
    with pytest.raises(AssertionError) as info:
        check_selector(toy)
    message = str(info.value)
    assert message.startswith(f"check_selector({toy.__qualname__}, team "), message
    assert f": {prop}" in message, message


class _Split(CategoricalProposer):
    """sample_team follows the given weights, sample(i) is uniform."""

    def sample(self, rover, n, rng):
        return CategoricalProposer(np.ones_like(self.probs)).sample(rover, n, rng)


class Skewed(Tally):
    name = "skewed"

    def _build_proposer(self):
        return _Split(self.counts)

    def _absorb(self, successes, trials):
        self.counts = self.counts + 5 * successes
        self._cached = None


def test_rows_that_disagree_in_distribution_are_caught():
    """A random selector whose sample_team rows come from another distribution than sample(i)."""
    with pytest.raises(AssertionError, match=r"sample_team rows follow sample and posterior_means: "
                                             r"sample_team row frequencies differ from sample\(i\)"):
        check_selector(Skewed)
