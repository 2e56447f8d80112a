//! The side-by-side loop under its old path (`crl::lanes`), kept while the code moves to
//! `crl-sim`; new code uses [`crl_sim::lanes`].

pub use crl_sim::lanes::*;
