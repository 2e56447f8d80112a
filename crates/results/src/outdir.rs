//! A results directory as a state machine, and the two mechanisms every command that writes one
//! uses: [`open`] ("may I write into this directory?", under an OS file lock) and [`commit`]
//! ("finish atomically").
//!
//! States, from the files present (see ARCHITECTURE.md):
//! - **fresh**: absent, empty, or holding only our own temporaries (`*.part` of an output, the
//!   lock file): nothing of value, a writer may start.
//! - **foreign**: holds files but no marker of ours; they are the user's, refused without
//!   `--force`.
//! - **running / interrupted**: `checkpoint.json` (a lock held by a live process: running).
//! - **finishing**: `manifest.json.part`, the commit record, exists: every output is written
//!   and hashed, only renames remain. Any writer that opens the directory rolls it forward.
//! - **complete**: `manifest.json`.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::ResultsError;
use crate::layout::{CSV_FILES, KNOWN_OUTPUTS};

pub use crate::layout::{CHECKPOINT, LOCK, MANIFEST, PENDING, STUDY_MANIFEST, TRAJECTORIES, part};

/// The state of a results directory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum State {
    /// Nothing of value: absent, empty, or only our temporaries.
    Fresh,
    /// Files that are not ours (their names).
    Foreign(Vec<String>),
    /// A run's checkpoint: interrupted (or running, when another process holds the lock).
    Interrupted,
    /// A finish's commit record: only renames remain.
    Finishing,
    /// A manifest.
    Complete,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ResultsError + '_ {
    move |source| ResultsError::Io {
        path: path.to_owned(),
        source,
    }
}

/// Names that only a crl writer leaves behind as temporaries: `NAME.part` of an output, of the
/// checkpoint or of the manifest, and the temporaries of [`crate::write_all`].
fn is_our_temporary(name: &str) -> bool {
    if name == LOCK
        || name == PENDING
        || name == "manifest.json.tmp"
        || crate::layout::is_write_temporary(name)
    {
        return true;
    }
    KNOWN_OUTPUTS
        .iter()
        .chain(&[CHECKPOINT, MANIFEST])
        .any(|n| {
            name == format!("{n}.part")
                || name == Path::new(n).with_extension("part").to_string_lossy()
        })
}

/// A `trajectories/` folder holding only trajectory copies under temporary names (a merge
/// that was not committed).
fn only_temporaries(t: &Path) -> Result<bool, ResultsError> {
    if !t.is_dir() {
        return Ok(false);
    }
    for e in std::fs::read_dir(t).map_err(io(t))? {
        let name = e.map_err(io(t))?.file_name().to_string_lossy().into_owned();
        let temporary = (name.contains("-dyad") && name.ends_with(".csv.part"))
            || crate::layout::is_write_temporary(&name);
        if !temporary {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The state of `dir`, from the files present.
pub fn state(dir: &Path) -> Result<State, ResultsError> {
    if !dir.exists() {
        return Ok(State::Fresh);
    }
    if !dir.is_dir() {
        return Err(ResultsError::Io {
            path: dir.to_owned(),
            source: std::io::Error::other("exists and is not a directory"),
        });
    }
    if dir.join(MANIFEST).exists() {
        return Ok(State::Complete);
    }
    if dir.join(PENDING).exists() {
        return Ok(State::Finishing);
    }
    if dir.join(CHECKPOINT).exists() {
        return Ok(State::Interrupted);
    }
    let mut foreign = Vec::new();
    for e in std::fs::read_dir(dir).map_err(io(dir))? {
        let e = e.map_err(io(dir))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let temporary =
            is_our_temporary(&name) || (name == TRAJECTORIES && only_temporaries(&e.path())?);
        if !temporary {
            foreign.push(name);
        }
    }
    foreign.sort();
    Ok(if foreign.is_empty() {
        State::Fresh
    } else {
        State::Foreign(foreign)
    })
}

/// An OS lock on a results directory, released when dropped or when the process dies.
#[derive(Debug)]
pub struct Lock {
    _file: File,
}

/// Take the lock of `dir` (creating `dir`), or refuse if another process holds it.
pub fn lock(dir: &Path) -> Result<Lock, ResultsError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let p = dir.join(LOCK);
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&p)
        .map_err(io(&p))?;
    match f.try_lock() {
        Ok(()) => Ok(Lock { _file: f }),
        Err(std::fs::TryLockError::WouldBlock) => Err(ResultsError::Busy(dir.to_owned())),
        Err(std::fs::TryLockError::Error(e)) => Err(io(&p)(e)),
    }
}

/// Whether `p` is a symbolic link (not followed).
fn is_link(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink())
}

/// Whether `name` is a name crl writes, removes or locks in a results directory.
fn is_ours(name: &str) -> bool {
    is_our_temporary(name)
        || KNOWN_OUTPUTS.contains(&name)
        || name == CHECKPOINT
        || name == MANIFEST
        || name == TRAJECTORIES
        || name == STUDY_MANIFEST
}

/// The entries of `dir` under a name of ours that are symbolic links (and the links among a
/// real `trajectories/` folder's files): crl never writes, truncates or deletes through one.
pub fn links(dir: &Path) -> Result<Vec<String>, ResultsError> {
    let mut out = Vec::new();
    if !dir.is_dir() {
        return Ok(out);
    }
    for e in std::fs::read_dir(dir).map_err(io(dir))? {
        let e = e.map_err(io(dir))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if is_ours(&name) && is_link(&e.path()) {
            out.push(name);
        }
    }
    let t = dir.join(TRAJECTORIES);
    if t.is_dir() && !is_link(&t) {
        for e in std::fs::read_dir(&t).map_err(io(&t))? {
            let e = e.map_err(io(&t))?;
            if is_link(&e.path()) {
                out.push(format!(
                    "{TRAJECTORIES}/{}",
                    e.file_name().to_string_lossy()
                ));
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Refuse the symbolic links of [`links`], or with `remove` delete them as links (their
/// targets are left alone).
fn no_links(dir: &Path, remove: bool) -> Result<(), ResultsError> {
    let found = links(dir)?;
    if found.is_empty() {
        return Ok(());
    }
    if !remove {
        return Err(ResultsError::Invalid {
            path: dir.to_owned(),
            message: format!(
                "holds symbolic links under names crl writes ({}); crl never writes or deletes through a link: remove them, or pass --force to remove the links (their targets are left alone)",
                found.join(", ")
            ),
        });
    }
    for name in found {
        let p = dir.join(&name);
        std::fs::remove_file(&p).map_err(io(&p))?;
    }
    sync_dir(dir)
}

/// What a command means to do with a directory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Intent {
    /// Overwrite existing results, or write among the user's files.
    pub force: bool,
    /// Carry on from an interrupted run (only `crl run`).
    pub resume: bool,
}

fn refuse(dir: &Path, st: &State, intent: Intent) -> Result<(), ResultsError> {
    if intent.force {
        return Ok(());
    }
    match st {
        State::Foreign(files) => Err(ResultsError::Foreign {
            dir: dir.to_owned(),
            files: files.join(", "),
        }),
        State::Interrupted if !intent.resume => Err(ResultsError::Interrupted(dir.to_owned())),
        State::Complete if !intent.resume => Err(ResultsError::Exists(dir.to_owned())),
        _ => Ok(()),
    }
}

/// May I write into `dir`? Refuses, before creating anything, a directory holding the user's
/// files, results or an interrupted run that `intent` does not allow to touch; then takes the
/// lock, rolls an interrupted finish forward, and returns the lock and the state under it.
pub fn open(dir: &Path, intent: Intent) -> Result<(Lock, State), ResultsError> {
    // A link under one of our names would carry a write or a delete out of the directory;
    // --force (starting over) removes the links themselves.
    no_links(dir, intent.force && !intent.resume)?;
    // Where a lock file exists, a live writer is reported as such before anything else.
    let lock = if dir.join(LOCK).exists() {
        lock(dir)?
    } else {
        let before = state(dir)?;
        refuse(dir, &before, intent)?;
        lock(dir)?
    };
    let mut st = state(dir)?;
    if st == State::Finishing {
        match roll_forward(dir) {
            Ok(()) => st = State::Complete,
            // Replacing it anyway: a damaged finish is cleared like anything else of ours.
            Err(_) if intent.force && !intent.resume => {}
            Err(e) => return Err(e),
        }
    }
    if st == State::Complete && dir.join(CHECKPOINT).exists() {
        // The tail of a roll-forward killed before it removed the checkpoint.
        let cp = dir.join(CHECKPOINT);
        std::fs::remove_file(&cp).map_err(io(&cp))?;
    }
    refuse(dir, &st, intent)?;
    Ok((lock, st))
}

/// Remove every output of ours from `dir` (outputs, their temporaries, checkpoint, manifest,
/// commit record, recorded trajectories), leaving the user's other files alone.
pub fn clear(dir: &Path) -> Result<(), ResultsError> {
    if !dir.exists() {
        return Ok(());
    }
    // The markers of completion first: killed halfway, the directory never looks complete with
    // some of its files gone (what is left is refused until cleared again with --force).
    for m in [STUDY_MANIFEST, MANIFEST, PENDING] {
        let p = dir.join(m);
        if p.exists() || is_link(&p) {
            std::fs::remove_file(&p).map_err(io(&p))?;
        }
    }
    sync_dir(dir)?;
    for e in std::fs::read_dir(dir).map_err(io(dir))? {
        let e = e.map_err(io(dir))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let ours = (is_our_temporary(&name) && name != LOCK)
            || KNOWN_OUTPUTS.contains(&name.as_str())
            || name == CHECKPOINT
            || name == MANIFEST;
        // A link is removed as a link (`remove_file` never follows one); a folder of the
        // user's under one of our names is left alone.
        if ours && !e.file_type().map_err(io(dir))?.is_dir() {
            let p = e.path();
            std::fs::remove_file(&p).map_err(io(&p))?;
        }
    }
    let t = dir.join(TRAJECTORIES);
    if is_link(&t) {
        // Never into the folder a link names: the link goes, its target stays as it is.
        std::fs::remove_file(&t).map_err(io(&t))?;
    } else if t.is_dir() {
        for e in std::fs::read_dir(&t).map_err(io(&t))? {
            let e = e.map_err(io(&t))?;
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            let ours = (name.contains("-dyad")
                && (name.ends_with(".csv") || name.ends_with(".part")))
                || crate::layout::is_write_temporary(&name);
            if ours && !e.file_type().map_err(io(&t))?.is_dir() {
                std::fs::remove_file(&p).map_err(io(&p))?;
            }
        }
        // Only if nothing of the user's is left in it.
        let _ = std::fs::remove_dir(&t);
    }
    sync_dir(dir)
}

/// May a command write the single file `path` (a replay page, a human table)? Never over a file
/// of a results directory (an output, a manifest, a checkpoint, a temporary, the lock, a
/// recorded trajectory), and over any other existing file only with `force`.
pub fn may_write_file(path: &Path, force: bool) -> Result<(), ResultsError> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned();
    let results_dir = |d: &Path| {
        matches!(
            state(d),
            Ok(State::Complete | State::Interrupted | State::Finishing)
        )
    };
    let in_trajectories = parent.file_name().is_some_and(|n| n == TRAJECTORIES)
        && parent.parent().is_some_and(results_dir);
    let ours = KNOWN_OUTPUTS.contains(&name.as_str())
        || is_our_temporary(&name)
        || name == MANIFEST
        || name == CHECKPOINT;
    let refuse = |why: String| ResultsError::Io {
        path: path.to_owned(),
        source: std::io::Error::other(why),
    };
    if path.is_dir() {
        return Err(refuse("is a directory; name the file to write".into()));
    }
    if in_trajectories || (ours && results_dir(&parent)) {
        return Err(refuse(format!(
            "is a file of the results directory {}; write elsewhere",
            parent.display()
        )));
    }
    if path.exists() && !force {
        return Err(refuse("exists; pass --force to overwrite it".into()));
    }
    Ok(())
}

/// A path as absolute as can be known: canonical where it exists, else its existing parent's
/// canonical form joined with its name (so `out/x` compares equal before `out` is made).
fn resolved(p: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    match (p.parent(), p.file_name()) {
        (Some(parent), Some(name)) => {
            let parent = if parent.as_os_str().is_empty() {
                Path::new(".")
            } else {
                parent
            };
            resolved(parent).join(name)
        }
        _ => std::path::absolute(p).unwrap_or_else(|_| p.to_owned()),
    }
}

/// [`may_write_file`] for a single file written beside the results `results` a command is
/// about to write: also never one of the names those results will have, though the directory
/// does not hold them yet (`crl humans --out hx --table hx/dyads.csv`).
pub fn may_write_file_beside(path: &Path, force: bool, results: &Path) -> Result<(), ResultsError> {
    may_write_file(path, force)?;
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned();
    let inside = resolved(&parent) == resolved(results);
    let under_trajectories = parent.file_name().is_some_and(|n| n == TRAJECTORIES)
        && parent
            .parent()
            .is_some_and(|p| resolved(p) == resolved(results));
    if (inside && is_ours(&name)) || under_trajectories {
        return Err(ResultsError::Io {
            path: path.to_owned(),
            source: std::io::Error::other(format!(
                "is a file of the results this command writes into {}; write elsewhere",
                results.display()
            )),
        });
    }
    Ok(())
}

/// Make renames and creations in `dir` durable.
pub fn sync_dir(dir: &Path) -> Result<(), ResultsError> {
    // Opening a directory for fsync works on Unix; elsewhere it is not needed for atomicity.
    if cfg!(unix) {
        File::open(dir)
            .and_then(|f| f.sync_all())
            .map_err(io(dir))?;
    }
    Ok(())
}

/// A named point of the finish where a test may inject a failure: the environment variable
/// `CRL_FAULT=abort:POINT` aborts the process there (as a kill -9 would), `CRL_FAULT=fail:POINT`
/// fails there as a full disk would, `CRL_FAULT=panic:POINT` panics there (as a bug would: the
/// binary's panic hook must turn it into one line and exit code 2). Unset, it costs one look-up
/// per point.
pub fn fault(point: &str) -> std::io::Result<()> {
    static FAULT: std::sync::OnceLock<Option<String>> = std::sync::OnceLock::new();
    let f = FAULT.get_or_init(|| std::env::var("CRL_FAULT").ok());
    match f.as_deref().and_then(|f| f.split_once(':')) {
        Some(("abort", p)) if p == point => std::process::abort(),
        Some(("panic", p)) if p == point => panic!("injected at {point}"),
        Some(("fail", p)) if p == point => Err(std::io::Error::new(
            std::io::ErrorKind::StorageFull,
            format!("no space left on device (injected at {point})"),
        )),
        _ => Ok(()),
    }
}

/// Write `bytes` to `path` durably (the file is created or replaced, then synced).
pub fn write_synced(path: &Path, bytes: &[u8]) -> Result<(), ResultsError> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    fault(&name).map_err(io(path))?;
    let mut f = File::create(path).map_err(io(path))?;
    f.write_all(bytes).map_err(io(path))?;
    f.sync_all().map_err(io(path))
}

/// Finish atomically: `outputs` (names in `dir`) are complete as `NAME.part` (trajectories
/// under their own names); `manifest` is the JSON of the manifest that lists their hashes. The
/// manifest is first written as the commit record [`PENDING`] (itself through a temporary and a
/// rename, so it is whole or absent), then [`roll_forward`] renames every output into place and
/// the record to `manifest.json`, last. Killed before the record exists, the directory is still
/// interrupted (its checkpoint is intact); killed after, any writer completes the renames.
pub fn commit(dir: &Path, manifest: &[u8]) -> Result<(), ResultsError> {
    let tmp = dir.join("manifest.json.tmp");
    write_synced(&tmp, manifest)?;
    let p = dir.join(PENDING);
    std::fs::rename(&tmp, &p).map_err(io(&p))?;
    sync_dir(dir)?;
    fault("committed").map_err(io(&p))?;
    roll_forward(dir)
}

/// Complete a committed finish: rename every output listed in the commit record whose
/// temporary is still there, check that each listed output is in place, then rename the record
/// to `manifest.json` and drop the checkpoint.
pub fn roll_forward(dir: &Path) -> Result<(), ResultsError> {
    let p = dir.join(PENDING);
    let text = std::fs::read_to_string(&p).map_err(io(&p))?;
    let m: crate::manifest::Manifest =
        serde_json::from_str(&text).map_err(|e| ResultsError::Io {
            path: p.clone(),
            source: std::io::Error::other(format!("not a manifest: {e}")),
        })?;
    for name in m.files.keys() {
        let from = part(dir, name);
        let to = dir.join(name);
        if from.exists() {
            std::fs::rename(&from, &to).map_err(io(&from))?;
            fault(&format!("renamed:{name}")).map_err(io(&to))?;
        } else if !to.exists() {
            return Err(ResultsError::Io {
                path: to,
                source: std::io::Error::other(
                    "listed in the commit record but missing: the directory is damaged; rerun with --force",
                ),
            });
        }
    }
    // A run finished to Parquet journalled CSV: the journal goes before the directory is
    // complete, so a complete directory holds no temporary.
    for name in CSV_FILES {
        let journal = part(dir, name);
        if !m.files.contains_key(name) && journal.exists() {
            std::fs::remove_file(&journal).map_err(io(&journal))?;
        }
    }
    sync_dir(dir)?;
    std::fs::rename(&p, dir.join(MANIFEST)).map_err(io(&p))?;
    let cp = dir.join(CHECKPOINT);
    if cp.exists() {
        std::fs::remove_file(&cp).map_err(io(&cp))?;
    }
    sync_dir(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("crl-outdir-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn states_follow_the_files_present() {
        let d = tmp("states");
        assert_eq!(state(&d).unwrap(), State::Fresh);
        std::fs::create_dir_all(&d).unwrap();
        assert_eq!(state(&d).unwrap(), State::Fresh);
        std::fs::write(d.join(LOCK), "").unwrap();
        std::fs::write(d.join("rounds.csv.part"), "x").unwrap();
        std::fs::write(d.join("checkpoint.part"), "x").unwrap();
        assert_eq!(state(&d).unwrap(), State::Fresh);
        std::fs::write(d.join("report.md"), "mine").unwrap();
        assert_eq!(state(&d).unwrap(), State::Foreign(vec!["report.md".into()]));
        std::fs::write(d.join(CHECKPOINT), "{}").unwrap();
        assert_eq!(state(&d).unwrap(), State::Interrupted);
        std::fs::write(d.join(PENDING), "{}").unwrap();
        assert_eq!(state(&d).unwrap(), State::Finishing);
        std::fs::write(d.join(MANIFEST), "{}").unwrap();
        assert_eq!(state(&d).unwrap(), State::Complete);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn an_uncommitted_merges_trajectory_copies_are_temporaries() {
        let d = tmp("traj-temps");
        std::fs::create_dir_all(d.join(TRAJECTORIES)).unwrap();
        std::fs::write(d.join("rounds.csv.part"), "x").unwrap();
        std::fs::write(d.join("manifest.json.tmp"), "x").unwrap();
        std::fs::write(d.join(TRAJECTORIES).join("c-dyad1.csv.part"), "x").unwrap();
        assert_eq!(state(&d).unwrap(), State::Fresh);
        std::fs::write(d.join(TRAJECTORIES).join("c-dyad2.csv"), "x").unwrap();
        assert_eq!(
            state(&d).unwrap(),
            State::Foreign(vec![TRAJECTORIES.into()])
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_damaged_commit_record_is_refused_unless_replaced_with_force() {
        let d = tmp("damaged");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join(PENDING), "{ not json").unwrap();
        let no = Intent {
            force: false,
            resume: true,
        };
        let e = open(&d, no).unwrap_err().to_string();
        assert!(e.contains("not a manifest"), "{e}");
        let (_l, st) = open(
            &d,
            Intent {
                force: true,
                resume: false,
            },
        )
        .unwrap();
        assert_eq!(st, State::Finishing);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn open_refuses_the_users_files_without_writing_anything() {
        let d = tmp("foreign");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("rounds.csv"), "mine").unwrap();
        let no = Intent {
            force: false,
            resume: false,
        };
        let e = open(&d, no).unwrap_err().to_string();
        assert!(e.contains("rounds.csv") && e.contains("--force"), "{e}");
        assert!(!d.join(LOCK).exists(), "a refusal must create nothing");
        let e = open(&d, Intent { resume: true, ..no }).unwrap_err();
        assert!(matches!(e, ResultsError::Foreign { .. }));
        let (_l, st) = open(&d, Intent { force: true, ..no }).unwrap();
        assert_eq!(st, State::Foreign(vec!["rounds.csv".into()]));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_held_lock_refuses_a_second_writer_and_dies_with_it() {
        let d = tmp("lock");
        let l = lock(&d).unwrap();
        assert!(matches!(lock(&d), Err(ResultsError::Busy(_))));
        drop(l);
        // The file stays; the lock does not.
        assert!(d.join(LOCK).exists());
        let _again = lock(&d).unwrap();
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn clear_removes_ours_and_keeps_the_users() {
        let d = tmp("clear");
        std::fs::create_dir_all(d.join(TRAJECTORIES)).unwrap();
        for f in [
            "rounds.csv",
            "summary.json",
            MANIFEST,
            CHECKPOINT,
            "dyads.csv.part",
        ] {
            std::fs::write(d.join(f), "x").unwrap();
        }
        std::fs::write(d.join(TRAJECTORIES).join("a-dyad0.csv"), "x").unwrap();
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        clear(&d).unwrap();
        let left: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(left, vec!["notes.txt".to_string()]);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
