//! `crl merge`: shard directories into one, byte-identical to a single run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::schema::{DyadRow, PolicyRow, RoundRow, header};
use crate::summary::Summary;
use crate::{
    Format, Manifest, ResultsError, Shard, TABLES, bad, csv_err, finish, io, now_unix, verify,
};
use crl_config::plan::Job;

/// A row of one condition.
trait OfCondition: Serialize + DeserializeOwned + Default {
    fn condition(&self) -> &str;
}

impl OfCondition for RoundRow<'_> {
    fn condition(&self) -> &str {
        &self.condition
    }
}

impl OfCondition for DyadRow<'_> {
    fn condition(&self) -> &str {
        &self.condition
    }
}

impl OfCondition for PolicyRow<'_> {
    fn condition(&self) -> &str {
        &self.condition
    }
}

/// Merge table `stem` of the shards (in shard order, each in its own format) into `out` as the
/// CSV journal `stem.csv.part`, read and written in its schema type `T`: each shard's file is
/// ordered by job, then dyad, so every job's rows are taken shard by shard. Streamed: one
/// reader per shard is open at once and one row of each is held, so memory does not grow with
/// the shards' size.
fn merge_file<T: OfCondition + 'static>(
    out: &Path,
    shards: &[(&PathBuf, Format)],
    stem: &str,
    jobs: &[Job],
) -> Result<(), ResultsError> {
    let target = crate::layout::part(out, &Format::Csv.file(stem));
    let want = header::<T>();
    // Per shard: its file, its rows, and the next row not yet written.
    let mut readers: Vec<(PathBuf, super::format::Rows<T>, Option<T>)> = Vec::new();
    for (dir, format) in shards {
        let p = dir.join(format.file(stem));
        if *format == Format::Csv {
            let mut r = csv::Reader::from_path(&p).map_err(csv_err(&p))?;
            let h = r.byte_headers().map_err(csv_err(&p))?;
            let mut line = h.iter().collect::<Vec<_>>().join(&b","[..]);
            line.push(b'\n');
            if line != want {
                return Err(bad(&p, "its header is not the header crl writes"));
            }
        }
        let mut rows = super::rows::<T>(&p)?;
        let next = rows.next().transpose()?;
        readers.push((p, rows, next));
    }
    let mut file = std::io::BufWriter::new(std::fs::File::create(&target).map_err(io(&target))?);
    // The header even when no shard has a row.
    std::io::Write::write_all(&mut file, &want).map_err(io(&target))?;
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(file);
    for j in jobs {
        for (_, rows, next) in &mut readers {
            while let Some(row) = next.take_if(|r| r.condition() == j.cond.name) {
                w.serialize(&row).map_err(csv_err(&target))?;
                *next = rows.next().transpose()?;
            }
        }
    }
    // Every row belongs to a job, in the jobs' order (verified with each shard).
    if let Some((p, _, Some(row))) = readers.iter().find(|(_, _, n)| n.is_some()) {
        return Err(bad(
            p,
            format!(
                "a row of condition `{}` out of the configuration's order",
                row.condition()
            ),
        ));
    }
    let f = w
        .into_inner()
        .map_err(|e| bad(&target, e.to_string()))?
        .into_inner()
        .map_err(|e| io(&target)(e.into_error()))?;
    f.sync_all().map_err(io(&target))
}

/// Merge shard directories into `out`: the CSV rows of every condition in shard order, then the
/// summary, report and manifest, byte-identical to a single run of the same configuration and
/// seed. Every shard is verified first ([`verify`]: its hashes, its conditions, every dyad of
/// its slice); shards of different configurations or seeds, and a missing, duplicated or
/// incomplete shard, are refused, naming it. `out` is opened as every results directory is
/// ([`crate::outdir::open`]) and may not be one of the shards. The shards may be of either
/// format; the merge is written in the first shard's (see [`merge_as`] to choose).
pub fn merge(out: &Path, shards: &[PathBuf], force: bool) -> Result<Summary, ResultsError> {
    merge_as(out, shards, force, None)
}

/// [`merge`], written in `format` (`None`: the first shard's format).
pub fn merge_as(
    out: &Path,
    shards: &[PathBuf],
    force: bool,
    format: Option<Format>,
) -> Result<Summary, ResultsError> {
    if shards.is_empty() {
        return Err(bad(out, "no shard directories given"));
    }
    if let Ok(o) = std::fs::canonicalize(out) {
        for d in shards {
            if std::fs::canonicalize(d).is_ok_and(|s| s == o) {
                return Err(bad(
                    out,
                    "is one of the shards; merge into another directory",
                ));
            }
        }
    }
    // Each shard's lock, held while it is read: no writer can start in a shard under the merge,
    // and a shard a writer holds is refused. A shard on a read-only file system has no writer.
    let mut locks = Vec::new();
    let mut locked = std::collections::BTreeSet::new();
    for d in shards {
        // A shard named twice is locked once (and refused below as given twice).
        let canonical = std::fs::canonicalize(d).unwrap_or_else(|_| d.clone());
        if d.is_dir() && locked.insert(canonical) {
            match crate::outdir::lock(d) {
                Ok(l) => locks.push(l),
                Err(ResultsError::Io { source, .. })
                    if matches!(
                        source.kind(),
                        std::io::ErrorKind::PermissionDenied
                            | std::io::ErrorKind::ReadOnlyFilesystem
                    ) => {}
                Err(e) => return Err(e),
            }
        }
    }
    let mut manifests = Vec::new();
    for d in shards {
        verify(d).map_err(|e| bad(d, format!("not a valid shard: {e}")))?;
        manifests.push((d.clone(), Manifest::read(d)?));
    }
    let first = manifests[0].1.clone();
    if first.resolved_config.is_empty() {
        return Err(bad(
            &manifests[0].0,
            "holds human results, not a run's shard",
        ));
    }
    let n = first.shard.count;
    let mut by_index: BTreeMap<u32, PathBuf> = BTreeMap::new();
    for (d, m) in &manifests {
        if m.config_hash != first.config_hash
            || m.seed != first.seed
            || m.humans_table != first.humans_table
        {
            return Err(bad(
                d,
                format!(
                    "configuration, human table or seed differs from {}",
                    manifests[0].0.display()
                ),
            ));
        }
        if m.shard.count != n {
            return Err(bad(
                d,
                format!(
                    "is shard {} but {} is of {n}",
                    m.shard,
                    manifests[0].0.display()
                ),
            ));
        }
        if let Some(prev) = by_index.insert(m.shard.index, d.clone()) {
            return Err(bad(
                d,
                format!("shard {} is given twice (also {})", m.shard, prev.display()),
            ));
        }
    }
    let missing: Vec<String> = (1..=n)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(bad(out, format!("missing shard(s) {}", missing.join(", "))));
    }
    let (_lock, _) = crate::outdir::open(
        out,
        crate::outdir::Intent {
            force,
            resume: false,
        },
    )?;
    crate::outdir::clear(out)?;
    let jobs = first.jobs(&manifests[0].0)?;
    let format_of: BTreeMap<&PathBuf, Format> = manifests
        .iter()
        .map(|(d, m)| (d, Format::of_listed(m.files.keys())))
        .collect();
    let shard_dirs: Vec<(&PathBuf, Format)> = by_index
        .values()
        .map(|d| (d, format_of.get(d).copied().unwrap_or_default()))
        .collect();
    merge_file::<RoundRow>(out, &shard_dirs, TABLES[0], &jobs)?;
    merge_file::<DyadRow>(out, &shard_dirs, TABLES[1], &jobs)?;
    merge_file::<PolicyRow>(out, &shard_dirs, TABLES[2], &jobs)?;
    // Recorded trajectories come along.
    for (dir, m) in &manifests {
        for t in m.files.keys().filter(|k| k.starts_with("trajectories/")) {
            // Under a temporary name until the commit renames it.
            let to = crate::layout::part(out, t);
            let parent = to.parent().unwrap_or(out);
            std::fs::create_dir_all(parent).map_err(io(parent))?;
            std::fs::copy(dir.join(t), &to).map_err(io(&to))?;
        }
    }
    finish(
        out,
        &first.experiment,
        first.seed,
        &jobs,
        first.humans_table.as_deref(),
        first.threads,
        Shard::ALL,
        now_unix(),
        format.unwrap_or_else(|| Format::of_listed(first.files.keys())),
    )
}
