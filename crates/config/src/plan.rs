//! What a run runs: its jobs (one condition each, with the parameters in force) and the
//! resolved configuration that identifies them in checkpoints and manifests.

use sha2::{Digest, Sha256};

use crate::config::{ConditionSection, Experiment};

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
}
