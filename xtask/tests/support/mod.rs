//! What the kill-and-resume tests of the resumable studies share (`calibrate.rs`,
//! `sensitivity.rs`): a scratch folder, a study run whole, the same study killed with SIGKILL
//! part-way and run again to its end, and the bytes of their files.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A fresh, empty folder under the system's temporary one, named by the test.
pub fn scratch(prefix: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `experiments/ablation.toml` of this repository.
pub fn ablation() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/ablation.toml")
}

/// The bytes of `p`, or a panic naming it.
pub fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The runs of a study's `out/runs` that have written their journal `file`.
pub fn journals(out: &Path, file: &str) -> usize {
    std::fs::read_dir(out.join("runs"))
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| e.path().join(file).exists())
                .count()
        })
        .unwrap_or(0)
}

/// Run `c`, which must succeed: its standard output.
pub fn succeeds(c: &mut Command) -> String {
    let st = c.output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    String::from_utf8_lossy(&st.stdout).into_owned()
}

/// A study run whole and the same study killed and resumed.
pub struct Resumed {
    /// The uninterrupted study's folder.
    pub whole: PathBuf,
    /// The killed and resumed study's folder.
    pub cut: PathBuf,
    /// The uninterrupted study's standard output.
    pub first: String,
    /// The resumed study's standard output.
    pub again: String,
    /// The runs with a journal when the study was killed.
    pub done: usize,
}

/// Run `study(out)` whole into `dir/whole`; then into `dir/cut`, killed with SIGKILL once
/// three runs have written their `journal` (its `finished` file not yet written), and run
/// again to its end. The caller compares their files.
pub fn kill_and_resume(
    dir: &Path,
    study: impl Fn(&Path) -> Command,
    journal: &str,
    finished: &str,
) -> Resumed {
    let whole = dir.join("whole");
    let first = succeeds(&mut study(&whole));
    let cut = dir.join("cut");
    let mut child = study(&cut).spawn().unwrap();
    let t0 = Instant::now();
    while journals(&cut, journal) < 3 && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(
        !cut.join(finished).exists(),
        "the study finished before it could be killed"
    );
    let done = journals(&cut, journal);
    let again = succeeds(&mut study(&cut));
    Resumed {
        whole,
        cut,
        first,
        again,
        done,
    }
}

/// Assert that `rel` has the same bytes in both folders of `r`.
pub fn same(r: &Resumed, rel: &str) {
    assert_eq!(read(&r.whole.join(rel)), read(&r.cut.join(rel)), "{rel}");
}
