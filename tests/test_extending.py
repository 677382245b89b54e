"""Extending cceea from outside its packages: a user's selector, registered at runtime, trains end to end.

This file is the selector example of docs/guide/extending.md: it touches nothing in ``cceea/`` or ``cfselectors/``.
"""

from __future__ import annotations

import numpy as np
import pytest

from cceea import ConfigError, resolve_config, train
from cfselectors import (
    CategoricalProposer,
    Option,
    Selector,
    check_choice,
    declare_options,
    register_selector,
    unregister_selector,
)
from cfselectors.testing import check_selector


class Complement(Selector):
    """Proposes, for a rover of type t, the team's other types uniformly (``own: never``), or every type present
    with its own type at half weight (``own: half``)."""

    name = "complement"
    options = declare_options(
        Option("own", "never", check_choice("never", "half"), "weight of the rover's own type: never or half"),
    )

    def _build_proposer(self):
        return CategoricalProposer(self.posterior_means())

    def posterior_means(self) -> np.ndarray:
        present = np.zeros(self.n_types)
        present[np.unique(self.rover_types)] = 1.0
        w = np.tile(present, (self.n_rovers, 1))
        own = 0.0 if self.options["own"] == "never" else 0.5
        w[np.arange(self.n_rovers), self.rover_types] *= own
        w[w.sum(axis=1) == 0] = present  # a team of one type: fall back to it
        return w / w.sum(axis=1, keepdims=True)


SMALL = {
    "name": "complement",
    "generations": 4,
    "domain": {"rovers": 6, "pois": 6, "types": 2, "coupling": 2, "world_size": 15, "steps": 12},
    "learner": {"ga": {"pop_size": 6}},
    "evaluation": {"eval_every": 2, "test_worlds": 3},
    "reward": {"shaping": "dpp", "selector": "complement", "complement": {"own": "half"}},
}


@pytest.fixture
def registered():
    register_selector("complement", Complement)
    yield
    unregister_selector("complement")


def test_the_user_selector_passes_the_conformance_kit(registered):
    check_selector("complement")
    check_selector("complement", options={"own": "half"})


def test_the_user_selector_trains_identically_on_one_and_two_workers(registered, tmp_path):
    serial = train(SMALL, out=tmp_path / "serial", progress=False)
    pooled = train(SMALL, out=tmp_path / "pool", workers=2, progress=False)
    assert serial.config["reward"]["complement"] == {"own": "half"}
    a = [line.rsplit(",", 1)[0] for line in (serial.out / "seed_0/progress.csv").read_text().splitlines()]
    b = [line.rsplit(",", 1)[0] for line in (pooled.out / "seed_0/progress.csv").read_text().splitlines()]
    assert a == b and len(a) == SMALL["generations"] + 1


def test_the_config_validates_the_user_selectors_options(registered):
    with pytest.raises(ConfigError, match=r"reward\.complement\.own: unknown value 'always'"):
        resolve_config(SMALL, ["reward.complement.own=always"])
    # Its options may be set while another selector runs, so one base config sweeps over reward.selector.
    cfg = resolve_config(SMALL, ["reward.selector=uniform"])
    assert cfg["reward"]["complement"] == {"own": "half"}


def test_without_registering_the_name_is_refused():
    with pytest.raises(ConfigError, match="reward.complement"):
        resolve_config(SMALL)
