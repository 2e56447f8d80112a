//! The convention detector: a declared definition of a convention in the outcome sequence (who
//! got the high payoff, round by round), scored by the same code for the model and the humans.
//!
//! A convention is a run of at least `k` consecutive rounds that follows one rule:
//! [`Rule::Dominance`] (one player gets the high payoff every round) or [`Rule::TurnTaking`]
//! (the players alternate in getting it, no tie between), both read in the outcome sequence; or
//! [`Rule::FixedSpots`] (one player takes the top spot every round, the other the bottom, the
//! convention Hawkins & Goldstone's analysis describes in the ballistic game, where people
//! "use the random assignment of the payoffs to coordinate"), read in the direction sequence
//! (who took the top spot). Runs are maximal, so a run of a rule is counted once, from its
//! first round. Per dyad ([`DyadConventions`]): its runs, its
//! kind (the rule covering the most rounds), the onset (first round inside a convention) and
//! the rounds inside conventions; per condition ([`ConventionShares`]): the share of dyads of
//! each kind, the onsets and the share of rounds inside conventions.
//!
//! The definition (`k` and the rules) is a value, [`Detector`], checked when made; the file it
//! is declared in is read above this crate (`experiments/conventions.toml`).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::{Code, MeanSe};

/// A rule an outcome sequence may follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rule {
    /// One player gets the high payoff every round.
    Dominance,
    /// The players alternate in getting the high payoff, no tie between.
    TurnTaking,
    /// One player takes the top spot every round (the direction sequence), no tie between.
    FixedSpots,
}

impl Rule {
    /// Every rule, in the order of their names in outputs.
    pub const ALL: [Rule; 3] = [Rule::Dominance, Rule::TurnTaking, Rule::FixedSpots];

    /// The rule's name in files and outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            Rule::Dominance => "dominance",
            Rule::TurnTaking => "turn-taking",
            Rule::FixedSpots => "fixed-spots",
        }
    }

    /// Dense index 0..3.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether round `b` continues a run of this rule whose last round is `a`.
    fn continues(self, a: Code, b: Code) -> bool {
        a != Code::T
            && b != Code::T
            && match self {
                Rule::Dominance | Rule::FixedSpots => a == b,
                Rule::TurnTaking => a != b,
            }
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Rule {
    type Err = DetectorError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Rule::ALL
            .into_iter()
            .find(|r| r.as_str() == s)
            .ok_or_else(|| DetectorError::UnknownRule { name: s.to_owned() })
    }
}

/// Why a detector definition was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DetectorError {
    /// `k` below 2: one round follows every rule.
    #[error("min_rounds = {k}: allowed an integer >= 2 (one round follows every rule)")]
    MinRounds {
        /// The value given.
        k: i64,
    },
    /// A rule that is not one of [`Rule::ALL`].
    #[error("unknown rule `{name}`; allowed: dominance, turn-taking, fixed-spots")]
    UnknownRule {
        /// The name given.
        name: String,
    },
    /// No rule, or one rule twice.
    #[error(
        "rules: allowed a non-empty list of distinct rules (dominance, turn-taking, fixed-spots)"
    )]
    Rules,
}

/// A convention detector: the minimum run length `k` and the rules looked for.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Detector {
    min_rounds: usize,
    rules: Vec<Rule>,
}

/// One maximal run of a rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Run {
    /// The rule the run follows.
    pub rule: Rule,
    /// Its first round, 1-based.
    pub start: u32,
    /// Its length in rounds (at least `k`).
    pub len: u32,
}

/// A dyad's conventions.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DyadConventions {
    /// Every maximal run of at least `k` rounds, by start round (a dominance run and a
    /// turn-taking run may share their border round).
    pub runs: Vec<Run>,
    /// The rule covering the most rounds (the first in the detector's order on a tie); `None`
    /// when no convention formed.
    pub kind: Option<Rule>,
    /// The first round inside a convention, 1-based.
    pub onset: Option<u32>,
    /// Rounds inside a convention (a round inside two runs counted once).
    pub rounds_inside: u32,
    /// Rounds inside a convention of each rule, in [`Rule::ALL`] order.
    pub rounds_by_rule: [u32; 3],
    /// The dyad's rounds.
    pub rounds: u32,
}

impl Detector {
    /// A detector of runs of at least `min_rounds` rounds following one of `rules`.
    pub fn new(min_rounds: u64, rules: &[Rule]) -> Result<Self, DetectorError> {
        if min_rounds < 2 {
            return Err(DetectorError::MinRounds {
                k: i64::try_from(min_rounds).unwrap_or(i64::MAX),
            });
        }
        let mut seen = [false; 3];
        for r in rules {
            if std::mem::replace(&mut seen[r.index()], true) {
                return Err(DetectorError::Rules);
            }
        }
        if rules.is_empty() {
            return Err(DetectorError::Rules);
        }
        Ok(Self {
            min_rounds: usize::try_from(min_rounds).unwrap_or(usize::MAX),
            rules: rules.to_vec(),
        })
    }

    /// The minimum run length `k`.
    pub fn min_rounds(&self) -> usize {
        self.min_rounds
    }

    /// The rules, in the order declared.
    pub fn rules(&self) -> &[Rule] {
        &self.rules
    }

    /// Find the conventions of one dyad: its outcome sequence (who got the high payoff each
    /// round, [`Code`]) and its direction sequence (who took the top spot), of equal length.
    pub fn detect(&self, outcomes: &[Code], directions: &[Code]) -> DyadConventions {
        let mut runs = Vec::new();
        for &rule in &self.rules {
            let outcomes = match rule {
                Rule::Dominance | Rule::TurnTaking => outcomes,
                Rule::FixedSpots => directions,
            };
            let mut start = 0;
            for i in 1..=outcomes.len() {
                let goes_on = i < outcomes.len() && rule.continues(outcomes[i - 1], outcomes[i]);
                if !goes_on {
                    let len = i - start;
                    if len >= self.min_rounds && outcomes[start] != Code::T {
                        runs.push(Run {
                            rule,
                            start: start as u32 + 1,
                            len: len as u32,
                        });
                    }
                    start = i;
                }
            }
        }
        runs.sort_by_key(|r| (r.start, r.rule));
        let mut inside = vec![false; outcomes.len().max(directions.len())];
        let mut by_rule = [0u32; 3];
        for r in &runs {
            by_rule[r.rule.index()] += r.len;
            let a = r.start as usize - 1;
            inside[a..a + r.len as usize].fill(true);
        }
        let kind = self
            .rules
            .iter()
            .copied()
            .filter(|r| by_rule[r.index()] > 0)
            .fold(None, |best: Option<Rule>, r| match best {
                Some(b) if by_rule[b.index()] >= by_rule[r.index()] => Some(b),
                _ => Some(r),
            });
        DyadConventions {
            onset: runs.first().map(|r| r.start),
            kind,
            rounds_inside: inside.iter().filter(|&&x| x).count() as u32,
            rounds_by_rule: by_rule,
            rounds: outcomes.len().max(directions.len()) as u32,
            runs,
        }
    }
}

/// A condition's convention measures over its dyads.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConventionShares {
    /// Dyads scored.
    pub dyads: usize,
    /// Share of dyads with any convention (mean and SE of the 0/1 values over dyads).
    pub any: MeanSe,
    /// Share of dyads whose kind is each rule, in [`Rule::ALL`] order.
    pub by_kind: [MeanSe; 3],
    /// Onset round over the dyads with a convention.
    pub onset: MeanSe,
    /// Each dyad's share of rounds inside conventions, over dyads.
    pub inside: MeanSe,
}

impl ConventionShares {
    /// Summarise the dyads of a condition.
    pub fn of(dyads: &[DyadConventions]) -> Self {
        let flag = |f: &dyn Fn(&DyadConventions) -> bool| -> MeanSe {
            MeanSe::of(
                &dyads
                    .iter()
                    .map(|d| f64::from(u8::from(f(d))))
                    .collect::<Vec<_>>(),
            )
        };
        let onsets: Vec<f64> = dyads
            .iter()
            .filter_map(|d| d.onset.map(f64::from))
            .collect();
        let inside: Vec<f64> = dyads
            .iter()
            .filter(|d| d.rounds > 0)
            .map(|d| f64::from(d.rounds_inside) / f64::from(d.rounds))
            .collect();
        Self {
            dyads: dyads.len(),
            any: flag(&|d| d.kind.is_some()),
            by_kind: Rule::ALL.map(|r| flag(&|d| d.kind == Some(r))),
            onset: MeanSe::of(&onsets),
            inside: MeanSe::of(&inside),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Code::{A, B, T};

    fn det(k: u64) -> Detector {
        Detector::new(k, &[Rule::Dominance, Rule::TurnTaking]).unwrap()
    }

    /// Outcomes alone: every direction a tie, so no fixed-spots run.
    fn out(d: &Detector, s: &[Code]) -> DyadConventions {
        d.detect(s, &vec![T; s.len()])
    }

    #[test]
    fn definitions_are_checked() {
        assert_eq!(
            Detector::new(1, &Rule::ALL).unwrap_err().to_string(),
            "min_rounds = 1: allowed an integer >= 2 (one round follows every rule)"
        );
        assert_eq!(Detector::new(3, &[]).unwrap_err(), DetectorError::Rules);
        assert_eq!(
            Detector::new(3, &[Rule::Dominance, Rule::Dominance]).unwrap_err(),
            DetectorError::Rules
        );
        assert_eq!(
            "taking-turns".parse::<Rule>().unwrap_err().to_string(),
            "unknown rule `taking-turns`; allowed: dominance, turn-taking, fixed-spots"
        );
        assert_eq!("turn-taking".parse::<Rule>(), Ok(Rule::TurnTaking));
    }

    #[test]
    fn runs_by_hand() {
        // Rounds 1-2 noise, 3-6 A dominates (4 rounds), 6-10 alternate A B A B A (5 rounds,
        // sharing round 6), 11 a tie, 12-13 B B.
        let s = [B, T, A, A, A, A, B, A, B, A, T, B, B];
        let d = out(&det(4), &s);
        assert_eq!(
            d.runs,
            [
                Run {
                    rule: Rule::Dominance,
                    start: 3,
                    len: 4
                },
                Run {
                    rule: Rule::TurnTaking,
                    start: 6,
                    len: 5
                }
            ]
        );
        assert_eq!(d.onset, Some(3));
        assert_eq!(d.rounds_inside, 8); // rounds 3..=10
        assert_eq!(d.rounds_by_rule, [4, 5, 0]);
        assert_eq!(d.kind, Some(Rule::TurnTaking));
        assert_eq!(d.rounds, 13);
        // With k = 6 neither run counts.
        let d = out(&det(6), &s);
        assert_eq!((d.kind, d.onset, d.rounds_inside), (None, None, 0));
        // Only dominance looked for, k = 2: rounds 3-6 and 12-13.
        let d = out(&Detector::new(2, &[Rule::Dominance]).unwrap(), &s);
        assert_eq!(d.runs.len(), 2);
        assert_eq!(d.rounds_inside, 6);
        assert_eq!(d.kind, Some(Rule::Dominance));
    }

    #[test]
    fn ties_break_runs_and_never_start_one() {
        let d = out(&det(2), &[T, T, T, T]);
        assert!(d.runs.is_empty());
        let d = out(&det(3), &[A, A, T, A, A, A]);
        assert_eq!(
            d.runs,
            [Run {
                rule: Rule::Dominance,
                start: 4,
                len: 3
            }]
        );
        assert_eq!(out(&det(2), &[]).rounds, 0);
    }

    #[test]
    fn a_tie_in_coverage_goes_to_the_first_declared_rule() {
        let s = [A, A, A, B, A, B];
        let both = out(&det(3), &s);
        assert_eq!(both.rounds_by_rule, [3, 4, 0]);
        let d = out(&det(3), &[A, A, A, A, B, A, B]);
        assert_eq!(d.rounds_by_rule, [4, 4, 0]);
        assert_eq!(d.kind, Some(Rule::Dominance));
        let rev = Detector::new(3, &[Rule::TurnTaking, Rule::Dominance]).unwrap();
        assert_eq!(
            out(&rev, &[A, A, A, A, B, A, B]).kind,
            Some(Rule::TurnTaking)
        );
    }

    #[test]
    fn condition_shares() {
        let k = det(3);
        let dyads = [
            out(&k, &[A, A, A, A]),    // dominance from 1, all inside
            out(&k, &[T, A, B, A, B]), // turn-taking from 2, 4 of 5 inside
            out(&k, &[T, T, A, B]),    // none
            out(&k, &[B, B, B, B]),    // dominance from 1
        ];
        let s = ConventionShares::of(&dyads);
        assert_eq!(s.dyads, 4);
        assert_eq!(s.any.mean, 0.75);
        assert_eq!(s.by_kind[0].mean, 0.5);
        assert_eq!(s.by_kind[1].mean, 0.25);
        assert_eq!((s.onset.mean, s.onset.n), (4.0 / 3.0, 3));
        assert!((s.inside.mean - (1.0 + 0.8 + 0.0 + 1.0) / 4.0).abs() < 1e-12);
    }

    #[test]
    fn fixed_spots_are_read_in_the_direction_sequence() {
        // Player 1 takes the top spot in rounds 2-7 while the high payoff moves at random: no
        // outcome rule, a fixed-spots run of 6.
        let outcomes = [T, A, B, B, A, B, A, T];
        let directions = [T, A, A, A, A, A, A, T];
        let d = Detector::new(5, &Rule::ALL)
            .unwrap()
            .detect(&outcomes, &directions);
        assert_eq!(
            d.runs,
            [Run {
                rule: Rule::FixedSpots,
                start: 2,
                len: 6
            }]
        );
        assert_eq!(d.kind, Some(Rule::FixedSpots));
        assert_eq!(d.rounds_by_rule, [0, 0, 6]);
        // Not looked for: nothing.
        assert_eq!(det(5).detect(&outcomes, &directions).kind, None);
    }

    #[test]
    fn swapping_the_players_changes_nothing() {
        let s = [B, A, A, A, B, A, B, B, B, T, A];
        let sw: Vec<Code> = s
            .iter()
            .map(|c| match c {
                A => B,
                B => A,
                T => T,
            })
            .collect();
        assert_eq!(out(&det(3), &s), out(&det(3), &sw));
        // With directions too: swapping both sequences' players.
        let d = [A, A, A, A, A, B, T, B, B, B, B];
        let dsw: Vec<Code> = d
            .iter()
            .map(|c| match c {
                A => B,
                B => A,
                T => T,
            })
            .collect();
        let all = Detector::new(3, &Rule::ALL).unwrap();
        assert_eq!(all.detect(&s, &d), all.detect(&sw, &dsw));
        assert_eq!(all.detect(&s, &d).rounds_by_rule[2], 9);
    }
}
