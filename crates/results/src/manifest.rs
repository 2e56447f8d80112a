//! `manifest.json`: what made a results directory, and the SHA-256 of every output; written
//! last, it is the commit record of the directory.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::{ResultsError, Shard, bad, config_hash, file_hash, hex, io, now_unix};
use crl_config::config::Experiment;
use crl_config::plan::Job;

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
    ) -> Result<Self, ResultsError> {
        let mut files = BTreeMap::new();
        for name in outputs {
            let p = crate::layout::part(dir, name);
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
    pub fn to_json(&self) -> Result<Vec<u8>, ResultsError> {
        let mut text = serde_json::to_string_pretty(self)
            .map_err(|e| bad(Path::new(crate::layout::MANIFEST), e.to_string()))?;
        text.push('\n');
        Ok(text.into_bytes())
    }

    /// Read the manifest of a complete directory.
    pub fn read(dir: &Path) -> Result<Self, ResultsError> {
        let p = Self::path(dir);
        if !p.exists() {
            if dir.join(crate::layout::PENDING).exists() {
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
    pub fn jobs(&self, dir: &Path) -> Result<Vec<Job>, ResultsError> {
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
            .collect::<Result<Vec<Job>, ResultsError>>()?;
        if let Some(first) = jobs.first() {
            let mut all = first.exp.clone();
            all.conditions = jobs.iter().map(|j| j.cond.clone()).collect();
            all.validate(&p).map_err(|e| bad(&p, e.to_string()))?;
        }
        Ok(jobs)
    }
}
