#!/usr/bin/env bash
# Tests .ci/doc-commands.sh on small fixture repositories: a passing block runs, a failing block
# fails the script, an unknown directive, a bare fence, a skip without a reason and a directive
# that is not before a ```sh block are refused before anything runs, and `small`, `small:TASK`
# and `again` change exactly the command lines they name. `crl` in the fixtures is a stub in
# target/release that records its arguments, and so is `cargo`.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

# A fixture repository with README.md from stdin; prints its path.
fixture() {
  local d="$tmp/$1"
  mkdir -p "$d/.ci" "$d/docs" "$d/target/release"
  cp "$here/doc-commands.sh" "$d/.ci/"
  cat >"$d/README.md"
  printf '#!/usr/bin/env bash\necho "crl $*" >>"%s/calls"\n' "$d" >"$d/target/release/crl"
  printf '#!/usr/bin/env bash\necho "cargo $*" >>"%s/calls"\n' "$d" >"$d/target/release/cargo"
  chmod +x "$d/target/release/crl" "$d/target/release/cargo"
  echo "$d"
}

check() { # NAME EXPECTED-EXIT DIR [ARGS...]; the output is left in $out
  local name="$1" want="$2" dir="$3"; shift 3
  local rc=0
  out=$(bash "$dir/.ci/doc-commands.sh" "$@" 2>&1) || rc=$?
  if [[ "$rc" != "$want" ]]; then
    echo "FAIL $name: exit $rc, expected $want; output:"; printf '%s\n' "$out" | sed 's/^/  /'
    failures=$((failures + 1))
  else
    echo "ok   $name"
  fi
}

expect() { # NAME FILE EXPECTED-CONTENT
  if [[ "$(cat "$2" 2>/dev/null)" != "$3" ]]; then
    echo "FAIL $1: $2 holds:"; sed 's/^/  /' "$2" 2>/dev/null || echo "  (nothing)"
    echo "  expected:"; printf '%s\n' "$3" | sed 's/^/  /'
    failures=$((failures + 1))
  else
    echo "ok   $1"
  fi
}

d=$(fixture pass <<'EOF'
# Fixture

```sh
crl run experiments/paper.toml --out results/paper
mkdir -p results/paper
```

```text
this is output, not run
```

<!-- ci: small --dyads 4 -->
```sh
crl run experiments/paper.toml --out results/x --dyads 50 --quiet   # a comment
crl replay results/x
```

<!-- ci: small:bench --scaling 1000 -->
<!-- ci: again -->
```sh
cargo xtask bench --scaling 1000,10000   # shorter
cargo xtask sweep --set reactive.avoid.k=2,4,8
```

<!-- ci: skip a cluster -->
```sh
false
```

```rust
fn main() {}
```
EOF
)
check "passing blocks run and a skipped block does not" 0 "$d"
expect "small replaces a flag's value, appends the others and keeps the comment" "$d/calls" \
"crl run experiments/paper.toml --out results/paper
crl run experiments/paper.toml --out results/x --dyads 4 --quiet
crl replay results/x --dyads 4
cargo xtask bench --scaling 1000 --force
cargo xtask sweep --set reactive.avoid.k=2,4,8 --force"
check "--list prints the commands after the directives" 0 "$d" --list
if grep -qF 'cargo xtask bench --scaling 1000 --force   # shorter' <<<"$out" \
  && grep -qF 'cargo xtask sweep --set reactive.avoid.k=2,4,8 --force' <<<"$out" \
  && ! grep -qF 'avoid.k=2,4,8 --force --scaling' <<<"$out"; then
  echo "ok   small:TASK changes its task's lines only, again appends --force"
else
  echo "FAIL small:TASK / again; --list printed:"; printf '%s\n' "$out" | sed 's/^/  /'
  failures=$((failures + 1))
fi
check "a second run refuses results it did not clean" 1 "$d"
check "--clean deletes them and runs again" 0 "$d" --clean
expect "the second run ran the blocks again" "$d/calls" "$(sed -n 1,5p "$d/calls")
$(sed -n 1,5p "$d/calls")"

d=$(fixture failing <<'EOF'
```sh
true
```

```sh
echo before
false
echo after >after
```
EOF
)
check "a failing block fails the script" 1 "$d"
[[ ! -e "$d/after" ]] && echo "ok   a block stops at its first failing command" \
  || { echo "FAIL the block ran on after its failing command"; failures=$((failures + 1)); }

refused() { # NAME MESSAGE, README from stdin
  local name="$1" msg="$2" d
  d=$(fixture "r$RANDOM$RANDOM" <<<"$(cat)")
  check "$name is refused" 1 "$d"
  if grep -qF "$msg" <<<"$out" && [[ ! -e "$d/ran" ]]; then
    echo "ok   $name: the refusal names it, and nothing ran"
  else
    echo "FAIL $name: output:"; printf '%s\n' "$out" | sed 's/^/  /'
    failures=$((failures + 1))
  fi
}
refused "an unknown directive" "README.md:5: unknown directive <!-- ci: smal --dyads 4 -->" <<'EOF'
```sh
touch ran
```

<!-- ci: smal --dyads 4 -->
```sh
crl run x
```
EOF
refused "a bare fence" "README.md:5: a block fenced \`\`\` without a language" <<'EOF'
```sh
touch ran
```

```
crl run x
```
EOF
refused "a skip without a reason" "unknown directive <!-- ci: skip -->" <<'EOF'
```sh
touch ran
```
<!-- ci: skip -->
```sh
crl run x
```
EOF
refused "a directive before a text block" "a ci directive before a \`\`\`text block" <<'EOF'
```sh
touch ran
```
<!-- ci: small --dyads 4 -->
```text
output
```
EOF
refused "a directive before prose" "a ci directive that is not right before a \`\`\`sh block" <<'EOF'
```sh
touch ran
```
<!-- ci: again -->
Some prose.

```sh
crl run x
```
EOF

if (( failures )); then
  echo "doc-commands-test: $failures failed" >&2
  exit 1
fi
echo "doc-commands-test: all passed"
