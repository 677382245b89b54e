"""The requirement sensors ``needs``, ``own_needs`` and ``open_needs`` (docs/design.md#sensor): against a
plain reference, their jitted kernels against their Python, in the env and in training, and what they show
that ``density`` (and, for ``open_needs``, ``needs``) does not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cceea import train
from domains.rover import RoverDomain, WorldSpec, sense
from domains.rover.policy import policy_forward
from domains.rover.sensors import SENSORS, get_sensor
from tests.configs import TINY_DPP


def _quadrant(dx: float, dy: float) -> int:
    return int((math.degrees(math.atan2(dy, dx)) % 360.0) // 90.0)


def open_need_reference(pos, types, poi_xy, poi_radius, poi_need) -> list[list[int]]:
    """Per POI and type, the need no rover of that type observing the POI now fills:
    ``max(need_ik - #{type-k rovers with max(distance, 1) <= R_i}, 0)``."""
    out = []
    for (px, py), radius, need in zip(poi_xy, poi_radius, poi_need, strict=True):
        present = [0] * len(need)
        for (x, y), k in zip(pos, types, strict=True):
            if max(math.dist((x, y), (px, py)), 1.0) <= radius:
                present[k] += 1
        out.append([max(int(n) - c, 0) for n, c in zip(need, present, strict=True)])
    return out


def requirement_reference(pos, types, poi_xy, poi_value, poi_need, own: bool, shown=None) -> np.ndarray:
    """The requirement channels from the definition, in plain Python: per quadrant the mean over its POIs of
    ``V_i * need_ik / (m_i * d)`` (every type k, or the sensing rover's own type with ``own``); ``open_needs``'
    channels are these with ``need_ik`` the open need ``shown`` (:func:`open_need_reference`), ``m_i`` still
    the total need."""
    n_types = len(poi_need[0])
    kinds = 1 if own else n_types
    rows = []
    for a, (x, y) in enumerate(pos):
        sums = [[0.0] * 4 for _ in range(kinds)]
        count = [0] * 4
        for (px, py), v, need, show in zip(poi_xy, poi_value, poi_need, poi_need if shown is None else shown,
                                           strict=True):
            q = _quadrant(px - x, py - y)
            count[q] += 1
            m = sum(need)
            d = max(math.dist((x, y), (px, py)), 1.0)
            for j in range(kinds):
                k = types[a] if own else j
                if m:
                    sums[j][q] += v * show[k] / (m * d)
        rows.append([sums[j][q] / count[q] if count[q] else 0.0 for j in range(kinds) for q in range(4)])
    return np.array(rows)


def _scene(seed: int, n_rovers=5, n_pois=7, n_types=3):
    rng = np.random.default_rng(seed)
    pos, poi_xy = rng.uniform(0, 20, (n_rovers, 2)), rng.uniform(0, 20, (n_pois, 2))
    types, value = rng.integers(0, n_types, n_rovers), rng.uniform(1, 5, n_pois)
    need = rng.integers(0, 3, (n_pois, n_types))
    need[0] = 0  # a POI needing no rover adds nothing but counts in its quadrant's mean
    pos[1] = poi_xy[2]  # a rover on a POI (distance clamped to 1, quadrant 0)
    return pos, types, poi_xy, value, need


@pytest.mark.parametrize("name,own", [("needs", False), ("own_needs", True)])
def test_the_requirement_sensors_read_what_their_definition_says(name, own):
    for seed in range(20):
        pos, types, poi_xy, value, need = _scene(seed)
        n_types = need.shape[1]
        got = sense(pos, types, poi_xy, value, n_types, sensor=name, poi_radius=np.ones(len(value)), poi_need=need)
        density = sense(pos, types, poi_xy, value, n_types, poi_radius=np.ones(len(value)), poi_need=need)
        base = 4 + 4 * n_types
        assert got.shape == (len(pos), base + (4 if own else 4 * n_types))
        assert np.array_equal(got[:, :base], density)  # the paper's entries come first, bit for bit
        np.testing.assert_allclose(got[:, base:], requirement_reference(pos, types, poi_xy, value, need, own),
                                   rtol=1e-12, atol=1e-15)


def test_open_needs_reads_what_its_definition_says():
    hits = 0
    for seed in range(40):
        pos, types, poi_xy, value, need = _scene(seed)
        n_types = need.shape[1]
        radius = np.random.default_rng(seed).uniform(1.0, 6.0, len(value))
        got = sense(pos, types, poi_xy, value, n_types, sensor="open_needs", poi_radius=radius, poi_need=need)
        base = 4 + 4 * n_types
        assert got.shape == (len(pos), 4 + 8 * n_types)
        assert np.array_equal(got[:, :base], sense(pos, types, poi_xy, value, n_types, poi_radius=radius,
                                                   poi_need=need))
        shown = open_need_reference(pos, types, poi_xy, radius, need)
        hits += int(np.sum(np.array(shown) < need))
        np.testing.assert_allclose(got[:, base:], requirement_reference(pos, types, poi_xy, value, need, False,
                                                                        shown), rtol=1e-12, atol=1e-15)
        # with no rover observing anything (radii below the clamped distance 1), it is needs, bit for bit
        blind = np.full(len(value), 0.5)
        assert np.array_equal(sense(pos, types, poi_xy, value, n_types, sensor="open_needs", poi_radius=blind,
                                    poi_need=need),
                              sense(pos, types, poi_xy, value, n_types, sensor="needs", poi_radius=blind,
                                    poi_need=need))
    assert hits > 20, "scenes where observers fill some need, so the open needs are not all the needs"


def test_open_needs_tells_apart_what_needs_cannot():
    # The same rovers, POIs, values and needs: only the radius differs, so that the type-0 rover observes the
    # POI in one world and not in the other. needs (and density) cannot see it; open_needs can.
    pos, types = np.array([[5.0, 5.0], [9.0, 9.0]]), np.array([0, 1])
    poi_xy, value, need = np.array([[6.5, 5.0]]), np.array([3.0]), np.array([[1, 1]])
    rows = {}
    for name in ("needs", "open_needs"):
        near, far = (sense(pos, types, poi_xy, value, 2, sensor=name, poi_radius=np.array([r]), poi_need=need)
                     for r in (2.0, 1.2))
        rows[name] = (near, far)
    assert np.array_equal(*rows["needs"])
    near, far = rows["open_needs"]
    assert not np.array_equal(near[1], far[1])
    assert near[1, 14] == 0.0 and far[1, 14] > 0.0  # type 0's open need in rover 1's quadrant 2, filled or not


@pytest.mark.parametrize("name", ["needs", "own_needs", "open_needs"])
def test_the_compiled_kernel_agrees_with_its_python(name):
    sensor = get_sensor(name)
    pos, types, poi_xy, value, need = _scene(4)
    width = sensor.row_width(need.shape[1])
    compiled, python = np.empty((len(pos), width)), np.empty((len(pos), width))
    radius = np.full(len(value), 4.0)
    sensor.kernel(pos, types, poi_xy, value, radius, need, compiled, np.empty_like(compiled))
    sensor.fill.py_func(pos, types, poi_xy, value, radius, need, python, np.empty_like(python))
    assert np.array_equal(compiled, python)


def test_their_widths_follow_the_number_of_types():
    for k in range(1, 6):
        assert SENSORS["needs"].row_width(k) == 4 + 8 * k
        assert SENSORS["own_needs"].row_width(k) == 4 + 4 * k + 4
        assert SENSORS["open_needs"].row_width(k) == 4 + 8 * k


def test_a_requirement_sensor_tells_apart_two_worlds_that_density_cannot():
    # The same rovers, POIs and values; only what the POIs need differs (one needs type 0, one type 1).
    pos = np.array([[5.0, 5.0], [9.0, 9.0]])
    types = np.array([0, 1])
    poi_xy, value, radius = np.array([[8.0, 6.0], [2.0, 1.0]]), np.array([3.0, 2.0]), np.full(2, 3.0)
    first, second = np.array([[2, 0], [0, 2]]), np.array([[0, 2], [2, 0]])
    layout_rng = np.random.default_rng(0)
    spec = WorldSpec(n_rovers=2, n_pois=2, n_types=2, coupling=2)
    for name in ("density", "needs", "own_needs"):
        a = sense(pos, types, poi_xy, value, 2, sensor=name, poi_radius=radius, poi_need=first)
        b = sense(pos, types, poi_xy, value, 2, sensor=name, poi_radius=radius, poi_need=second)
        genome = layout_rng.normal(0, 1, RoverDomain(spec, 4, sensor=name).genome_length)
        moves = [policy_forward(genome, row, 4) for row in (a[0], b[0])]
        if name == "density":
            assert np.array_equal(a, b) and np.array_equal(*moves)  # blind to the requirements
        else:
            assert not np.array_equal(a[0], b[0]) and not np.array_equal(*moves)


@pytest.mark.parametrize("name", ["needs", "own_needs", "open_needs"])
def test_the_env_offers_the_requirement_sensors(name):
    domain = RoverDomain(WorldSpec(n_rovers=4, n_pois=5, n_types=2, coupling=2), hidden=3, sensor=name)
    env = domain.env()
    obs, _ = env.reset(seed=2)
    agent = env.possible_agents[0]
    width = get_sensor(name).row_width(2)
    assert env.observation_space(agent).shape == (width,) and obs[agent].shape == (width,)
    w = env.world
    rows = sense(env._pos, env.rover_types, w.poi_xy, w.poi_value, 2, sensor=name, poi_radius=w.poi_radius,
                 poi_need=w.poi_need)
    assert np.array_equal(obs[agent], rows[env.agent_index[agent]])


TINY = {**TINY_DPP, "name": "needs"}


@pytest.mark.parametrize("learner", ["ga", "pg"])
def test_a_run_senses_through_domain_sensor(learner, tmp_path):
    base = {**TINY, "learner": {**TINY["learner"], "name": learner}}
    lines = {}
    for name in ("density", "needs", "own_needs", "open_needs"):
        cfg = {**base, "domain": {**TINY["domain"], "sensor": name}}
        result = train(cfg, out=tmp_path / f"{learner}_{name}", progress=False)
        lines[name] = (result.out / "seed_0/progress.csv").read_text().splitlines()
        assert len(lines[name]) == TINY["generations"] + 1
    assert all(lines[name] != lines["density"] for name in ("needs", "own_needs", "open_needs"))
