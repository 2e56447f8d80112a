//! What the end-to-end tests of the results directory share (`results_dir.rs`, `robust.rs`,
//! `parquet.rs`):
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
    same_files(a, b, &OUTPUTS);
}

/// Assert that the two results directories hold the same bytes in every one of `files`.
pub fn same_files(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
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

/// Wait until the run writing `out` has checkpointed at least `dyads` dyads (its
/// `checkpoint.json`'s `next_dyad`), for at most a minute.
pub fn wait_for_checkpoint(out: &Path, dyads: u32) {
    let t = std::time::Instant::now();
    loop {
        let cp = std::fs::read_to_string(out.join("checkpoint.json")).unwrap_or_default();
        let next: u32 = cp
            .split("\"next_dyad\":")
            .nth(1)
            .and_then(|s| s.trim_start().split(|c: char| !c.is_ascii_digit()).next())
            .and_then(|s| s.parse().ok())
            .unwrap_or(0);
        if next >= dyads {
            return;
        }
        assert!(
            t.elapsed() < std::time::Duration::from_secs(60),
            "no checkpoint appeared in {}",
            out.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}
