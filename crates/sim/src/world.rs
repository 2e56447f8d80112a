//! The world of a condition: the arena, the bodies' physics, the sensors, the time step and
//! the game's rules, all fixed for a run, and how a body starts a round.

use crl_body::{DriveParams, MAX_KINDS, Physics, Pose, SensorParams};
use crl_game::{Arena, Emitter, Payoffs, Rule, TimeoutPolicy};

/// Everything about the arena and physics of a condition that does not change during a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct World {
    /// Spots, reach and tie radii.
    pub arena: Arena,
    /// Start poses of player 1 and player 2.
    pub starts: [Pose; 2],
    /// Sum of the two body radii: the closest two centres may come.
    pub contact_distance: f64,
    /// Drive gains.
    pub drive: DriveParams,
    /// The drive, contact and walls options (`body.drive`, `body.contact`, `arena.walls`).
    pub physics: Physics,
    /// Sensor geometry and noise, one pair per emitter kind.
    pub sensors: SensorParams,
    /// The game's emitter kinds, in the order of the sensor pairs (`None` past the last one):
    /// kind `k`'s sensors see `emitters[k]` ([`emitters`]).
    pub emitters: [Option<Emitter>; MAX_KINDS],
    /// Time step, s.
    pub dt: f64,
    /// Steps before a timeout.
    pub max_steps: u32,
    /// Spot payoffs.
    pub payoffs: Payoffs,
    /// The game's payoff rule (the Battle of the Exes or of the Sexes).
    pub rule: Rule,
    /// Timeout policy.
    pub timeout_policy: TimeoutPolicy,
    /// Consecutive replays before a timeout counts as a tie.
    pub max_replays: u32,
}

/// A game's declaration of its emitter kinds as a world holds it: `kinds` in order, then
/// `None`.
///
/// # Panics
/// With more than [`MAX_KINDS`] kinds (the configuration refuses more before this).
pub fn emitters(kinds: &[Emitter]) -> [Option<Emitter>; MAX_KINDS] {
    assert!(
        kinds.len() <= MAX_KINDS,
        "at most {MAX_KINDS} emitter kinds"
    );
    std::array::from_fn(|k| kinds.get(k).copied())
}

/// How a body starts a round.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Launch {
    /// From its start pose; the controller steers (dynamic).
    FromStart,
    /// Turned at the start to face the spot its action names (`none`: a spot drawn uniformly from
    /// the game stream), then left to its controller (ballistic and adaptive-only).
    AimAtChoice,
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crl_body::{Contact, Drive};
    use glam::DVec2;

    /// A world of the layers' defaults with the paper's start poses: enough to play rounds.
    pub(crate) fn paper_world() -> World {
        let drive = DriveParams::default();
        let radius = 0.48;
        World {
            arena: Arena::default(),
            starts: [
                Pose::new(DVec2::new(-4.0, 2.7), 0.0),
                Pose::new(DVec2::new(4.0, 2.7), std::f64::consts::PI),
            ],
            contact_distance: 2.0 * radius,
            drive,
            physics: Physics {
                drive: Drive::Settled(drive),
                contact: Contact::PushApart,
                walls: None,
                radius,
            },
            sensors: SensorParams::default(),
            emitters: emitters(&Emitter::BATTLE_OF_THE_EXES),
            dt: 0.02,
            max_steps: 1500,
            payoffs: Payoffs {
                high: 4.0,
                low: 1.0,
            },
            rule: Rule::BattleOfTheExes,
            timeout_policy: TimeoutPolicy::Tie,
            max_replays: 0,
        }
    }
}
