"""`crl run --format parquet`: pandas reads each Parquet table to the same frame as its CSV.

The `crl` release binary runs the same experiment twice, once per format; the CSV is read with
`pandas.read_csv`, the Parquet file with `pandas.read_parquet` (pyarrow). They must agree in
columns, order, values and nulls. Two differences are by design and asserted as such: a
Parquet integer keeps its width (`player` is INT32, where read_csv always says int64), and a
text column that is empty in every row is text in Parquet (its type is in the file) where
read_csv, seeing no value, guesses float64.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from conftest import ROOT

TABLES = ["rounds", "dyads", "policies"]


@pytest.fixture(scope="module")
def runs(crl_bin: Path, tmp_path_factory) -> dict[str, Path]:
    """The paper's experiment, 4 dyads per condition, written once as CSV and once as Parquet."""
    base = tmp_path_factory.mktemp("formats")
    out = {}
    for fmt in ["csv", "parquet"]:
        out[fmt] = base / fmt
        subprocess.run(
            [
                os.fspath(crl_bin),
                "run",
                "experiments/paper.toml",
                "--dyads",
                "4",
                "--quiet",
                "--format",
                fmt,
                "--out",
                os.fspath(out[fmt]),
            ],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
    return out


def test_a_parquet_run_writes_parquet_tables_and_no_csv(runs):
    names = sorted(p.name for p in runs["parquet"].iterdir() if not p.name.startswith("."))
    assert names == sorted(
        [f"{t}.parquet" for t in TABLES] + ["report.md", "summary.json", "manifest.json"]
    )
    assert (runs["csv"] / "summary.json").read_bytes() == (
        runs["parquet"] / "summary.json"
    ).read_bytes()


@pytest.mark.parametrize("table", TABLES)
def test_pandas_reads_the_parquet_table_to_the_csv_frame(runs, table):
    csv = pd.read_csv(runs["csv"] / f"{table}.csv")
    pq = pd.read_parquet(runs["parquet"] / f"{table}.parquet")
    assert list(pq.columns) == list(csv.columns)
    assert len(pq) == len(csv) > 0
    for col in csv.columns:
        c, p = csv[col].dtype, pq[col].dtype
        if pd.api.types.is_integer_dtype(c):
            # The same integers; Parquet keeps the width of the Rust type (INT32 or INT64).
            assert pd.api.types.is_integer_dtype(p), (col, p)
            pq[col] = pq[col].astype(c)
        elif csv[col].isna().all():
            # Empty in every row: read_csv cannot tell it is text; Parquet says so, all null.
            assert pq[col].isna().all(), col
            pq[col] = csv[col]
        else:
            assert p.kind == c.kind or (
                pd.api.types.is_string_dtype(c) and pd.api.types.is_string_dtype(p)
            ), (col, c, p)
    pd.testing.assert_frame_equal(pq, csv)


def test_empty_cells_are_nulls_in_parquet(runs):
    import pyarrow.parquet as papq

    rounds = papq.read_table(runs["parquet"] / "rounds.parquet")
    field = rounds.schema.field("timeout_kind")
    assert field.nullable and str(field.type) in ("string", "large_string")
    csv = pd.read_csv(runs["csv"] / "rounds.csv", keep_default_na=False)
    empty = (csv["timeout_kind"] == "").to_numpy()
    assert rounds.column("timeout_kind").is_null().to_numpy(zero_copy_only=False).tolist() == (
        empty.tolist()
    )
    dyads = papq.read_table(runs["parquet"] / "dyads.parquet")
    # Integers as INT32/INT64, floats as DOUBLE, text as UTF8, booleans as BOOLEAN.
    types = {f.name: str(f.type) for f in dyads.schema}
    assert types["dyad"] == "int64" and types["seed_lo"] == "int64"
    assert types["efficiency"] == "double" and types["model"] == "string"
    assert str(rounds.schema.field("timeout").type) == "bool"
    player = papq.read_table(runs["parquet"] / "policies.parquet").schema.field("player")
    assert str(player.type) == "int32" and not player.nullable


def test_crl_run_with_format_parquet_writes_the_binarys_bytes(runs, tmp_path):
    import crl

    r = crl.run("experiments/paper.toml", dyads=4, out=tmp_path / "py", format="parquet")
    for t in TABLES:
        assert (tmp_path / "py" / f"{t}.parquet").read_bytes() == (
            runs["parquet"] / f"{t}.parquet"
        ).read_bytes(), t
    pd.testing.assert_frame_equal(r.dyads, pd.read_parquet(runs["parquet"] / "dyads.parquet"))
    with pytest.raises(crl.ConfigError, match="unknown format `feather`: csv or parquet"):
        crl.run("experiments/paper.toml", dyads=1, format="feather")
