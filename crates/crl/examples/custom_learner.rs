//! A learner written outside the library crates, registered in one line and run on the paper
//! experiment.
//!
//! ```text
//! cargo run --release --example custom_learner
//! ```
//!
//! The learner, "win-stay lose-shift", keeps its last action after a high or low payoff and
//! switches to a random other action after a tie. It passes the conformance check before it runs.

use std::path::Path;

use crl::conformance::check_learner;
use crl::{Experiment, Registry, RunOptions, run_experiment};
use crl_adaptive::{Action, Learner, SimRng, State, Transition, sample};

/// Win-stay, lose-shift over the three actions.
struct WinStayLoseShift {
    last: Option<Action>,
}

impl Learner for WinStayLoseShift {
    fn name(&self) -> &str {
        "win-stay-lose-shift"
    }
    fn choose(&mut self, state: State, rng: &mut SimRng) -> Action {
        let a = sample(&self.policy(state), rng);
        self.last = Some(a);
        a
    }
    fn learn(&mut self, _: &Transition) {}
    fn policy(&self, state: State) -> [f64; 3] {
        match (self.last, state) {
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
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut registry = Registry::builtin();
    // The one line: a name and a factory.
    registry.register("win-stay-lose-shift", |_| {
        Ok(Box::new(WinStayLoseShift { last: None }))
    });

    check_learner(|cx| registry.make("win-stay-lose-shift", cx)).map_err(|e| e.join("; "))?;
    println!("win-stay-lose-shift passes the conformance check");

    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml");
    let set =
        vec!["adaptive.learners=[\"win-stay-lose-shift\", \"win-stay-lose-shift\"]".to_string()];
    let exp = Experiment::load(&paper, &set)?;
    let mut opts = RunOptions::new(std::env::temp_dir().join("crl-custom-learner"));
    opts.force = true;
    let summary = run_experiment(&exp, &registry, &opts)?;
    print!("{}", summary.table());
    println!("results in {}", opts.out.display());
    Ok(())
}
