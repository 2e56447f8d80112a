//! A social learner: fictitious play conditioned on the previous outcome, with a softmax best
//! response (Brown 1951's fictitious play; the conditioning on the last round and the softmax
//! choice are ours, docs/model.md "The social learner").
//!
//! The agent models its partner: for each outcome state of the previous round it counts the
//! partner's actions that followed it, with a symmetric Dirichlet prior, so its belief of the
//! partner's next action is `P(a' | s) = (N(s, a') + alpha_0) / (sum_b N(s, b) + 3 alpha_0)`. It
//! takes each own action's expected payoff under that belief, with the Battle of the Exes' rule
//! (the same spot: a tie, 0 each; different spots: the high payoff to the one on the high spot;
//! `none` a fair coin between the spots), and chooses by softmax with temperature `tau` over
//! the expected payoffs divided by the high payoff (so `tau` means the same at every stake).

use crate::{Action, Learner, RoundContext, SimRng, State, Transition, sample};

/// Constants of [`FictitiousPlay`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FictitiousPlayParams {
    /// Softmax temperature over payoffs relative to the high payoff, `> 0`.
    pub tau: f64,
    /// The Dirichlet prior's count for each partner action, `> 0` (1: Laplace's rule, as the
    /// paper's actor uses).
    pub prior: f64,
    /// The condition's high payoff.
    pub high: f64,
    /// The condition's low payoff.
    pub low: f64,
}

/// Fictitious play of the partner's choice given the previous outcome, best response by
/// softmax. It sees the partner's action through [`Learner::learn_in`]'s [`RoundContext`]; a
/// round without a partner in its context teaches it nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct FictitiousPlay {
    params: FictitiousPlayParams,
    /// `N(s, a')` indexed `[s][a']`: the partner's actions after each of this agent's states.
    counts: [[f64; 3]; 3],
}

impl FictitiousPlay {
    /// A fresh learner: every belief is the prior's, uniform.
    pub fn new(params: FictitiousPlayParams) -> Self {
        Self {
            params,
            counts: [[0.0; 3]; 3],
        }
    }

    /// The belief `P(a' | s)` of the partner's next action, in [`Action::ALL`] order.
    pub fn belief(&self, s: State) -> [f64; 3] {
        let n = self.counts[s.index()];
        let a0 = self.params.prior;
        let z = n[0] + n[1] + n[2] + 3.0 * a0;
        n.map(|x| (x + a0) / z)
    }

    /// The expected payoff of each own action against the belief in `s`, in [`Action::ALL`]
    /// order.
    pub fn expected(&self, s: State) -> [f64; 3] {
        let (h, l) = (self.params.high, self.params.low);
        // Own payoff for (own, partner) spots, where `none` is a coin between the spots: the
        // probability of taking the high spot is 1, 0 or 1/2.
        let top = |a: Action| match a {
            Action::GoHigh => 1.0,
            Action::GoLow => 0.0,
            Action::None => 0.5,
        };
        let b = self.belief(s);
        Action::ALL.map(|a| {
            let me = top(a);
            Action::ALL
                .iter()
                .zip(b)
                .map(|(&o, p)| {
                    let them = top(o);
                    // Me high and them low pays h; me low and them high pays l; else a tie.
                    p * (me * (1.0 - them) * h + (1.0 - me) * them * l)
                })
                .sum()
        })
    }
}

impl Learner for FictitiousPlay {
    fn name(&self) -> &str {
        "fictitious-play"
    }
    fn choose(&mut self, state: State, rng: &mut SimRng) -> Action {
        sample(&self.policy(state), rng)
    }
    fn learn(&mut self, _: &Transition) {}
    fn learn_in(&mut self, t: &Transition, cx: &RoundContext) {
        if let Some(p) = cx.partner {
            self.counts[t.prev.index()][p.action.index()] += 1.0;
        }
    }
    fn policy(&self, s: State) -> [f64; 3] {
        let scale = self.params.high.abs().max(f64::MIN_POSITIVE);
        let u = self.expected(s).map(|x| x / scale / self.params.tau);
        let m = u[0].max(u[1]).max(u[2]);
        let e = u.map(|x| (x - m).exp());
        let z = e[0] + e[1] + e[2];
        e.map(|x| x / z)
    }
    fn values(&self) -> [f64; 3] {
        State::ALL.map(|s| {
            let u = self.expected(s);
            u[0].max(u[1]).max(u[2])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PartnerMove;

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} != {b}");
    }

    fn fp() -> FictitiousPlay {
        FictitiousPlay::new(FictitiousPlayParams {
            tau: 0.25,
            prior: 1.0,
            high: 4.0,
            low: 1.0,
        })
    }

    fn partner(a: Action) -> RoundContext {
        RoundContext {
            round: 1,
            partner: Some(PartnerMove {
                action: a,
                payoff: 0.0,
            }),
        }
    }

    fn t(prev: State) -> Transition {
        Transition {
            prev,
            action: Action::GoLow,
            payoff: 0.0,
            next: State::Tie,
        }
    }

    #[test]
    fn expected_payoffs_under_the_uniform_prior_by_hand() {
        let l = fp();
        for p in l.belief(State::Tie) {
            close(p, 1.0 / 3.0);
        }
        // go-high: h against go-low, h/2 against none: (4 + 2) / 3 = 2.
        // go-low: l against go-high, l/2 against none: (1 + 0.5) / 3 = 0.5.
        // none: against go-high l/2, go-low h/2, none (h + l)/4: (0.5 + 2 + 1.25) / 3 = 1.25.
        let u = l.expected(State::Tie);
        close(u[0], 2.0);
        close(u[1], 0.5);
        close(u[2], 1.25);
        // Softmax over u / h / tau = [2, 0.5, 1.25] / 4 / 0.25 = [2, 0.5, 1.25].
        let p = l.policy(State::Tie);
        let z = 2f64.exp() + 0.5f64.exp() + 1.25f64.exp();
        close(p[0], 2f64.exp() / z);
        close(p[1], 0.5f64.exp() / z);
    }

    #[test]
    fn it_learns_the_partners_habit_per_state_and_answers_it() {
        let mut l = fp();
        // After a high outcome the partner always went high: the belief follows the counts.
        for _ in 0..8 {
            l.learn_in(&t(State::High), &partner(Action::GoHigh));
        }
        let b = l.belief(State::High);
        close(b[0], 9.0 / 11.0);
        close(b[1], 1.0 / 11.0);
        // The best response there is go-low; the other states are untouched.
        let p = l.policy(State::High);
        assert!(p[1] > p[0] && p[1] > p[2], "{p:?}");
        assert_eq!(l.belief(State::Low), [1.0 / 3.0; 3]);
        // Learning without a partner teaches nothing.
        let before = l.clone();
        l.learn(&t(State::Low));
        l.learn_in(&t(State::Low), &RoundContext::default());
        assert_eq!(l, before);
    }

    #[test]
    fn large_payoffs_keep_a_finite_distribution() {
        let mut l = FictitiousPlay::new(FictitiousPlayParams {
            tau: 1e-3,
            prior: 1e-3,
            high: 1e6,
            low: 1.0,
        });
        l.learn_in(&t(State::Tie), &partner(Action::GoLow));
        let p = l.policy(State::Tie);
        assert!(p.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)));
        close(p.iter().sum(), 1.0);
        assert!(l.values().iter().all(|v| v.is_finite()));
    }
}
