//! What the end-to-end tests of the results directory share (`results_dir.rs`, `robust.rs`):
//! the binary, the repository's experiment files, scratch folders, the outputs of a run and
//! their comparison.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `crl` binary of this build.
pub fn crl() -> Command {
    Command::new(env!("CARGO_BIN_EXE_crl"))
}

/// `experiments/NAME.toml` of this repository.
pub fn experiment(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../experiments/{name}.toml"))
}

/// A scratch path under the system's temporary folder, named by the test file and the test,
/// removed if a previous run left it.
pub fn tmp(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Standard output, then standard error.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The output of a command that must succeed.
pub fn ok(o: Output) -> Output {
    assert!(o.status.success(), "{}", text(&o));
    o
}

/// `crl run CONFIG --out OUT --quiet EXTRA...`.
pub fn run(config: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = crl();
    c.args([
        "run",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ])
    .args(extra);
    c
}

/// The files of a run whose bytes every way of running must give alike.
pub const OUTPUTS: [&str; 5] = [
    "rounds.csv",
    "dyads.csv",
    "policies.csv",
    "summary.json",
    "report.md",
];

/// Assert that the two results directories hold the same bytes in every one of [`OUTPUTS`].
pub fn same_outputs(a: &Path, b: &Path) {
    for f in OUTPUTS {
        let x = std::fs::read(a.join(f)).unwrap_or_else(|e| panic!("{}: {e}", a.join(f).display()));
        let y = std::fs::read(b.join(f)).unwrap_or_else(|e| panic!("{}: {e}", b.join(f).display()));
        assert!(
            x == y,
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}
