//! Learners written in Python, registered by name beside the built-in ones.
//!
//! [`registry`] is the registry every run from Python uses: the built-in learners, models and
//! parts, plus the learners registered with `crl.register_learner`.

use crl::Registry;

/// The registry of a run started from Python.
pub fn registry() -> Registry {
    Registry::builtin()
}
