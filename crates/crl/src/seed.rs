//! Seed derivation under its old path (`crl::seed`), kept while the code moves to `crl-sim`;
//! new code uses [`crl_sim::seed`].

pub use crl_sim::seed::*;
