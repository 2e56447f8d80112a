"""`crl.studies` runs the CLI's studies: the same files as `crl sweep`, read back as a `Study`."""

from __future__ import annotations

import json

import pandas as pd
import pytest

import crl
import crl.studies
from conftest import cli, files_of


def test_sweep_writes_the_files_of_crl_sweep(tmp_path, crl_bin):
    s = crl.studies.sweep(dyads=2, seed=5, out=tmp_path / "py")
    p = cli(crl_bin, "sweep", "--dyads", "2", "--seed", "5", "--out", tmp_path / "cli", "--quiet")
    assert p.returncode == 0, p.stderr
    py, ours = files_of(tmp_path / "py"), files_of(tmp_path / "cli")
    assert sorted(py) == sorted(ours)
    for name in py:
        assert py[name] == ours[name], name

    assert s.task == "sweep" and s.path == tmp_path / "py"
    assert list(s.runs) == ["sweep"]
    r = s.result
    assert r is s.runs["sweep"]
    # Six payoff ratios, 1-1 to 32-1, of two dyads each.
    assert len(r.dyads) == 6 * 2
    assert r.summary == json.loads((tmp_path / "py" / "summary.json").read_text()) == s.summary
    pd.testing.assert_frame_equal(
        s.tables["reliance_by_round"], pd.read_csv(tmp_path / "py" / "reliance_by_round.csv")
    )
    assert "rounds" not in s.tables
    assert {f.name for f in s.figures} >= {"sweep.svg", "sweep.png", "learning.svg", "learning.png"}


def test_a_study_refuses_its_results_without_force(tmp_path):
    crl.studies.ablate(dyads=1, out=tmp_path / "a")
    with pytest.raises(crl.ResultsError):
        crl.studies.ablate(dyads=1, out=tmp_path / "a")
    s = crl.studies.ablate(dyads=1, out=tmp_path / "a", force=True)
    assert {f.name for f in s.figures} >= {"ablation.svg", "ablation.png"}


def test_a_study_flag_the_cli_refuses_raises_config_error(tmp_path, crl_bin):
    p = cli(crl_bin, "paper", "--dyads", "1", "--out", tmp_path / "c", "--quiet",
            "--set", "body.dt=-1")
    assert p.returncode == 1
    with pytest.raises(crl.ConfigError) as e:
        crl.studies.paper(dyads=1, out=tmp_path / "p", set=["body.dt=-1"])
    assert str(e.value) == p.stderr[len("error: "):].rstrip("\n")
