"""Shared fixtures of the Python package's tests: the repository root as the working directory
(the experiment files and the studies' `experiments/` are found from it), and the release `crl`
binary that the byte-identity tests compare against (built here unless `CRL_BIN` names one)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: The environment `.ci/run` builds release binaries with (no LTO, 16 codegen units, no debug
#: info: the same output bytes, several times faster to build).
RELEASE_ENV = {
    "CARGO_PROFILE_RELEASE_LTO": "off",
    "CARGO_PROFILE_RELEASE_CODEGEN_UNITS": "16",
    "CARGO_PROFILE_RELEASE_DEBUG": "0",
}

#: The manifest's fields that record when and where a run happened, not what it wrote.
VOLATILE = {"start_unix", "end_unix", "host", "digest"}


@pytest.fixture(autouse=True)
def _at_root(monkeypatch):
    monkeypatch.chdir(ROOT)


@pytest.fixture(autouse=True)
def _own_learners():
    """Each test starts with the Python learners registered before it and leaves none behind:
    the registry is per process, and a learner one test registers would otherwise appear in
    another's list of names."""
    import crl

    before = set(crl.registered_learners())
    yield
    for name in set(crl.registered_learners()) - before:
        crl.unregister_learner(name)


@pytest.fixture(scope="session")
def crl_bin() -> Path:
    """The release `crl` binary: `CRL_BIN`, or built from this checkout by cargo."""
    given = os.environ.get("CRL_BIN")
    if given:
        return Path(given)
    env = {**os.environ, **RELEASE_ENV}
    subprocess.run(
        ["cargo", "build", "--release", "--locked", "-q", "-p", "crl-cli", "--bin", "crl"],
        cwd=ROOT,
        env=env,
        check=True,
    )
    return ROOT / "target" / "release" / "crl"


def cli(crl_bin: Path, *args, cwd=ROOT) -> subprocess.CompletedProcess:
    """`crl ARGS...` from `cwd`, its output captured as text."""
    return subprocess.run(
        [os.fspath(crl_bin), *map(os.fspath, args)], cwd=cwd, capture_output=True, text=True
    )


def cli_error(crl_bin: Path, *args, cwd=ROOT) -> str:
    """The message `crl ARGS...` prints on failure: its standard error after `error: `."""
    p = cli(crl_bin, *args, cwd=cwd)
    assert p.returncode == 1, p
    assert p.stderr.startswith("error: "), p.stderr
    return p.stderr[len("error: ") :].rstrip("\n")


def files_of(directory: Path) -> dict:
    """Every file under `directory` by relative path, as bytes (the manifest without its
    volatile fields and a study's manifest without the digests that seal it, parsed)."""
    import json

    out = {}
    for p in sorted(directory.rglob("*")):
        if p.is_file():
            rel = p.relative_to(directory).as_posix()
            if p.name == "manifest.json":
                m = json.loads(p.read_text())
                out[rel] = {k: v for k, v in m.items() if k not in VOLATILE}
            elif p.name == "study.json":
                # A study's manifest seals its run's manifest.json, whose times and host differ
                # between two runs: the digests of the side files are what must agree.
                m = json.loads(p.read_text())
                out[rel] = {k: v for k, v in m.items() if k not in ("run_manifest", "digest")}
            else:
                out[rel] = p.read_bytes()
    return out
