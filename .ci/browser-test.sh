#!/usr/bin/env bash
# The replay page in a real headless Chromium: installs Debian's chromium and playwright-core
# (from the npm registry, into target/) when missing, generates a page from a fresh run, and
# drives it (crates/results/tests/browser/replay_check.mjs).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v chromium >/dev/null 2>&1; then
  echo "== installing chromium"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
command -v node >/dev/null 2>&1 || { echo "ci: node is missing" >&2; exit 1; }
NODE_DIR=target/browser-test
if [ ! -d "$NODE_DIR/node_modules/playwright-core" ]; then
  echo "== installing playwright-core"
  mkdir -p "$NODE_DIR"
  npm install --silent --no-audit --no-fund --prefix "$NODE_DIR" playwright-core@1 >/dev/null
fi
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
cargo build --release --locked --quiet -p crl-cli --bin crl
./target/release/crl run experiments/paper.toml --out "$OUT/run" --dyads 3 --record high-dynamic:1 --quiet >/dev/null
./target/release/crl replay "$OUT/run" --condition high-dynamic --dyad 1 --out "$OUT/replay.html"
cp crates/results/tests/browser/replay_check.mjs "$NODE_DIR/"
node "$NODE_DIR/replay_check.mjs" "$OUT/run" high-dynamic 1 "$OUT/replay.html"
