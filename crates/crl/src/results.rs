//! A results directory as a unit: its summary computed from the CSV files themselves, its
//! manifest, its checkpoint for resuming, merging shards, and verifying hashes.
//!
//! One code path makes every `summary.json`: [`summarize`] reads `rounds.csv` and `dyads.csv`
//! back. A single run, a resumed run and a merge of shards therefore give the same bytes by
//! construction, not by care.
//!
//! A directory is complete when it has `manifest.json`, which is written last; until then the
//! CSV files carry a `.part` suffix and a `checkpoint.json` records how far they are valid.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};

use crl_game::TimeoutKind;
use crl_metrics::{Code, DyadStability};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::config::{ConditionSection, Experiment};
use crate::run::{Job, RunError, write_all};
use crate::score::ConditionAccumulator;
use crate::summary::{ConditionSummary, Summary};

/// The CSV outputs, in write order.
pub const CSV_FILES: [&str; 3] = ["rounds.csv", "dyads.csv", "policies.csv"];

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_owned(),
        source,
    }
}

fn bad(path: &Path, msg: impl Into<String>) -> RunError {
    RunError::Io {
        path: path.to_owned(),
        source: std::io::Error::other(msg.into()),
    }
}

/// Which slice of every condition's dyads a run covers: shard `index` (1-based) of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based index.
    pub index: u32,
    /// Number of shards.
    pub count: u32,
}

impl Shard {
    /// The whole run.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parse `I/N` with `1 <= I <= N`.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let err = || format!("--shard {s}: expected I/N with 1 <= I <= N, for example 2/3");
        let (i, n) = s.split_once('/').ok_or_else(err)?;
        let (index, count) = (
            i.trim().parse().map_err(|_| err())?,
            n.trim().parse().map_err(|_| err())?,
        );
        if index == 0 || count == 0 || index > count {
            return Err(err());
        }
        Ok(Shard { index, count })
    }

    /// The dyads of a condition with `dyads` dyads that this shard runs: a contiguous slice,
    /// `[(I-1) D / N, I D / N)`.
    pub fn range(&self, dyads: u32) -> std::ops::Range<u32> {
        let d = dyads as u64;
        let lo = (self.index as u64 - 1) * d / self.count as u64;
        let hi = self.index as u64 * d / self.count as u64;
        lo as u32..hi as u32
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The resolved configuration of a list of jobs: one experiment file per job with that job's
/// condition alone, every default filled in.
pub fn resolved_configs(jobs: &[Job]) -> Vec<String> {
    jobs.iter()
        .map(|j| {
            let mut e = j.exp.clone();
            e.conditions = vec![j.cond.clone()];
            e.to_toml()
        })
        .collect()
}

/// SHA-256 of the resolved configuration, hex.
pub fn config_hash(configs: &[String]) -> String {
    let mut h = Sha256::new();
    for c in configs {
        h.update(c.as_bytes());
        h.update([0u8]);
    }
    hex(&h.finalize())
}

/// Bytes as lowercase hex.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of a file, hex.
pub fn file_hash(path: &Path) -> Result<String, RunError> {
    let mut f = std::fs::File::open(path).map_err(io(path))?;
    let mut h = Sha256::new();
    std::io::copy(&mut f, &mut h).map_err(io(path))?;
    Ok(hex(&h.finalize()))
}

/// `checkpoint.json`: how far the `.part` files of an interrupted run are valid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Hash of the resolved configuration the files belong to.
    pub config_hash: String,
    /// Seed.
    pub seed: u64,
    /// Shard.
    pub shard: Shard,
    /// Index of the job in progress.
    pub job: usize,
    /// Next dyad of that job.
    pub next_dyad: u32,
    /// Valid length in bytes of each `.part` file, in [`CSV_FILES`] order.
    pub lengths: [u64; 3],
    /// SHA-256 of those valid bytes of each `.part` file.
    #[serde(default)]
    pub hashes: [String; 3],
    /// SHA-256 of the checkpoint's other fields (as JSON with `digest` empty): an edited or
    /// damaged checkpoint is refused.
    #[serde(default)]
    pub digest: String,
}

impl Checkpoint {
    /// A sealed checkpoint.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        config_hash: &str,
        seed: u64,
        shard: Shard,
        job: usize,
        next_dyad: u32,
        lengths: [u64; 3],
        hashes: [String; 3],
    ) -> Self {
        let mut c = Self {
            config_hash: config_hash.into(),
            seed,
            shard,
            job,
            next_dyad,
            lengths,
            hashes,
            digest: String::new(),
        };
        c.digest = c.compute_digest();
        c
    }

    /// The digest the checkpoint's fields give.
    pub fn compute_digest(&self) -> String {
        let mut c = self.clone();
        c.digest.clear();
        hex(&Sha256::digest(serde_json::to_vec(&c).unwrap_or_default()))
    }

    /// Refuse a checkpoint that cannot describe the `.part` files of these jobs in `dir`:
    /// edited, a job or dyad out of range, or more valid bytes than a file holds. The bytes
    /// themselves are checked against [`Checkpoint::hashes`] when the run reopens the files.
    pub fn validate(&self, dir: &Path, jobs: &[Job], shard: Shard) -> Result<(), RunError> {
        let p = Self::path(dir);
        let damaged = |what: String| {
            RunError::Resume(format!(
                "{}: {what}; the checkpoint is damaged: rerun with --force to start over",
                p.display()
            ))
        };
        if self.digest != self.compute_digest() {
            return Err(damaged(
                "its digest does not match its contents (it was edited)".into(),
            ));
        }
        if self.job > jobs.len() {
            return Err(damaged(format!(
                "job {} is out of range: the run has {} conditions",
                self.job,
                jobs.len()
            )));
        }
        if let Some(j) = jobs.get(self.job) {
            let r = shard.range(j.cond.dyads);
            if self.next_dyad < r.start || self.next_dyad > r.end {
                return Err(damaged(format!(
                    "next_dyad {} is outside dyads {}..{} of condition `{}` in shard {shard}",
                    self.next_dyad, r.start, r.end, j.cond.name
                )));
            }
        }
        for (name, &len) in CSV_FILES.iter().zip(&self.lengths) {
            let f = crate::outdir::part(dir, name);
            let have = std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0);
            if len > have {
                return Err(damaged(format!(
                    "lengths: {} holds {have} bytes, fewer than the {len} it says are valid",
                    f.display()
                )));
            }
        }
        // The valid bytes must hold exactly the dyads before (job, next_dyad): their rows in
        // dyads.csv, their rounds in rounds.csv, their policies in policies.csv.
        let done: u64 = jobs
            .iter()
            .take(self.job)
            .map(|j| shard.range(j.cond.dyads).len() as u64)
            .sum::<u64>()
            + jobs
                .get(self.job)
                .map(|j| (self.next_dyad - shard.range(j.cond.dyads).start) as u64)
                .unwrap_or(0);
        // Streamed: the files can be large.
        let prefix = |i: usize| -> Result<BufReader<std::io::Take<std::fs::File>>, RunError> {
            let p = crate::outdir::part(dir, CSV_FILES[i]);
            let f = std::fs::File::open(&p).map_err(io(&p))?;
            Ok(BufReader::new(f.take(self.lengths[i])))
        };
        let lines = |i: usize| -> Result<u64, RunError> {
            let p = crate::outdir::part(dir, CSV_FILES[i]);
            let mut r = prefix(i)?;
            let mut n = 0u64;
            loop {
                let buf = r.fill_buf().map_err(io(&p))?;
                if buf.is_empty() {
                    break;
                }
                n += buf.iter().filter(|&&c| c == b'\n').count() as u64;
                let k = buf.len();
                r.consume(k);
            }
            // Not counting the header.
            Ok(n.saturating_sub(1))
        };
        let mut r = csv::Reader::from_reader(prefix(1)?);
        let (mut n, mut rounds) = (0u64, 0u64);
        for row in r.deserialize::<DyadKey>() {
            let k = row.map_err(|e| damaged(format!("dyads.csv.part: {e}")))?;
            n += 1;
            rounds += k.rounds;
        }
        let policies = lines(2)?;
        let round_rows = lines(0)?;
        let per_dyad = 2 * crl_adaptive::State::ALL.len() as u64;
        if n != done || round_rows != rounds || policies != per_dyad * done {
            return Err(damaged(format!(
                "it says {done} dyads are written, but the valid bytes hold {n} dyads, {round_rows} rounds of their {rounds} and {policies} policy rows of their {}",
                per_dyad * done
            )));
        }
        Ok(())
    }

    /// Path in a results directory.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join("checkpoint.json")
    }
    /// Write atomically.
    pub fn write(&self, dir: &Path) -> Result<(), RunError> {
        let p = Self::path(dir);
        let text = serde_json::to_string_pretty(self).map_err(|e| bad(&p, e.to_string()))?;
        write_all(&p, text.as_bytes()).map_err(io(&p))
    }
    /// Read, if present.
    pub fn read(dir: &Path) -> Result<Option<Self>, RunError> {
        let p = Self::path(dir);
        if !p.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&p).map_err(io(&p))?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| bad(&p, format!("not a checkpoint: {e}")))
    }
}

/// `manifest.json`: what made a results directory, and the hash of every output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Crate version of the `crl` that wrote it.
    pub crl_version: String,
    /// Git commit of the working directory, when known.
    pub git_commit: Option<String>,
    /// Experiment name.
    pub experiment: String,
    /// Seed.
    pub seed: u64,
    /// Worker threads (results do not depend on it).
    pub threads: usize,
    /// Shard.
    pub shard: Shard,
    /// SHA-256 of the resolved configuration.
    pub config_hash: String,
    /// The resolved configuration: one TOML document per job.
    pub resolved_config: Vec<String>,
    /// The human table compared with, if any (absolute path).
    pub humans_table: Option<PathBuf>,
    /// Start, seconds since the Unix epoch (UTC).
    pub start_unix: u64,
    /// End, seconds since the Unix epoch (UTC).
    pub end_unix: u64,
    /// Host name.
    pub host: String,
    /// SHA-256 of each output file by name (recorded trajectories as `trajectories/NAME`).
    pub files: BTreeMap<String, String>,
    /// SHA-256 of every other field (the manifest as JSON with `digest` empty): an edited seed,
    /// shard, name, human table or file list is refused by `crl verify`.
    #[serde(default)]
    pub digest: String,
}

/// A path made absolute (canonical when it exists), as the manifest records the human table.
pub fn absolute(p: Option<&Path>) -> Option<PathBuf> {
    p.map(|h| std::fs::canonicalize(h).unwrap_or_else(|_| h.to_owned()))
}

/// The recorded trajectories of `dir`, as manifest names (`trajectories/NAME`), sorted.
pub fn trajectory_names(dir: &Path) -> Result<Vec<String>, RunError> {
    let t = dir.join(crate::outdir::TRAJECTORIES);
    let mut names = Vec::new();
    if t.is_dir() {
        for e in std::fs::read_dir(&t).map_err(io(&t))? {
            let e = e.map_err(io(&t))?;
            let f = e.file_name().to_string_lossy().into_owned();
            // A copy still under its temporary name (a merge not yet committed) counts as its
            // final name.
            let f = f.strip_suffix(".part").unwrap_or(&f);
            names.push(format!("{}/{f}", crate::outdir::TRAJECTORIES));
        }
    }
    names.sort();
    names.dedup();
    Ok(names)
}

/// Seconds since the Unix epoch.
pub fn now_unix() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
}

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

fn git_commit() -> Option<String> {
    let o = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .stderr(std::process::Stdio::null())
        .output()
        .ok()?;
    if !o.status.success() {
        return None;
    }
    let s = String::from_utf8(o.stdout).ok()?.trim().to_string();
    (s.len() == 40).then_some(s)
}

impl Manifest {
    /// Path in a results directory.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join("manifest.json")
    }

    /// A sealed manifest for `dir` listing `outputs`, each hashed from its `NAME.part` when
    /// that is present (before the commit renames it), else from `NAME`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        dir: &Path,
        experiment: &str,
        seed: u64,
        threads: usize,
        shard: Shard,
        configs: Vec<String>,
        humans_table: Option<PathBuf>,
        start_unix: u64,
        outputs: &[String],
    ) -> Result<Self, RunError> {
        let mut files = BTreeMap::new();
        for name in outputs {
            let p = crate::outdir::part(dir, name);
            let p = if p.exists() { p } else { dir.join(name) };
            files.insert(name.clone(), file_hash(&p)?);
        }
        let mut m = Self {
            crl_version: env!("CARGO_PKG_VERSION").into(),
            git_commit: git_commit(),
            experiment: experiment.into(),
            seed,
            threads,
            shard,
            config_hash: config_hash(&configs),
            resolved_config: configs,
            humans_table,
            start_unix,
            end_unix: now_unix(),
            host: host(),
            files,
            digest: String::new(),
        };
        m.digest = m.compute_digest();
        Ok(m)
    }

    /// The digest the manifest's fields give.
    pub fn compute_digest(&self) -> String {
        let mut c = self.clone();
        c.digest.clear();
        hex(&Sha256::digest(serde_json::to_vec(&c).unwrap_or_default()))
    }

    /// The manifest as the bytes of `manifest.json`.
    pub fn to_json(&self) -> Result<Vec<u8>, RunError> {
        let mut text = serde_json::to_string_pretty(self)
            .map_err(|e| bad(Path::new(crate::outdir::MANIFEST), e.to_string()))?;
        text.push('\n');
        Ok(text.into_bytes())
    }

    /// Read the manifest of a complete directory.
    pub fn read(dir: &Path) -> Result<Self, RunError> {
        let p = Self::path(dir);
        if !p.exists() {
            if dir.join(crate::outdir::PENDING).exists() {
                return Err(bad(
                    dir,
                    "no manifest.json: its finish was interrupted after every output was written; any crl command writing into it (for example the same `crl run` with --resume) completes it",
                ));
            }
            return Err(bad(
                dir,
                "no manifest.json: the directory is incomplete (interrupted, or not a results directory)",
            ));
        }
        let text = std::fs::read_to_string(&p).map_err(io(&p))?;
        serde_json::from_str(&text).map_err(|e| bad(&p, format!("not a manifest: {e}")))
    }

    /// The jobs the manifest describes.
    pub fn jobs(&self, dir: &Path) -> Result<Vec<Job>, RunError> {
        let p = Self::path(dir);
        // Each job's configuration holds its own condition only, so a `baseline` names a
        // condition of another job: each is read on its own, and validated with all conditions.
        let jobs = self
            .resolved_config
            .iter()
            .map(|t| {
                let exp = Experiment::from_resolved(t, &p).map_err(|e| bad(&p, e.to_string()))?;
                let cond = exp
                    .conditions
                    .first()
                    .cloned()
                    .ok_or_else(|| bad(&p, "a job without a condition"))?;
                Ok(Job { exp, cond })
            })
            .collect::<Result<Vec<Job>, RunError>>()?;
        if let Some(first) = jobs.first() {
            let mut all = first.exp.clone();
            all.conditions = jobs.iter().map(|j| j.cond.clone()).collect();
            all.validate(&p).map_err(|e| bad(&p, e.to_string()))?;
        }
        Ok(jobs)
    }
}

/// Re-check a results directory against its manifest: the manifest itself (its digest, so no
/// field was edited, and every output it must list), the SHA-256 of every listed file, no
/// recorded trajectory left unlisted, and for a run the rows themselves: every condition of
/// the configuration, every dyad of the manifest's shard exactly once and in order with its
/// seed, and each dyad's rounds and policies. Returns the files checked.
pub fn verify(dir: &Path) -> Result<Vec<String>, RunError> {
    let m = Manifest::read(dir)?;
    let mp = Manifest::path(dir);
    if m.digest != m.compute_digest() {
        return Err(bad(
            &mp,
            "its digest does not match its contents: the manifest was edited or damaged",
        ));
    }
    if m.config_hash != config_hash(&m.resolved_config) {
        return Err(bad(&mp, "config_hash does not match resolved_config"));
    }
    let required: &[&str] = if m.resolved_config.is_empty() {
        &HUMANS_FILES
    } else {
        &crate::run::OUTPUT_FILES
    };
    for r in required {
        if !m.files.contains_key(*r) {
            return Err(bad(&mp, format!("lists no `{r}`: an entry was removed")));
        }
    }
    for name in m.files.keys() {
        let known = required.contains(&name.as_str())
            || name
                .strip_prefix("trajectories/")
                .is_some_and(|t| !t.is_empty() && !t.contains('/') && !t.contains(".."));
        if !known {
            return Err(bad(
                &mp,
                format!("lists `{name}`, which is not an output of crl"),
            ));
        }
    }
    for t in trajectory_names(dir)? {
        if !m.files.contains_key(&t) {
            return Err(bad(
                &dir.join(&t),
                "is not in the manifest (left from another run?)",
            ));
        }
    }
    let mut checked = Vec::new();
    for (name, want) in &m.files {
        let p = dir.join(name);
        if !p.exists() {
            return Err(bad(&p, "listed in the manifest but missing"));
        }
        let got = file_hash(&p)?;
        if &got != want {
            return Err(bad(
                &p,
                format!("SHA-256 {got} does not match the manifest's {want}"),
            ));
        }
        checked.push(name.clone());
    }
    if !m.resolved_config.is_empty() {
        check_rows(dir, &m)?;
    }
    Ok(checked)
}

/// The outputs of `crl humans`.
pub const HUMANS_FILES: [&str; 2] = ["report.md", "summary.json"];

#[derive(Deserialize)]
struct DyadKey {
    condition: String,
    dyad: u32,
    seed: u64,
    rounds: u64,
}

#[derive(Deserialize)]
struct RowKey {
    condition: String,
    dyad: u32,
}

/// Rows of a file grouped by (condition, dyad) in file order, with their counts; a key seen
/// again after another is refused (a file is ordered by condition, then dyad).
fn groups(p: &Path) -> Result<Vec<(String, u32, u64)>, RunError> {
    let mut r = csv::Reader::from_path(p).map_err(|e| bad(p, e.to_string()))?;
    let mut out: Vec<(String, u32, u64)> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (i, row) in r.deserialize::<RowKey>().enumerate() {
        let k = row.map_err(|e| bad(p, e.to_string()))?;
        match out.last_mut() {
            Some(last) if last.0 == k.condition && last.1 == k.dyad => last.2 += 1,
            _ => {
                if !seen.insert((k.condition.clone(), k.dyad)) {
                    return Err(bad(
                        p,
                        format!(
                            "line {}: rows of condition `{}` dyad {} are split",
                            i + 2,
                            k.condition,
                            k.dyad
                        ),
                    ));
                }
                out.push((k.condition, k.dyad, 1));
            }
        }
    }
    Ok(out)
}

/// The rows of a run's CSV files against its manifest (see [`verify`]).
fn check_rows(dir: &Path, m: &Manifest) -> Result<(), RunError> {
    let mp = Manifest::path(dir);
    let jobs = m.jobs(dir)?;
    let mut expected: Vec<(&str, u32)> = Vec::new();
    for j in &jobs {
        if j.exp.experiment.seed != m.seed || j.exp.experiment.name != m.experiment {
            return Err(bad(
                &mp,
                format!(
                    "seed {} or experiment `{}` differs from its resolved configuration's",
                    m.seed, m.experiment
                ),
            ));
        }
        for d in m.shard.range(j.cond.dyads) {
            expected.push((j.cond.name.as_str(), d));
        }
    }
    let headers = crate::run::csv_headers();
    for (name, h) in CSV_FILES.iter().zip(&headers) {
        let p = dir.join(name);
        let mut first = Vec::with_capacity(h.len());
        let f = std::fs::File::open(&p).map_err(io(&p))?;
        BufReader::new(f)
            .take(h.len() as u64)
            .read_to_end(&mut first)
            .map_err(io(&p))?;
        if &first != h {
            return Err(bad(&p, "its header is not the header crl writes"));
        }
    }
    let dp = dir.join("dyads.csv");
    let mut r = csv::Reader::from_path(&dp).map_err(|e| bad(&dp, e.to_string()))?;
    let mut rounds_of = Vec::with_capacity(expected.len());
    for (i, row) in r.deserialize::<DyadKey>().enumerate() {
        let k = row.map_err(|e| bad(&dp, e.to_string()))?;
        let Some(&(c, d)) = expected.get(i) else {
            return Err(bad(
                &dp,
                format!(
                    "line {}: condition `{}` dyad {} is beyond the {} dyads of shard {}",
                    i + 2,
                    k.condition,
                    k.dyad,
                    expected.len(),
                    m.shard
                ),
            ));
        };
        if k.condition != c || k.dyad != d {
            return Err(bad(
                &dp,
                format!(
                    "line {}: expected condition `{c}` dyad {d}, found condition `{}` dyad {}",
                    i + 2,
                    k.condition,
                    k.dyad
                ),
            ));
        }
        if k.seed != crate::seed::dyad_seed(m.seed, c, d as u64) {
            return Err(bad(
                &dp,
                format!(
                    "line {}: the seed of `{c}` dyad {d} is not the one seed {} gives",
                    i + 2,
                    m.seed
                ),
            ));
        }
        rounds_of.push(k.rounds);
    }
    if rounds_of.len() < expected.len() {
        let (c, d) = expected[rounds_of.len()];
        return Err(bad(
            &dp,
            format!(
                "has {} dyads, shard {} has {}: condition `{c}` dyad {d} is missing",
                rounds_of.len(),
                m.shard,
                expected.len()
            ),
        ));
    }
    let per_dyad_policies = 2 * crl_adaptive::State::ALL.len() as u64;
    for (name, want) in [
        ("rounds.csv", None),
        ("policies.csv", Some(per_dyad_policies)),
    ] {
        let p = dir.join(name);
        let g = groups(&p)?;
        let got: Vec<(&str, u32)> = g.iter().map(|(c, d, _)| (c.as_str(), *d)).collect();
        // Dyads with no counted round have no rows in rounds.csv.
        let want_keys: Vec<(&str, u32)> = expected
            .iter()
            .zip(&rounds_of)
            .filter(|(_, n)| want.is_some() || **n > 0)
            .map(|(k, _)| *k)
            .collect();
        if got != want_keys {
            let at = got
                .iter()
                .zip(&want_keys)
                .position(|(a, b)| a != b)
                .unwrap_or(got.len().min(want_keys.len()));
            let what = match (got.get(at), want_keys.get(at)) {
                (Some(g), Some(w)) => format!(
                    "condition `{}` dyad {} where `{}` dyad {} belongs",
                    g.0, g.1, w.0, w.1
                ),
                (None, Some(w)) => format!("condition `{}` dyad {} is missing", w.0, w.1),
                (Some(g), None) => format!("condition `{}` dyad {} is extra", g.0, g.1),
                (None, None) => "differs".into(),
            };
            return Err(bad(
                &p,
                format!("does not cover the dyads of dyads.csv: {what}"),
            ));
        }
        let wants: Vec<u64> = match want {
            Some(n) => vec![n; want_keys.len()],
            None => rounds_of.iter().copied().filter(|n| *n > 0).collect(),
        };
        for ((c, d, n), w) in g.iter().zip(wants) {
            if *n != w {
                return Err(bad(
                    &p,
                    format!("condition `{c}` dyad {d} has {n} rows, not {w}"),
                ));
            }
        }
    }
    Ok(())
}

/// The rows of `rounds.csv` and `dyads.csv` the summary needs.
#[derive(Deserialize)]
struct RoundIn {
    condition: String,
    dyad: u32,
    outcome: String,
    direction: String,
    timeout: bool,
    timeout_kind: String,
}

#[derive(Deserialize)]
struct DyadIn {
    condition: String,
    efficiency: f64,
    fairness: f64,
    reliance_1: f64,
    reliance_2: f64,
    timeouts: u64,
    replays: u64,
}

/// Rebuild every job's accumulator from the CSV files of a directory (`rounds` and `dyads` are
/// the paths, `.part` or final).
pub fn accumulate(
    rounds: &Path,
    dyads: &Path,
    jobs: &[Job],
) -> Result<Vec<ConditionAccumulator>, RunError> {
    let index: BTreeMap<&str, usize> = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| (j.cond.name.as_str(), i))
        .collect();
    let mut accs = vec![ConditionAccumulator::default(); jobs.len()];
    let find = |p: &Path, c: &str| {
        index
            .get(c)
            .copied()
            .ok_or_else(|| bad(p, format!("condition `{c}` is not in the configuration")))
    };
    let mut r = csv::Reader::from_path(dyads).map_err(|e| bad(dyads, e.to_string()))?;
    for row in r.deserialize::<DyadIn>() {
        let d = row.map_err(|e| bad(dyads, e.to_string()))?;
        let a = &mut accs[find(dyads, &d.condition)?];
        a.efficiency.push(d.efficiency);
        a.fairness.push(d.fairness);
        a.reliance.push(d.reliance_1);
        a.reliance.push(d.reliance_2);
        a.timeouts += d.timeouts;
        a.replays += d.replays;
    }
    // Stability from the per-round codes, dyad by dyad.
    let mut r = csv::Reader::from_path(rounds).map_err(|e| bad(rounds, e.to_string()))?;
    let mut cur: Option<(usize, u32)> = None;
    let (mut out, mut dir) = (Vec::new(), Vec::new());
    let flush = |key: Option<(usize, u32)>,
                 out: &mut Vec<Code>,
                 dir: &mut Vec<Code>,
                 accs: &mut Vec<ConditionAccumulator>| {
        if let Some((j, _)) = key {
            let s = DyadStability::new(out, dir);
            accs[j].stability.extend_from_slice(&s.values);
            if s.encoding == crl_metrics::Encoding::Direction {
                accs[j].direction_kept += 1;
            }
        }
        out.clear();
        dir.clear();
    };
    for row in r.deserialize::<RoundIn>() {
        let row = row.map_err(|e| bad(rounds, e.to_string()))?;
        let key = (find(rounds, &row.condition)?, row.dyad);
        if cur != Some(key) {
            flush(cur, &mut out, &mut dir, &mut accs);
            cur = Some(key);
        }
        let code =
            |s: &str| Code::parse(s).ok_or_else(|| bad(rounds, format!("code `{s}`: A, B or T")));
        out.push(code(&row.outcome)?);
        dir.push(code(&row.direction)?);
        let a = &mut accs[key.0];
        match (row.timeout, TimeoutKind::parse(&row.timeout_kind)) {
            (true, Some(TimeoutKind::Escape)) => a.escapes += 1,
            (true, Some(TimeoutKind::Standoff)) => a.standoffs += 1,
            (false, None) if row.timeout_kind.is_empty() => {}
            _ => {
                return Err(bad(
                    rounds,
                    format!(
                        "timeout {} with timeout_kind `{}`: a timed-out round is `escape` or `standoff`, any other round empty",
                        row.timeout, row.timeout_kind
                    ),
                ));
            }
        }
    }
    flush(cur, &mut out, &mut dir, &mut accs);
    Ok(accs)
}

/// The summary of a directory's CSV files (and the human comparison), the one code path for
/// every `summary.json`.
pub fn summarize(
    name: &str,
    seed: u64,
    jobs: &[Job],
    rounds: &Path,
    dyads: &Path,
    humans: Option<&Path>,
) -> Result<Summary, RunError> {
    let accs = accumulate(rounds, dyads, jobs)?;
    let conditions = jobs
        .iter()
        .zip(&accs)
        .map(|(j, a)| ConditionSummary::new(&j.cond, j.exp.learners_for(&j.cond), a))
        .collect();
    let conds: Vec<ConditionSection> = jobs.iter().map(|j| j.cond.clone()).collect();
    let mut summary = Summary::new(name, seed, conditions);
    summary.add_model_tests(&conds, &accs);
    if let Some(t) = humans {
        let data = crate::humans::read_table(t)?;
        let (hsum, haccs) = crate::humans::summarise(&data);
        summary.add_human_tests(&conds, &accs, &hsum, &haccs);
        summary.conditions.extend(hsum);
    }
    Ok(summary)
}

/// [`summarize`] of the final `rounds.csv` and `dyads.csv` of a results directory.
pub fn summarize_dir(
    dir: &Path,
    name: &str,
    seed: u64,
    jobs: &[Job],
    humans: Option<&Path>,
) -> Result<Summary, RunError> {
    summarize(
        name,
        seed,
        jobs,
        &dir.join("rounds.csv"),
        &dir.join("dyads.csv"),
        humans,
    )
}

/// Finish a run atomically: `rounds.csv`, `dyads.csv` and `policies.csv` are complete as
/// `.part` files; the summary is computed from them, `report.md.part` and
/// `summary.json.part` are written beside them, and [`crate::outdir::commit`] writes the
/// manifest as the commit record and renames everything into place, `manifest.json` last.
#[allow(clippy::too_many_arguments)]
pub fn finish(
    dir: &Path,
    name: &str,
    seed: u64,
    jobs: &[Job],
    humans: Option<&Path>,
    threads: usize,
    shard: Shard,
    start_unix: u64,
) -> Result<Summary, RunError> {
    use crate::outdir::{part, write_synced};
    let summary = summarize(
        name,
        seed,
        jobs,
        &part(dir, "rounds.csv"),
        &part(dir, "dyads.csv"),
        humans,
    )?;
    write_synced(&part(dir, "report.md"), summary.report().as_bytes())?;
    write_synced(&part(dir, "summary.json"), &summary_json(&summary)?)?;
    let mut outputs: Vec<String> = crate::run::OUTPUT_FILES.map(String::from).to_vec();
    outputs.extend(trajectory_names(dir)?);
    let m = Manifest::new(
        dir,
        name,
        seed,
        threads,
        shard,
        resolved_configs(jobs),
        absolute(humans),
        start_unix,
        &outputs,
    )?;
    crate::outdir::commit(dir, &m.to_json()?)?;
    Ok(summary)
}

fn summary_json(s: &Summary) -> Result<Vec<u8>, RunError> {
    let mut text = serde_json::to_string_pretty(s)
        .map_err(|e| bad(Path::new("summary.json"), e.to_string()))?;
    text.push('\n');
    Ok(text.into_bytes())
}

/// Write the results of `crl humans` into `dir` the way every results directory is written:
/// under the directory's lock, refusing the user's files or existing results without `force`,
/// and finished atomically with a manifest (`data` is recorded as its human table).
pub fn write_humans(
    dir: &Path,
    summary: &Summary,
    data: &Path,
    force: bool,
) -> Result<(), RunError> {
    use crate::outdir::{Intent, part, write_synced};
    let (_lock, _) = crate::outdir::open(
        dir,
        Intent {
            force,
            resume: false,
        },
    )?;
    crate::outdir::clear(dir)?;
    write_synced(&part(dir, "report.md"), summary.report().as_bytes())?;
    write_synced(&part(dir, "summary.json"), &summary_json(summary)?)?;
    let outputs = HUMANS_FILES.map(String::from);
    let m = Manifest::new(
        dir,
        "humans",
        0,
        1,
        Shard::ALL,
        Vec::new(),
        absolute(Some(data)),
        now_unix(),
        &outputs,
    )?;
    crate::outdir::commit(dir, &m.to_json()?)
}

/// Merge shard directories into `out`: the CSV rows of every condition in shard order, then the
/// summary, report and manifest, byte-identical to a single run of the same configuration and
/// seed. Every shard is verified first ([`verify`]: its hashes, its conditions, every dyad of
/// its slice); shards of different configurations or seeds, and a missing, duplicated or
/// incomplete shard, are refused, naming it. `out` is opened as every results directory is
/// ([`crate::outdir::open`]) and may not be one of the shards.
pub fn merge(out: &Path, shards: &[PathBuf], force: bool) -> Result<Summary, RunError> {
    if shards.is_empty() {
        return Err(bad(out, "no shard directories given"));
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
    let (_lock, _) = crate::outdir::open(
        out,
        crate::outdir::Intent {
            force,
            resume: false,
        },
    )?;
    crate::outdir::clear(out)?;
    let jobs = first.jobs(&manifests[0].0)?;
    for name in CSV_FILES {
        let target = crate::outdir::part(out, name);
        let file = std::fs::File::create(&target).map_err(io(&target))?;
        let mut w = std::io::BufWriter::new(file);
        let mut header: Option<(String, &PathBuf)> = None;
        // Each shard's file is ordered by job, then dyad: take every job's rows shard by shard.
        let mut per_shard: Vec<BTreeMap<String, Vec<String>>> = Vec::new();
        for dir in by_index.values() {
            let p = dir.join(name);
            let f = std::fs::File::open(&p).map_err(io(&p))?;
            let mut lines = BufReader::new(f).lines();
            let h = lines
                .next()
                .transpose()
                .map_err(io(&p))?
                .unwrap_or_default();
            match &header {
                None => {
                    writeln!(w, "{h}").map_err(io(&target))?;
                    header = Some((h, dir));
                }
                Some((first_h, first_dir)) if *first_h != h => {
                    return Err(bad(
                        &p,
                        format!("its header differs from {}", first_dir.join(name).display()),
                    ));
                }
                Some(_) => {}
            }
            let mut rows: BTreeMap<String, Vec<String>> = BTreeMap::new();
            for line in lines {
                let line = line.map_err(io(&p))?;
                let cond = line.split(',').next().unwrap_or_default().to_string();
                rows.entry(cond).or_default().push(line);
            }
            per_shard.push(rows);
        }
        for j in &jobs {
            for rows in &per_shard {
                for line in rows.get(&j.cond.name).into_iter().flatten() {
                    writeln!(w, "{line}").map_err(io(&target))?;
                }
            }
        }
        let f = w.into_inner().map_err(|e| io(&target)(e.into_error()))?;
        f.sync_all().map_err(io(&target))?;
    }
    // Recorded trajectories come along.
    for (dir, m) in &manifests {
        for t in m.files.keys().filter(|k| k.starts_with("trajectories/")) {
            // Under a temporary name until the commit renames it.
            let to = crate::outdir::part(out, t);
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
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_dyads() {
        for d in [0u32, 1, 7, 50, 101] {
            for n in 1..6 {
                let mut all = Vec::new();
                for i in 1..=n {
                    all.extend(Shard { index: i, count: n }.range(d));
                }
                assert_eq!(all, (0..d).collect::<Vec<_>>(), "{d} dyads in {n} shards");
            }
        }
        assert_eq!(Shard::parse("2/3"), Ok(Shard { index: 2, count: 3 }));
        for bad in ["0/3", "4/3", "a/b", "3", "1/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn escapes_and_standoffs_are_counted_from_rounds_csv() {
        let exp = Experiment::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml"),
            &[],
        )
        .unwrap();
        let jobs = crate::run::jobs_of(&exp);
        let dir = std::env::temp_dir().join(format!("crl-results-kinds-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (rounds, dyads) = (dir.join("rounds.csv"), dir.join("dyads.csv"));
        let head = "condition,dyad,round,high_at,action_1,action_2,state_1,state_2,payoff_1,payoff_2,outcome,direction,steps,replays,timeout,timeout_kind\n";
        let row = |c: &str, d: u32, r: u32, timeout: bool, kind: &str| {
            format!("{c},{d},{r},top,none,none,tie,tie,0,0,T,T,9,0,{timeout},{kind}\n")
        };
        let mut text = head.to_string();
        text += &row("high-dynamic", 0, 1, true, "escape");
        text += &row("high-dynamic", 0, 2, true, "escape");
        text += &row("high-dynamic", 0, 3, false, "");
        text += &row("high-dynamic", 1, 1, true, "standoff");
        text += &row("low-dynamic", 0, 1, true, "escape");
        std::fs::write(&rounds, &text).unwrap();
        std::fs::write(
            &dyads,
            "condition,efficiency,fairness,reliance_1,reliance_2,timeouts,replays\n\
             high-dynamic,0,1,0,0,2,0\nhigh-dynamic,0,1,0,0,1,0\nlow-dynamic,0,1,0,0,1,0\n",
        )
        .unwrap();
        let accs = accumulate(&rounds, &dyads, &jobs).unwrap();
        let at = |name: &str| &accs[jobs.iter().position(|j| j.cond.name == name).unwrap()];
        let kinds = |name: &str| (at(name).timeouts, at(name).escapes, at(name).standoffs);
        assert_eq!(kinds("high-dynamic"), (3, 2, 1));
        assert_eq!(kinds("low-dynamic"), (1, 1, 0));
        assert_eq!(kinds("high-ballistic"), (0, 0, 0));
        // A kind on a round that did not time out, none on one that did, or an unknown word.
        for (timeout, kind) in [(false, "escape"), (true, ""), (true, "stand-off")] {
            std::fs::write(
                &rounds,
                format!("{head}{}", row("high-dynamic", 0, 1, timeout, kind)),
            )
            .unwrap();
            let e = accumulate(&rounds, &dyads, &jobs).unwrap_err().to_string();
            assert!(
                e.contains("rounds.csv") && e.contains("`escape` or `standoff`"),
                "{e}"
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
