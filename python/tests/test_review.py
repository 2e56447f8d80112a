"""What a new user met first (a review of the package from its docs alone): `set=` given one
string, a negative count, a folder that holds no results, an environment stepped before its first
`reset()` and `crl.env` without PettingZoo or Gymnasium installed."""

from __future__ import annotations

import json
import sys

import pytest

import crl

PAPER = "experiments/paper.toml"


def test_set_given_one_string_is_one_override():
    # Iterated as a list, "body.dt=0.001" was 13 overrides of one character ("--set b: ...").
    assert crl.resolved(PAPER, set="body.dt=0.001")["body"]["dt"] == 0.001
    assert crl.resolved(PAPER, set=["body.dt=0.001"]) == crl.resolved(PAPER, set="body.dt=0.001")
    crl.check(PAPER, set="body.dt=0.001")
    with pytest.raises(crl.ConfigError) as e:
        crl.check(PAPER, set="body.dt=-0.5")
    assert str(e.value) == "experiments/paper.toml: `body.dt` = -0.5: a finite number > 0"


@pytest.mark.parametrize(
    "kw, message",
    [
        (dict(dyads=-1), "dyads=-1: an integer in 1..=4294967295"),
        (dict(dyads=2**32), "dyads=4294967296: an integer in 1..=4294967295"),
        (dict(seed=-1), "seed=-1: an integer in 0..=18446744073709551615"),
        (dict(threads=-2), "threads=-2: an integer in 0..=18446744073709551615"),
    ],
)
def test_a_negative_or_too_large_count_is_a_config_error_naming_it(tmp_path, kw, message):
    with pytest.raises(crl.ConfigError) as e:
        crl.run(PAPER, out=tmp_path / "r", **kw)
    assert str(e.value) == message
    assert not (tmp_path / "r").exists()  # refused before the run touched anything


def test_reading_a_folder_without_results_says_so(tmp_path):
    with pytest.raises(crl.ResultsError) as e:
        crl.Result.read(tmp_path)
    assert str(e.value) == (
        f"{tmp_path}: no manifest.json: the directory is incomplete (interrupted, or not a "
        "results directory)"
    )


def test_everything_the_docs_use_is_in_all():
    names = {}
    exec("from crl import *", names)
    for name in ("run", "check", "resolved", "Result", "State", "Action", "Transition",
                 "register_learner", "check_learner", "LearnerCheckError", "env", "studies"):
        assert name in names, name
    assert set(crl.__all__) <= set(dir(crl))


def test_stepping_before_the_first_reset_asks_for_one():
    pytest.importorskip("gymnasium")
    pytest.importorskip("pettingzoo")
    from crl.env import BattleOfTheExes, SingleAgent

    with pytest.raises(RuntimeError, match=r"none started.*call reset\(\)"):
        SingleAgent(PAPER, condition="high-ballistic").step(0)
    with pytest.raises(RuntimeError, match=r"none started.*call reset\(\)"):
        BattleOfTheExes(PAPER, condition="high-ballistic").step({"player_1": 0, "player_2": 0})


@pytest.mark.parametrize("missing", ["gymnasium", "pettingzoo"])
def test_an_environment_without_its_packages_says_what_to_install(monkeypatch, missing):
    pytest.importorskip("gymnasium")  # with both installed, each one is taken away in turn
    pytest.importorskip("pettingzoo")
    monkeypatch.setitem(sys.modules, missing, None)  # `import missing` fails
    monkeypatch.delitem(sys.modules, "crl._environments", raising=False)
    monkeypatch.delattr(crl, "_environments", raising=False)
    with pytest.raises(ModuleNotFoundError) as e:
        crl.env.SingleAgent
    assert e.value.name == missing
    assert str(e.value) == (
        f"crl.env.SingleAgent needs PettingZoo and Gymnasium, and {missing!r} is not installed: "
        "pip install pettingzoo gymnasium (or, from the clone, pip install './python[env]')"
    )
    # The module's constants need neither.
    assert crl.env.ACTIONS == ("go-high", "go-low", "none")


def test_an_environments_unknown_partner_is_a_learner_error_as_in_a_run():
    pytest.importorskip("gymnasium")
    pytest.importorskip("pettingzoo")
    from crl.env import BattleOfTheExes, SingleAgent

    with pytest.raises(crl.LearnerError) as e:
        SingleAgent(PAPER, partner="wobbly")
    assert not isinstance(e.value, crl.ConfigError)
    assert str(e.value).startswith("unknown learner `wobbly`; registered: actor-critic, ")
    with pytest.raises(crl.LearnerError, match="unknown learner `wobbly`"):
        BattleOfTheExes(PAPER, set=['adaptive.learners=["wobbly", "random"]'])
    # A bad part of the model stays a ConfigError.
    with pytest.raises(crl.ConfigError, match="no condition `nope`"):
        SingleAgent(PAPER, condition="nope")


def test_a_run_a_python_learner_interrupted_resumes_to_the_bytes_of_a_whole_run(tmp_path):
    # The message of an interrupted directory asks for `--resume`: `resume=True` is it.
    from conftest import files_of

    calls = {"n": 0, "stop_at": None}

    class Random:
        def __init__(self, params, player):
            pass

        def choose(self, state, rng):
            calls["n"] += 1
            if calls["n"] == calls["stop_at"]:
                raise KeyboardInterrupt  # as a user's Ctrl-C inside the learner
            return rng.choice([1 / 3] * 3)

        def learn(self, transition):
            pass

        def policy(self, state):
            return [1 / 3] * 3

    crl.register_learner("py-random", Random)
    flags = dict(dyads=3)
    over = ['adaptive.learners=["actor-critic", "py-random"]']
    whole = crl.run(PAPER, set=over, out=tmp_path / "whole", **flags)
    calls.update(n=0, stop_at=400)  # of 660 rounds: in the third condition
    with pytest.raises(KeyboardInterrupt):
        crl.run(PAPER, set=over, out=tmp_path / "cut", **flags)
    assert not (tmp_path / "cut" / "manifest.json").exists()
    checkpoint = json.loads((tmp_path / "cut" / "checkpoint.json").read_text())
    assert (checkpoint["job"], checkpoint["next_dyad"]) > (0, 0)  # resumed midway, not from 0
    with pytest.raises(crl.ResultsError, match="--resume"):
        crl.run(PAPER, set=over, out=tmp_path / "cut", **flags)
    calls["stop_at"] = None
    resumed = crl.run(PAPER, set=over, out=tmp_path / "cut", resume=True, **flags)
    assert files_of(tmp_path / "cut") == files_of(tmp_path / "whole")
    assert resumed.summary == whole.summary
    with pytest.raises(crl.ConfigError, match="resume=True: give the `out`"):
        crl.run(PAPER, set=over, resume=True, **flags)


def test_a_studys_repr_is_one_line_naming_its_runs_tables_and_figures(tmp_path):
    # The dataclass repr printed the whole summary.json: a notebook cell ending in `study`
    # showed every test of every condition.
    s = crl.studies.ablate(dyads=1, out=tmp_path / "abl")
    assert repr(s) == (
        f"Study('ablate' in {str(tmp_path / 'abl')!r}: runs ['ablation'], tables [], "
        "figures ['ablation.png', 'ablation.svg'])"
    )


def test_importing_the_source_folder_says_why_it_fails():
    # From python/ of the clone, `import crl` finds the source folder before the installed
    # package; it has no compiled extension (unless one was built in place).
    import subprocess

    from conftest import ROOT

    source = ROOT / "python"
    p = subprocess.run([sys.executable, "-c", "import crl"], cwd=source, capture_output=True,
                       text=True)
    if list((source / "crl").glob("_crl*")):  # built in place (maturin develop): it imports
        assert p.returncode == 0, p.stderr
        return
    assert p.returncode == 1
    assert p.stderr.rstrip().splitlines()[-1] == (
        f"ImportError: crl's compiled extension crl._crl is not in {source / 'crl'}: this is the "
        "source folder of the package, which Python imports first when run from python/ of the "
        "clone; run from another folder (the clone's root, say) to use the installed package "
        "(pip install ./python)"
    )


def test_the_q_learning_example_is_deterministic_and_plays_player_2():
    import subprocess

    from conftest import ROOT

    def run():
        return subprocess.run([sys.executable, "python/examples/q_learning.py", "--dyads", "2"],
                              cwd=ROOT, capture_output=True, text=True, check=True).stdout

    first = run()
    assert first == run()  # rng.numpy is seeded from the dyad's stream
    lines = first.splitlines()
    assert lines[0] == "actor-critic (player 1) vs eps-q (player 2): 2 dyads per condition, mean per dyad"
    conditions = [line.split()[0] for line in lines[4:]]
    assert conditions == ["high-ballistic", "high-dynamic", "low-ballistic", "low-dynamic"]


def test_register_learner_given_one_parameter_name_as_a_string_takes_it_whole():
    # list("epsilon") allowed the keys e, p, s, i, l, o, n.
    class Stubborn:
        def __init__(self, params, player):
            self.params = params

        def choose(self, state, rng):
            return crl.Action.GO_HIGH

        def learn(self, transition):
            pass

        def policy(self, state):
            return [1.0, 0.0, 0.0]

    crl.register_learner("stubborn", Stubborn, params="epsilon")
    game = {
        "adaptive": {"learners": ["stubborn", "stubborn"], "params": {"stubborn": {"epsilon": 0.1}}},
        "condition": [{"name": "c", "model": "crl", "payoff": {"high": 4.0, "low": 1.0},
                       "rounds": 5, "dyads": 1}],
    }
    crl.check(game)
    game["adaptive"]["params"]["stubborn"] = {"e": 0.1}
    with pytest.raises(crl.LearnerError) as e:
        crl.check(game)
    assert str(e.value) == (
        "<dict>: `adaptive.params.stubborn.e`: unknown key; allowed here: epsilon"
    )


def test_a_misspelt_condition_key_lists_every_key_a_condition_takes(crl_bin, tmp_path):
    # The list was cut at 120 characters, in the middle of `dyads`.
    game = {"condition": [{"name": "c", "model": "crl", "payoff": {"high": 4.0, "low": 1.0},
                           "rounds": 5, "dyadz": 1}]}
    with pytest.raises(crl.ConfigError) as e:
        crl.check(game)
    last = str(e.value).splitlines()[-1]
    assert last.startswith("unknown field `dyadz`, expected one of `name`, `model`, ")
    for key in ("`payoff`", "`rounds`", "`dyads`", "`learners`", "`baseline`", "`human`"):
        assert key in last
    assert "more bytes" not in last
    # The command line says the same of a file.
    from conftest import cli_error

    bad = tmp_path / "bad.toml"
    bad.write_text('[[condition]]\nname = "c"\nmodel = "crl"\npayoff = { high = 4.0, low = 1.0 }\n'
                   "rounds = 5\ndyadz = 1\n")
    assert cli_error(crl_bin, "check", bad).splitlines()[-1] == last
