"""crl.env: the PettingZoo environment and the Gymnasium wrapper.

The checks PettingZoo and Gymnasium publish for environments, a hand-checked round in a ballistic
condition, and the environment driven with the actions of a `crl.run` dyad giving that run's
rounds (the same code path as a run).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

# Imported, not skipped when missing: the checks of both libraries are what these tests are for.
import gymnasium
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test, seed_test
from pettingzoo.utils.conversions import parallel_to_aec

import crl
from crl import _crl
from crl.env import ACTIONS, BattleOfTheExes, SingleAgent

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "experiments" / "paper.toml"
HIGH, LOW, NONE = (ACTIONS.index(a) for a in ("go-high", "go-low", "none"))


def env(condition="high-dynamic", **kw):
    kw.setdefault("rounds", 8)
    return BattleOfTheExes(PAPER, condition=condition, **kw)


@pytest.mark.parametrize("condition", ["high-dynamic", "low-ballistic"])
@pytest.mark.parametrize("observe_payoff", [False, True])
def test_it_passes_pettingzoos_parallel_api_test(condition, observe_payoff):
    with warnings.catch_warnings():
        # Any warning of the API test is a failure.
        warnings.simplefilter("error")
        parallel_api_test(env(condition, observe_payoff=observe_payoff), num_cycles=100)


def test_it_passes_pettingzoos_seed_tests():
    parallel_seed_test(lambda: env(), num_cycles=100)
    seed_test(lambda: parallel_to_aec(env()), num_cycles=100)


def test_the_single_agent_wrapper_passes_gymnasiums_env_checker():
    check_env(SingleAgent(PAPER, rounds=6), skip_render_check=True)
    check_env(
        SingleAgent(
            PAPER,
            condition="high-ballistic",
            partner="random",
            player=2,
            rounds=6,
            observe_payoff=True,
        ),
        skip_render_check=True,
    )
    made = gymnasium.make("crl/SingleAgent-v0", config=PAPER, rounds=6, render_mode="trajectories")
    check_env(made.unwrapped)


def test_both_going_high_in_a_ballistic_condition_tie_and_one_high_one_low_pays_both():
    e = env("high-ballistic")
    obs, infos = e.reset(seed=5)
    assert obs == {"player_1": 2, "player_2": 2}  # tie, as a learner starts
    obs, rew, term, trunc, infos = e.step({"player_1": HIGH, "player_2": HIGH})
    # Both aim at the high spot from mirrored starts and arrive together: a tie pays nothing.
    assert rew == {"player_1": 0.0, "player_2": 0.0}
    assert obs == {"player_1": 2, "player_2": 2}
    assert infos["player_1"]["outcome"] == "tie" and not infos["player_1"]["timeout"]
    obs, rew, term, trunc, infos = e.step({"player_1": LOW, "player_2": HIGH})
    # Each goes to its own spot: the high payoff (4) to the one who went high, the low (1) to
    # the other; their states are the outcomes.
    assert rew == {"player_1": 1.0, "player_2": 4.0}
    assert obs == {"player_1": 1, "player_2": 0}
    p2 = infos["player_2"]
    assert (p2["outcome"], p2["action"], p2["partner_action"]) == ("high", "go-high", "go-low")
    assert not any(term.values()) and not any(trunc.values())


def test_an_episode_is_the_dyads_rounds_then_every_agent_terminates():
    e = env("low-ballistic", rounds=3)
    e.reset(seed=1)
    for k in range(3):
        assert e.agents == ["player_1", "player_2"]
        _, rew, term, trunc, infos = e.step({"player_1": LOW, "player_2": HIGH})
        assert rew == {"player_1": 1.0, "player_2": 2.0}  # the low condition pays 2 and 1
        assert infos["player_1"]["round"] == k + 1
        assert all(v == (k == 2) for v in term.values()) and not any(trunc.values())
    assert e.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        e.step({"player_1": LOW, "player_2": HIGH})


def run_dyad(condition, dyad, seed):
    r = crl.run(PAPER, dyads=dyad + 1, seed=seed)
    rows = r.rounds[(r.rounds.condition == condition) & (r.rounds.dyad == dyad)]
    assert len(rows) > 0
    return rows


@pytest.mark.parametrize("condition", ["high-dynamic", "low-ballistic"])
def test_driven_with_a_runs_actions_it_plays_that_runs_rounds(condition):
    rows = run_dyad(condition, dyad=1, seed=7)
    e = BattleOfTheExes(PAPER, condition=condition)
    e.reset(seed=7)
    e.reset()  # the second episode after reset(seed=7) is dyad 1 of seed 7
    assert e.dyad.dyad == 1 and e.dyad.seed == 7
    for row in rows.itertuples():
        obs, rew, term, _, infos = e.step(
            {"player_1": ACTIONS.index(row.action_1), "player_2": ACTIONS.index(row.action_2)}
        )
        assert (rew["player_1"], rew["player_2"]) == (row.payoff_1, row.payoff_2)
        info = infos["player_1"]
        assert (info["round"], info["high_at"], info["steps"], info["replays"]) == (
            row.round,
            row.high_at,
            row.steps,
            row.replays,
        )
    assert e.agents == [] and len(rows) == e.dyad.rounds


def test_with_both_learners_choosing_a_dyad_is_the_runs_dyad():
    rows = run_dyad("high-dynamic", dyad=0, seed=3)
    d = _crl.Dyad(str(PAPER), condition="high-dynamic", external=(False, False))
    d.reset(seed=3)
    for row in rows.itertuples():
        rec = d.step()
        assert rec["action_names"] == [row.action_1, row.action_2]
        assert rec["payoffs"] == [row.payoff_1, row.payoff_2]
        assert rec["steps"] == row.steps
    assert d.done


def test_the_single_agent_plays_against_a_partner_inside_rust():
    e = SingleAgent(PAPER, condition="high-ballistic", partner="always-high", rounds=4)
    e.reset(seed=2)
    assert e.dyad.learners == ("none", "always-high")
    # Against a partner that always goes high: going low pays the low payoff, going high ties.
    _, r, term, trunc, info = e.step(LOW)
    assert (r, info["partner_action"], info["outcome"]) == (1.0, "go-high", "low")
    _, r, _, _, info = e.step(HIGH)
    assert (r, info["outcome"]) == (0.0, "tie")
    e2 = SingleAgent(PAPER, condition="high-ballistic", partner="always-high", player=2, rounds=4)
    e2.reset(seed=2)
    _, r, _, _, info = e2.step(LOW)
    assert (r, info["partner_action"]) == (1.0, "go-high")


def test_render_returns_the_rounds_trajectories():
    e = env("high-ballistic", render_mode="trajectories")
    e.reset(seed=4)
    _, _, _, _, infos = e.step({"player_1": HIGH, "player_2": LOW})
    t = e.render()
    n = infos["player_1"]["steps"] + 1
    assert t["step"].tolist() == list(range(n))
    assert t["position"].shape == (n, 2, 2) and t["heading"].shape == (n, 2)
    # Step 0 is the launch pose, at the experiment's starts.
    np.testing.assert_array_equal(t["position"][0], [[-4.0, 2.7], [4.0, 2.7]])
    # Each ended within reach (0.675) of a spot: (0, 5.2) or (0, 0.2).
    spots = np.array([[0.0, 5.2], [0.0, 0.2]])
    ends = t["position"][-1]
    assert min(np.linalg.norm(ends[:, None, :] - spots[None], axis=-1).min(axis=1)) <= 0.675
    with pytest.warns(UserWarning, match="render_mode"):
        assert env().render() is None  # no render_mode


def test_a_dict_of_the_files_shape_is_the_same_experiment():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11
    doc = tomllib.loads(PAPER.read_text())
    a, b = env("high-dynamic"), BattleOfTheExes(doc, condition="high-dynamic", rounds=8)
    a.reset(seed=9)
    b.reset(seed=9)
    for _ in range(8):
        acts = {"player_1": NONE, "player_2": HIGH}
        assert a.step(acts)[1:] == b.step(acts)[1:]


def test_bad_input_raises_with_the_clis_message():
    with pytest.raises(crl.CrlError, match="no condition `nope`.*high-ballistic"):
        BattleOfTheExes(PAPER, condition="nope")
    with pytest.raises(crl.CrlError, match="body.dt"):
        BattleOfTheExes(PAPER, set=["body.dt=-1"])
    with pytest.raises(crl.CrlError, match="wobbly"):
        SingleAgent(PAPER, partner="wobbly")
    e = env()
    e.reset(seed=0)
    with pytest.raises(ValueError, match="action 3"):
        e.step({"player_1": 3, "player_2": 0})
    with pytest.raises(KeyError, match="player_2"):
        e.step({"player_1": 0})
    with pytest.raises(ValueError, match="render_mode"):
        env(render_mode="human")


def test_with_observe_payoff_an_observation_carries_the_last_payoff():
    e = env("low-ballistic", observe_payoff=True)
    obs, _ = e.reset(seed=2)
    assert obs["player_1"]["state"] == 2 and obs["player_1"]["payoff"].tolist() == [0.0]
    obs, rew, _, _, _ = e.step({"player_1": HIGH, "player_2": LOW})
    for a in e.agents:
        assert obs[a]["payoff"].tolist() == [rew[a]]
        assert e.observation_space(a).contains(obs[a])
    assert (obs["player_1"]["state"], obs["player_2"]["state"]) == (0, 1)


def test_timeouts_are_replayed_as_the_experiment_configures():
    # 0.8 s of play (400 steps of 2 ms), at most 2 replays: with these actions some rounds end
    # at once, some after a replay, some time out after both replays.
    replay = ['rounds.timeout_policy="replay"', "rounds.timeout_s=0.8", "rounds.max_replays=2"]
    e = env("high-dynamic", rounds=12, set=replay)
    e.reset(seed=1)
    infos = []
    while e.agents:
        k = len(infos)
        infos.append(e.step({"player_1": k % 3, "player_2": k // 3 % 3})[4]["player_1"])
    seen = {(i["replays"], i["timeout"]) for i in infos}
    assert {(0, False), (1, False), (2, True)} <= seen, seen
    # A round counts as timed out only once its replays are used up, at the timeout's step.
    assert all(i["replays"] == 2 and i["steps"] == 400 for i in infos if i["timeout"])
    assert all(0 <= i["replays"] <= 2 and i["steps"] <= 400 for i in infos)


def test_a_dict_config_loads_as_crl_run_loads_it():
    """crl.env and crl.run read a dict through one converter (api::Source): the same dict
    loads, and a bad value gives crl.run's very message."""
    import tomllib

    doc = tomllib.loads(PAPER.read_text())
    # A dict's relative paths resolve against the working directory, a file's against its folder.
    doc["humans"]["table"] = str(PAPER.parent / doc["humans"]["table"])
    crl.check(doc)
    env = crl.env.BattleOfTheExes(doc, condition="high-ballistic", rounds=2)
    env.reset(seed=1)
    env.step({"player_1": 0, "player_2": 1})
    doc["body"] = {**doc.get("body", {}), "dt": -1.0}
    with pytest.raises(crl.ConfigError) as run_err:
        crl.check(doc)
    with pytest.raises(crl.ConfigError) as env_err:
        crl.env.BattleOfTheExes(doc, condition="high-ballistic")
    assert str(env_err.value) == str(run_err.value)
