"""The classes of `crl.env` (imported on first use: they need PettingZoo and Gymnasium)."""

from __future__ import annotations

import os
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np
from gymnasium import Env, logger, spaces
from pettingzoo import ParallelEnv

from crl import _crl
from crl._args import _overrides
from crl._vocab import ACTIONS, AGENTS, STATES

Config = Union[str, "os.PathLike[str]", Mapping[str, Any]]

#: What `step` says when no episode is under way: before the first `reset()`, or after the
#: episode's last round.
_NO_EPISODE = "no episode under way (none started, or its last round was played): call reset()"


def _dyad(config: Config, condition, set, learners, external, rounds, trajectories):
    kw = dict(
        set=_overrides(set),
        condition=condition,
        learners=learners,
        external=external,
        rounds=rounds,
        trajectories=trajectories,
    )
    if isinstance(config, Mapping):
        return _crl.Dyad(dict(config), **kw)
    return _crl.Dyad(os.fspath(config), **kw)


class _Episodes:
    """The seeding shared by both environments: `reset(seed=s)` plays dyad 0 of experiment seed
    `s`, each `reset()` without a seed the next dyad (the first one, of the file's seed), so
    episode k after `reset(seed=s)` is dyad k of `crl run --seed s`."""

    def __init__(self, dyad):
        self._dyad = dyad
        self._seed = None
        self._next = 0

    def start(self, seed):
        if seed is not None:
            self._seed, self._next = int(seed), 0
        self._dyad.reset(seed=self._seed, dyad=self._next)
        self._next += 1


def _observation_space(dyad, observe_payoff):
    state = spaces.Discrete(len(STATES))
    if not observe_payoff:
        return state
    high, low = dyad.payoffs
    return spaces.Dict(
        {
            "state": state,
            "payoff": spaces.Box(
                low=min(0.0, high, low), high=max(0.0, high, low), shape=(1,), dtype=np.float32
            ),
        }
    )


def _observation(state, payoff, observe_payoff):
    if not observe_payoff:
        return np.int64(state)
    return {"state": np.int64(state), "payoff": np.array([payoff], dtype=np.float32)}


def _info(rec, i):
    return {
        "round": rec["round"],
        "outcome": rec["outcomes"][i],
        "action": rec["action_names"][i],
        "partner_action": rec["action_names"][1 - i],
        "high_at": rec["high_at"],
        "steps": rec["steps"],
        "replays": rec["replays"],
        "timeout": rec["timeout"],
        "timeout_kind": rec["timeout_kind"],
    }


def _render(dyad, render_mode):
    if render_mode is None:
        logger.warn("render() without a render_mode: BattleOfTheExes(render_mode='trajectories')")
        return None
    t = dyad.trajectory()
    return {
        "step": np.asarray(t["step"], dtype=np.int64),
        "position": np.stack(
            [np.asarray(t[k], dtype=np.float64).reshape(-1, 2) for k in ("x", "y")], axis=-1
        ),
        "heading": np.asarray(t["heading"], dtype=np.float64).reshape(-1, 2),
    }


def _action(space, a, who):
    if not space.contains(a):
        raise ValueError(f"{who}: action {a!r} is not one of 0 (go-high), 1 (go-low), 2 (none)")
    return int(a)


class BattleOfTheExes(ParallelEnv):
    """Both players of one dyad of a condition, one counted round per step (PettingZoo
    `ParallelEnv`).

    `config` is an experiment file or a dict of the same shape, `set` its `--set KEY=VALUE`
    overrides, `condition` one of its conditions; `rounds` overrides the condition's counted
    rounds (the episode's length). Agents `player_1` and `player_2`; an observation is the
    agent's state (`Discrete(3)` over `crl.env.STATES`) or, with `observe_payoff`, a dict adding
    its last payoff; an action is `Discrete(3)` over `crl.env.ACTIONS`; the rewards are the
    round's payoffs. All agents terminate after the last round (nothing truncates). `infos` carry
    the round, the agent's outcome, both actions, where the high spot was, the steps, replays,
    timeout and its kind. With `render_mode="trajectories"`, `render()` returns the last round's
    poses: `step` (n,), `position` (n, player, xy) and `heading` (n, player) in radians.
    """

    metadata = {
        "name": "battle_of_the_exes_v0",
        "render_modes": ["trajectories"],
        "is_parallelizable": True,
    }

    def __init__(
        self,
        config: Config = "experiments/paper.toml",
        condition: Optional[str] = "high-dynamic",
        rounds: Optional[int] = None,
        observe_payoff: bool = False,
        render_mode: Optional[str] = None,
        *,
        set: Optional[Sequence[str]] = None,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: None or 'trajectories'")
        self.render_mode = render_mode
        self.observe_payoff = observe_payoff
        keep = render_mode == "trajectories"
        self._dyad = _dyad(config, condition, set, None, (True, True), rounds, keep)
        self._episodes = _Episodes(self._dyad)
        self.possible_agents = list(AGENTS)
        self.agents = []
        self._observation_spaces = {
            a: _observation_space(self._dyad, observe_payoff) for a in AGENTS
        }
        self._action_spaces = {a: spaces.Discrete(len(ACTIONS)) for a in AGENTS}

    @property
    def dyad(self):
        """The `crl._crl.Dyad` being played (its seed, dyad index, rounds, condition)."""
        return self._dyad

    def observation_space(self, agent):
        return self._observation_spaces[agent]

    def action_space(self, agent):
        return self._action_spaces[agent]

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        self._episodes.start(seed)
        self.agents = list(AGENTS)
        s = self._dyad.states()
        obs = {a: _observation(s[i], 0.0, self.observe_payoff) for i, a in enumerate(AGENTS)}
        return obs, {a: {} for a in AGENTS}

    def step(self, actions):
        if not self.agents:
            raise RuntimeError(_NO_EPISODE)
        chosen = []
        for a in AGENTS:
            if a not in actions:
                raise KeyError(f"no action for {a}")
            chosen.append(_action(self._action_spaces[a], actions[a], a))
        rec = self._dyad.step(chosen[0], chosen[1])
        done = self._dyad.done
        s = rec["next_states"]
        obs = {
            a: _observation(s[i], rec["payoffs"][i], self.observe_payoff)
            for i, a in enumerate(AGENTS)
        }
        rewards = {a: float(rec["payoffs"][i]) for i, a in enumerate(AGENTS)}
        terminations = {a: done for a in AGENTS}
        truncations = {a: False for a in AGENTS}
        infos = {a: _info(rec, i) for i, a in enumerate(AGENTS)}
        if done:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def render(self):
        return _render(self._dyad, self.render_mode)

    def state(self):
        """Both players' states, player 1 first (indices into `crl.env.STATES`)."""
        return np.asarray(self._dyad.states(), dtype=np.int64)

    def close(self):
        pass


class SingleAgent(Env):
    """One player of a dyad against a partner whose learner plays inside Rust (Gymnasium `Env`).

    `partner` is a learner name of the registry (`actor-critic`, `random`, `always-high`, ...,
    or one registered from Python); None keeps the condition's. `player` (1 or 2) is the seat the
    agent takes. Observations, actions, rewards, infos, seeding and `render()` are those of
    `BattleOfTheExes` for that player; the episode terminates after the last round.
    """

    metadata = {"render_modes": ["trajectories"], "render_fps": 1}

    def __init__(
        self,
        config: Config = "experiments/paper.toml",
        condition: Optional[str] = "high-dynamic",
        partner: Optional[str] = "actor-critic",
        player: int = 1,
        rounds: Optional[int] = None,
        observe_payoff: bool = False,
        render_mode: Optional[str] = None,
        *,
        set: Optional[Sequence[str]] = None,
    ):
        if player not in (1, 2):
            raise ValueError(f"player {player!r}: 1 or 2")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: None or 'trajectories'")
        self.render_mode = render_mode
        self.observe_payoff = observe_payoff
        self.player = player
        self._seat = player - 1
        learners = None if partner is None else (partner, partner)
        external = (player == 1, player == 2)
        keep = render_mode == "trajectories"
        self._dyad = _dyad(config, condition, set, learners, external, rounds, keep)
        self._episodes = _Episodes(self._dyad)
        self.observation_space = _observation_space(self._dyad, observe_payoff)
        self.action_space = spaces.Discrete(len(ACTIONS))
        self._over = True

    @property
    def dyad(self):
        """The `crl._crl.Dyad` being played."""
        return self._dyad

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        self._episodes.start(seed)
        self._over = False
        return _observation(self._dyad.states()[self._seat], 0.0, self.observe_payoff), {}

    def step(self, action):
        if self._over:
            raise RuntimeError(_NO_EPISODE)
        a = _action(self.action_space, action, f"player_{self.player}")
        rec = self._dyad.step(a, None) if self._seat == 0 else self._dyad.step(None, a)
        i = self._seat
        obs = _observation(rec["next_states"][i], rec["payoffs"][i], self.observe_payoff)
        self._over = self._dyad.done
        return obs, float(rec["payoffs"][i]), self._over, False, _info(rec, i)

    def render(self):
        return _render(self._dyad, self.render_mode)


def _register():
    """`gymnasium.make("crl/SingleAgent-v0", ...)`: the single-agent environment by id."""
    from gymnasium.envs.registration import register, registry

    if "crl/SingleAgent-v0" not in registry:
        register(id="crl/SingleAgent-v0", entry_point="crl._environments:SingleAgent")


_register()
