//! Scoring recorded rounds: moved to [`crl_metrics::score`], re-exported here for this session so
//! that code written against `crl::score` keeps compiling.

pub use crl_metrics::score::*;
