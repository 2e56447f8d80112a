//! A results directory as a unit: one schema per output file ([`schema`]), the writer of a
//! run's CSV files ([`writer`]), trajectories ([`trajectory`]), the checkpoint for resuming
//! ([`checkpoint`]), the manifest ([`manifest`]), shards ([`shard`]) and their [`merge`],
//! the Parquet format of the tables ([`format`]),
//! [`verify`], and the summary computed from the files themselves ([`summarize`]).
//!
//! One code path makes every `summary.json`: [`summarize()`] reads `rounds.csv` and
//! `dyads.csv` back. A single run, a resumed run and a merge of shards therefore give the same
//! bytes by construction, not by care.
//!
//! A directory is complete when it has `manifest.json`, which is written last; until then the
//! CSV files carry a `.part` suffix and a `checkpoint.json` records how far they are valid.
//!
//! Arrows point one way: [`schema`] and [`files`] import nothing of this module; the others
//! import them; nothing here imports `crate::run`.

use std::path::{Path, PathBuf};

pub mod checkpoint;
pub(crate) mod digest;
pub mod files;
pub mod format;
pub mod manifest;
pub mod merge;
pub mod schema;
pub mod shard;
pub mod summarize;
pub mod trajectory;
pub mod verify;
pub mod writer;

pub use checkpoint::Checkpoint;
pub(crate) use files::hex;
pub use files::{
    CSV_FILES, HUMANS_FILES, KNOWN_OUTPUTS, OUTPUT_FILES, absolute, file_hash, now_unix,
    trajectory_names, trajectory_path, write_all,
};
pub use format::{Format, PARQUET_FILES, TABLES, UnknownFormat, rows};
pub use manifest::Manifest;
pub use merge::{merge, merge_as};
pub use shard::{Shard, ShardParseError};
pub use summarize::{accumulate, finish, summarize, summarize_dir, write_humans};
pub use trajectory::{Trajectory, TrajectoryError, read_trajectory};
pub use verify::verify;

pub use crate::plan::{config_hash, resolved_configs};

/// What can go wrong reading or writing a results directory.
#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    /// A file or directory could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A CSV file could not be read or written (its line is in the message).
    #[error("{path}: {source}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: csv::Error,
    },
    /// A file or directory is not what crl writes there (or what the command needs).
    #[error("{path}: {message}")]
    Invalid {
        /// The file or directory.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A Parquet file could not be read or written.
    #[error("{path}: {source}")]
    Parquet {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: ::parquet::errors::ParquetError,
    },
    /// A file's SHA-256 is not the one its manifest records.
    #[error("{path}: SHA-256 {got} does not match the manifest's {want}")]
    HashMismatch {
        /// The file.
        path: PathBuf,
        /// Its hash.
        got: String,
        /// The manifest's.
        want: String,
    },
    /// The output directory already holds results.
    #[error(
        "{0}: already holds results; pass --force to overwrite (or --resume to finish an interrupted run)"
    )]
    Exists(PathBuf),
    /// A run cannot be resumed.
    #[error("cannot resume: {0}")]
    Resume(String),
    /// The output directory holds an interrupted run, and the command did not ask to resume it.
    #[error(
        "{0}: holds an interrupted run; to finish it, repeat the `crl run` that made it with --resume added; to start over instead, pass --force"
    )]
    Interrupted(PathBuf),
    /// Another process holds the lock of the output directory.
    #[error(
        "{0}: another crl command is writing into this directory (it holds the lock); wait for it or choose another --out"
    )]
    Busy(PathBuf),
    /// The output directory holds files that are not crl results.
    #[error(
        "{dir}: holds files that are not crl results ({files}); choose another directory, or pass --force to write among them (files of the same names are replaced)"
    )]
    Foreign {
        /// The directory.
        dir: PathBuf,
        /// The user's files, comma-separated.
        files: String,
    },
    /// The human table could not be read.
    #[error("human data: {0}")]
    Humans(#[from] crate::humans::HumanDataError),
    /// A trajectory file could not be read.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ResultsError + '_ {
    move |source| ResultsError::Io {
        path: path.to_owned(),
        source,
    }
}

pub(crate) fn csv_err(path: &Path) -> impl FnOnce(csv::Error) -> ResultsError + '_ {
    move |source| ResultsError::Csv {
        path: path.to_owned(),
        source,
    }
}

pub(crate) fn bad(path: &Path, msg: impl Into<String>) -> ResultsError {
    ResultsError::Invalid {
        path: path.to_owned(),
        message: msg.into(),
    }
}
