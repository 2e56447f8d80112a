"""`crl.run` writes exactly what `crl run` writes, from a file or a dict, and reads it back."""

from __future__ import annotations

import json
import tomllib

import pandas as pd

import crl
from conftest import ROOT, cli, files_of

PAPER = ROOT / "experiments" / "paper.toml"


def test_run_writes_the_bytes_of_crl_run(tmp_path, crl_bin):
    r = crl.run("experiments/paper.toml", dyads=3, seed=7, out=tmp_path / "py")
    p = cli(crl_bin, "run", "experiments/paper.toml", "--dyads", "3", "--seed", "7",
            "--out", tmp_path / "cli", "--quiet")
    assert p.returncode == 0, p.stderr
    py, ours = files_of(tmp_path / "py"), files_of(tmp_path / "cli")
    assert sorted(py) == sorted(ours) == [
        ".crl.lock", "dyads.csv", "manifest.json", "policies.csv", "report.md", "rounds.csv", "summary.json",
    ]
    for name in py:
        assert py[name] == ours[name], name
    # The manifest's hashes are those of the files as written.
    assert r.manifest["files"] == ours["manifest.json"]["files"]
    assert r.path == tmp_path / "py"


def test_run_reads_back_every_file(tmp_path):
    r = crl.run(PAPER, dyads=2, set=["experiment.seed=3"], out=tmp_path / "r")
    for name, frame in [("rounds", r.rounds), ("dyads", r.dyads), ("policies", r.policies)]:
        pd.testing.assert_frame_equal(frame, pd.read_csv(tmp_path / "r" / f"{name}.csv"))
    assert r.summary == json.loads((tmp_path / "r" / "summary.json").read_text())
    # Four conditions of two dyads; 50 rounds at high stakes and 60 at low (paper.toml).
    assert len(r.dyads) == 4 * 2
    assert len(r.rounds) == 2 * (50 + 50 + 60 + 60)
    assert r.manifest["seed"] == 3


def test_run_without_out_leaves_no_directory():
    r = crl.run(PAPER, dyads=1)
    assert r.path is None
    assert len(r.dyads) == 4


def test_a_dict_runs_as_its_file(tmp_path, monkeypatch):
    # From the file's folder, the dict's relative paths (the human table) name the same files.
    monkeypatch.chdir(ROOT / "experiments")
    d = tomllib.loads(PAPER.read_text())
    crl.run(d, dyads=2, out=tmp_path / "dict")
    crl.run("paper.toml", dyads=2, out=tmp_path / "file")
    assert files_of(tmp_path / "dict") == files_of(tmp_path / "file")


def test_a_dict_with_another_value_runs_that_value(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT / "experiments")
    d = tomllib.loads(PAPER.read_text())
    d["experiment"]["seed"] = 11
    a = crl.run(d, dyads=1)
    b = crl.run("paper.toml", dyads=1, seed=11)
    pd.testing.assert_frame_equal(a.rounds, b.rounds)
    assert a.manifest["config_hash"] == b.manifest["config_hash"]


def test_summary_frame_holds_every_metric_of_the_summary():
    r = crl.run(PAPER, dyads=2)
    f = r.summary_frame()
    by = {(row.condition, row.metric): row for row in f.itertuples()}
    for c in r.summary["conditions"]:
        for metric in ["efficiency", "fairness", "stability", "stability_by_dyad"]:
            row = by[(c["name"], metric)]
            assert (row.mean, row.se, row.n) == (c[metric]["mean"], c[metric]["se"], c[metric]["n"])
    # The humans have no adaptive layer, so no adaptive reliance.
    assert not any(m == "adaptive_reliance" and c.startswith("human-") for c, m in by)
    # Four model and four human conditions.
    assert f["condition"].nunique() == 8
    assert "high-dynamic" in repr(r) and "efficiency" in repr(r)
