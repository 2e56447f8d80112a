//! The names of a results directory's files, and the small file helpers every writer shares.

use std::io::Write;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::ResultsError;

/// Write a whole file through a temporary (`NAME.part`) and a rename, synced.
pub fn write_all(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("part");
    let mut f = std::fs::File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    std::fs::rename(tmp, path)
}

pub(crate) use crl_config::digest::hex;

/// SHA-256 of a file, hex.
pub fn file_hash(path: &Path) -> Result<String, ResultsError> {
    let mut f = std::fs::File::open(path).map_err(crate::io(path))?;
    let mut h = Sha256::new();
    std::io::copy(&mut f, &mut h).map_err(crate::io(path))?;
    Ok(hex(&h.finalize()))
}

/// A path made absolute (canonical when it exists), as the manifest records the human table.
pub fn absolute(p: Option<&Path>) -> Option<PathBuf> {
    p.map(|h| std::fs::canonicalize(h).unwrap_or_else(|_| h.to_owned()))
}

/// Seconds since the Unix epoch.
pub fn now_unix() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

/// The recorded trajectories of `dir`, as manifest names (`trajectories/NAME`), sorted.
pub fn trajectory_names(dir: &Path) -> Result<Vec<String>, ResultsError> {
    let t = dir.join(crate::layout::TRAJECTORIES);
    let mut names = Vec::new();
    if t.is_dir() {
        for e in std::fs::read_dir(&t).map_err(crate::io(&t))? {
            let e = e.map_err(crate::io(&t))?;
            let f = e.file_name().to_string_lossy().into_owned();
            // A copy still under its temporary name (a merge not yet committed) counts as its
            // final name.
            let f = f.strip_suffix(".part").unwrap_or(&f);
            names.push(format!("{}/{f}", crate::layout::TRAJECTORIES));
        }
    }
    names.sort();
    names.dedup();
    Ok(names)
}
