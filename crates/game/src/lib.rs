//! The rules of the embodied Battle of the Exes (the paper's methods and the 2017 simulator): two reward spots at fixed
//! locations, the random draw of which one is high each round, when a round ends (a reach), who
//! gets what (payoffs, ties within the tie radius), and what a timeout means.
//!
//! Key types: [`Location`], [`Payoffs`], [`Arena`], [`Layout`] (this round's high/low
//! assignment), [`Resolution`] (the end of a round) with [`judge`], [`TimeoutPolicy`] and
//! [`Mode`].
//!
//! This crate knows nothing of layers, learning or bodies beyond their centre positions: the
//! rules judge points in the plane.

use glam::DVec2;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// One of the two fixed spot locations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Location {
    /// The top spot, (0, 5.2) by default.
    Top,
    /// The bottom spot, (0, 0.2) by default.
    Bottom,
}

impl Location {
    /// The other location.
    pub fn other(self) -> Location {
        match self {
            Location::Top => Location::Bottom,
            Location::Bottom => Location::Top,
        }
    }
    /// Name as written in outputs (`top` / `bottom`, as in the human data).
    pub fn as_str(self) -> &'static str {
        match self {
            Location::Top => "top",
            Location::Bottom => "bottom",
        }
    }
}

/// Ballistic (choose once, go straight) or dynamic (steer in real time) condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Ballistic.
    Ballistic,
    /// Dynamic.
    Dynamic,
}

impl Mode {
    /// Name as written in outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Ballistic => "ballistic",
            Mode::Dynamic => "dynamic",
        }
    }
}

/// Payoffs of the two spots; a tie pays 0 to both.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payoffs {
    /// Payoff of the high spot: 4 (high stakes) or 2 (low stakes).
    pub high: f64,
    /// Payoff of the low spot: 1.
    pub low: f64,
}

/// Arena geometry (all [ref-2017]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arena {
    /// Centre of the top spot. Default (0, 5.2).
    pub top: DVec2,
    /// Centre of the bottom spot. Default (0, 0.2).
    pub bottom: DVec2,
    /// A body reaches a spot when its centre is within this distance of the spot centre. 0.675.
    pub reach_radius: f64,
    /// The other body within this distance of the reached spot makes the round a tie. 1.5.
    pub tie_radius: f64,
}

impl Default for Arena {
    fn default() -> Self {
        Self {
            top: DVec2::new(0.0, 5.2),
            bottom: DVec2::new(0.0, 0.2),
            reach_radius: 0.675,
            tie_radius: 1.5,
        }
    }
}

impl Arena {
    /// Centre of a location.
    pub fn position(&self, at: Location) -> DVec2 {
        match at {
            Location::Top => self.top,
            Location::Bottom => self.bottom,
        }
    }

    /// Whether `p` is within reach of either spot: [`judge`] ends no round while this is false
    /// for both bodies.
    #[inline(always)]
    pub fn within_reach(&self, p: DVec2) -> bool {
        let r2 = self.reach_radius * self.reach_radius;
        (p.distance_squared(self.top) <= r2) | (p.distance_squared(self.bottom) <= r2)
    }

    /// The location whose spot `p` has reached, if any (the nearer one if, in a degenerate
    /// arena, both are within reach).
    pub fn reached(&self, p: DVec2) -> Option<Location> {
        let r2 = self.reach_radius * self.reach_radius;
        let dt = p.distance_squared(self.top);
        let db = p.distance_squared(self.bottom);
        match (dt <= r2, db <= r2) {
            (false, false) => None,
            (true, false) => Some(Location::Top),
            (false, true) => Some(Location::Bottom),
            (true, true) => Some(if dt <= db {
                Location::Top
            } else {
                Location::Bottom
            }),
        }
    }
}

/// This round's assignment of the high payoff to a location, and where each spot is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// Where the high spot is this round.
    pub high_at: Location,
    /// Centre of the high spot.
    pub high: DVec2,
    /// Centre of the low spot.
    pub low: DVec2,
}

/// What the game puts in the arena for the bodies to sense, one emitter kind per sensor pair:
/// a game declares its kinds in order, kind `k` being the `k`-th (the body's sensors and the
/// reactive layer's wiring refer to a kind by that index).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Emitter {
    /// This round's high spot.
    HighSpot,
    /// This round's low spot.
    LowSpot,
    /// The other player's body.
    OtherAgent,
}

impl Emitter {
    /// The Battle of the Exes' kinds, the 2017 simulator's three sensor pairs: the high spot,
    /// the low spot, the other agent.
    pub const BATTLE_OF_THE_EXES: [Emitter; 3] =
        [Emitter::HighSpot, Emitter::LowSpot, Emitter::OtherAgent];
}

impl Layout {
    /// The layout with the high spot at `high_at`.
    pub fn new(arena: &Arena, high_at: Location) -> Self {
        Self {
            high_at,
            high: arena.position(high_at),
            low: arena.position(high_at.other()),
        }
    }

    /// Where a spot emitter stands this round; `None` for the other agent, which moves.
    pub fn spot(&self, e: Emitter) -> Option<DVec2> {
        match e {
            Emitter::HighSpot => Some(self.high),
            Emitter::LowSpot => Some(self.low),
            Emitter::OtherAgent => None,
        }
    }

    /// Draw the high spot's location, top or bottom with probability 1/2 (one uniform draw).
    pub fn draw<R: Rng + ?Sized>(arena: &Arena, rng: &mut R) -> Self {
        let at = if rng.random::<bool>() {
            Location::Top
        } else {
            Location::Bottom
        };
        Self::new(arena, at)
    }

    /// Payoff of the spot at `at` this round.
    pub fn payoff_at(&self, at: Location, payoffs: &Payoffs) -> f64 {
        if at == self.high_at {
            payoffs.high
        } else {
            payoffs.low
        }
    }
}

/// How a round ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolution {
    /// Each player's payoff.
    pub payoffs: [f64; 2],
    /// The player (0 or 1) who got the high payoff; `None` for a tie.
    pub high_winner: Option<usize>,
    /// The location each player is credited with (its own spot, or the other spot for the one
    /// that did not reach); `None` for both in a tie.
    pub spots: [Option<Location>; 2],
    /// Whether the round ended by timeout rather than a reach.
    pub timeout: bool,
    /// What kind of timeout it was, classified where the bodies stood when time ran out; `None`
    /// when the round ended by a reach (or a timeout was built without positions by
    /// [`Resolution::tie`]).
    pub timeout_kind: Option<TimeoutKind>,
}

impl Resolution {
    /// A tie: both get 0.
    pub fn tie(timeout: bool) -> Self {
        Self {
            payoffs: [0.0; 2],
            high_winner: None,
            spots: [None; 2],
            timeout,
            timeout_kind: None,
        }
    }

    /// A round ended because a body's position is no longer a finite number (a custom
    /// controller's NaN command, say): a tie marked [`TimeoutKind::NonFinite`], which a run
    /// refuses to record.
    pub fn non_finite() -> Self {
        Self {
            timeout_kind: Some(TimeoutKind::NonFinite),
            ..Self::tie(true)
        }
    }

    /// A round that ran out of time with the bodies at `pos`: a tie (both get 0), its kind
    /// classified by [`TimeoutKind::classify`].
    pub fn timed_out(pos: [DVec2; 2], arena: &Arena, sensor_range: f64) -> Self {
        Self {
            timeout_kind: Some(TimeoutKind::classify(pos, arena, sensor_range)),
            ..Self::tie(true)
        }
    }

    /// Whether the round is a tie (no one got the high payoff). Note that with equal payoffs
    /// (the 1-1 sweep point) a non-tie still has one player on the designated high spot.
    pub fn is_tie(&self) -> bool {
        self.high_winner.is_none()
    }

    /// The player who took the top spot, `None` in a tie (the direction encoding of Hawkins & Goldstone).
    pub fn top_taker(&self) -> Option<usize> {
        self.spots.iter().position(|s| *s == Some(Location::Top))
    }

    fn split(first: usize, first_at: Location, layout: &Layout, payoffs: &Payoffs) -> Self {
        let mut spots = [None; 2];
        let mut pay = [0.0; 2];
        spots[first] = Some(first_at);
        spots[1 - first] = Some(first_at.other());
        pay[first] = layout.payoff_at(first_at, payoffs);
        pay[1 - first] = layout.payoff_at(first_at.other(), payoffs);
        let high_winner = if first_at == layout.high_at {
            first
        } else {
            1 - first
        };
        Self {
            payoffs: pay,
            high_winner: Some(high_winner),
            spots,
            timeout: false,
            timeout_kind: None,
        }
    }
}

/// Judge the positions after a step: `None` while no one has reached a spot.
///
/// - One reacher: a tie if the other is within the tie radius of the same spot; otherwise the
///   reacher gets its spot's payoff and the other the other spot's.
/// - Both reach different spots in the same step: each gets its own. The same spot: a tie.
#[inline]
pub fn judge(
    pos: [DVec2; 2],
    layout: &Layout,
    arena: &Arena,
    payoffs: &Payoffs,
) -> Option<Resolution> {
    // Every step but the last of a round: no one is within reach of either spot.
    if !(arena.within_reach(pos[0]) | arena.within_reach(pos[1])) {
        return None;
    }
    judge_reached(pos, layout, arena, payoffs)
}

/// [`judge`] once someone is within reach.
fn judge_reached(
    pos: [DVec2; 2],
    layout: &Layout,
    arena: &Arena,
    payoffs: &Payoffs,
) -> Option<Resolution> {
    let r = [arena.reached(pos[0]), arena.reached(pos[1])];
    match r {
        [None, None] => None,
        [Some(a), Some(b)] => {
            if a == b {
                Some(Resolution::tie(false))
            } else {
                Some(Resolution::split(0, a, layout, payoffs))
            }
        }
        [Some(a), None] | [None, Some(a)] => {
            let reacher = if r[0].is_some() { 0 } else { 1 };
            let other = pos[1 - reacher];
            if !other.is_finite() {
                return Some(Resolution::non_finite());
            }
            if other.distance_squared(arena.position(a)) <= arena.tie_radius * arena.tie_radius {
                Some(Resolution::tie(false))
            } else {
                Some(Resolution::split(reacher, a, layout, payoffs))
            }
        }
    }
}

/// The matrix form of the game: both choose a location; the same is a tie, different ones pay
/// each its own spot. The ballistic condition must equal this.
pub fn matrix_game(choice: [Location; 2], layout: &Layout, payoffs: &Payoffs) -> Resolution {
    if choice[0] == choice[1] {
        Resolution::tie(false)
    } else {
        Resolution::split(0, choice[0], layout, payoffs)
    }
}

/// The game played in the arena: who is paid when a round ends. Both games share the arena,
/// the layout draw, the reach and tie radii, the emitter kinds and the timeout rules; only
/// the payoff rule differs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rule {
    /// The Battle of the Exes (the paper's game, [`judge`]): both want the high spot, and
    /// only an agent alone at a spot is paid.
    #[default]
    BattleOfTheExes,
    /// The Battle of the Sexes, the game the paper names next for the model: both agents are
    /// paid only when both are at the same spot, and each prefers a different one (player 1
    /// this round's high spot, player 2 the low one). [`judge_sexes`].
    BattleOfTheSexes,
}

impl Rule {
    /// Name as written in configuration files.
    pub fn as_str(self) -> &'static str {
        match self {
            Rule::BattleOfTheExes => "battle-of-the-exes",
            Rule::BattleOfTheSexes => "battle-of-the-sexes",
        }
    }

    /// The emitter kinds the game puts in the arena: both games declare the same three.
    pub fn emitters(self) -> &'static [Emitter] {
        &Emitter::BATTLE_OF_THE_EXES
    }

    /// Judge the positions after a step by this game's rule: `None` while no one has reached
    /// a spot.
    #[inline]
    pub fn judge(
        self,
        pos: [DVec2; 2],
        layout: &Layout,
        arena: &Arena,
        payoffs: &Payoffs,
    ) -> Option<Resolution> {
        match self {
            Rule::BattleOfTheExes => judge(pos, layout, arena, payoffs),
            Rule::BattleOfTheSexes => judge_sexes(pos, layout, arena, payoffs),
        }
    }
}

/// The Battle of the Sexes' judge, on the Battle of the Exes' reach and tie radii. Player 1
/// prefers this round's high spot, player 2 the low one.
///
/// - One reacher at spot `s`: if the other is within the tie radius of `s`, both are paid,
///   the player who prefers `s` `payoffs.high` and the other `payoffs.low`; otherwise nobody
///   is paid (0 to both).
/// - Both reach in the same step: the same spot pays both as above; different spots pay
///   nobody.
///
/// A paid round credits both players with `s` and names the player who prefers it as the
/// high winner; an unpaid one is a [`Resolution::tie`].
#[inline]
pub fn judge_sexes(
    pos: [DVec2; 2],
    layout: &Layout,
    arena: &Arena,
    payoffs: &Payoffs,
) -> Option<Resolution> {
    if !(arena.within_reach(pos[0]) | arena.within_reach(pos[1])) {
        return None;
    }
    let r = [arena.reached(pos[0]), arena.reached(pos[1])];
    let together = |at: Location| {
        // Player 1 (index 0) prefers the high spot, player 2 the low one.
        let prefers = if at == layout.high_at { 0 } else { 1 };
        let mut pay = [payoffs.low; 2];
        pay[prefers] = payoffs.high;
        Resolution {
            payoffs: pay,
            high_winner: Some(prefers),
            spots: [Some(at); 2],
            timeout: false,
            timeout_kind: None,
        }
    };
    match r {
        [None, None] => None,
        [Some(a), Some(b)] => Some(if a == b {
            together(a)
        } else {
            Resolution::tie(false)
        }),
        [Some(a), None] | [None, Some(a)] => {
            let reacher = if r[0].is_some() { 0 } else { 1 };
            let other = pos[1 - reacher];
            Some(
                if other.distance_squared(arena.position(a)) <= arena.tie_radius * arena.tie_radius
                {
                    together(a)
                } else {
                    Resolution::tie(false)
                },
            )
        }
    }
}

/// Why a round ran out of time, judged from where the two bodies are when it does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeoutKind {
    /// Both bodies are beyond the sensor range from both spots: neither senses a spot any more,
    /// so nothing pulls either back (on the open plane they have driven off for good).
    Escape,
    /// Any other timeout: at least one body still senses at least one spot, yet no one reached.
    Standoff,
    /// A body's position is not a finite number (NaN or infinite): no spot can be reached any
    /// more. Never written: a run stops with an error naming the round.
    NonFinite,
}

impl TimeoutKind {
    /// Classify a timeout with the bodies' centres at `pos`. A body is beyond the range from a
    /// spot when its squared distance is at least `sensor_range^2`, the test by which a
    /// proximity sensor reads nothing (`crl_body::sense_pair`).
    pub fn classify(pos: [DVec2; 2], arena: &Arena, sensor_range: f64) -> TimeoutKind {
        let r2 = sensor_range * sensor_range;
        let blind = |p: DVec2| {
            (p.distance_squared(arena.top) >= r2) & (p.distance_squared(arena.bottom) >= r2)
        };
        if !(pos[0].is_finite() && pos[1].is_finite()) {
            TimeoutKind::NonFinite
        } else if blind(pos[0]) & blind(pos[1]) {
            TimeoutKind::Escape
        } else {
            TimeoutKind::Standoff
        }
    }

    /// Name as written in `rounds.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            TimeoutKind::Escape => "escape",
            TimeoutKind::Standoff => "standoff",
            TimeoutKind::NonFinite => "non-finite",
        }
    }

    /// Parse a name written by [`TimeoutKind::as_str`].
    pub fn parse(s: &str) -> Option<TimeoutKind> {
        match s {
            "escape" => Some(TimeoutKind::Escape),
            "standoff" => Some(TimeoutKind::Standoff),
            "non-finite" => Some(TimeoutKind::NonFinite),
            _ => None,
        }
    }
}

/// What a round with no reach within the time limit means.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TimeoutPolicy {
    /// It counts as a tie: both get 0 and learners update as after any tie (default).
    #[default]
    Tie,
    /// It does not count and is replayed (fresh spot draw, no learning); after `max_replays`
    /// consecutive replays the round counts as a tie [ref-2017].
    Replay,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_pcg::Pcg64Mcg as SimRng;

    fn setup() -> (Arena, Layout, Payoffs) {
        let a = Arena::default();
        (
            a,
            Layout::new(&a, Location::Top),
            Payoffs {
                high: 4.0,
                low: 1.0,
            },
        )
    }

    /// The Battle of the Sexes by hand, every case, on both layouts (top at (0, 5.2), bottom at
    /// (0, 0.2), reach 0.675, tie radius 1.5; high 4, low 1).
    #[test]
    fn battle_of_the_sexes_pays_both_only_together() {
        let a = Arena::default();
        let p = Payoffs {
            high: 4.0,
            low: 1.0,
        };
        let far = DVec2::new(4.0, 2.7);
        let at_top = DVec2::new(0.0, 4.6); // 0.6 from the top spot: within reach
        let near_top = DVec2::new(1.0, 5.2); // 1.0 from it: within the tie radius, not reach
        let at_bottom = DVec2::new(0.0, 0.5);
        let near_bottom = DVec2::new(-1.2, 0.2);
        let sexes = |pos, l: &Layout| Rule::BattleOfTheSexes.judge(pos, l, &a, &p);
        for high_at in [Location::Top, Location::Bottom] {
            let l = Layout::new(&a, high_at);
            // Who prefers a spot: player 1 the high one, player 2 the low one.
            let prefers = |at: Location| if at == high_at { 0 } else { 1 };
            // Nobody within reach: the round goes on.
            assert_eq!(sexes([far, far], &l), None);
            assert_eq!(sexes([near_top, near_bottom], &l), None);
            for (at, on, near) in [
                (Location::Top, at_top, near_top),
                (Location::Bottom, at_bottom, near_bottom),
            ] {
                let w = prefers(at);
                let mut pay = [1.0; 2];
                pay[w] = 4.0;
                let paid = Resolution {
                    payoffs: pay,
                    high_winner: Some(w),
                    spots: [Some(at); 2],
                    timeout: false,
                    timeout_kind: None,
                };
                // One reacher, the other within the tie radius of the same spot: both paid,
                // whoever reached.
                assert_eq!(sexes([on, near], &l), Some(paid));
                assert_eq!(sexes([near, on], &l), Some(paid));
                // One reacher alone: nobody paid.
                assert_eq!(sexes([on, far], &l), Some(Resolution::tie(false)));
                assert_eq!(sexes([far, on], &l), Some(Resolution::tie(false)));
                // Both reach the same spot in the same step: both paid.
                assert_eq!(sexes([on, on], &l), Some(paid));
            }
            // Both reach different spots in the same step: nobody paid.
            assert_eq!(sexes([at_top, at_bottom], &l), Some(Resolution::tie(false)));
            assert_eq!(sexes([at_bottom, at_top], &l), Some(Resolution::tie(false)));
            // The other within the tie radius of the other spot only: nobody paid.
            assert_eq!(
                sexes([at_top, near_bottom], &l),
                Some(Resolution::tie(false))
            );
        }
        // With the high spot on top, together on top pays player 1 (who prefers it) 4.
        let l = Layout::new(&a, Location::Top);
        assert_eq!(sexes([at_top, near_top], &l).unwrap().payoffs, [4.0, 1.0]);
        assert_eq!(
            sexes([at_bottom, near_bottom], &l).unwrap().payoffs,
            [1.0, 4.0]
        );
    }

    #[test]
    fn the_exes_rule_is_judge() {
        let (a, l, p) = setup();
        for pos in [
            [DVec2::new(0.0, 4.6), DVec2::new(4.0, 2.7)],
            [DVec2::new(0.0, 4.6), DVec2::new(1.0, 5.2)],
            [DVec2::new(0.0, 4.6), DVec2::new(0.0, 0.5)],
            [DVec2::new(-4.0, 2.7), DVec2::new(4.0, 2.7)],
        ] {
            assert_eq!(
                Rule::BattleOfTheExes.judge(pos, &l, &a, &p),
                judge(pos, &l, &a, &p)
            );
        }
        assert_eq!(Rule::default(), Rule::BattleOfTheExes);
    }

    #[test]
    fn no_reach_no_end() {
        let (a, l, p) = setup();
        assert!(judge([DVec2::new(-4.0, 2.7), DVec2::new(4.0, 2.7)], &l, &a, &p).is_none());
    }

    #[test]
    fn lone_reach_pays_both_spots() {
        let (a, l, p) = setup();
        let r = judge([DVec2::new(0.0, 4.6), DVec2::new(4.0, 2.7)], &l, &a, &p).unwrap();
        assert_eq!(r.payoffs, [4.0, 1.0]);
        assert_eq!(r.high_winner, Some(0));
        assert_eq!(r.top_taker(), Some(0));
        // Reaching the low (bottom) spot: the other gets the high.
        let r = judge([DVec2::new(4.0, 2.7), DVec2::new(0.5, 0.2)], &l, &a, &p).unwrap();
        assert_eq!(r.payoffs, [4.0, 1.0]);
        assert_eq!(r.high_winner, Some(0));
        assert_eq!(r.top_taker(), Some(0));
    }

    #[test]
    fn other_within_tie_radius_is_a_tie() {
        let (a, l, p) = setup();
        // Reacher at distance 0.6, the other at 1.4 < 1.5 from the same spot.
        let r = judge([DVec2::new(0.0, 4.6), DVec2::new(1.4, 5.2)], &l, &a, &p).unwrap();
        assert!(r.is_tie());
        assert_eq!(r.payoffs, [0.0, 0.0]);
        let r = judge([DVec2::new(0.0, 4.6), DVec2::new(1.6, 5.2)], &l, &a, &p).unwrap();
        assert!(!r.is_tie());
    }

    #[test]
    fn simultaneous_reaches() {
        let (a, l, p) = setup();
        let r = judge([DVec2::new(0.0, 4.6), DVec2::new(0.0, 0.3)], &l, &a, &p).unwrap();
        assert_eq!(r.payoffs, [4.0, 1.0]);
        let r = judge([DVec2::new(0.0, 0.3), DVec2::new(0.0, 4.6)], &l, &a, &p).unwrap();
        assert_eq!(r.payoffs, [1.0, 4.0]);
        assert_eq!(r.top_taker(), Some(1));
        let r = judge([DVec2::new(-0.3, 5.2), DVec2::new(0.3, 5.2)], &l, &a, &p).unwrap();
        assert!(r.is_tie());
    }

    #[test]
    fn timeouts_classified_on_hand_placed_positions() {
        // Spots at (0, 5.2) and (0, 0.2), range 6.5: a body is blind to both beyond 6.5 of each.
        let a = Arena::default();
        let range = 6.5;
        let k = |p: [(f64, f64); 2]| {
            TimeoutKind::classify(
                [DVec2::new(p[0].0, p[0].1), DVec2::new(p[1].0, p[1].1)],
                &a,
                range,
            )
        };
        // Both far off to the sides: 10 from the top spot's axis and farther from both.
        assert_eq!(k([(-10.0, 2.7), (10.0, 2.7)]), TimeoutKind::Escape);
        // Both far above: (0, 11.8) is 6.6 from the top spot and 11.6 from the bottom one.
        assert_eq!(k([(0.0, 11.8), (0.0, -6.4)]), TimeoutKind::Escape);
        // Exactly at the range counts as beyond it (the sensor reads nothing there): spots at
        // (0, 4) and (0, 0), range 2, bodies at (0, 6) and (0, -2), every distance exact.
        let exact = Arena {
            top: DVec2::new(0.0, 4.0),
            bottom: DVec2::ZERO,
            ..a
        };
        let at = |y0: f64, y1: f64| {
            TimeoutKind::classify([DVec2::new(0.0, y0), DVec2::new(0.0, y1)], &exact, 2.0)
        };
        assert_eq!(at(6.0, -2.0), TimeoutKind::Escape);
        assert_eq!(at(5.999, -2.0), TimeoutKind::Standoff);
        assert_eq!(at(6.0, -1.999), TimeoutKind::Standoff);
        // One body just inside the range of the top spot: a standoff.
        assert_eq!(k([(0.0, 11.6), (0.0, -6.4)]), TimeoutKind::Standoff);
        // One escaped, the other between the spots: a standoff.
        assert_eq!(k([(-10.0, 2.7), (0.5, 2.7)]), TimeoutKind::Standoff);
        // Both near the spots (pushing at each other): a standoff.
        assert_eq!(k([(0.0, 4.0), (0.0, 1.4)]), TimeoutKind::Standoff);
        // A shorter range turns the same positions into an escape: 2.7 from both spots >= 2.5.
        let p = [DVec2::new(-2.7, 2.7), DVec2::new(2.7, 2.7)];
        assert_eq!(TimeoutKind::classify(p, &a, 2.5), TimeoutKind::Escape);
        assert_eq!(TimeoutKind::classify(p, &a, 6.5), TimeoutKind::Standoff);
        let r = Resolution::timed_out(p, &a, 2.5);
        assert!(r.timeout && r.is_tie());
        assert_eq!(r.payoffs, [0.0, 0.0]);
        assert_eq!(r.timeout_kind, Some(TimeoutKind::Escape));
        for t in [
            TimeoutKind::Escape,
            TimeoutKind::Standoff,
            TimeoutKind::NonFinite,
        ] {
            assert_eq!(TimeoutKind::parse(t.as_str()), Some(t));
        }
        // A body at NaN or infinity is neither: the round's state is no longer a number.
        for bad in [f64::NAN, f64::INFINITY] {
            assert_eq!(k([(bad, 2.7), (10.0, 2.7)]), TimeoutKind::NonFinite);
            assert_eq!(k([(0.0, 4.0), (0.0, bad)]), TimeoutKind::NonFinite);
        }
        assert_eq!(TimeoutKind::parse(""), None);
    }

    #[test]
    fn draw_is_fair() {
        use rand::SeedableRng;
        let a = Arena::default();
        let mut rng = SimRng::seed_from_u64(5);
        let tops = (0..10_000)
            .filter(|_| Layout::draw(&a, &mut rng).high_at == Location::Top)
            .count();
        assert!((4800..5200).contains(&tops), "{tops}");
    }

    #[test]
    fn a_reach_beside_a_non_finite_body_ends_the_round_as_non_finite() {
        let a = Arena::default();
        let p = Payoffs {
            high: 4.0,
            low: 1.0,
        };
        let layout = Layout::new(&a, Location::Top);
        for bad in [f64::NAN, f64::INFINITY] {
            let r = judge([a.top, DVec2::new(bad, 0.0)], &layout, &a, &p).unwrap();
            assert_eq!(r, Resolution::non_finite());
            assert!(r.timeout && r.is_tie());
        }
        // A finite partner far away: the reacher's spot and payoff, as before.
        let r = judge([a.top, DVec2::new(30.0, 0.0)], &layout, &a, &p).unwrap();
        assert_eq!(r.payoffs, [4.0, 1.0]);
    }
}
