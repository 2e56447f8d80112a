//! The contextual layer of CRL, after the contextual layer of the Distributed Adaptive Control
//! architecture (DAC5: Verschure, Voegtlin & Douglas 2003, Nature 425; Verschure 2012; the DAC
//! tutorial on foraging, whose contextual module has the seven parameters of
//! [`ContextualParams`]).
//!
//! A short-term memory (STM) holds the couplets of the rounds since the last reward: what the
//! agent perceived when it chose (its own outcome of the previous round and its partner's
//! previous action, a [`Percept`]) and the action it took. When a round pays the agent anything,
//! the STM is copied into the long-term memory (LTM) as one sequence and cleared. At the start of
//! every round the present percept is matched against every stored couplet; the couplets whose
//! activity passes the selection threshold and the %-WTA competition vote for their actions, and
//! the winner is the layer's [`Proposal`]. A proposal drives the round while the layer's
//! discrepancy (the share of its recent rounds that paid nothing) is below its threshold;
//! otherwise the adaptive layer's learner chooses. The couplet that follows a selected one in its
//! sequence gets a raised trigger, which decays back to 1: sequential chaining.
//!
//! Key items: [`ContextualParams`] (with [`ContextualParams::check`] and the bounds), the
//! [`ContextualMemory`] itself, and [`Contextual`], a [`Learner`] combining a memory with any
//! adaptive learner, so a model with the layer is a value, not a branch in the loop.
//!
//! This crate knows what the adaptive layer knows and nothing more: states, actions, payoffs and
//! the partner's last action of a [`RoundContext`].

use crl_adaptive::{Action, Learner, RoundContext, SimRng, State, Transition};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The largest LTM height (sequences stored) a configuration may ask for.
pub const MAX_LTM_HEIGHT: usize = 1024;
/// The largest sequence width (couplets per sequence) a configuration may ask for.
pub const MAX_SEQUENCE_WIDTH: usize = 256;
/// The largest trigger reset a configuration may ask for.
pub const MAX_TRIGGER_RESET: f64 = 100.0;

/// The seven parameters of the DAC tutorial's contextual module, with the names of the experiment
/// file's `[contextual]` table. The tutorial defines each but gives no default value; the
/// defaults here are ours, chosen before any run (docs/model.md, "The contextual layer").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContextualParams {
    /// LTM height `N_L`: how many sequences the LTM holds (the oldest is replaced when full).
    pub ltm_height: usize,
    /// Sequence width `N_S`: how many couplets a sequence holds in the STM and the LTM (the
    /// oldest is dropped when the STM is full); also the window of the discrepancy.
    pub sequence_width: usize,
    /// Discrepancy threshold `theta_D` in [0, 1]: the layer's proposals drive rounds only while
    /// its discrepancy is below it.
    pub discrepancy_threshold: f64,
    /// Selection threshold `theta_S` in [0, 1]: only couplets whose activity is above it
    /// compete.
    pub selection_threshold: f64,
    /// %-WTA `kappa` in [0, 1]: a competing couplet is selected when its activity is at least
    /// `kappa` times the largest activity.
    pub wta: f64,
    /// Trigger reset `t_R` in [1, 100]: the trigger the couplet after a selected one gets.
    pub trigger_reset: f64,
    /// Trigger decay `lambda` in [0, 1]: each round a trigger moves this share of the way back
    /// to its default of 1.
    pub trigger_decay: f64,
}

impl Default for ContextualParams {
    fn default() -> Self {
        Self {
            ltm_height: 20,
            sequence_width: 5,
            discrepancy_threshold: 0.5,
            selection_threshold: 0.5,
            wta: 0.9,
            trigger_reset: 2.0,
            trigger_decay: 0.5,
        }
    }
}

/// A contextual parameter outside its bounds.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}` = {value}: allowed {allowed}")]
pub struct ParamError {
    /// The parameter's key in the `[contextual]` table.
    pub key: &'static str,
    /// The value given, as written.
    pub value: String,
    /// The values allowed, in words.
    pub allowed: &'static str,
}

impl ContextualParams {
    /// The parameter keys, in the order of the struct.
    pub const KEYS: [&'static str; 7] = [
        "ltm_height",
        "sequence_width",
        "discrepancy_threshold",
        "selection_threshold",
        "wta",
        "trigger_reset",
        "trigger_decay",
    ];

    /// Check every bound: memory sizes at least 1 and at most [`MAX_LTM_HEIGHT`] and
    /// [`MAX_SEQUENCE_WIDTH`], thresholds, %-WTA and decay in [0, 1], the trigger reset in
    /// [1, [`MAX_TRIGGER_RESET`]]. The first value out of bounds is named.
    pub fn check(&self) -> Result<(), ParamError> {
        let size = |key, v: usize, max: usize, allowed| {
            if (1..=max).contains(&v) {
                Ok(())
            } else {
                Err(ParamError {
                    key,
                    value: v.to_string(),
                    allowed,
                })
            }
        };
        let real = |key, v: f64, lo: f64, hi: f64, allowed| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(ParamError {
                    key,
                    value: v.to_string(),
                    allowed,
                })
            }
        };
        size(
            "ltm_height",
            self.ltm_height,
            MAX_LTM_HEIGHT,
            "an integer in [1, 1024]",
        )?;
        size(
            "sequence_width",
            self.sequence_width,
            MAX_SEQUENCE_WIDTH,
            "an integer in [1, 256]",
        )?;
        let unit = "a number in [0, 1]";
        real(
            "discrepancy_threshold",
            self.discrepancy_threshold,
            0.0,
            1.0,
            unit,
        )?;
        real(
            "selection_threshold",
            self.selection_threshold,
            0.0,
            1.0,
            unit,
        )?;
        real("wta", self.wta, 0.0, 1.0, unit)?;
        real(
            "trigger_reset",
            self.trigger_reset,
            1.0,
            MAX_TRIGGER_RESET,
            "a number in [1, 100]",
        )?;
        real("trigger_decay", self.trigger_decay, 0.0, 1.0, unit)
    }
}

/// What the agent perceived when it chose: its own outcome of the previous round (as the
/// adaptive layer's state) and the action its partner took in it (`None` before the first
/// round). Both are what a player of the Battle of the Exes sees on the screen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Percept {
    /// The agent's own previous outcome.
    pub own: State,
    /// The partner's previous action.
    pub partner: Option<Action>,
}

impl Percept {
    /// The distance of two percepts in [0, 1]: the share of their two components that differ.
    pub fn distance(&self, other: &Percept) -> f64 {
        0.5 * f64::from(u8::from(self.own != other.own))
            + 0.5 * f64::from(u8::from(self.partner != other.partner))
    }
}

/// One couplet of a sequence: a percept and the action taken on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Couplet {
    /// What the agent perceived.
    pub percept: Percept,
    /// What it did.
    pub action: Action,
}

/// The action a couplet records: the action chosen, or, when the agent left the round to the
/// reactive layer (`none`), the spot the outcome shows it took (the high payoff: the high spot,
/// the low payoff: the low spot); `none` when a tie hides it.
pub fn realised(action: Action, next: State) -> Action {
    match (action, next) {
        (Action::None, State::High) => Action::GoHigh,
        (Action::None, State::Low) => Action::GoLow,
        (a, _) => a,
    }
}

/// The contextual layer's proposal for a round.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proposal {
    /// The action proposed.
    pub action: Action,
    /// The largest activity of a selected couplet voting for it (above the selection
    /// threshold; may exceed 1 through a raised trigger).
    pub activity: f64,
    /// Its share of the selected couplets' summed activity, in (0, 1]: the confidence.
    pub confidence: f64,
}

/// A couplet's activity for a percept: `(1 - d(e, e_lj)) t_lj`.
fn activity(percept: &Percept, c: &Couplet, trigger: f64) -> f64 {
    (1.0 - percept.distance(&c.percept)) * trigger
}

/// One stored sequence with the trigger of each couplet.
#[derive(Clone, Debug, PartialEq)]
struct Sequence {
    couplets: Vec<Couplet>,
    triggers: Vec<f64>,
}

/// The contextual layer's memory: the STM, the LTM with its triggers, and the discrepancy.
/// Every buffer is allocated when the memory is made, so a round allocates nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct ContextualMemory {
    params: ContextualParams,
    stm: Vec<Couplet>,
    ltm: Vec<Sequence>,
    /// The LTM slot the next sequence goes to once the LTM is full (first in, first out).
    oldest: usize,
    /// Over the last `sequence_width` rounds: whether the layer drove the round and it paid
    /// nothing.
    misses: Vec<bool>,
    miss_at: usize,
    /// The couplets (sequence, index) selected for the proposal that drove this round.
    chain: Vec<(usize, usize)>,
}

impl ContextualMemory {
    /// An empty memory (parameters assumed checked: see [`ContextualParams::check`]).
    pub fn new(params: ContextualParams) -> Self {
        let (h, w) = (params.ltm_height, params.sequence_width);
        Self {
            params,
            stm: Vec::with_capacity(w),
            ltm: Vec::with_capacity(h),
            oldest: 0,
            misses: vec![false; w],
            miss_at: 0,
            chain: Vec::with_capacity(h * w),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &ContextualParams {
        &self.params
    }

    /// The couplets in the STM, oldest first.
    pub fn stm(&self) -> &[Couplet] {
        &self.stm
    }

    /// The sequences in the LTM, in slot order, each with its couplets' triggers.
    pub fn ltm(&self) -> impl Iterator<Item = (&[Couplet], &[f64])> {
        self.ltm
            .iter()
            .map(|s| (s.couplets.as_slice(), s.triggers.as_slice()))
    }

    /// The discrepancy `D` in [0, 1]: the share of the last `sequence_width` rounds that the
    /// layer drove and that paid nothing.
    pub fn discrepancy(&self) -> f64 {
        self.misses.iter().filter(|&&m| m).count() as f64 / self.misses.len() as f64
    }

    /// Whether the layer's proposals may drive a round: `D < theta_D`.
    pub fn enabled(&self) -> bool {
        self.discrepancy() < self.params.discrepancy_threshold
    }

    /// The largest activity of a stored couplet for `percept`, `f = (1 - d(e, e_lj)) t_lj`.
    fn max_activity(&self, percept: &Percept) -> f64 {
        let mut max = f64::NEG_INFINITY;
        for s in &self.ltm {
            for (c, t) in s.couplets.iter().zip(&s.triggers) {
                max = max.max(activity(percept, c, *t));
            }
        }
        max
    }

    /// Recall: the couplets whose activity `f = (1 - d(e, e_lj)) t_lj` is above the selection
    /// threshold and at least %-WTA times the largest activity vote for their actions with
    /// their activities; the action with the largest vote is proposed, a tie between actions
    /// broken by one uniform draw from `rng`. `None` when no couplet passes the selection
    /// threshold. Records the winner's voters for chaining ([`ContextualMemory::learn`] with
    /// `drove`). Allocates nothing.
    pub fn recall(&mut self, percept: &Percept, rng: &mut SimRng) -> Option<Proposal> {
        self.chain.clear();
        let max = self.max_activity(percept);
        let theta = self.params.selection_threshold;
        // An empty LTM has no activity (-inf): nothing passes.
        if max <= theta {
            return None;
        }
        let floor = self.params.wta * max;
        let selected = |f: f64| f > theta && f >= floor;
        let mut votes = [0.0f64; 3];
        let mut best = [0.0f64; 3];
        for s in &self.ltm {
            for (c, t) in s.couplets.iter().zip(&s.triggers) {
                let f = activity(percept, c, *t);
                if selected(f) {
                    let i = c.action.index();
                    votes[i] += f;
                    best[i] = best[i].max(f);
                }
            }
        }
        let top = votes[0].max(votes[1]).max(votes[2]);
        let mut tied = [0usize; 3];
        let mut n = 0;
        for (i, v) in votes.iter().enumerate() {
            if *v == top {
                tied[n] = i;
                n += 1;
            }
        }
        let win = if n == 1 {
            tied[0]
        } else {
            tied[rng.random_range(0..n)]
        };
        let action = Action::from_index(win);
        for (l, s) in self.ltm.iter().enumerate() {
            for (j, (c, t)) in s.couplets.iter().zip(&s.triggers).enumerate() {
                if c.action == action && selected(activity(percept, c, *t)) {
                    self.chain.push((l, j));
                }
            }
        }
        Some(Proposal {
            action,
            activity: best[win],
            confidence: votes[win] / (votes[0] + votes[1] + votes[2]),
        })
    }

    /// Learn from a counted round: `percept` is what the agent perceived when it chose, `action`
    /// what it did, `payoff` its own payoff and `next` its new state; `drove` whether the
    /// layer's proposal chose the round. In order: every trigger decays, `t <- 1 + (t - 1)(1 -
    /// lambda)`; if the layer drove the round, the couplet after each selected one gets the
    /// trigger reset; the round's miss (drove and paid nothing) enters the discrepancy window;
    /// the couplet `(percept, realised(action, next))` enters the STM (the oldest dropped when
    /// full); if the round paid anything, the STM is stored in the LTM (the oldest sequence
    /// replaced when full) with every trigger at 1, and cleared.
    pub fn learn(
        &mut self,
        percept: &Percept,
        action: Action,
        payoff: f64,
        next: State,
        drove: bool,
    ) {
        let keep = 1.0 - self.params.trigger_decay;
        for s in &mut self.ltm {
            for t in &mut s.triggers {
                *t = 1.0 + (*t - 1.0) * keep;
            }
        }
        if drove {
            for &(l, j) in &self.chain {
                let s = &mut self.ltm[l];
                if j + 1 < s.triggers.len() {
                    s.triggers[j + 1] = self.params.trigger_reset;
                }
            }
        }
        self.chain.clear();
        let rewarded = payoff > 0.0;
        self.misses[self.miss_at] = drove && !rewarded;
        self.miss_at = (self.miss_at + 1) % self.misses.len();
        if self.stm.len() == self.params.sequence_width {
            self.stm.remove(0);
        }
        self.stm.push(Couplet {
            percept: *percept,
            action: realised(action, next),
        });
        if rewarded {
            self.store();
        }
    }

    /// Copy the STM into the LTM as a sequence and clear it.
    fn store(&mut self) {
        if self.ltm.len() < self.params.ltm_height {
            self.ltm.push(Sequence {
                couplets: Vec::with_capacity(self.params.sequence_width),
                triggers: Vec::with_capacity(self.params.sequence_width),
            });
            let s = self.ltm.last_mut().expect("just pushed");
            s.couplets.extend_from_slice(&self.stm);
            s.triggers.resize(self.stm.len(), 1.0);
        } else {
            let s = &mut self.ltm[self.oldest];
            s.couplets.clear();
            s.couplets.extend_from_slice(&self.stm);
            s.triggers.clear();
            s.triggers.resize(self.stm.len(), 1.0);
            self.oldest = (self.oldest + 1) % self.params.ltm_height;
        }
        self.stm.clear();
    }
}

/// A learner with the contextual layer on top of an adaptive learner: each round the memory
/// recalls; its proposal drives the round when there is one and the layer is enabled, otherwise
/// the inner learner chooses. Both layers learn from every counted round (the inner one from the
/// action actually taken). `policy` and `values` are the inner learner's: the adaptive layer's
/// state, which the round's records show beside the actions actually taken.
pub struct Contextual {
    memory: ContextualMemory,
    inner: Box<dyn Learner>,
    name: String,
    /// The partner's action in the last counted round (`None` before the first).
    last_partner: Option<Action>,
    /// Whether the layer chose the round being played.
    drove: bool,
    /// How many counted rounds the layer chose.
    driven: u64,
}

impl Contextual {
    /// The layer with `params` over `inner`; its name is `contextual+INNER`.
    pub fn new(params: ContextualParams, inner: Box<dyn Learner>) -> Self {
        let name = format!("contextual+{}", inner.name());
        Self {
            memory: ContextualMemory::new(params),
            inner,
            name,
            last_partner: None,
            drove: false,
            driven: 0,
        }
    }

    /// The memory.
    pub fn memory(&self) -> &ContextualMemory {
        &self.memory
    }

    /// How many counted rounds the layer's proposal chose.
    pub fn driven(&self) -> u64 {
        self.driven
    }

    fn percept(&self, own: State) -> Percept {
        Percept {
            own,
            partner: self.last_partner,
        }
    }
}

impl std::fmt::Debug for Contextual {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Contextual")
            .field("name", &self.name)
            .field("memory", &self.memory)
            .finish()
    }
}

impl Learner for Contextual {
    fn name(&self) -> &str {
        &self.name
    }
    fn choose(&mut self, state: State, rng: &mut SimRng) -> Action {
        self.choose_in(state, &RoundContext::default(), rng)
    }
    fn choose_in(&mut self, state: State, cx: &RoundContext, rng: &mut SimRng) -> Action {
        let percept = self.percept(state);
        match self.memory.recall(&percept, rng) {
            Some(p) if self.memory.enabled() => {
                self.drove = true;
                p.action
            }
            _ => {
                self.drove = false;
                self.inner.choose_in(state, cx, rng)
            }
        }
    }
    fn learn(&mut self, t: &Transition) {
        self.learn_in(t, &RoundContext::default())
    }
    fn learn_in(&mut self, t: &Transition, cx: &RoundContext) {
        self.inner.learn_in(t, cx);
        let percept = self.percept(t.prev);
        self.memory
            .learn(&percept, t.action, t.payoff, t.next, self.drove);
        self.driven += u64::from(self.drove);
        self.drove = false;
        self.last_partner = cx.partner.map(|p| p.action);
    }
    fn policy(&self, state: State) -> [f64; 3] {
        self.inner.policy(state)
    }
    fn values(&self) -> [f64; 3] {
        self.inner.values()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crl_adaptive::{Fixed, NoLearner, PartnerMove, UniformRandom};
    use rand::SeedableRng;

    fn p(own: State, partner: Option<Action>) -> Percept {
        Percept { own, partner }
    }

    fn params() -> ContextualParams {
        ContextualParams::default()
    }

    #[test]
    fn defaults_pass_and_each_bound_is_refused_by_key() {
        assert_eq!(params().check(), Ok(()));
        let bad = [
            (
                ContextualParams {
                    ltm_height: 0,
                    ..params()
                },
                "ltm_height",
                "an integer in [1, 1024]",
            ),
            (
                ContextualParams {
                    ltm_height: 1025,
                    ..params()
                },
                "ltm_height",
                "an integer in [1, 1024]",
            ),
            (
                ContextualParams {
                    sequence_width: 0,
                    ..params()
                },
                "sequence_width",
                "an integer in [1, 256]",
            ),
            (
                ContextualParams {
                    discrepancy_threshold: 1.5,
                    ..params()
                },
                "discrepancy_threshold",
                "a number in [0, 1]",
            ),
            (
                ContextualParams {
                    selection_threshold: -0.1,
                    ..params()
                },
                "selection_threshold",
                "a number in [0, 1]",
            ),
            (
                ContextualParams {
                    wta: f64::NAN,
                    ..params()
                },
                "wta",
                "a number in [0, 1]",
            ),
            (
                ContextualParams {
                    trigger_reset: 0.5,
                    ..params()
                },
                "trigger_reset",
                "a number in [1, 100]",
            ),
            (
                ContextualParams {
                    trigger_decay: 2.0,
                    ..params()
                },
                "trigger_decay",
                "a number in [0, 1]",
            ),
        ];
        for (q, key, allowed) in bad {
            let e = q.check().unwrap_err();
            assert_eq!((e.key, e.allowed), (key, allowed));
            assert!(e.to_string().starts_with(&format!("`{key}` = ")), "{e}");
        }
        // The bounds themselves are allowed.
        let edge = ContextualParams {
            ltm_height: MAX_LTM_HEIGHT,
            sequence_width: 1,
            discrepancy_threshold: 0.0,
            selection_threshold: 1.0,
            wta: 0.0,
            trigger_reset: MAX_TRIGGER_RESET,
            trigger_decay: 1.0,
        };
        assert_eq!(edge.check(), Ok(()));
    }

    #[test]
    fn distance_is_the_share_of_differing_components() {
        let a = p(State::High, Some(Action::GoLow));
        assert_eq!(a.distance(&a), 0.0);
        assert_eq!(a.distance(&p(State::Low, Some(Action::GoLow))), 0.5);
        assert_eq!(a.distance(&p(State::High, None)), 0.5);
        assert_eq!(a.distance(&p(State::Tie, Some(Action::GoHigh))), 1.0);
    }

    #[test]
    fn a_rewarded_round_stores_the_stm_and_clears_it() {
        let mut m = ContextualMemory::new(params());
        let e0 = p(State::Tie, None);
        let e1 = p(State::Tie, Some(Action::GoHigh));
        // A tie (nothing paid) stays in the STM.
        m.learn(&e0, Action::GoHigh, 0.0, State::Tie, false);
        assert_eq!(m.stm().len(), 1);
        assert_eq!(m.ltm().count(), 0);
        // The low payoff is a reward: the two couplets become one sequence.
        m.learn(&e1, Action::GoLow, 1.0, State::Low, false);
        assert!(m.stm().is_empty());
        let seqs: Vec<_> = m.ltm().collect();
        assert_eq!(seqs.len(), 1);
        assert_eq!(
            seqs[0].0,
            &[
                Couplet {
                    percept: e0,
                    action: Action::GoHigh
                },
                Couplet {
                    percept: e1,
                    action: Action::GoLow
                }
            ]
        );
        assert_eq!(seqs[0].1, &[1.0, 1.0]);
    }

    #[test]
    fn none_is_stored_as_the_spot_the_outcome_shows() {
        assert_eq!(realised(Action::None, State::High), Action::GoHigh);
        assert_eq!(realised(Action::None, State::Low), Action::GoLow);
        assert_eq!(realised(Action::None, State::Tie), Action::None);
        assert_eq!(realised(Action::GoLow, State::High), Action::GoLow);
    }

    #[test]
    fn the_stm_keeps_the_last_width_couplets_and_the_ltm_replaces_its_oldest() {
        let q = ContextualParams {
            ltm_height: 2,
            sequence_width: 2,
            ..params()
        };
        let mut m = ContextualMemory::new(q);
        let e = |s| p(s, None);
        for s in [State::High, State::Low, State::Tie] {
            m.learn(&e(s), Action::GoHigh, 0.0, State::Tie, false);
        }
        let kept: Vec<State> = m.stm().iter().map(|c| c.percept.own).collect();
        assert_eq!(kept, [State::Low, State::Tie]);
        // Three rewarded one-couplet sequences into two slots: the first is replaced.
        m.stm.clear();
        for s in [State::High, State::Low, State::Tie] {
            m.learn(&e(s), Action::GoLow, 4.0, State::High, false);
        }
        let firsts: Vec<State> = m.ltm().map(|(c, _)| c[0].percept.own).collect();
        assert_eq!(firsts, [State::Tie, State::Low]);
    }

    #[test]
    fn recall_follows_the_hand_computed_activities() {
        let mut m = ContextualMemory::new(params());
        let mut rng = SimRng::seed_from_u64(1);
        let hi_lo = p(State::High, Some(Action::GoLow));
        let lo_hi = p(State::Low, Some(Action::GoHigh));
        // Empty memory: nothing to propose.
        assert_eq!(m.recall(&hi_lo, &mut rng), None);
        // One sequence: after high (partner went low) go low, rewarded.
        m.learn(&hi_lo, Action::GoLow, 1.0, State::Low, false);
        // Exact match: f = 1 > 0.5, proposed with the whole vote.
        let r = m.recall(&hi_lo, &mut rng).unwrap();
        assert_eq!(
            r,
            Proposal {
                action: Action::GoLow,
                activity: 1.0,
                confidence: 1.0
            }
        );
        // Half a match: f = 0.5, not above the selection threshold 0.5.
        assert_eq!(m.recall(&p(State::High, None), &mut rng), None);
        // No match at all.
        assert_eq!(m.recall(&lo_hi, &mut rng), None);
        // A second sequence: after low (partner went high) go high.
        m.learn(&lo_hi, Action::GoHigh, 4.0, State::High, false);
        assert_eq!(m.recall(&lo_hi, &mut rng).unwrap().action, Action::GoHigh);
        // A third, conflicting with the first on the same percept: an even vote, broken by the
        // RNG: both actions come up over draws.
        m.learn(&hi_lo, Action::GoHigh, 4.0, State::High, false);
        let mut seen = [false; 3];
        for _ in 0..64 {
            let r = m.recall(&hi_lo, &mut rng).unwrap();
            assert_eq!(r.confidence, 0.5);
            seen[r.action.index()] = true;
        }
        assert_eq!(seen, [true, true, false]);
    }

    #[test]
    fn wta_keeps_only_couplets_near_the_best() {
        // Two sequences: one matching exactly (f = 1) for go-low, one half (f = 0.5 x 2 after a
        // raised trigger) for go-high; with %-WTA 0.9 only the best competes.
        let q = ContextualParams {
            selection_threshold: 0.2,
            ..params()
        };
        let mut m = ContextualMemory::new(q);
        let mut rng = SimRng::seed_from_u64(2);
        let e = p(State::High, Some(Action::GoLow));
        m.learn(&e, Action::GoLow, 1.0, State::Low, false);
        m.learn(
            &p(State::Low, Some(Action::GoLow)),
            Action::GoHigh,
            4.0,
            State::High,
            false,
        );
        let r = m.recall(&e, &mut rng).unwrap();
        assert_eq!((r.action, r.confidence), (Action::GoLow, 1.0));
        // With %-WTA 0.4 both compete: votes 1 for go-low, 0.5 for go-high.
        m.params.wta = 0.4;
        let r = m.recall(&e, &mut rng).unwrap();
        assert_eq!(r.action, Action::GoLow);
        assert!((r.confidence - 1.0 / 1.5).abs() < 1e-12);
    }

    #[test]
    fn a_selected_couplet_raises_its_successors_trigger_which_decays_to_one() {
        let mut m = ContextualMemory::new(params());
        let mut rng = SimRng::seed_from_u64(3);
        let a = p(State::Tie, None);
        let b = p(State::Tie, Some(Action::GoHigh));
        // A two-couplet sequence: a tie after a (nothing paid), then a reward after b.
        m.learn(&a, Action::GoHigh, 0.0, State::Tie, false);
        m.learn(&b, Action::GoLow, 1.0, State::Low, false);
        // Recall on a selects couplet 0; the round, driven by the layer, pays nothing.
        assert_eq!(m.recall(&a, &mut rng).unwrap().action, Action::GoHigh);
        m.learn(&a, Action::GoHigh, 0.0, State::Tie, true);
        let t: Vec<f64> = m.ltm().next().unwrap().1.to_vec();
        assert_eq!(t, [1.0, 2.0]);
        // Now a percept half like b is selected through its trigger: f = 0.5 x 2 = 1.
        let half_b = p(State::Low, Some(Action::GoHigh));
        let r = m.recall(&half_b, &mut rng).unwrap();
        assert_eq!((r.action, r.activity), (Action::GoLow, 1.0));
        // An undriven round: the trigger decays half-way back to 1 (lambda = 0.5), and again.
        m.learn(&half_b, Action::GoHigh, 0.0, State::Tie, false);
        assert_eq!(m.ltm().next().unwrap().1, &[1.0, 1.5]);
        m.learn(&half_b, Action::GoHigh, 0.0, State::Tie, false);
        assert_eq!(m.ltm().next().unwrap().1, &[1.0, 1.25]);
    }

    #[test]
    fn discrepancy_counts_driven_rounds_that_paid_nothing_over_the_window() {
        let q = ContextualParams {
            sequence_width: 4,
            discrepancy_threshold: 0.5,
            ..params()
        };
        let mut m = ContextualMemory::new(q);
        let e = p(State::Tie, None);
        assert_eq!(m.discrepancy(), 0.0);
        assert!(m.enabled());
        m.learn(&e, Action::GoHigh, 0.0, State::Tie, true); // miss
        m.learn(&e, Action::GoHigh, 0.0, State::Tie, false); // not driven: no miss
        assert_eq!(m.discrepancy(), 0.25);
        assert!(m.enabled());
        m.learn(&e, Action::GoHigh, 0.0, State::Tie, true); // miss: D = 0.5, not below 0.5
        assert_eq!(m.discrepancy(), 0.5);
        assert!(!m.enabled());
        m.learn(&e, Action::GoHigh, 4.0, State::High, true); // driven and paid
        m.learn(&e, Action::GoHigh, 0.0, State::Tie, false); // the first miss leaves the window
        assert_eq!(m.discrepancy(), 0.25);
        assert!(m.enabled());
    }

    fn partner(action: Action, payoff: f64) -> RoundContext {
        RoundContext {
            round: 1,
            partner: Some(PartnerMove { action, payoff }),
        }
    }

    #[test]
    fn the_wrapper_lets_a_confident_memory_drive_and_the_learner_choose_otherwise() {
        // Over a learner that always goes high, a memory that learnt "after high with the partner
        // low, go low" proposes go-low there and nowhere else.
        let mut c = Contextual::new(params(), Box::new(Fixed::new(Action::GoHigh)));
        assert_eq!(c.name(), "contextual+always-high");
        let mut rng = SimRng::seed_from_u64(4);
        // Round 1 (percept: tie, no partner yet): the learner's go-high; the partner went low.
        assert_eq!(
            c.choose_in(State::Tie, &RoundContext::default(), &mut rng),
            Action::GoHigh
        );
        c.learn_in(
            &Transition {
                prev: State::Tie,
                action: Action::GoHigh,
                payoff: 4.0,
                next: State::High,
            },
            &partner(Action::GoLow, 1.0),
        );
        assert_eq!(c.driven(), 0);
        // Round 2 (percept: high, partner low): the memory's couplet (tie, none) -> go-high is
        // not near enough (f = 0); the learner chooses.
        assert_eq!(
            c.choose_in(State::High, &RoundContext::default(), &mut rng),
            Action::GoHigh
        );
        // Given from outside: the layer took go-low in that percept and got the low payoff.
        c.learn_in(
            &Transition {
                prev: State::High,
                action: Action::GoLow,
                payoff: 1.0,
                next: State::Low,
            },
            &partner(Action::GoHigh, 4.0),
        );
        // The same percept again later: the memory drives.
        c.last_partner = Some(Action::GoLow);
        assert_eq!(
            c.choose_in(State::High, &RoundContext::default(), &mut rng),
            Action::GoLow
        );
        assert_eq!(c.policy(State::High), [1.0, 0.0, 0.0]);
        c.learn_in(
            &Transition {
                prev: State::High,
                action: Action::GoLow,
                payoff: 1.0,
                next: State::Low,
            },
            &partner(Action::GoHigh, 4.0),
        );
        assert_eq!(c.driven(), 1);
    }

    #[test]
    fn over_no_learner_the_memory_stores_what_the_reactive_layer_did() {
        let mut c = Contextual::new(params(), Box::new(NoLearner));
        let mut rng = SimRng::seed_from_u64(5);
        assert_eq!(c.choose(State::Tie, &mut rng), Action::None);
        // The reactive layer took the high spot: stored as go-high.
        c.learn(&Transition {
            prev: State::Tie,
            action: Action::None,
            payoff: 4.0,
            next: State::High,
        });
        assert_eq!(c.memory().ltm().next().unwrap().0[0].action, Action::GoHigh);
        // Same percept (tie, no partner seen through `learn`): the memory proposes go-high.
        c.last_partner = None;
        assert_eq!(c.choose(State::Tie, &mut rng), Action::GoHigh);
    }

    #[test]
    fn same_seed_same_choices() {
        let run = |seed| {
            let mut c = Contextual::new(params(), Box::new(UniformRandom));
            let mut rng = SimRng::seed_from_u64(seed);
            let mut env = SimRng::seed_from_u64(seed + 100);
            let mut s = State::Tie;
            let mut out = Vec::new();
            for round in 1..=200 {
                let a = c.choose_in(s, &RoundContext::default(), &mut rng);
                let next = State::ALL[env.random_range(0..3)];
                let payoff = match next {
                    State::High => 4.0,
                    State::Low => 1.0,
                    State::Tie => 0.0,
                };
                let pa = Action::ALL[env.random_range(0..3)];
                c.learn_in(
                    &Transition {
                        prev: s,
                        action: a,
                        payoff,
                        next,
                    },
                    &RoundContext {
                        round,
                        partner: Some(PartnerMove {
                            action: pa,
                            payoff: 0.0,
                        }),
                    },
                );
                out.push(a);
                s = next;
            }
            (out, c.driven())
        };
        let a = run(7);
        assert_eq!(a, run(7));
        assert!(a.1 > 0, "the memory drove no round in 200");
    }
}
