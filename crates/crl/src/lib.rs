//! The orchestrator of the CRL toolkit: it composes the layer crates into agents, owns the
//! simulation loop, runs the conditions of a TOML experiment over seeded dyads in parallel, and
//! writes the results (`rounds.csv`, `dyads.csv`, `policies.csv`, `summary.json`).
//!
//! Key items: [`config::Experiment`] (the experiment file), [`registry::Registry`] (learners by
//! name), [`compose`] (an experiment's condition as a `crl-sim` world and agents,
//! [`compose::build_agents`]), [`simulate`] (in-memory runs), [`run::run_experiment`], and
//! [`score`] (the bridge to the metrics crate, shared with the human data). The loop itself is
//! `crl-sim`'s.
//!
//! This is the only crate that reads TOML, touches the file system or knows about threads.

pub mod compose;
pub mod config;
pub mod conformance;
pub mod humans;
pub mod outdir;
pub mod plan;
pub mod registry;
pub mod replay;
pub mod results;
pub mod run;
pub mod runner;
pub mod simulate;
pub mod summary;

// The root API: what the studies (`crl-studies`, which uses nothing else of this crate, as
// `xtask/tests/architecture.rs` checks) and a user's own code need to run experiments, read their
// results and write figures beside them. The modules stay public for their finer items.
pub use compose::{build_agents, world};
pub use config::{ConfigError, Experiment, Model, PRESET_SECTIONS, PRESETS};
pub use humans::HumanData;
pub use plan::{Job, config_hash, jobs_of, resolved_configs};
pub use registry::Registry;
pub use replay::{ReplayError, write_replay};
pub use results::schema::RoundRow;
pub use results::summarize::summary_json;
pub use results::{
    Checkpoint, Manifest, ResultsError, TrajectoryError, read_trajectory, trajectory_path, verify,
    write_all,
};
pub use run::{
    ProgressHook, RunError, RunOptions, read_human_table, run_experiment, run_in_memory, run_jobs,
};
pub use runner::Threads;
pub use simulate::simulate_one;
pub use summary::{ConditionSummary, PayoffJson, Summary, SummaryModel, TestEntry};
