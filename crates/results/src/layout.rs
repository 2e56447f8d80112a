//! The names of a results directory's files: a leaf that the state machine ([`crate::outdir`])
//! and every reader and writer of the files share, so none imports another for a name.

use std::path::{Path, PathBuf};

/// The lock file: an OS lock (`File::try_lock`) on it is held while a command writes. The lock
/// dies with its process, so a file left by a killed run never blocks a later one.
pub const LOCK: &str = ".crl.lock";
/// The checkpoint of a running or interrupted run.
pub const CHECKPOINT: &str = "checkpoint.json";
/// The manifest of a complete directory, written last.
pub const MANIFEST: &str = "manifest.json";
/// The commit record of a finish: the manifest, before its outputs are renamed into place.
pub const PENDING: &str = "manifest.json.part";
/// Where recorded trajectories go.
pub const TRAJECTORIES: &str = "trajectories";
/// A study's manifest of its side files and figures ([`crate::StudyManifest`]), removed with
/// the run's markers when a directory is cleared.
pub const STUDY_MANIFEST: &str = "study.json";

/// How every temporary of [`crate::write_all`] ends.
pub const TEMPORARY_SUFFIX: &str = ".crl-tmp";

/// Whether `name` is a temporary of [`crate::write_all`]: `.NAME.PID-N.crl-tmp`.
pub fn is_write_temporary(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(TEMPORARY_SUFFIX)
}

/// The CSV outputs of a run, in write order.
pub const CSV_FILES: [&str; 3] = ["rounds.csv", "dyads.csv", "policies.csv"];

/// Result files of a run, in the order they are written.
pub const OUTPUT_FILES: [&str; 5] = [
    "rounds.csv",
    "dyads.csv",
    "policies.csv",
    "report.md",
    "summary.json",
];

/// Every name a run's output may have in either format (the [`OUTPUT_FILES`] and the
/// [`crate::PARQUET_FILES`]): what a writer counts as its own in a directory.
pub const KNOWN_OUTPUTS: [&str; 8] = [
    "rounds.csv",
    "dyads.csv",
    "policies.csv",
    "report.md",
    "summary.json",
    "rounds.parquet",
    "dyads.parquet",
    "policies.parquet",
];

/// The outputs of `crl humans`.
pub const HUMANS_FILES: [&str; 3] = ["dyads.csv", "report.md", "summary.json"];

/// Where the recorded trajectory of a dyad is written.
pub fn trajectory_path(out: &Path, condition: &str, dyad: u32) -> PathBuf {
    out.join(TRAJECTORIES)
        .join(format!("{condition}-dyad{dyad}.csv"))
}

/// The temporary of an output name: `NAME.part`.
pub fn part(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.part"))
}
