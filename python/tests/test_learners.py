"""Learners written in Python inside the embodied loop (`crl.register_learner`, `crl.Rng`,
`crl.check_learner`): they draw from the loop's own streams, so a Python mirror of a built-in
learner gives the built-in learner's records; their exceptions and bad return values stop the
run and surface in Python."""

from __future__ import annotations

import traceback
from pathlib import Path

import pytest

import crl

#: A small experiment: the dynamic model (the reactive layer steers) and the ballistic one (a
#: `none` launch draws its spot from the game stream), player 2 named by `{learner}`.
EXPERIMENT = """
[experiment]
name = "python-learners"
seed = 11

[[condition]]
name = "dynamic"
model = "crl"
payoff = {{ high = 4, low = 1 }}
rounds = 25
dyads = 6
learners = ["actor-critic", "{learner}"]

[[condition]]
name = "ballistic"
model = "td-learning"
payoff = {{ high = 2, low = 1 }}
rounds = 25
dyads = 6
learners = ["{learner}", "{learner}"]
"""

FILES = ["rounds.csv", "dyads.csv", "policies.csv", "summary.json", "report.md"]


def experiment(tmp_path: Path, learner: str, extra: str = "") -> Path:
    p = tmp_path / f"{learner}.toml"
    p.write_text(extra + EXPERIMENT.format(learner=learner))
    return p


def outputs(out: Path) -> dict:
    return {f: (out / f).read_bytes() for f in FILES}


@pytest.fixture(autouse=True)
def _no_python_learners_left():
    yield
    for name in crl.registered_learners():
        crl.unregister_learner(name)


UNIFORM = [1 / 3, 1 / 3, 1 / 3]


class RandomByChoice:
    """The built-in `random` learner: a uniform policy, drawn with `rng.choice`."""

    def choose(self, state, rng):
        return rng.choice(UNIFORM)

    def learn(self, transition):
        pass

    def policy(self, state):
        return UNIFORM


class RandomByHand(RandomByChoice):
    """The built-in `random` learner with `crl_adaptive::sample` written out over
    `rng.random()`: one uniform draw, the first action whose cumulated mass exceeds it."""

    def choose(self, state, rng):
        u, acc = rng.random(), 0.0
        for action, p in zip(crl.Action, UNIFORM):
            acc += p
            if u < acc:
                return action
        return crl.Action.NONE


@pytest.mark.parametrize("mirror", [RandomByChoice, RandomByHand])
def test_a_python_mirror_of_the_random_learner_writes_the_random_learners_records(
    tmp_path, mirror
):
    crl.register_learner("py-random", lambda params, player: mirror())
    builtin = crl.run(experiment(tmp_path, "random"), out=tmp_path / "builtin")
    python = crl.run(experiment(tmp_path, "py-random"), out=tmp_path / "python")
    a, b = outputs(builtin.path), outputs(python.path)
    # rounds.csv names no learner: the same bytes.
    assert a["rounds.csv"] == b["rounds.csv"]
    # The other files differ only in the learner's name.
    for f in FILES:
        assert a[f] == b[f].replace(b"py-random", b"random"), f
    assert (python.dyads.learner_2 == "py-random").all()
    assert len(python.rounds) == 2 * 6 * 25


class ActorCritic:
    """The paper's actor-critic (crl_adaptive::ActorCritic) in Python, with its default constants
    (gamma 0.40, eta 0.15, delta 0.45) and the same floating-point operations in the same order:
    V(s), C(a, s) from 0; e = r + gamma V(s_t) - V(s_t-1); V += eta e; C = max(C + delta e, 0);
    P(a | s) = (C(a, s) + 1) / (sum_a C(a, s) + 3)."""

    gamma, eta, delta = 0.40, 0.15, 0.45

    def __init__(self, params, player):
        self.v = {s: 0.0 for s in crl.State}
        self.c = {s: [0.0, 0.0, 0.0] for s in crl.State}

    def choose(self, state, rng):
        return rng.choice(self.policy(state))

    def learn(self, t):
        e = t.payoff + self.gamma * self.v[t.next] - self.v[t.prev]
        self.v[t.prev] += self.eta * e
        i = list(crl.Action).index(t.action)
        self.c[t.prev][i] = max(self.c[t.prev][i] + self.delta * e, 0.0)

    def policy(self, state):
        c = self.c[state]
        denom = c[0] + c[1] + c[2] + 3.0
        return [(c[0] + 1.0) / denom, (c[1] + 1.0) / denom, (c[2] + 1.0) / denom]

    def values(self):
        return [self.v[s] for s in crl.State]


def test_a_python_mirror_of_the_actor_critic_writes_the_actor_critics_records(tmp_path):
    # Learning from the transitions handed in, and `values()`, reach policies.csv bit for bit.
    crl.register_learner("py-actor-critic", ActorCritic)
    builtin = outputs(crl.run(experiment(tmp_path, "actor-critic"), out=tmp_path / "rs").path)
    python = outputs(crl.run(experiment(tmp_path, "py-actor-critic"), out=tmp_path / "py").path)
    assert builtin["rounds.csv"] == python["rounds.csv"]
    for f in FILES:
        assert builtin[f] == python[f].replace(b"py-actor-critic", b"actor-critic"), f
    assert crl.check_learner(ActorCritic) is None


def test_runs_with_a_python_learner_are_deterministic_and_single_threaded(tmp_path):
    class NumpyLearner:
        """Draws from `rng.numpy`, the Generator that stays with the learner for its dyad."""

        def __init__(self):
            self.generators = set()

        def choose(self, state, rng):
            self.generators.add(id(rng.numpy))
            assert len(self.generators) == 1, "rng.numpy is one Generator per learner"
            return list(crl.Action)[rng.numpy.integers(3)]

        def learn(self, transition):
            pass

        def policy(self, state):
            return UNIFORM

    crl.register_learner("py-numpy", lambda params, player: NumpyLearner())
    config = experiment(tmp_path, "py-numpy")
    first = outputs(crl.run(config, out=tmp_path / "one", threads=1).path)
    again = outputs(crl.run(config, out=tmp_path / "again", threads=1).path)
    with pytest.warns(UserWarning, match=r"threads=2: .*\(py-numpy\) runs on one thread"):
        two = outputs(crl.run(config, out=tmp_path / "two", threads=2).path)
    assert first == again == two
    # And the Generator is seeded from the learner's stream: another seed, other choices.
    other = crl.run(config, seed=12)
    assert not other.rounds.action_2.equals(crl.run(config).rounds.action_2)


def test_the_rng_gives_uniform_integers_and_is_only_valid_during_its_call(tmp_path):
    seen = []

    class Keeper(RandomByChoice):
        def choose(self, state, rng):
            seen.append(rng.integers(3))
            self.rng = rng
            return list(crl.Action)[seen[-1]]

        def learn(self, transition):
            self.rng.random()

    crl.register_learner("keeper", lambda params, player: Keeper())
    with pytest.raises(RuntimeError, match="valid only during the call it was handed to"):
        crl.run(experiment(tmp_path, "keeper"))
    assert seen and set(seen) <= {0, 1, 2}

    class Zero(RandomByChoice):
        def choose(self, state, rng):
            return rng.integers(0)

    crl.register_learner("zero", lambda params, player: Zero())
    with pytest.raises(ValueError, match=r"integers\(n\): n must be at least 1"):
        crl.run(experiment(tmp_path, "zero"))

    class NotADistribution(RandomByChoice):
        def choose(self, state, rng):
            return rng.choice([0.5, 0.6, 0.0])

    crl.register_learner("nad", lambda params, player: NotADistribution())
    with pytest.raises(ValueError, match="not three probabilities summing to 1"):
        crl.run(experiment(tmp_path, "nad"))


def test_a_learner_with_context_sees_the_round_and_its_partners_last_move(tmp_path):
    seen = {"choose": [], "learn": []}

    class Watcher(RandomByChoice):
        def __init__(self, player):
            self.player = player

        def choose_in(self, state, context, rng):
            if self.player == 1:
                seen["choose"].append(context)
            return self.choose(state, rng)

        def learn_in(self, transition, context):
            if self.player == 1:
                seen["learn"].append((transition, context))

    crl.register_learner("watcher", lambda params, player: Watcher(player))
    config = tmp_path / "watch.toml"
    config.write_text(
        '[experiment]\nname = "w"\nseed = 5\n[[condition]]\nname = "c"\nmodel = "crl"\n'
        'payoff = { high = 4, low = 1 }\nrounds = 12\ndyads = 1\n'
        'learners = ["actor-critic", "watcher"]\n'
    )
    rounds = crl.run(config).rounds
    assert [c.round for c in seen["choose"]] == list(range(1, 13))
    assert seen["choose"][0].partner is None
    for row, c in zip(rounds.itertuples(), seen["choose"][1:]):
        # Before round r + 1, the partner's move in round r.
        assert (c.partner.action, c.partner.payoff) == (row.action_1, row.payoff_1)
    for row, (t, c) in zip(rounds.itertuples(), seen["learn"]):
        assert c.round == row.round
        assert (c.partner.action, c.partner.payoff) == (row.action_1, row.payoff_1)
        assert (t.prev, t.action, t.payoff) == (row.state_2, row.action_2, row.payoff_2)
        assert isinstance(t.prev, crl.State) and isinstance(t.action, crl.Action)
    assert len(seen["learn"]) == 12


def test_the_factory_gets_its_parameters_and_the_player(tmp_path):
    calls = []

    def factory(params, player):
        calls.append((dict(params), player))
        return RandomByChoice()

    crl.register_learner("with-rate", factory, params=["rate"])
    table = '[adaptive.params.with-rate]\nrate = 0.25\n'
    crl.run(experiment(tmp_path, "with-rate", table))
    assert ({"rate": 0.25}, 0) in calls and ({"rate": 0.25}, 1) in calls
    bad = '[adaptive.params.with-rate]\nspeed = 2\n'
    unknown = r"`adaptive.params.with-rate.speed`: unknown key; allowed here: rate"
    with pytest.raises(crl.CrlError, match=unknown):
        crl.run(experiment(tmp_path, "with-rate", bad))


class Raises(RandomByChoice):
    def __init__(self, where):
        self.where = where

    def choose(self, state, rng):
        if self.where == "choose":
            raise ZeroDivisionError("no choice")
        return super().choose(state, rng)

    def learn(self, transition):
        if self.where == "learn":
            raise KeyError("nothing learnt")

    def policy(self, state):
        if self.where == "policy":
            raise ArithmeticError("no policy")
        return UNIFORM


@pytest.mark.parametrize(
    "where, error", [("choose", ZeroDivisionError), ("learn", KeyError), ("policy", ArithmeticError)]
)
def test_an_exception_in_a_learner_stops_the_run_and_is_raised_as_itself(tmp_path, where, error):
    crl.register_learner("raises", lambda params, player: Raises(where))
    out = tmp_path / "out"
    with pytest.raises(error) as info:
        crl.run(experiment(tmp_path, "raises"), out=out)
    # The learner's own frame is in the traceback, and the note names the learner and method.
    frames = [f.name for f in traceback.extract_tb(info.value.__traceback__)]
    assert where in frames, frames
    notes = getattr(info.value, "__notes__", [])
    assert any(f"Python learner `raises` in {where}" in n for n in notes), notes
    # The run stopped: its results directory is not complete.
    assert not (out / "manifest.json").exists()


def test_an_exception_in_a_factory_is_raised_as_itself(tmp_path):
    def factory(params, player):
        raise LookupError("no learner today")

    crl.register_learner("no-learner", factory)
    with pytest.raises(LookupError, match="no learner today"):
        crl.run(experiment(tmp_path, "no-learner"))


@pytest.mark.parametrize(
    "method, value, message",
    [
        ("choose", 5, r"learner `bad`: choose returned 5 \(int\); expected a crl.Action or one of"),
        ("choose", "go-left", r"learner `bad`: choose returned 'go-left' \(str\)"),
        ("policy", "abc", r"learner `bad`: policy returned 'abc' \(str\); expected three numbers"),
        ("policy", [0.5, 0.5], r"learner `bad`: policy returned \[0.5, 0.5\] \(list\)"),
        ("values", None, r"learner `bad`: values returned None \(NoneType\)"),
    ],
)
def test_a_return_value_of_the_wrong_type_names_the_learner_and_the_method(
    tmp_path, method, value, message
):
    class Bad(RandomByChoice):
        pass

    setattr(Bad, method, lambda self, *args: value)
    crl.register_learner("bad", lambda params, player: Bad())
    with pytest.raises(TypeError, match=message):
        crl.run(experiment(tmp_path, "bad"))


def test_codes_name_actions_as_the_enum_does(tmp_path):
    class ByCode(RandomByChoice):
        def choose(self, state, rng):
            return rng.choice(UNIFORM).value

    crl.register_learner("py-random", lambda params, player: ByCode())
    a = crl.run(experiment(tmp_path, "random"))
    b = crl.run(experiment(tmp_path, "py-random"))
    assert a.rounds.equals(b.rounds)
    assert [s.value for s in crl.State] == ["high", "low", "tie"]
    assert [a.value for a in crl.Action] == ["go-high", "go-low", "none"]


def test_built_in_names_cannot_be_shadowed_and_names_must_be_plain(tmp_path):
    for name in ["random", "actor-critic", "q-softmax"]:
        with pytest.raises(ValueError, match=f"`{name}` is a built-in learner"):
            crl.register_learner(name, lambda params, player: RandomByChoice())
    with pytest.raises(ValueError, match="use letters, digits"):
        crl.register_learner("my learner", lambda params, player: RandomByChoice())
    with pytest.raises(TypeError, match="the factory must be callable"):
        crl.register_learner("mine", RandomByChoice())
    assert crl.registered_learners() == []
    # A registered name is a learner of the run; unregistered, it is unknown again.
    crl.register_learner("mine", lambda params, player: RandomByChoice())
    assert crl.registered_learners() == ["mine"]
    crl.run(experiment(tmp_path, "mine"))
    assert crl.unregister_learner("mine") and not crl.unregister_learner("mine")
    with pytest.raises(crl.CrlError, match="unknown learner `mine`"):
        crl.run(experiment(tmp_path, "mine"))


class WinStayLoseShift:
    def __init__(self, params=None, player=0):
        self.last = None

    def choose(self, state, rng):
        self.last = rng.choice(self.policy(state))
        return self.last

    def learn(self, transition):
        pass

    def policy(self, state):
        if self.last is None:
            return UNIFORM
        i = list(crl.Action).index(self.last)
        stay = state != crl.State.TIE
        return [float(j == i) if stay else (0.0 if j == i else 0.5) for j in range(3)]


def test_check_learner_passes_learners_that_keep_the_contract():
    assert crl.check_learner(lambda params, player: RandomByChoice()) is None
    assert crl.check_learner(WinStayLoseShift) is None


def test_check_learner_lists_every_failure():
    class NotADistribution(RandomByChoice):
        def policy(self, state):
            return [0.5, 0.6, 0.0]

    with pytest.raises(crl.LearnerCheckError) as info:
        crl.check_learner(lambda params, player: NotADistribution())
    f = info.value.failures
    assert len(f) == 6
    assert f[0] == "payoff 1, round 0: P(.|high) = [0.5, 0.6, 0.0] is not a distribution"
    assert isinstance(info.value, crl.CrlError)

    class GlobalRandom(RandomByChoice):
        def choose(self, state, rng):
            import random

            return random.choice(list(crl.Action))

    with pytest.raises(crl.LearnerCheckError) as info:
        crl.check_learner(lambda params, player: GlobalRandom())
    assert info.value.failures[0] == "payoff 1: the same seed gave different trajectories"

    class BigPayoffs(RandomByChoice):
        def learn(self, transition):
            if transition.payoff >= 16:
                raise OverflowError("too much")

    with pytest.raises(crl.LearnerCheckError) as info:
        crl.check_learner(lambda params, player: BigPayoffs())
    assert info.value.failures == [
        "payoff 16: learn raised OverflowError: too much",
        "payoff 32: learn raised OverflowError: too much",
    ]

    class NoPolicy:
        def choose(self, state, rng):
            return "none"

        def learn(self, transition):
            pass

    with pytest.raises(crl.LearnerCheckError, match="which has no method `policy`"):
        crl.check_learner(lambda params, player: NoPolicy())

    class BadChoice(RandomByChoice):
        def choose(self, state, rng):
            return 1

    with pytest.raises(crl.LearnerCheckError) as info:
        crl.check_learner(lambda params, player: BadChoice())
    assert info.value.failures[0].startswith("payoff 1: choose raised TypeError: learner `<lambda>`")


def test_check_learner_hands_the_factory_its_parameters():
    got = []

    def factory(params, player):
        got.append((params, player))
        return RandomByChoice()

    crl.check_learner(factory, params={"rate": 2})
    assert got and all(g == ({"rate": 2}, 0) for g in got)
