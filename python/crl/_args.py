"""The arguments `crl.run`, `crl.check`, the studies and the environments share: an experiment
given as a path or a dict, `set=` overrides, and the count flags. A leaf of the package: it
imports nothing of crl but the extension's `ConfigError`."""

from __future__ import annotations

import os
from typing import Any, Iterable, Mapping, Optional, Union

from crl._crl import ConfigError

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
