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
pub mod lanes;
pub mod outdir;
pub mod plan;
pub mod registry;
pub mod replay;
pub mod results;
pub mod run;
pub mod score;
pub mod seed;
pub mod sim;
pub mod simulate;
pub mod summary;

pub use config::{ConfigError, Experiment};
pub use registry::Registry;
pub use run::{RunError, RunOptions, run_experiment};
