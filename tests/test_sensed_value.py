"""``domain.sensed_value: remaining`` (docs/design.md#sensor): the sensor reads what each POI can still add
to G, V_i less its best value in the states so far. Against a plain step loop built from the public pieces,
the jitted rollout against its Python, the team kernel and the env against the rollout, and in a run."""

from __future__ import annotations

import numpy as np
import pytest

from cceea import train
from cceea.running.config import ConfigError, resolve_config
from domains.rover import RoverDomain, WorldSpec, poi_value_table, rollout, sense
from domains.rover.policy import policy_forward
from domains.rover.rewards import InputError
from domains.rover.rollout import move_positions, rollout_arguments
from domains.rover.world import assign_types, resolve_type_distribution, sample_world
from tests.configs import TINY_DPP


def _world(seed: int, steps: int = 12):
    spec = WorldSpec(n_rovers=6, n_pois=4, n_types=2, coupling=2, steps=steps, world_size=8.0,
                     poi_radius=(3.0, 5.0))
    rng = np.random.default_rng(seed)
    types = assign_types(spec, rng)
    return spec, sample_world(spec, types, resolve_type_distribution(spec, rng), rng), rng


def reference_rollout(genomes, hidden, world, sensor):
    """The step loop from its definition: sense the positions with each POI's value less its best value in
    the post-move states so far (none before the first move), move every rover by its policy."""
    pos = world.start.copy()
    states = []
    for _ in range(world.steps):
        if states:
            best = poi_value_table(np.array(states), *world.reward_args()).max(axis=1)
        else:
            best = np.zeros_like(world.poi_value)
        rows = sense(pos, world.rover_types, world.poi_xy, world.poi_value - best, world.n_types, sensor=sensor,
                     poi_radius=world.poi_radius, poi_need=world.poi_need)
        actions = np.array([policy_forward(genomes[r], rows[r], hidden) for r in range(len(pos))])
        pos = move_positions(pos, actions, world.dmax, world.world_size)
        states.append(pos)
    return np.array(states)


def _paying_team(sensor="density", hidden=4):
    """A world and a team whose trajectory pays some POI before its last state, so the two readings part."""
    for seed in range(200):
        spec, world, rng = _world(seed)
        genomes = rng.normal(0.0, 2.0, (spec.n_rovers, RoverDomain(spec, hidden, sensor=sensor).genome_length))
        table = poi_value_table(rollout(genomes, hidden, world, sensor=sensor), *world.reward_args())
        if table[:, :-1].max() > 0:
            return spec, world, genomes
    raise AssertionError("no paying team among 200 seeds")


@pytest.mark.parametrize("sensor", ["density", "needs", "own_needs"])
def test_the_rollout_reads_the_remaining_values_as_defined(sensor):
    spec, world, genomes = _paying_team(sensor)
    got = rollout(genomes, 4, world, sensor=sensor, sensed_value="remaining")
    np.testing.assert_array_equal(got, reference_rollout(genomes, 4, world, sensor))
    # it matters: the same team reading the full values moves otherwise once a POI has paid
    assert not np.array_equal(got, rollout(genomes, 4, world, sensor=sensor))


def test_the_jitted_rollout_agrees_with_its_python():
    _, world, genomes = _paying_team()
    args = rollout_arguments(genomes, 4, world, sensed_value="remaining")
    assert args[-1] is True
    np.testing.assert_array_equal(rollout.jitted(*args), rollout.py_func(*args))


def test_full_is_the_default_and_reads_the_values():
    _, world, genomes = _paying_team()
    xy = rollout(genomes, 4, world)
    np.testing.assert_array_equal(xy, rollout(genomes, 4, world, sensed_value="full"))
    assert rollout_arguments(genomes, 4, world)[-1] is False


def test_before_any_poi_pays_the_readings_agree():
    spec, world, genomes = _paying_team()
    full = rollout(genomes, 4, world)
    table = poi_value_table(full, *world.reward_args())
    first = int(np.argmax(table.max(axis=0) > 0))  # the first state in which some POI pays
    remaining = rollout(genomes, 4, world, sensed_value="remaining")
    # the states up to and including the first paying one are moved from readings that saw nothing paid
    np.testing.assert_array_equal(remaining[: first + 1], full[: first + 1])


def test_the_team_kernel_plays_what_the_rollout_plays():
    from domains.rover.teams import MODE_GLOBAL, RewardRule, new_outcomes

    spec, world, genomes = _paying_team()
    domain = RoverDomain(spec, 4, sensed_value="remaining")
    out = new_outcomes(1, spec.n_rovers, 1, 0)
    domain.play(world, genomes[None], RewardRule(MODE_GLOBAL, 0, False, False),
                np.zeros((1, spec.n_rovers, 1, 0), dtype=np.int64), out)
    xy = domain.rollout(genomes, world)
    np.testing.assert_array_equal(xy, rollout(genomes, 4, world, sensed_value="remaining"))
    from domains.rover import global_reward

    assert out.g[0] == global_reward(xy, *world.reward_args())
    assert domain.score(genomes, [world])[0] == out.g[0]


def test_the_env_reads_the_remaining_values_as_the_rollout_does():
    spec, world, genomes = _paying_team()
    env = RoverDomain(spec, 4, sensed_value="remaining").env()
    obs, _ = env.reset(options={"world": world})
    states = []
    for _ in range(spec.steps):
        actions = {a: policy_forward(genomes[env.agent_index[a]], obs[a], 4) for a in env.agents}
        obs, *_ = env.step(actions)
        states.append(env.state().reshape(-1, 2))
    np.testing.assert_array_equal(np.array(states), rollout(genomes, 4, world, sensed_value="remaining"))


@pytest.mark.parametrize("make", [lambda: RoverDomain(WorldSpec(), sensed_value="left"),
                                  lambda: RoverDomain(WorldSpec()).env(sensed_value="left")])
def test_a_bad_value_is_named_with_the_choices(make):
    with pytest.raises(InputError, match=r"sensed_value: 'left' is not one of full, remaining"):
        make()


def test_the_config_checks_the_key():
    with pytest.raises(ConfigError, match="domain.sensed_value.*full.*remaining"):
        resolve_config({"domain": {"sensed_value": "remainder"}})
    assert resolve_config({})["domain"]["sensed_value"] == "full"


TINY = {**TINY_DPP, "name": "remaining"}


@pytest.mark.parametrize("learner", ["ga", "pg"])
def test_a_run_reads_domain_sensed_value(learner, tmp_path):
    lines = {}
    for value in ("full", "remaining"):
        cfg = {**TINY, "learner": {**TINY["learner"], "name": learner},
               "domain": {**TINY["domain"], "sensed_value": value}}
        result = train(cfg, out=tmp_path / f"{learner}_{value}", progress=False)
        lines[value] = (result.out / "seed_0/progress.csv").read_text().splitlines()
        assert len(lines[value]) == TINY["generations"] + 1
    assert lines["remaining"] != lines["full"]
