"""Extending the world from outside its packages: a sensor, a reward and a domain, each defined in this file.

This file is the table of docs/guide/extending.md for the world: it touches nothing in ``cceea/``,
``cfselectors/`` or ``domains/``. A sensor is a jitted function of the sensor signature and a width,
registered by name; a reward is a name for a team-kernel mode; a domain is a subclass of the rover's face
with a different world, registered by name.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from cceea import ConfigError, resolve_config, train
from cceea.learners import LEARNERS
from domains.registry import DOMAINS, register_domain
from domains.rover import (
    MODE_GLOBAL,
    SENSORS,
    SHAPERS,
    RoverDomain,
    Shaper,
    World,
    WorldSpec,
    register_sensor,
    register_shaper,
    sense,
)

# ------------------------------------------------------------------------------------------ a sensor


@njit(cache=True)
def nearest_fill(pos, types, poi_xy, poi_value, poi_radius, poi_need, out, scratch):
    """Per quadrant, ``V / d`` of the most valuable-for-its-distance POI there; then per type, the share of
    the other rovers of that type within 10 (``d = max(distance, 1)``)."""
    n_rovers, n_types = pos.shape[0], poi_need.shape[1]
    for a in range(n_rovers):
        for c in range(4 + n_types):
            out[a, c] = 0.0
        for i in range(poi_xy.shape[0]):
            dx, dy = poi_xy[i, 0] - pos[a, 0], poi_xy[i, 1] - pos[a, 1]
            d = max(math.sqrt(dx * dx + dy * dy), 1.0)
            q = 0 if dx > 0.0 and dy >= 0.0 else 1 if dx <= 0.0 and dy > 0.0 else 2 if dx < 0.0 and dy <= 0.0 else 3
            if dx == 0.0 and dy == 0.0:
                q = 0
            out[a, q] = max(out[a, q], poi_value[i] / d)
        for b in range(n_rovers):
            if b != a and math.hypot(pos[b, 0] - pos[a, 0], pos[b, 1] - pos[a, 1]) <= 10.0:
                out[a, 4 + types[b]] += 1.0 / (n_rovers - 1)


def nearest_reference(pos, types, poi_xy, poi_value, n_types):
    """:func:`nearest_fill` in plain numpy-free Python, from the definition."""
    rows = []
    for a, (x, y) in enumerate(pos):
        row = [0.0] * (4 + n_types)
        for (px, py), v in zip(poi_xy, poi_value, strict=True):
            ang = math.degrees(math.atan2(py - y, px - x)) % 360.0
            q = int(ang // 90) % 4
            row[q] = max(row[q], v / max(math.dist((x, y), (px, py)), 1.0))
        for b, (bx, by) in enumerate(pos):
            if b != a and math.dist((x, y), (bx, by)) <= 10.0:
                row[4 + types[b]] += 1.0 / (len(pos) - 1)
        rows.append(row)
    return np.array(rows)


@pytest.fixture
def nearest():
    register_sensor("nearest", lambda k: 4 + k, nearest_fill, "nearest POI per quadrant, nearby rovers per type")
    yield
    SENSORS.pop("nearest")


TINY = {
    "name": "ext",
    "generations": 3,
    "domain": {"rovers": 4, "pois": 5, "types": 2, "coupling": 2, "world_size": 12, "steps": 8},
    "policy": {"hidden": 3},
    "learner": {"ga": {"pop_size": 4}, "pg": {"episodes_per_update": 4}, "snes": {"popsize": 4},
                "pgpe": {"popsize": 4}, "openai_es": {"popsize": 4}, "cma": {"popsize": 4}},
    "evaluation": {"eval_every": 1, "test_worlds": 2},
    "reward": {"shaping": "dpp", "selector": "uniform"},
}


def rows(result) -> list[str]:
    """progress.csv without its last column (seconds)."""
    return [line.rsplit(",", 1)[0] for line in (result.out / "seed_0/progress.csv").read_text().splitlines()]


def test_the_user_sensor_reads_what_its_definition_says(nearest):
    rng = np.random.default_rng(3)
    pos, poi_xy = rng.uniform(0, 12, (5, 2)), rng.uniform(0, 12, (6, 2))
    types, value = np.array([0, 1, 0, 1, 1]), rng.uniform(1, 5, 6)
    got = sense(pos, types, poi_xy, value, 2, sensor="nearest")
    np.testing.assert_allclose(got, nearest_reference(pos, types, poi_xy, value, 2), rtol=1e-12)
    assert got.shape == (5, 6)


@pytest.mark.parametrize("learner", sorted(LEARNERS))
def test_the_user_sensor_trains_under_every_learner(nearest, learner, tmp_path):
    cfg = {**TINY, "domain": {**TINY["domain"], "sensor": "nearest"}, "learner": {**TINY["learner"], "name": learner}}
    result = train(cfg, out=tmp_path / learner, progress=False)
    assert len(rows(result)) == TINY["generations"] + 1
    from cceea.loop.coevolution import Coevolution

    run = Coevolution(result.config, 0)
    assert run.domain.n_inputs == 4 + 2 and run.domain.genome_length == 6 * 3 + 3 * 3 + 2
    assert run.learner.center().shape == (4, run.domain.genome_length)
    density = train({**cfg, "domain": TINY["domain"]}, out=tmp_path / f"{learner}_density", progress=False)
    assert rows(density) != rows(result)  # what the rovers sense changed what they learned


def test_the_user_sensor_gives_the_same_numbers_on_one_and_two_workers(nearest, tmp_path):
    cfg = {**TINY, "domain": {**TINY["domain"], "sensor": "nearest"}}
    assert rows(train(cfg, out=tmp_path / "a", progress=False)) == \
        rows(train(cfg, out=tmp_path / "b", workers=2, progress=False))


def test_the_env_observes_through_the_user_sensor(nearest):
    env = RoverDomain(WorldSpec(n_rovers=4, n_pois=5, n_types=2, coupling=2), hidden=3, sensor="nearest").env()
    obs, _ = env.reset(seed=1)
    agent = env.possible_agents[0]
    assert env.observation_space(agent).shape == (6,) and obs[agent].shape == (6,)


def test_an_unknown_sensor_is_refused_in_one_line_with_a_hint():
    with pytest.raises(ConfigError, match=r"^domain\.sensor: 'densty' is not one of density.*did you mean 'density'"):
        resolve_config(TINY, ["domain.sensor=densty"])


# ------------------------------------------------------------------------------------------ a reward


def test_a_user_reward_that_names_a_kernel_mode_trains_as_that_mode(tmp_path):
    register_shaper(Shaper("team", MODE_GLOBAL, "G (team)", False, "every rover gets the team reward G"))
    try:
        team = train(TINY, overrides=["reward.shaping=team"], out=tmp_path / "team", progress=False)
        plain = train(TINY, overrides=["reward.shaping=global"], out=tmp_path / "global", progress=False)
        assert rows(team) == rows(plain)
    finally:
        SHAPERS.pop("team")


# ------------------------------------------------------------------------------------------ a domain


class RingWorld(RoverDomain):
    """The rover world with its POIs on a circle around the centre and every rover starting at the centre."""

    name = "ring"

    def sample_world(self, rover_types: np.ndarray, q: np.ndarray, rng: np.random.Generator) -> World:
        w = super().sample_world(rover_types, q, rng)
        c, r = self.spec.world_size / 2, self.spec.world_size / 3
        angles = rng.uniform(0.0, 2.0 * math.pi, w.poi_xy.shape[0])
        ring = np.array([[c + r * math.cos(a), c + r * math.sin(a)] for a in angles])
        return World(w.rover_types, np.full_like(w.start, c), ring, w.poi_value, w.poi_radius, w.poi_need,
                     w.world_size, w.steps, w.dmax)


@pytest.fixture
def ring():
    register_domain("ring", RingWorld)
    yield
    DOMAINS.pop("ring")


@pytest.mark.parametrize("learner", ["ga", "pg"])
def test_a_user_domain_trains_behind_the_same_face(ring, learner, tmp_path):
    cfg = {**TINY, "domain": {**TINY["domain"], "name": "ring"}, "learner": {**TINY["learner"], "name": learner}}
    result = train(cfg, out=tmp_path / learner, progress=False)
    assert len(rows(result)) == TINY["generations"] + 1
    from cceea.loop.coevolution import Coevolution

    run = Coevolution(result.config, 0)
    assert isinstance(run.domain, RingWorld)
    for w in run.test_worlds:  # the worlds the champions were scored on are the ring's
        np.testing.assert_allclose(np.hypot(*(w.poi_xy - 6.0).T), 4.0, rtol=1e-12)
        assert np.all(w.start == 6.0)
    rover = train({**cfg, "domain": TINY["domain"]}, out=tmp_path / f"{learner}_rover", progress=False)
    assert rows(rover) != rows(result)


def test_an_unknown_domain_is_refused_in_one_line():
    with pytest.raises(ConfigError, match=r"^domain\.name: 'ringg' is not one of rover"):
        resolve_config(TINY, ["domain.name=ringg"])
