"""crl: the embodied CRL model of Freire et al. playing the Battle of the Exes, from Python.

The physics, the reactive layer and the loop run in Rust (the `crl._crl` extension module);
`crl.run` runs an experiment (a file, or a dict of the same shape) exactly as `crl run` does and
returns its results as pandas DataFrames; `crl.check` and `crl.resolved` check it as `crl check`
does; `crl.studies` runs the studies as `crl paper` etc. do. Errors raise `crl.CrlError` (or one
of its subclasses) with the message `crl` prints.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Iterable, Optional, Union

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
from crl._args import Config, _config, _count, _overrides
from crl._results import Result, _read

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


from crl import studies  # noqa: E402  (the studies build on crl._results, as run does)

# --- learners in Python (pylearn) -------------------------------------------------------------

from crl.learners import Action, Context, Learner, LearnerCheckError, PartnerMove, Rng, State, Transition, check_learner, register_learner, registered_learners, unregister_learner  # noqa: E402,E501

# --- environments (pyenv) ---------------------------------------------------------------------

from crl import env  # noqa: E402
