#!/usr/bin/env bash
# The Python package in CI: a virtual environment in target/ci-venv (seeing the system's
# packages), the packages a fresh machine lacks installed by name from PyPI, `pip install
# ./python` (the release build settings of .ci/run), the release `crl` binary the tests compare
# against, then `pytest python/tests -q` and every `python/examples/*.py`.
#
# .ci/run sources it (`. .ci/python-test.sh`), so the environment stays active for the docs'
# command step after it (their `python` and `pip` are this environment's); run on its own
# (`bash .ci/python-test.sh`) it tests and leaves nothing active.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

export CARGO_PROFILE_RELEASE_LTO="${CARGO_PROFILE_RELEASE_LTO:-off}"
export CARGO_PROFILE_RELEASE_CODEGEN_UNITS="${CARGO_PROFILE_RELEASE_CODEGEN_UNITS:-16}"
export CARGO_PROFILE_RELEASE_DEBUG="${CARGO_PROFILE_RELEASE_DEBUG:-0}"

command -v python3 >/dev/null 2>&1 || { echo "ci: 'python3' is missing on this machine" >&2; exit 1; }
python3 -c 'import venv, ensurepip' 2>/dev/null \
  || { echo "ci: python3 cannot make virtual environments (install python3-venv)" >&2; exit 1; }

venv=target/ci-venv
echo "== python: virtual environment $venv"
python3 -m venv --system-site-packages "$venv"
# shellcheck disable=SC1091
. "$venv/bin/activate"

# PyPI name and import name of every package the tests, notebook and examples use.
missing=()
for pair in numpy:numpy pandas:pandas pyarrow:pyarrow pytest:pytest matplotlib:matplotlib \
            nbclient:nbclient ipykernel:ipykernel pettingzoo:pettingzoo gymnasium:gymnasium \
            maturin:maturin; do
  python -c "import ${pair#*:}" 2>/dev/null || missing+=("${pair%%:*}")
done
if ((${#missing[@]})); then
  echo "== python: pip install ${missing[*]}"
  python -m pip install -q "${missing[@]}"
fi

echo "== python: pip install ./python"
python -m pip install -q ./python
echo "== python: the release crl binary"
cargo build --release --locked -q -p crl-cli --bin crl
export CRL_BIN="$PWD/target/release/crl"

echo "== python: pytest python/tests -q"
python -m pytest python/tests -q -p no:cacheprovider
for example in python/examples/*.py; do
  [[ -e "$example" ]] || continue
  echo "== python: python $example"
  python "$example"
done
