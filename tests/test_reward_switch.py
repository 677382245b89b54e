"""``reward.then``: a second shaping from the generation whose earlier generations played
``reward.then.after_episodes`` training episodes (docs/guide/configs.md, "A switch of shaping")."""

from __future__ import annotations

import pytest

from cceea import train
from cceea.analysis.labels import reward_label
from cceea.loop.coevolution import Coevolution
from cceea.loop.workers import Evaluator
from cceea.run import main
from cceea.running.config import inactive_keys, resolve_config
from tests.configs import TINY_DPP
from tests.test_ccea import SMALL

SWITCH_GENERATION = 3
GENERATIONS = 6


def _rows(run: Coevolution, generations: int) -> list[dict]:
    with Evaluator("serial") as e:
        rows = [run.step(e) for _ in range(generations)]
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]


def _config(learner: str, *overrides: str) -> dict:
    base = SMALL if learner == "ga" else {**TINY_DPP, "generations": GENERATIONS}
    return resolve_config(base, [f"learner.name={learner}", *overrides])


@pytest.mark.parametrize("learner", ["ga", "pg"])
def test_a_switched_run_is_dpp_before_and_d_from_the_same_state_after(learner):
    dpp = _config(learner)
    episodes = Coevolution(dpp, 0).episodes_through(SWITCH_GENERATION - 1)  # played before the switch
    switched = _config(learner, f"reward.then.after_episodes={episodes}")
    plain = Coevolution(dpp, 0)
    before = _rows(plain, SWITCH_GENERATION)
    # D from the D++ run's state at the switch: the same learner state, generation and history
    after = _rows(Coevolution.from_state(_config(learner, "reward.shaping=difference"), plain.state_dict()),
                  GENERATIONS - SWITCH_GENERATION)
    run = Coevolution(switched, 0)
    got = _rows(run, GENERATIONS)
    assert got[:SWITCH_GENERATION] == before
    assert got[SWITCH_GENERATION:] == after
    assert all(r["stepping_stone_rate"] is not None for r in got[:SWITCH_GENERATION])
    assert all(r["stepping_stone_rate"] is None for r in got[SWITCH_GENERATION:])
    assert [run.options_at(g).shaper.name for g in range(GENERATIONS)] == \
        ["dpp"] * SWITCH_GENERATION + ["difference"] * (GENERATIONS - SWITCH_GENERATION)
    # one episode fewer, and the switch comes a generation later
    late = Coevolution(_config(learner, f"reward.then.after_episodes={episodes + 1}"), 0)
    assert [late.options_at(g).shaper.name for g in range(GENERATIONS)].index("difference") == SWITCH_GENERATION + 1


def test_the_posterior_stands_after_a_switch_to_d_one_row_per_generation():
    dpp = _config("ga")
    episodes = Coevolution(dpp, 0).episodes_through(SWITCH_GENERATION - 1)
    run = Coevolution(_config("ga", f"reward.then.after_episodes={episodes}"), 0)
    _rows(run, GENERATIONS)
    assert len(run.posteriors) == GENERATIONS
    for later in run.posteriors[SWITCH_GENERATION:]:
        assert (later == run.posteriors[SWITCH_GENERATION - 1]).all()
    assert not (run.posteriors[1] == run.posteriors[0]).all()  # it learned before the switch


def test_a_switch_from_d_to_dpp_starts_the_selector_at_the_switch():
    d = _config("ga", "reward.shaping=difference")
    episodes = Coevolution(d, 0).episodes_through(SWITCH_GENERATION - 1)
    run = Coevolution(_config("ga", "reward.shaping=difference", "reward.then.shaping=dpp",
                              f"reward.then.after_episodes={episodes}"), 0)
    assert run.selector is not None
    rows = _rows(run, GENERATIONS)
    assert [r["stepping_stone_rate"] is None for r in rows] == \
        [True] * SWITCH_GENERATION + [False] * (GENERATIONS - SWITCH_GENERATION)
    assert (run.posteriors[SWITCH_GENERATION - 1] == run.posteriors[0]).all()
    assert not (run.posteriors[-1] == run.posteriors[0]).all()


def test_a_switched_run_resumes_bit_identically(tmp_path):
    overrides = ["reward.then.after_episodes=30"]  # the GA's 12 teams a generation: the switch at generation 3
    whole = train(SMALL, overrides=overrides, out=tmp_path / "whole", progress=False)
    # stopped at generation 5 (0-4, past the switch; generation 4 is scored either way, eval_every 2)
    part = train(SMALL, overrides=[*overrides, "generations=5"], out=tmp_path / "part", progress=False)
    resumed = train(resume=part.out, overrides=["generations=6"], progress=False)
    strip = [line.rsplit(",", 1)[0] for line in (whole.out / "seed_0" / "progress.csv").read_text().splitlines()]
    again = [line.rsplit(",", 1)[0] for line in (resumed.out / "seed_0" / "progress.csv").read_text().splitlines()]
    assert strip == again and len(strip) == 7


def test_labels_and_unused_keys_name_the_switch():
    cfg = resolve_config("runs/recommended.yaml", ["reward.then.after_episodes=20000"])
    assert reward_label(cfg) == "D++ uniform, best of 4, then D after 20000 episodes"
    assert inactive_keys(cfg, changed_only=True) == []
    assert inactive_keys(resolve_config(None, ["reward.then.shaping=global"]), changed_only=True) == [
        "reward.then.shaping (reward.then.after_episodes is null: no switch)"]
    # a switch to D++ keeps the D++ options in force; without one they are unused under D
    d_then_dpp = resolve_config(None, ["reward.shaping=difference", "reward.samples=4", "reward.then.shaping=dpp",
                                       "reward.then.after_episodes=100"])
    assert inactive_keys(d_then_dpp, changed_only=True) == []
    assert inactive_keys(resolve_config(None, ["reward.shaping=difference", "reward.samples=4"]),
                         changed_only=True) == ["reward.samples (reward.shaping difference uses no selector)"]


@pytest.mark.parametrize("overrides, said", [
    (["reward.then.after_episodes=0"], "reward.then.after_episodes: expected null (no switch) or a positive number"),
    (["reward.then.after_episodes=-5"], "reward.then.after_episodes: expected null"),
    (["reward.then.after_episodes=many"], "reward.then.after_episodes: expected null"),
    (["reward.then.after_episodes=10", "reward.then.shaping=dp"], "reward.then.shaping: expected one of global, "
                                                                   "difference, dpp, got 'dp' (did you mean 'dpp'?)"),
    (["reward.then.after_episodes=10", "reward.then.shaping=dpp"], "reward.then.shaping: dpp is reward.shaping "
                                                                    "already"),
    (["reward.then.after=10"], "unknown key 'reward.then.after'"),
])
def test_bad_switch_keys_are_one_line_and_status_2(overrides, said, capsys):
    args = ["runs/quick.yaml", "--quiet"] + [a for o in overrides for a in ("--set", o)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and said in err, err
