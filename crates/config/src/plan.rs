//! What a run runs: its jobs (one condition each, with the parameters in force) and the
//! resolved configuration that identifies them in checkpoints and manifests; and the [`Plan`],
//! an experiment with the values of a run's flags checked once, before any work.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::compose::{ComposeError, build_agents};
use crate::config::{ConditionSection, ConfigError, Experiment, bounds, locate, locate_key};
use crate::registry::{ParamsError, Registry, RegistryError};

/// One condition to run, with the experiment whose parameters it uses. A study that sweeps a
/// parameter runs several jobs whose experiments differ in that parameter.
#[derive(Clone, Debug)]
pub struct Job {
    /// Parameters in force.
    pub exp: Experiment,
    /// The condition.
    pub cond: ConditionSection,
}

/// The jobs of one experiment file: its conditions in order. A job's experiment holds no
/// conditions (the job's own is `cond`): with one copy of the whole list per job, memory would
/// grow with the square of the number of conditions.
pub fn jobs_of(exp: &Experiment) -> Vec<Job> {
    let mut shared = exp.clone();
    shared.conditions = Vec::new();
    exp.conditions
        .iter()
        .map(|c| Job {
            exp: shared.clone(),
            cond: c.clone(),
        })
        .collect()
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
    crate::digest::hex(&h.finalize())
}

/// The values of a run's flags (`crl run --seed --dyads --threads --batch`, the keywords of
/// `crl.run`), as given: [`Plan::new`] bounds each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanOptions {
    /// The experiment's seed instead of the file's.
    pub seed: Option<u64>,
    /// Every condition's number of dyads instead of the file's (at least 1).
    pub dyads: Option<u32>,
    /// Worker threads (0: one per core; at most [`bounds::MAX_THREADS`]).
    pub threads: usize,
    /// Dyads per parallel batch (1 to `u32::MAX`).
    pub batch: usize,
}

impl Default for PlanOptions {
    /// The file's seed and dyads, one thread per core, batches of 1024 dyads.
    fn default() -> Self {
        Self {
            seed: None,
            dyads: None,
            threads: 0,
            batch: 1024,
        }
    }
}

/// An experiment checked once with the values of a run's flags: every bound (the file's keys
/// with `--seed` and `--dyads` applied, and the flags' own), every `[adaptive.params.NAME]`
/// table against its learner, every condition's agents built from the registry. A run started
/// from a plan fails on nothing of its configuration.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The experiment with `--seed` and `--dyads` applied.
    pub experiment: Experiment,
    /// Its jobs ([`jobs_of`]).
    pub jobs: Vec<Job>,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// Dyads per parallel batch.
    pub batch: usize,
}

/// What [`Plan::new`] refuses, each error naming the file (and the key's line and column in it,
/// when it is there) or the flag, and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The experiment with the values of `--seed` and `--dyads` breaks a bound.
    #[error("{0} (with --seed and --dyads)")]
    CommandLine(Box<ConfigError>),
    /// A flag's value is out of its bounds.
    #[error("--{flag} {value}: {allowed}")]
    Flag {
        /// The flag, without its dashes.
        flag: &'static str,
        /// Its value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// An `[adaptive.params.NAME]` table, located in the experiment file.
    #[error("{}{at}: {source}", file.display())]
    Params {
        /// The experiment file.
        file: PathBuf,
        /// `:LINE:COLUMN` of the key, if found.
        at: String,
        /// What is wrong.
        source: Box<ParamsError>,
    },
    /// The agents of a condition cannot be built (an unregistered model or part, say).
    #[error("{}{at}: condition `{condition}`: {message}", file.display())]
    Agents {
        /// The experiment file.
        file: PathBuf,
        /// `:LINE:COLUMN` of the key naming an unregistered model or part, if found.
        at: String,
        /// The condition.
        condition: String,
        /// The registry's message.
        message: String,
    },
}

impl Plan {
    /// Check `experiment` (read from `file`, which names it in messages and in which keys are
    /// located) with `options` applied, against `registry`.
    pub fn new(
        mut experiment: Experiment,
        registry: &Registry,
        file: &Path,
        options: PlanOptions,
    ) -> Result<Plan, PlanError> {
        let flag = |flag, value: &dyn std::fmt::Display, allowed: String| PlanError::Flag {
            flag,
            value: value.to_string(),
            allowed,
        };
        if let Some(s) = options.seed {
            experiment.experiment.seed = s;
        }
        if let Some(d) = options.dyads {
            if d == 0 {
                return Err(flag("dyads", &d, "at least 1 dyad".into()));
            }
            experiment.set_dyads(d);
        }
        // The flags' values keep the file's bounds too.
        experiment
            .validate(file)
            .map_err(|e| PlanError::CommandLine(Box::new(e)))?;
        check_learners(&experiment, registry, file)?;
        if options.batch == 0 {
            return Err(flag("batch", &0, "at least 1 dyad per batch".into()));
        }
        if options.batch > bounds::MAX_BATCH {
            return Err(flag(
                "batch",
                &options.batch,
                format!("at most {} dyads per batch", bounds::MAX_BATCH),
            ));
        }
        if options.threads > bounds::MAX_THREADS {
            return Err(flag(
                "threads",
                &options.threads,
                format!("at most {} (0: one per core)", bounds::MAX_THREADS),
            ));
        }
        Ok(Plan {
            jobs: jobs_of(&experiment),
            experiment,
            threads: options.threads,
            batch: options.batch,
        })
    }
}

/// The key `key` of the experiment file `file` as `:LINE:COLUMN`, when the file is there and
/// holds it (`locate` finds a dotted key, or one of a condition's).
fn located(file: &Path, find: impl FnOnce(&str) -> Option<(usize, usize)>) -> String {
    std::fs::read(file)
        .ok()
        .and_then(|text| find(&String::from_utf8_lossy(&text)))
        .map(|(l, c)| format!(":{l}:{c}"))
        .unwrap_or_default()
}

/// Every `[adaptive.params.NAME]` table against its learner's declared keys (used by a
/// condition or not), then one pair of agents per condition, so that an unknown learner or a
/// bad parameter is refused at its key before any work starts.
fn check_learners(exp: &Experiment, registry: &Registry, file: &Path) -> Result<(), PlanError> {
    // A validated experiment has a condition; its payoffs bound the learners' parameters.
    if let Some(first) = exp.conditions.first()
        && let Err(source) = registry.check_params(
            &exp.adaptive.params,
            exp.adaptive.actor_critic,
            first.payoff,
        )
    {
        return Err(PlanError::Params {
            file: file.to_owned(),
            at: located(file, |text| locate_key(text, &source.key())),
            source: Box::new(source),
        });
    }
    for (i, c) in exp.conditions.iter().enumerate() {
        build_agents(exp, c, registry).map_err(|e| {
            // An unregistered model or part is located at the key that names it: the
            // condition's own `reactive`, `bridge` or `launch`, else its `model`.
            let key = match &e {
                ComposeError::Part(RegistryError::UnknownPart { kind, .. }) => match *kind {
                    "controller" if c.reactive.is_some() => Some("reactive"),
                    "bridge" if c.bridge.is_some() => Some("bridge"),
                    "launch rule" if c.launch.is_some() => Some("launch"),
                    _ => Some("model"),
                },
                _ => None,
            };
            let at = key
                .map(|k| {
                    located(file, |text| {
                        locate(text, &format!("condition[{i}] ({}).{k}", c.name))
                    })
                })
                .unwrap_or_default();
            PlanError::Agents {
                file: file.to_owned(),
                at,
                condition: c.name.clone(),
                message: e.to_string(),
            }
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn jobs_share_no_condition_list_and_resolve_as_before() {
        let mut text = String::new();
        for i in 0..50 {
            text += &format!(
                "[[condition]]\nname = \"c{i}\"\nmodel = \"crl\"\npayoff = {{ high = 4, low = 1 }}\nrounds = 5\ndyads = 2\n"
            );
        }
        let exp = Experiment::from_str_at(&text, Path::new("t.toml"), &[]).unwrap();
        let jobs = jobs_of(&exp);
        assert_eq!(jobs.len(), 50);
        assert!(jobs.iter().all(|j| j.exp.conditions.is_empty()));
        // The resolved configuration (and so the config hash) is that of full copies.
        let full: Vec<Job> = exp
            .conditions
            .iter()
            .map(|c| Job {
                exp: exp.clone(),
                cond: c.clone(),
            })
            .collect();
        assert_eq!(resolved_configs(&jobs), resolved_configs(&full));
    }

    const COND: &str = "[[condition]]\nname = \"c\"\nmodel = \"crl\"\npayoff = { high = 4, low = 1 }\nrounds = 5\ndyads = 2\n";

    fn plan(text: &str, file: &Path, options: PlanOptions) -> Result<Plan, PlanError> {
        let exp = Experiment::from_str_at(text, file, &[]).unwrap();
        Plan::new(exp, &Registry::builtin(), file, options)
    }

    #[test]
    fn a_plan_applies_the_flags_and_refuses_each_out_of_bounds_with_its_flag() {
        let file = Path::new("t.toml");
        let p = plan(
            COND,
            file,
            PlanOptions {
                seed: Some(7),
                dyads: Some(3),
                threads: 2,
                batch: 5,
            },
        )
        .unwrap();
        assert_eq!(p.experiment.experiment.seed, 7);
        assert_eq!(p.experiment.conditions[0].dyads, 3);
        assert_eq!((p.jobs.len(), p.jobs[0].cond.dyads), (1, 3));
        assert_eq!((p.threads, p.batch), (2, 5));
        let refused = |options: PlanOptions| plan(COND, file, options).unwrap_err().to_string();
        let d = PlanOptions::default();
        assert_eq!(
            refused(PlanOptions {
                dyads: Some(0),
                ..d
            }),
            "--dyads 0: at least 1 dyad"
        );
        assert_eq!(
            refused(PlanOptions { batch: 0, ..d }),
            "--batch 0: at least 1 dyad per batch"
        );
        assert_eq!(
            refused(PlanOptions {
                batch: bounds::MAX_BATCH + 1,
                ..d
            }),
            format!(
                "--batch {}: at most {} dyads per batch",
                bounds::MAX_BATCH + 1,
                bounds::MAX_BATCH
            )
        );
        assert_eq!(
            refused(PlanOptions {
                threads: bounds::MAX_THREADS + 1,
                ..d
            }),
            "--threads 1025: at most 1024 (0: one per core)"
        );
        // A flag's value keeps the file's bounds too.
        let e = refused(PlanOptions {
            dyads: Some(bounds::MAX_DYADS + 1),
            ..d
        });
        assert!(e.ends_with("(with --seed and --dyads)"), "{e}");
        assert!(e.contains("dyads"), "{e}");
    }

    #[test]
    fn a_plan_locates_a_bad_learner_table_and_an_unregistered_model_in_the_file() {
        let dir = std::env::temp_dir().join(format!("crl-plan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("bad.toml");
        let text = format!("[adaptive.params.nope]\nz = 1\n{COND}");
        std::fs::write(&file, &text).unwrap();
        let e = plan(&text, &file, PlanOptions::default()).unwrap_err();
        assert!(matches!(e, PlanError::Params { .. }), "{e:?}");
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!("{}:1:1: ", file.display())),
            "{msg}"
        );
        assert!(msg.contains("no learner `nope`"), "{msg}");
        let text = COND.replace("model = \"crl\"", "model = \"no-such-model\"");
        std::fs::write(&file, &text).unwrap();
        // An unregistered model is refused at the key that names it.
        let e = plan(&text, &file, PlanOptions::default()).unwrap_err();
        assert!(matches!(e, PlanError::Agents { .. }), "{e:?}");
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!("{}:3:1: condition `c`: ", file.display())),
            "{msg}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
