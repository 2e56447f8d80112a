//! The seam between the configuration and the simulation core: a validated [`Experiment`] and
//! one of its conditions, with a [`Registry`], become a [`World`] and two [`Agent`]s of
//! `crl-sim`. Nothing else in the crate builds a world or an agent.

use crl_adaptive::{Learner, NoLearner};
use crl_body::{Contact, DampedBody, Drive, DriveParams, Physics, Pose, SensorParams};
use crl_game::Arena;
use crl_inhibitor::PaperBridge;
use crl_reactive::{Braitenberg, Controller, ForwardOnly};
use crl_sim::{Agent, Launch, World};
use glam::DVec2;

use crate::config::{ConditionSection, ContactKind, DriveKind, Experiment, Model};
use crate::registry::{LearnerContext, Registry, RegistryError};

/// Why a condition's agents could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ComposeError {
    /// A player's learner could not be made.
    #[error("{source}")]
    Learner {
        /// 0 for player 1, 1 for player 2.
        player: usize,
        /// The registry's reason.
        #[source]
        source: RegistryError,
    },
}

/// The world of a condition of an experiment: arena, physics, sensors, time step and rules.
pub fn world(exp: &Experiment, cond: &ConditionSection) -> World {
    let a = &exp.arena;
    let v = |p: [f64; 2]| DVec2::new(p[0], p[1]);
    let s = &exp.sensors;
    let drive = DriveParams {
        k_v: exp.body.k_v,
        k_w: exp.body.k_w,
    };
    let physics = Physics {
        drive: match exp.body.drive {
            DriveKind::Settled => Drive::Settled(drive),
            DriveKind::Damped => {
                Drive::Damped(DampedBody::new(exp.body.damped.params(), a.body_radius))
            }
        },
        contact: match exp.body.contact {
            ContactKind::PushApart => Contact::PushApart,
            ContactKind::Impulse => Contact::Impulse(exp.body.impulse.params()),
        },
        walls: a.walls.walls(),
        radius: a.body_radius,
    };
    World {
        arena: Arena {
            top: v(a.top),
            bottom: v(a.bottom),
            reach_radius: a.reach_radius,
            tie_radius: a.tie_radius,
        },
        starts: [
            Pose::new(v(a.start_1), a.heading_1_deg.to_radians()),
            Pose::new(v(a.start_2), a.heading_2_deg.to_radians()),
        ],
        contact_distance: 2.0 * a.body_radius,
        drive,
        physics,
        sensors: SensorParams {
            range: s.range,
            agent_angle: s.agent_angle_deg.to_radians(),
            high_angle: s.high_angle_deg.to_radians(),
            low_angle: s.low_angle_deg.to_radians(),
            agent_noise: s.agent_noise,
            spot_noise: s.spot_noise,
        },
        dt: exp.body.dt,
        max_steps: exp.max_steps(),
        payoffs: cond.payoff,
        timeout_policy: exp.rounds.timeout_policy,
        max_replays: exp.rounds.max_replays,
    }
}

/// Build the two agents of a condition's model: the ablations are values here, not branches in
/// the loop.
pub fn build_agents(
    exp: &Experiment,
    cond: &ConditionSection,
    registry: &Registry,
) -> Result<[Agent; 2], ComposeError> {
    let names = exp.learners_for(cond);
    let mk = |player: usize| -> Result<Agent, ComposeError> {
        let learner: Box<dyn Learner> = match cond.model {
            Model::ReactiveOnly => Box::new(NoLearner),
            _ => registry
                .make(
                    &names[player],
                    &LearnerContext {
                        params: exp.adaptive.params.get(&names[player]),
                        actor_critic: exp.adaptive.actor_critic,
                        payoffs: cond.payoff,
                        player,
                    },
                )
                .map_err(|source| ComposeError::Learner { player, source })?,
        };
        let params = exp.reactive.params();
        let (controller, launch): (Controller, Launch) = match cond.model {
            Model::Crl | Model::ReactiveOnly => (
                Braitenberg::new(params, exp.reactive.payoff_scale(&cond.payoff)).into(),
                Launch::FromStart,
            ),
            Model::TdLearning | Model::AdaptiveOnly => (
                ForwardOnly {
                    forward: params.forward,
                }
                .into(),
                Launch::AimAtChoice,
            ),
        };
        Ok(Agent {
            learner,
            controller,
            inhibitor: Box::new(PaperBridge),
            launch,
        })
    };
    Ok([mk(0)?, mk(1)?])
}
