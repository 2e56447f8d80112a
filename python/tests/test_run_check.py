"""`crl.check` and `crl.resolved` do what `crl check` and `crl check --print` do."""

from __future__ import annotations

import tomllib

import crl
from conftest import ROOT, cli


def test_check_returns_none_on_a_good_file():
    assert crl.check("experiments/paper.toml") is None
    assert crl.check("experiments/paper.toml", preset="paper-linear") is None


def test_resolved_is_what_check_print_prints(crl_bin):
    for args in [[], ["--set", "body.dt=0.001"], ["--preset", "paper-linear"]]:
        p = cli(crl_bin, "check", "experiments/ablation.toml", "--print", *args)
        assert p.returncode == 0, p.stderr
        kw = {}
        if args and args[0] == "--set":
            kw["set"] = [args[1]]
        if args and args[0] == "--preset":
            kw["preset"] = args[1]
        assert crl.resolved("experiments/ablation.toml", **kw) == tomllib.loads(p.stdout)


def test_resolved_fills_the_defaults_a_file_leaves_out():
    c = {"name": "c", "model": "crl", "rounds": 5, "dyads": 1, "payoff": {"high": 4.0, "low": 1.0}}
    r = crl.resolved({"condition": [c]})
    assert r["condition"] == [c]
    # The defaults of docs/model.md: the 2017 simulator's step and the actor-critic on both sides.
    assert r["body"]["dt"] == 0.002
    assert r["adaptive"]["learners"] == ["actor-critic", "actor-critic"]


def test_resolving_a_resolved_configuration_changes_nothing(monkeypatch):
    monkeypatch.chdir(ROOT / "experiments")
    once = crl.resolved("paper.toml", set=["reactive.forward=0.25"])
    assert once["reactive"]["forward"] == 0.25
    assert crl.resolved(once) == once
