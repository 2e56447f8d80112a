//! The simulation core's items under their old paths (`crl::sim`), kept while the code moves to
//! `crl-sim` (the world, agents and dyads) and [`crate::compose`] (building them from an
//! experiment). New code uses those two directly.

pub use crate::compose::{ComposeError, build_agents, world};
pub use crl_sim::agent::{Agent, StepObserver, TrajectoryRecorder};
pub use crl_sim::dyad::{CONVERGENCE_WINDOW, DyadRecord, PolicySnapshot, RoundRecord};
pub use crl_sim::lanes::{play_round, simulate_dyad};
pub use crl_sim::world::{Launch, World};
