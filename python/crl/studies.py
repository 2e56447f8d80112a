"""The studies of crl from Python: `paper`, `ablate`, `sweep` and `sensitivity` run the same code
as `crl paper`, `crl ablate`, `crl sweep` and `crl sensitivity` (`crl_cli::study`), from the
working directory (its `experiments/`, unless `experiments=`), with the command line's flags as
keyword arguments, and write into `out` (default: the CLI's `target/studies/<task>`, and
`target/studies/sweep-grid` for a `set` grid sweep). Each returns a `Study`: every run's
`Result` by name, the study's own tables as DataFrames and its figures' paths.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterable, Iterator, List, Optional, Union

from crl import _crl
from crl._args import _overrides
from crl._results import Result

__all__ = ["Study", "paper", "ablate", "sweep", "sensitivity"]

PathLike = Union[str, os.PathLike]

#: The files of a run's results directory, which are its `Result`, not the study's tables.
_RUN_TABLES = {"rounds", "dyads", "policies"}


class Runs(Mapping):
    """The runs of a study by name, each read as a `Result` when it is first looked up.

    The name of a run in the study's folder itself is its experiment's name (`paper`,
    `ablation`, `sweep`); a run in a subfolder is named by its path in the folder
    (`runs/p0001-s1/paper` in a sensitivity study).
    """

    def __init__(self, out: Path):
        self._dirs: Dict[str, Path] = {}
        for manifest in sorted(out.rglob("manifest.json")):
            d = manifest.parent
            if d == out:
                name = json.loads((d / "summary.json").read_text()).get("experiment", out.name)
            else:
                name = d.relative_to(out).as_posix()
            self._dirs[name] = d
        self._read: Dict[str, Result] = {}

    def __getitem__(self, name: str) -> Result:
        if name not in self._read:
            self._read[name] = Result.read(self._dirs[name])
        return self._read[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._dirs)

    def __len__(self) -> int:
        return len(self._dirs)

    def __repr__(self) -> str:
        return f"Runs({list(self._dirs)})"


@dataclass(repr=False)
class Study:
    """What a study wrote into `path`.

    `runs` maps each run's name to its `Result` (read on first use); `tables` holds every CSV file
    of the study besides the runs' own (`reliance_by_round`, `grid` of a sweep; `design`,
    `replicates`, `indices` of a sensitivity study) as DataFrames, by file stem; `figures` lists
    the SVG and PNG figures; `summary` is the study's `summary.json` (a sensitivity study:
    `sensitivity.json`) as a dict.
    """

    task: str
    path: Path
    runs: Runs
    tables: Dict[str, Any] = field(default_factory=dict)
    figures: List[Path] = field(default_factory=list)
    summary: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        # The dataclass's repr would print the whole summary (every test of every condition).
        return (
            f"Study({self.task!r} in {os.fspath(self.path)!r}: runs {list(self.runs)}, "
            f"tables {list(self.tables)}, figures {[f.name for f in self.figures]})"
        )

    @property
    def result(self) -> Result:
        """The one run of a `paper`, `ablate` or payoff `sweep` study."""
        if len(self.runs) != 1:
            raise ValueError(f"{self.task}: {len(self.runs)} runs; look one up in `runs`")
        return next(iter(self.runs.values()))

    @classmethod
    def read(cls, task: str, path: PathLike) -> "Study":
        """The study folder `path` of `task` read back."""
        import pandas as pd

        path = Path(path)
        tables = {
            p.stem: pd.read_csv(p)
            for p in sorted(path.glob("*.csv"))
            if p.stem not in _RUN_TABLES
        }
        figures = sorted(
            p for d in (path, path / "figures") for ext in ("svg", "png") for p in d.glob(f"*.{ext}")
        )
        summary = {}
        for name in ("summary.json", "sensitivity.json"):
            if (path / name).exists():
                summary = json.loads((path / name).read_text())
                break
        return cls(task, path, Runs(path), tables, figures, summary)


def _text(v: Any) -> str:
    return os.fspath(v) if isinstance(v, os.PathLike) else str(v)


def _flags(**kw: Any) -> List[str]:
    """Keyword arguments as the command line's flags: `design_seed=1` is `--design-seed=1`, a
    true bool a bare flag, a list one flag per item; None and False are left out. (`--flag=VALUE`,
    so that a value starting with `-` is read as the value.)"""
    flags: List[str] = []
    for k, v in kw.items():
        if v is None or v is False:
            continue
        flag = "--" + k.replace("_", "-")
        if v is True:
            flags.append(flag)
        elif isinstance(v, (list, tuple)):
            flags += [f"{flag}={_text(x)}" for x in v]
        else:
            flags.append(f"{flag}={_text(v)}")
    return flags


def _study(task: str, **kw: Any) -> Study:
    out = _crl.study(task, _flags(**kw))
    return Study.read(task, out)


def paper(
    *,
    out: Optional[PathLike] = None,
    experiments: Optional[PathLike] = None,
    dyads: Optional[int] = None,
    seed: Optional[int] = None,
    threads: int = 0,
    set: Optional[Iterable[str]] = None,
    preset: Optional[str] = None,
    force: bool = False,
) -> Study:
    """`crl paper`: the 2 x 2 design (`experiments/paper.toml`) beside the humans, with
    `paper.svg`, `topview.svg` and their PNGs."""
    return _study(
        "paper", out=out, experiments=experiments, dyads=dyads, seed=seed, threads=threads,
        set=_overrides(set), preset=preset, force=force,
    )


def ablate(
    *,
    out: Optional[PathLike] = None,
    experiments: Optional[PathLike] = None,
    dyads: Optional[int] = None,
    seed: Optional[int] = None,
    threads: int = 0,
    set: Optional[Iterable[str]] = None,
    preset: Optional[str] = None,
    force: bool = False,
) -> Study:
    """`crl ablate`: CRL against its ablations (`experiments/ablation.toml`), with
    `ablation.svg` and its PNG."""
    return _study(
        "ablate", out=out, experiments=experiments, dyads=dyads, seed=seed, threads=threads,
        set=_overrides(set), preset=preset, force=force,
    )


def sweep(
    *,
    out: Optional[PathLike] = None,
    experiments: Optional[PathLike] = None,
    dyads: Optional[int] = None,
    seed: Optional[int] = None,
    threads: int = 0,
    set: Optional[Iterable[str]] = None,
    preset: Optional[str] = None,
    force: bool = False,
) -> Study:
    """`crl sweep`: the payoff sweep 1-1 .. 32-1 (`experiments/sweep.toml`), or with
    `set=["KEY=V1,V2,..."]` a parameter grid; tables `reliance_by_round` (and `grid`), figures
    `sweep.svg`, `learning.svg` and their PNGs."""
    return _study(
        "sweep", out=out, experiments=experiments, dyads=dyads, seed=seed, threads=threads,
        set=_overrides(set), preset=preset, force=force,
    )


def sensitivity(
    *,
    out: Optional[PathLike] = None,
    spec: Optional[PathLike] = None,
    method: Optional[str] = None,
    samples: Optional[int] = None,
    trajectories: Optional[int] = None,
    levels: Optional[int] = None,
    seeds: Optional[str] = None,
    design_seed: Optional[int] = None,
    bootstrap: Optional[int] = None,
    sample_file: Optional[PathLike] = None,
    function: Optional[str] = None,
    dyads: Optional[int] = None,
    seed: Optional[int] = None,
    threads: int = 0,
    set: Optional[Iterable[str]] = None,
    force: bool = False,
    keep_runs: bool = False,
) -> Study:
    """`crl sensitivity`: Morris or Sobol indices of every output over the design space `spec`
    (default `experiments/sensitivity.toml`); tables `design`, `replicates`, `indices`, the
    figures in `figures/`; with `keep_runs=True` every run's results directory under `runs/`
    (otherwise the runs are made in memory and `runs` is empty). The flags are `crl
    sensitivity`'s (see `crl sensitivity --help`)."""
    return _study(
        "sensitivity", out=out, spec=spec, method=method, samples=samples,
        trajectories=trajectories, levels=levels, seeds=seeds, design_seed=design_seed,
        bootstrap=bootstrap, sample_file=sample_file, function=function, dyads=dyads, seed=seed,
        threads=threads, set=_overrides(set), force=force, keep_runs=keep_runs,
    )
