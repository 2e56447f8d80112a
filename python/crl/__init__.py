"""crl: the embodied CRL model of Freire et al. playing the Battle of the Exes, from Python.

The physics, the reactive layer and the loop run in Rust (the `crl._crl` extension module);
`crl.run` runs an experiment (a file, or a dict of the same shape) exactly as `crl run` does and
returns its results as pandas DataFrames; `crl.check` and `crl.resolved` check it as `crl check`
does; `crl.studies` runs the studies as `crl paper` etc. do. Errors raise `crl.CrlError` (or one
of its subclasses) with the message `crl` prints.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Union

from crl import _crl
from crl._crl import ConfigError, CrlError, LearnerError, ResultsError, __version__

__all__ = [
    "ConfigError",
    "CrlError",
    "LearnerError",
    "Result",
    "ResultsError",
    "__version__",
    "check",
    "resolved",
    "run",
    "studies",
]

# --- runs, checks and results (pyapi) ---------------------------------------------------------

#: An experiment: the path of an experiment file, or a dict of the same shape.
Config = Union[str, os.PathLike, Mapping[str, Any]]


def _config(config: Config) -> Any:
    """A path as a string, a dict as it is (the extension converts it value by value)."""
    if isinstance(config, Mapping):
        return dict(config)
    return os.fspath(config)


def _table(out: Path, name: str):
    """`out/NAME.csv` (or `NAME.parquet`) as a DataFrame."""
    import pandas as pd

    parquet = out / f"{name}.parquet"
    if parquet.exists():
        return pd.read_parquet(parquet)
    return pd.read_csv(out / f"{name}.csv")


#: The metrics of `summary.json`, in the report's order (docs/model.md).
_METRICS = ("efficiency", "fairness", "stability", "stability_by_dyad", "adaptive_reliance")


@dataclass(repr=False)
class Result:
    """The results of one run: the files of `crl run` read back.

    `rounds`, `dyads` and `policies` are pandas DataFrames of `rounds.csv`, `dyads.csv` and
    `policies.csv` (every column in docs/data.md); `summary` is `summary.json` as a dict; `path` is
    the results directory when `run` was given `out`, else None (the files were in a temporary
    directory, now removed); `manifest` is `manifest.json` as a dict.
    """

    rounds: Any
    dyads: Any
    policies: Any
    summary: dict
    path: Optional[Path] = None
    manifest: dict = field(default_factory=dict)

    def summary_frame(self):
        """The summary as a tidy DataFrame: one row per condition (the model's, then the humans')
        and metric, with its `mean`, `se` (the population SE of Hawkins & Goldstone's analysis)
        and `n` (the sample each metric uses: dyads, pooled surprisal values, agents; see
        report.md). A metric without a sample (the humans' adaptive reliance) has no row."""
        import pandas as pd

        rows = []
        for c in self.summary.get("conditions", []):
            for metric in _METRICS:
                m = c.get(metric)
                if not isinstance(m, dict) or not m.get("n"):
                    continue  # no sample: the humans' adaptive reliance
                rows.append(
                    {
                        "condition": c["name"],
                        "model": c["model"],
                        "mode": c["mode"],
                        "payoff_high": c["payoff"]["high"],
                        "payoff_low": c["payoff"]["low"],
                        "metric": metric,
                        "mean": m["mean"],
                        "se": m["se"],
                        "n": m["n"],
                    }
                )
        columns = ["condition", "model", "mode", "payoff_high", "payoff_low", "metric", "mean",
                   "se", "n"]
        return pd.DataFrame(rows, columns=columns)

    def __repr__(self) -> str:
        frame = self.summary_frame()
        where = f" in {self.path}" if self.path is not None else ""
        head = (f"Result({self.summary.get('experiment', '?')!r}, seed "
                f"{self.summary.get('seed', '?')}{where}: {len(self.dyads)} dyads, "
                f"{len(self.rounds)} rounds)")
        if frame.empty:
            return head
        table = frame.pivot_table(index="condition", columns="metric", values="mean",
                                  sort=False)
        table = table[[m for m in _METRICS if m in table.columns]]
        return f"{head}\n{table.to_string(float_format=lambda x: f'{x:.3f}')}"

    @classmethod
    def read(cls, directory: Union[str, os.PathLike]) -> "Result":
        """The results directory `directory` (complete: with its `manifest.json`) read back."""
        directory = Path(directory)
        return _read(directory, directory)


def _read(out: Path, path: Optional[Path]) -> Result:
    return Result(
        rounds=_table(out, "rounds"),
        dyads=_table(out, "dyads"),
        policies=_table(out, "policies"),
        summary=json.loads((out / "summary.json").read_text()),
        path=path,
        manifest=json.loads((out / "manifest.json").read_text()),
    )


def run(
    config: Config,
    *,
    set: Optional[Iterable[str]] = None,
    dyads: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    preset: Optional[str] = None,
    out: Optional[Union[str, os.PathLike]] = None,
    force: bool = False,
    format: str = "csv",
) -> Result:
    """Run an experiment as `crl run CONFIG` does and return its results.

    `config` is an experiment file's path or a dict of the same shape (named `<dict>` in
    messages; its relative paths resolve against the working directory). `set` takes the
    `--set KEY=VALUE` strings, `dyads`, `seed`, `threads` and `preset` the flags of the same
    names. With `out`, the results directory is written there (the same files, manifest and
    guarantees as `crl run --out`; `force` as `--force`); without it, in a temporary directory
    that is removed. `format="parquet"` writes the tables as `rounds.parquet`, `dyads.parquet`
    and `policies.parquet` (as `--format parquet`; the frames are the same). The run releases
    the GIL.

    Raises `ConfigError` (a bad file, key, value or flag; also a `ValueError`), `LearnerError`
    (a learner that cannot be built), `ResultsError` (`out` holds results and `force` is not
    given, and the like) or `CrlError`, each with the message `crl run` prints; an exception
    raised by a Python learner during the run is raised as itself.
    """
    kw = dict(
        set=list(set or []),
        dyads=dyads,
        seed=seed,
        threads=threads or 0,
        preset=preset,
        force=force,
        format=format,
    )
    if out is not None:
        out = Path(out)
        _crl.run(_config(config), os.fspath(out), **kw)
        return _read(out, out)
    with tempfile.TemporaryDirectory(prefix="crl-run-") as tmp:
        target = Path(tmp) / "results"
        _crl.run(_config(config), os.fspath(target), **kw)
        return _read(target, None)


def check(
    config: Config,
    *,
    set: Optional[Iterable[str]] = None,
    preset: Optional[str] = None,
) -> None:
    """Check an experiment as `crl check CONFIG` does: return None, or raise what `crl run`
    would refuse before it starts (the exceptions of `run`, with the messages `crl check`
    prints)."""
    _crl.check(_config(config), set=list(set or []), preset=preset)


def resolved(
    config: Config,
    *,
    set: Optional[Iterable[str]] = None,
    preset: Optional[str] = None,
) -> dict:
    """The resolved configuration of an experiment as a dict: every value in force, defaults
    filled in, as `crl check CONFIG --print` prints it (that TOML read as a dict). It is checked
    first, as `check` does. Its relative paths (`humans.table`) are as the file gives them."""
    return _crl.check(_config(config), set=list(set or []), preset=preset, resolved=True)


from crl import studies  # noqa: E402  (the studies build on Result)

# --- learners in Python (pylearn) -------------------------------------------------------------

from crl.learners import Action, Context, Learner, LearnerCheckError, PartnerMove, Rng, State, Transition, check_learner, register_learner, registered_learners, unregister_learner  # noqa: E402,E501

# --- environments (pyenv) ---------------------------------------------------------------------

from crl import env  # noqa: E402
