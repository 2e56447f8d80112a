"""crl: the embodied CRL model of Freire et al. playing the Battle of the Exes, from Python.

The physics, the reactive layer and the loop run in Rust (the `crl._crl` extension module);
`crl.run` runs an experiment file exactly as `crl run` does and returns its results as pandas
DataFrames.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Optional, Union

from crl._crl import CrlError, __version__
from crl import _crl
from crl import env

__all__ = ["CrlError", "Result", "__version__", "run"]


@dataclass
class Result:
    """The results of one run: the files of `crl run` read back.

    `rounds`, `dyads` and `policies` are pandas DataFrames of `rounds.csv`, `dyads.csv` and
    `policies.csv` (every column in docs/data.md); `summary` is `summary.json` as a dict; `path` is
    the results directory when `run` was given `out`, else None (the files were in a temporary
    directory, now removed).
    """

    rounds: Any
    dyads: Any
    policies: Any
    summary: dict
    path: Optional[Path] = None
    manifest: dict = field(default_factory=dict)


def _read(out: Path, path: Optional[Path]) -> Result:
    import pandas as pd

    return Result(
        rounds=pd.read_csv(out / "rounds.csv"),
        dyads=pd.read_csv(out / "dyads.csv"),
        policies=pd.read_csv(out / "policies.csv"),
        summary=json.loads((out / "summary.json").read_text()),
        path=path,
        manifest=json.loads((out / "manifest.json").read_text()),
    )


def run(
    config: Union[str, os.PathLike],
    *,
    set: Optional[Iterable[str]] = None,
    dyads: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    preset: Optional[str] = None,
    out: Optional[Union[str, os.PathLike]] = None,
    force: bool = False,
) -> Result:
    """Run an experiment file as `crl run CONFIG` does and return its results.

    `set` takes the `--set KEY=VALUE` strings, `dyads`, `seed`, `threads` and `preset` the flags of
    the same names. With `out`, the results directory is written there (the same files, manifest
    and guarantees as `crl run --out`); without it, in a temporary directory that is removed.
    Errors raise `crl.CrlError` with the message `crl run` prints.
    """
    kw = dict(
        set=list(set or []),
        dyads=dyads,
        seed=seed,
        threads=threads or 0,
        preset=preset,
        force=force,
    )
    if out is not None:
        out = Path(out)
        _crl.run_file(os.fspath(config), os.fspath(out), **kw)
        return _read(out, out)
    with tempfile.TemporaryDirectory(prefix="crl-run-") as tmp:
        target = Path(tmp) / "results"
        _crl.run_file(os.fspath(config), os.fspath(target), **kw)
        return _read(target, None)
