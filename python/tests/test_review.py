"""What a new user met first (a review of the package from its docs alone): `set=` given one
string, a negative count, a folder that holds no results, `from crl import *`."""

from __future__ import annotations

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
