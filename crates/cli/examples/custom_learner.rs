//! A binary of your own: the whole `crl` command line with one more learner and one more model
//! registered.
//!
//! ```text
//! cargo run --release --example custom_learner -- check experiments/win-stay-lose-shift.toml
//! cargo run --release --example custom_learner -- run experiments/win-stay-lose-shift.toml --out results/wsls
//! cargo run --release --example custom_learner -- sweep --set adaptive.learners='["win-stay-lose-shift","win-stay-lose-shift"]'
//! ```
//!
//! The learner, "win-stay lose-shift", keeps its last action after a high or low payoff and
//! switches to one of the other two actions after a tie; with probability `epsilon` (a parameter
//! of the experiment file, default 0) it chooses uniformly instead. It passes the conformance
//! check before the command line starts. This file is the `src/main.rs` of docs/extending.md.

use std::process::ExitCode;

use crl::Registry;
use crl::conformance::{ConformanceError, check_registered};
use crl::registry::{AgentSpec, LearnerChoice};
use crl_adaptive::{Action, Learner, SimRng, State, Transition, sample};
use serde::Deserialize;

/// The name the experiment files use.
pub const NAME: &str = "win-stay-lose-shift";

/// A variant of the model the experiment files may name: CRL with the inhibitor bridge off.
pub const UNBRIDGED: &str = "crl-unbridged";

/// `[adaptive.params.win-stay-lose-shift]`: every key optional (`Default` and
/// `#[serde(default)]`), any other key refused (`deny_unknown_fields`).
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WslsParams {
    /// Probability of a uniform choice instead of the rule, in [0, 1]. Default 0.
    pub epsilon: f64,
}

impl Default for WslsParams {
    fn default() -> Self {
        Self { epsilon: 0.0 }
    }
}

/// Win-stay, lose-shift over the three actions.
pub struct WinStayLoseShift {
    params: WslsParams,
    last: Option<Action>,
}

impl Learner for WinStayLoseShift {
    fn name(&self) -> &str {
        NAME
    }
    fn choose(&mut self, state: State, rng: &mut SimRng) -> Action {
        let a = sample(&self.policy(state), rng);
        self.last = Some(a);
        a
    }
    fn learn(&mut self, _: &Transition) {}
    fn policy(&self, state: State) -> [f64; 3] {
        let rule = match (self.last, state) {
            (None, _) => [1.0 / 3.0; 3],
            (Some(a), State::High | State::Low) => {
                let mut p = [0.0; 3];
                p[a.index()] = 1.0;
                p
            }
            (Some(a), State::Tie) => {
                let mut p = [0.5; 3];
                p[a.index()] = 0.0;
                p
            }
        };
        let e = self.params.epsilon;
        rule.map(|p| (1.0 - e) * p + e / 3.0)
    }
}

/// The built-in learners and this one, checked.
pub fn registry() -> Result<Registry, ConformanceError> {
    let mut registry = Registry::builtin();
    registry.register_with_params(NAME, &["epsilon"], |cx| {
        let params: WslsParams = cx.parse()?;
        if !(0.0..=1.0).contains(&params.epsilon) {
            return Err(format!("`epsilon` = {}: a number in [0, 1]", params.epsilon).into());
        }
        Ok(Box::new(WinStayLoseShift { params, last: None }))
    });
    check_registered(&registry, NAME)?;
    // A model is its parts by name: CRL's reactive controller, learner and launch rule, and no
    // bridge, so the adaptive choice never reaches the wheels (`model = "crl-unbridged"`).
    registry.register_model(
        UNBRIDGED,
        AgentSpec::new(
            "braitenberg",
            LearnerChoice::Configured,
            "none",
            "from-start",
        ),
    );
    Ok(registry)
}

fn main() -> ExitCode {
    match registry() {
        Ok(registry) => crl_cli::main_with(registry),
        Err(e) => {
            eprintln!("error: {NAME}: {e}");
            ExitCode::FAILURE
        }
    }
}
