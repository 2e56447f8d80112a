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

try:
    from crl import _crl
except ImportError as e:
    # Run from `python/` of the clone, Python imports the source folder `python/crl`, which has
    # no compiled extension: "cannot import name '_crl' from partially initialized module"
    # (a circular import, it guesses) says nothing of that. An extension that is there but
    # fails to load keeps its own message.
    if any(Path(__file__).parent.glob("_crl*")):
        raise
    raise ImportError(
        f"crl's compiled extension crl._crl is not in {os.path.dirname(__file__)}: this is the "
        "source folder of the package, which Python imports first when run from python/ of the "
        "clone; run from another folder (the clone's root, say) to use the installed package "
        "(pip install ./python)",
        name="crl._crl",
    ) from e
from crl._crl import ConfigError, CrlError, LearnerError, ResultsError, __version__

__all__ = [
    "Action",
    "ConfigError",
    "Context",
    "CrlError",
    "Learner",
    "LearnerCheckError",
    "LearnerError",
    "PartnerMove",
    "Result",
    "ResultsError",
    "Rng",
    "State",
    "Transition",
    "__version__",
    "check",
    "check_learner",
    "env",
    "register_learner",
    "registered_learners",
    "resolved",
    "run",
    "studies",
    "unregister_learner",
]

# --- runs, checks and results (pyapi) ---------------------------------------------------------

#: An experiment: the path of an experiment file, or a dict of the same shape.
Config = Union[str, os.PathLike, Mapping[str, Any]]


def _config(config: Config) -> Any:
    """A path as a string, a dict as it is (the extension converts it value by value)."""
    if isinstance(config, Mapping):
        return dict(config)
    return os.fspath(config)


def _overrides(set: Union[str, Iterable[str], None]) -> list:
    """`set=` as the list of `KEY=VALUE` strings: one string is one override (not its
    characters)."""
    if set is None:
        return []
    if isinstance(set, str):
        return [set]
    return list(set)


def _count(flag: str, value: Optional[int], bits: int, least: int = 0) -> Optional[int]:
    """A count or seed flag (`dyads`, `seed`, `threads`) checked to fit its unsigned integer,
    so that a negative value is a `ConfigError` naming it rather than an `OverflowError`
    (`dyads=0` is left to the run, which refuses it with the CLI's message)."""
    if value is None:
        return None
    if not 0 <= value < 2**bits:
        raise ConfigError(f"{flag}={value}: an integer in {least}..={2**bits - 1}")
    return value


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
        """The results directory `directory` (complete: with its `manifest.json`) read back;
        `ResultsError` for a directory without one (interrupted, or not a results directory),
        with the message of `crl verify`."""
        directory = Path(directory)
        if not (directory / "manifest.json").is_file():
            raise ResultsError(
                f"{directory}: no manifest.json: the directory is incomplete (interrupted, or "
                "not a results directory)"
            )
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
    resume: bool = False,
    format: str = "csv",
) -> Result:
    """Run an experiment as `crl run CONFIG` does and return its results.

    `config` is an experiment file's path or a dict of the same shape (named `<dict>` in
    messages; its relative paths resolve against the working directory). `set` takes the
    `--set KEY=VALUE` strings (a list; one string is one override), `dyads`, `seed`, `threads`
    and `preset` the flags of the same names (a negative one is a `ConfigError`). With `out`,
    the results directory is written there (the same files, manifest and guarantees as `crl run
    --out`; `force` as `--force`; `resume` as `--resume`: finish the interrupted run in `out`
    from its checkpoint, given the same arguments); without it, in a temporary directory that is
    removed. `format="parquet"` writes the tables as `rounds.parquet`,
    `dyads.parquet` and `policies.parquet` (as `--format parquet`; the frames are the same). The
    run releases the GIL.

    Raises `ConfigError` (a bad file, key, value or flag; also a `ValueError`), `LearnerError`
    (a learner that cannot be built), `ResultsError` (`out` holds results and `force` is not
    given, and the like) or `CrlError`, each with the message `crl run` prints; an exception
    raised by a Python learner during the run is raised as itself.
    """
    kw = dict(
        set=_overrides(set),
        dyads=_count("dyads", dyads, 32, least=1),
        seed=_count("seed", seed, 64),
        threads=_count("threads", threads, 64) or 0,
        preset=preset,
        force=force,
        resume=resume,
        format=format,
    )
    if resume and out is None:
        raise ConfigError("resume=True: give the `out` of the interrupted run")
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
    _crl.check(_config(config), set=_overrides(set), preset=preset)


def resolved(
    config: Config,
    *,
    set: Optional[Iterable[str]] = None,
    preset: Optional[str] = None,
) -> dict:
    """The resolved configuration of an experiment as a dict: every value in force, defaults
    filled in, as `crl check CONFIG --print` prints it (that TOML read as a dict). It is checked
    first, as `check` does. Its relative paths (`humans.table`) are as the file gives them."""
    return _crl.check(_config(config), set=_overrides(set), preset=preset, resolved=True)


from crl import studies  # noqa: E402  (the studies build on Result)

# --- learners in Python (pylearn) -------------------------------------------------------------

from crl.learners import Action, Context, Learner, LearnerCheckError, PartnerMove, Rng, State, Transition, check_learner, register_learner, registered_learners, unregister_learner  # noqa: E402,E501

# --- environments (pyenv) ---------------------------------------------------------------------

from crl import env  # noqa: E402
