//! A conformance check for learners, in the spirit of PettingZoo's `api_test` and `seed_test`:
//! run it on your own learner before trusting its numbers.
//!
//! [`check_learner`] builds learners from a factory and checks that
//! 1. `policy` gives three finite probabilities in `[0, 1]` summing to 1 for every state, before
//!    and after learning;
//! 2. `values` stay finite;
//! 3. the same seed gives the same trajectory of choices and policies (and a fresh instance
//!    behaves like the first one: no hidden global state);
//! 4. no panic and no NaN for any payoff of the sweep range, 1 to 32, including ties.

use std::panic::{AssertUnwindSafe, catch_unwind};

use crl_adaptive::{Action, ActorCriticParams, Learner, State, Transition};
use crl_game::Payoffs;
use rand::{Rng, SeedableRng};

use crate::registry::{LearnerContext, Registry, RegistryError};
use crate::seed::SimRng;

/// Rounds each check plays.
pub const ROUNDS: usize = 300;

/// The high payoffs the check plays at (low is 1).
pub const PAYOFFS: [f64; 6] = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];

/// Each round's action and the policies after learning from it.
type Trace = Vec<(Action, [[f64; 3]; 3])>;

/// Run the conformance check on the learner built by `make`. Returns every failure found.
pub fn check_learner<F>(make: F) -> Result<(), Vec<String>>
where
    F: Fn(&LearnerContext<'_>) -> Result<Box<dyn Learner>, RegistryError>,
{
    let mut failures = Vec::new();
    for &high in &PAYOFFS {
        let payoffs = Payoffs { high, low: 1.0 };
        let cx = LearnerContext {
            params: None,
            actor_critic: ActorCriticParams::default(),
            payoffs,
            player: 0,
        };
        let run = |seed: u64| -> Result<Trace, String> {
            let mut l = make(&cx).map_err(|e| e.to_string())?;
            let mut rng = SimRng::seed_from_u64(seed);
            let mut env = SimRng::seed_from_u64(seed ^ 0xABCD);
            let mut s = State::Tie;
            let mut trace = Vec::with_capacity(ROUNDS);
            for round in 0..ROUNDS {
                let a = l.choose(s, &mut rng);
                // A made-up opponent: the outcome is drawn at random, independent of the action,
                // so every state and payoff occurs.
                let (payoff, next) = match env.random_range(0..3) {
                    0 => (high, State::High),
                    1 => (1.0, State::Low),
                    _ => (0.0, State::Tie),
                };
                l.learn(&Transition {
                    prev: s,
                    action: a,
                    payoff,
                    next,
                });
                let pol = State::ALL.map(|st| l.policy(st));
                for (st, p) in State::ALL.iter().zip(pol) {
                    let sum: f64 = p.iter().sum();
                    if p.iter().any(|x| !x.is_finite() || *x < 0.0 || *x > 1.0)
                        || (sum - 1.0).abs() > 1e-9
                    {
                        return Err(format!(
                            "payoff {high}, round {round}: P(.|{}) = {p:?} is not a distribution",
                            st.as_str()
                        ));
                    }
                }
                if l.values().iter().any(|v| !v.is_finite()) {
                    return Err(format!(
                        "payoff {high}, round {round}: values {:?} not finite",
                        l.values()
                    ));
                }
                trace.push((a, pol));
                s = next;
            }
            Ok(trace)
        };
        let outcome = catch_unwind(AssertUnwindSafe(|| (run(7), run(7), run(8))));
        match outcome {
            Err(_) => failures.push(format!("payoff {high}: the learner panicked")),
            Ok((Err(e), _, _)) | Ok((_, Err(e), _)) | Ok((_, _, Err(e))) => failures.push(e),
            Ok((Ok(a), Ok(b), Ok(_))) => {
                if a != b {
                    failures.push(format!(
                        "payoff {high}: the same seed gave different trajectories"
                    ));
                }
            }
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(failures)
    }
}

/// Run [`check_learner`] on a registered learner.
pub fn check_registered(registry: &Registry, name: &str) -> Result<(), Vec<String>> {
    check_learner(|cx| registry.make(name, cx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_learner_conforms() {
        let r = Registry::builtin();
        for name in r.names() {
            assert_eq!(check_registered(&r, name), Ok(()), "{name}");
        }
    }

    /// A learner that breaks the contract, to show the check can fail.
    struct Broken(u32);
    impl Learner for Broken {
        fn name(&self) -> &str {
            "broken"
        }
        fn choose(&mut self, _: State, _: &mut SimRng) -> Action {
            // Ignores the RNG it is handed and uses its own count: deterministic, but its policy
            // below is not a distribution.
            self.0 += 1;
            Action::GoHigh
        }
        fn learn(&mut self, _: &Transition) {}
        fn policy(&self, _: State) -> [f64; 3] {
            [0.5, 0.6, 0.0]
        }
    }

    #[test]
    fn the_check_catches_a_bad_policy_and_a_panic() {
        let e = check_learner(|_| Ok(Box::new(Broken(0)))).unwrap_err();
        assert!(e[0].contains("not a distribution"), "{e:?}");
        struct Panics;
        impl Learner for Panics {
            fn name(&self) -> &str {
                "panics"
            }
            fn choose(&mut self, _: State, _: &mut SimRng) -> Action {
                Action::None
            }
            fn learn(&mut self, t: &Transition) {
                assert!(t.payoff < 16.0, "cannot take big payoffs");
            }
            fn policy(&self, _: State) -> [f64; 3] {
                [0.0, 0.0, 1.0]
            }
        }
        let e = check_learner(|_| Ok(Box::new(Panics))).unwrap_err();
        assert!(
            e.iter()
                .any(|m| m.contains("payoff 16") && m.contains("panicked")),
            "{e:?}"
        );
        // Choices that depend on state shared between instances: not reproducible.
        static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        struct Leaky;
        impl Learner for Leaky {
            fn name(&self) -> &str {
                "leaky"
            }
            fn choose(&mut self, _: State, _: &mut SimRng) -> Action {
                let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if (n as usize) < ROUNDS {
                    Action::GoHigh
                } else {
                    Action::GoLow
                }
            }
            fn learn(&mut self, _: &Transition) {}
            fn policy(&self, _: State) -> [f64; 3] {
                [0.5, 0.5, 0.0]
            }
        }
        let e = check_learner(|_| Ok(Box::new(Leaky))).unwrap_err();
        assert!(e[0].contains("same seed"), "{e:?}");
    }
}
