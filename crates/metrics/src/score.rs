//! Scoring recorded rounds: one function for the model and the humans, so both are measured by
//! the very same code.
//!
//! [`RoundOutcome`] is what the metrics need of a round, [`score_dyad`] gives a [`DyadScore`],
//! [`ConditionAccumulator`] gathers a condition's samples (one per [`Sample`]) and
//! [`MetricSummary`] is their mean, standard error and n.

use crate::{
    Code, DyadStability, Encoding, MeanSe, Sample, adaptive_reliance, efficiency, fairness,
};
use serde::Serialize;

/// What the metrics need of one round.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoundOutcome {
    /// Who got the high payoff (`None`: tie).
    pub high_winner: Option<usize>,
    /// Who took the top spot (`None`: tie).
    pub top_taker: Option<usize>,
    /// Points of both players together.
    pub points: f64,
}

/// A dyad's metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct DyadScore {
    /// Efficiency.
    pub efficiency: f64,
    /// Fairness.
    pub fairness: f64,
    /// Kept stability values.
    pub stability: DyadStability,
    /// Rounds each player got the high payoff.
    pub highs: [usize; 2],
    /// Ties.
    pub ties: usize,
}

/// Score a dyad's counted rounds at payoffs `high`/`low`.
pub fn score_dyad(rounds: &[RoundOutcome], high: f64, low: f64) -> DyadScore {
    let points: f64 = rounds.iter().map(|r| r.points).sum();
    let mut highs = [0usize; 2];
    let mut ties = 0;
    for r in rounds {
        match r.high_winner {
            Some(p) => highs[p.min(1)] += 1,
            None => ties += 1,
        }
    }
    let outcome: Vec<Code> = rounds
        .iter()
        .map(|r| Code::of_player(r.high_winner))
        .collect();
    let direction: Vec<Code> = rounds
        .iter()
        .map(|r| Code::of_player(r.top_taker))
        .collect();
    DyadScore {
        efficiency: efficiency(points, high, low, rounds.len()),
        fairness: fairness(highs[0], highs[1]),
        stability: DyadStability::new(&outcome, &direction),
        highs,
        ties,
    }
}

/// Streaming accumulator of a condition's metrics.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ConditionAccumulator {
    /// Per-dyad efficiency.
    pub efficiency: Vec<f64>,
    /// Per-dyad fairness.
    pub fairness: Vec<f64>,
    /// All kept stability values pooled (the original analysis' sample).
    pub stability: Vec<f64>,
    /// Each dyad's mean kept surprisal (dyads with no window left out).
    pub stability_by_dyad: Vec<f64>,
    /// Per-agent adaptive reliance (empty for humans).
    pub reliance: Vec<f64>,
    /// Dyads whose stability was kept in the direction encoding.
    pub direction_kept: usize,
    /// Replays in all dyads.
    pub replays: u64,
    /// Counted rounds that ended by timeout.
    pub timeouts: u64,
    /// Timed-out counted rounds that were escapes (`rounds.csv` `timeout_kind`).
    pub escapes: u64,
    /// Timed-out counted rounds that were standoffs.
    pub standoffs: u64,
}

impl ConditionAccumulator {
    /// Add one dyad's score.
    pub fn add(&mut self, s: &DyadScore) {
        self.efficiency.push(s.efficiency);
        self.fairness.push(s.fairness);
        self.add_stability(&s.stability);
    }
    /// Add one dyad's stability alone: its windows to the pooled sample, its mean (if it has
    /// windows) to the dyad sample, and its encoding to the count.
    pub fn add_stability(&mut self, s: &DyadStability) {
        self.stability.extend_from_slice(&s.values);
        let mean = s.mean();
        if !mean.is_nan() {
            self.stability_by_dyad.push(mean);
        }
        if s.encoding == Encoding::Direction {
            self.direction_kept += 1;
        }
    }
    /// Add one agent's reliance from its count of adaptive rounds.
    pub fn add_reliance(&mut self, adaptive: usize, rounds: usize) {
        self.reliance.push(adaptive_reliance(adaptive, rounds));
    }
    /// The values of one sample.
    pub fn sample(&self, sample: Sample) -> &[f64] {
        match sample {
            Sample::Efficiency => &self.efficiency,
            Sample::Fairness => &self.fairness,
            Sample::StabilityWindows => &self.stability,
            Sample::StabilityDyads => &self.stability_by_dyad,
            Sample::AdaptiveReliance => &self.reliance,
        }
    }
    /// The summary statistics.
    pub fn metrics(&self) -> MetricSummary {
        MetricSummary {
            efficiency: MeanSe::of(&self.efficiency),
            fairness: MeanSe::of(&self.fairness),
            stability: MeanSe::of(&self.stability),
            stability_by_dyad: MeanSe::of(&self.stability_by_dyad),
            adaptive_reliance: MeanSe::of(&self.reliance),
        }
    }
}

/// Mean, SE and n of each metric.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MetricSummary {
    /// Over dyads.
    pub efficiency: MeanSe,
    /// Over dyads.
    pub fairness: MeanSe,
    /// Over all kept surprisal values pooled.
    pub stability: MeanSe,
    /// Over dyads: each dyad's mean kept surprisal.
    pub stability_by_dyad: MeanSe,
    /// Over agents.
    pub adaptive_reliance: MeanSe,
}

impl MetricSummary {
    /// The summary of one sample.
    pub fn of(&self, sample: Sample) -> MeanSe {
        match sample {
            Sample::Efficiency => self.efficiency,
            Sample::Fairness => self.fairness,
            Sample::StabilityWindows => self.stability,
            Sample::StabilityDyads => self.stability_by_dyad,
            Sample::AdaptiveReliance => self.adaptive_reliance,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(w: Option<usize>, top: Option<usize>, points: f64) -> RoundOutcome {
        RoundOutcome {
            high_winner: w,
            top_taker: top,
            points,
        }
    }

    #[test]
    fn hand_made_dyad() {
        // 4 rounds at 4-1: A wins (top), tie, B wins (bottom high => A on top), A wins.
        let rounds = [
            r(Some(0), Some(0), 5.0),
            r(None, None, 0.0),
            r(Some(1), Some(0), 5.0),
            r(Some(0), Some(1), 5.0),
        ];
        let s = score_dyad(&rounds, 4.0, 1.0);
        assert!((s.efficiency - 15.0 / 20.0).abs() < 1e-12);
        assert!((s.fairness - 0.5).abs() < 1e-12);
        assert_eq!(s.highs, [2, 1]);
        assert_eq!(s.ties, 1);
        assert_eq!(s.stability.values.len(), 1);
    }

    #[test]
    fn the_dyad_sample_holds_one_mean_per_dyad_with_windows() {
        // Two dyads of 6 rounds (3 windows each) and one of 3 rounds (no window).
        let a = [r(Some(0), Some(0), 5.0); 6];
        let mut b = a;
        b[3] = r(Some(1), Some(1), 5.0);
        let mut acc = ConditionAccumulator::default();
        for d in [&a[..], &b[..], &a[..3]] {
            acc.add(&score_dyad(d, 4.0, 1.0));
        }
        assert_eq!(acc.stability.len(), 6);
        assert_eq!(acc.stability_by_dyad.len(), 2);
        let first = MeanSe::of(&acc.stability[..3]).mean;
        let second = MeanSe::of(&acc.stability[3..]).mean;
        assert_eq!(acc.stability_by_dyad, vec![first, second]);
        assert_eq!(acc.sample(Sample::StabilityDyads), &[first, second][..]);
        assert_eq!(acc.sample(Sample::Efficiency).len(), 3);
        assert_eq!(acc.metrics().of(Sample::StabilityDyads).n, 2);
    }
}
