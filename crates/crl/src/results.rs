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
use std::io::{BufRead, BufReader, Write};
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

fn hex(bytes: &[u8]) -> String {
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
}

impl Checkpoint {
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
    /// SHA-256 of each output file by name.
    pub files: BTreeMap<String, String>,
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

    /// A manifest for `dir`, hashing every output present.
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
    ) -> Result<Self, RunError> {
        let mut files = BTreeMap::new();
        for name in crate::run::OUTPUT_FILES {
            let p = dir.join(name);
            if p.exists() {
                files.insert(name.to_string(), file_hash(&p)?);
            }
        }
        Ok(Self {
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
        })
    }

    /// Write atomically: the last file of a complete directory.
    pub fn write(&self, dir: &Path) -> Result<(), RunError> {
        let p = Self::path(dir);
        let mut text = serde_json::to_string_pretty(self).map_err(|e| bad(&p, e.to_string()))?;
        text.push('\n');
        write_all(&p, text.as_bytes()).map_err(io(&p))
    }

    /// Read the manifest of a complete directory.
    pub fn read(dir: &Path) -> Result<Self, RunError> {
        let p = Self::path(dir);
        if !p.exists() {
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
        self.resolved_config
            .iter()
            .map(|t| {
                let exp =
                    Experiment::from_str_at(t, &p, &[]).map_err(|e| bad(&p, e.to_string()))?;
                let cond = exp
                    .conditions
                    .first()
                    .cloned()
                    .ok_or_else(|| bad(&p, "a job without a condition"))?;
                Ok(Job { exp, cond })
            })
            .collect()
    }
}

/// Re-hash every output of `dir` against its manifest. Returns the files checked.
pub fn verify(dir: &Path) -> Result<Vec<String>, RunError> {
    let m = Manifest::read(dir)?;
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
    if m.config_hash != config_hash(&m.resolved_config) {
        return Err(bad(
            &Manifest::path(dir),
            "config_hash does not match resolved_config",
        ));
    }
    Ok(checked)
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
        let data = crate::humans::read_table(t).map_err(|e| RunError::Humans(e.to_string()))?;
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

/// Write `report.md` and `summary.json` from the final CSV files, then the manifest, last.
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
    let summary = summarize_dir(dir, name, seed, jobs, humans)?;
    write_all(&dir.join("report.md"), summary.report().as_bytes()).map_err(io(dir))?;
    summary.write(dir).map_err(io(dir))?;
    let humans_abs = humans.map(|h| std::fs::canonicalize(h).unwrap_or_else(|_| h.to_owned()));
    let m = Manifest::new(
        dir,
        name,
        seed,
        threads,
        shard,
        resolved_configs(jobs),
        humans_abs,
        start_unix,
    )?;
    m.write(dir)?;
    let cp = Checkpoint::path(dir);
    if cp.exists() {
        std::fs::remove_file(&cp).map_err(io(&cp))?;
    }
    Ok(summary)
}

/// Merge shard directories into `out`: the CSV rows of every condition in shard order, then the
/// summary, report and manifest, byte-identical to a single run of the same configuration and
/// seed. Refuses shards of different configurations or seeds, and a missing, duplicated or
/// incomplete shard, naming it.
pub fn merge(out: &Path, shards: &[PathBuf], force: bool) -> Result<Summary, RunError> {
    if shards.is_empty() {
        return Err(bad(out, "no shard directories given"));
    }
    let mut manifests = Vec::new();
    for d in shards {
        manifests.push((d.clone(), Manifest::read(d)?));
    }
    let first = manifests[0].1.clone();
    let n = first.shard.count;
    let mut by_index: BTreeMap<u32, PathBuf> = BTreeMap::new();
    for (d, m) in &manifests {
        if m.config_hash != first.config_hash || m.seed != first.seed {
            return Err(bad(
                d,
                format!(
                    "configuration or seed differs from {}",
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
    if Manifest::path(out).exists() && !force {
        return Err(RunError::Exists(out.to_owned()));
    }
    std::fs::create_dir_all(out).map_err(io(out))?;
    let jobs = first.jobs(&manifests[0].0)?;
    for name in CSV_FILES {
        let target = out.join(format!("{name}.part"));
        let mut w = std::io::BufWriter::new(std::fs::File::create(&target).map_err(io(&target))?);
        let mut header_written = false;
        // Each shard's file is ordered by job, then dyad: take every job's rows shard by shard.
        let mut per_shard: Vec<BTreeMap<String, Vec<String>>> = Vec::new();
        for dir in by_index.values() {
            let p = dir.join(name);
            let f = std::fs::File::open(&p).map_err(io(&p))?;
            let mut lines = BufReader::new(f).lines();
            let header = lines
                .next()
                .transpose()
                .map_err(io(&p))?
                .unwrap_or_default();
            if !header_written {
                writeln!(w, "{header}").map_err(io(&target))?;
                header_written = true;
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
        w.flush().map_err(io(&target))?;
        drop(w);
        std::fs::rename(&target, out.join(name)).map_err(io(&target))?;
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
