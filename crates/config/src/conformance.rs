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

use crate::registry::{LearnerContext, Registry};
use crl_sim::seed::SimRng;

/// Rounds each check plays.
pub const ROUNDS: usize = 300;

/// The high payoffs the check plays at (low is 1).
pub const PAYOFFS: [f64; 6] = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];

/// Each round's action and the policies after learning from it.
type Trace = Vec<(Action, [[f64; 3]; 3])>;

/// One way a learner broke the contract, at one payoff of [`PAYOFFS`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Failure {
    /// The factory refused to build the learner.
    #[error("payoff {payoff}: the learner could not be built: {message}")]
    Build {
        /// The high payoff.
        payoff: f64,
        /// The factory's message.
        message: String,
    },
    /// A policy is not three finite probabilities in `[0, 1]` summing to 1.
    #[error("payoff {payoff}, round {round}: P(.|{state}) = {policy:?} is not a distribution")]
    NotADistribution {
        /// The high payoff.
        payoff: f64,
        /// The round (from 0).
        round: usize,
        /// The state whose policy it is.
        state: &'static str,
        /// The policy.
        policy: [f64; 3],
    },
    /// A value is not finite.
    #[error("payoff {payoff}, round {round}: values {values:?} not finite")]
    NotFinite {
        /// The high payoff.
        payoff: f64,
        /// The round (from 0).
        round: usize,
        /// The values, in `State::ALL` order.
        values: [f64; 3],
    },
    /// The learner panicked.
    #[error("payoff {payoff}: the learner panicked")]
    Panicked {
        /// The high payoff.
        payoff: f64,
    },
    /// The same seed gave different choices or policies (hidden or shared state).
    #[error("payoff {payoff}: the same seed gave different trajectories")]
    NotReproducible {
        /// The high payoff.
        payoff: f64,
    },
}

/// A learner failed the conformance check: every failure found, at most one per payoff.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the learner fails the conformance check: {}", join(.failures))]
pub struct ConformanceError {
    /// The failures, in the order of [`PAYOFFS`].
    pub failures: Vec<Failure>,
}

fn join(failures: &[Failure]) -> String {
    failures
        .iter()
        .map(|f| f.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Run the conformance check on the learner built by `make` (a factory, or a registry's
/// `make` for one name). Returns every failure found.
pub fn check_learner<F, E>(make: F) -> Result<(), ConformanceError>
where
    F: Fn(&LearnerContext<'_>) -> Result<Box<dyn Learner>, E>,
    E: std::fmt::Display,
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
        let run = |seed: u64| -> Result<Trace, Failure> {
            let mut l = make(&cx).map_err(|e| Failure::Build {
                payoff: high,
                message: e.to_string(),
            })?;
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
                        return Err(Failure::NotADistribution {
                            payoff: high,
                            round,
                            state: st.as_str(),
                            policy: p,
                        });
                    }
                }
                if l.values().iter().any(|v| !v.is_finite()) {
                    return Err(Failure::NotFinite {
                        payoff: high,
                        round,
                        values: l.values(),
                    });
                }
                trace.push((a, pol));
                s = next;
            }
            Ok(trace)
        };
        let outcome = catch_unwind(AssertUnwindSafe(|| (run(7), run(7), run(8))));
        match outcome {
            Err(_) => failures.push(Failure::Panicked { payoff: high }),
            Ok((Err(e), _, _)) | Ok((_, Err(e), _)) | Ok((_, _, Err(e))) => failures.push(e),
            Ok((Ok(a), Ok(b), Ok(_))) => {
                if a != b {
                    failures.push(Failure::NotReproducible { payoff: high });
                }
            }
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(ConformanceError { failures })
    }
}

/// Run [`check_learner`] on a registered learner.
pub fn check_registered(registry: &Registry, name: &str) -> Result<(), ConformanceError> {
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
        let e = check_learner(|_| Ok::<_, String>(Box::new(Broken(0)))).unwrap_err();
        assert!(
            matches!(
                e.failures[0],
                Failure::NotADistribution {
                    payoff: 1.0,
                    round: 0,
                    state: "high",
                    policy: [0.5, 0.6, 0.0],
                }
            ),
            "{e:?}"
        );
        assert_eq!(e.failures.len(), PAYOFFS.len(), "{e}");
        assert!(e.to_string().starts_with(
            "the learner fails the conformance check: payoff 1, round 0: P(.|high) = [0.5, 0.6, 0.0] is not a distribution; "
        ), "{e}");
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
        let e = check_learner(|_| Ok::<_, String>(Box::new(Panics))).unwrap_err();
        assert_eq!(
            e.failures,
            [
                Failure::Panicked { payoff: 16.0 },
                Failure::Panicked { payoff: 32.0 }
            ],
            "{e}"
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
        let e = check_learner(|_| Ok::<_, String>(Box::new(Leaky))).unwrap_err();
        assert_eq!(
            e.failures[0],
            Failure::NotReproducible { payoff: 1.0 },
            "{e}"
        );
        // A factory that refuses is a failure too, with its message.
        let e = check_learner(|_| Err("no such thing")).unwrap_err();
        assert_eq!(
            e.failures[0],
            Failure::Build {
                payoff: 1.0,
                message: "no such thing".into()
            }
        );
    }
}
