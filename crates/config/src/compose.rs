//! The seam between the configuration and the simulation core: a validated [`Experiment`] and
//! one of its conditions, with a [`Registry`], become a [`World`] and two [`Agent`]s of
//! `crl-sim`. Nothing else in the crate builds a world or an agent.

use crl_adaptive::{Learner, NoLearner};
use crl_body::{Contact, DampedBody, Drive, DriveParams, PairParams, Physics, Pose, SensorParams};
use crl_game::Arena;
use crl_reactive::BraitenbergParams;
use crl_sim::world::emitters;
use crl_sim::{Agent, World};
use glam::DVec2;

use crate::config::{ConditionSection, ContactKind, DriveKind, Experiment};
use crate::registry::{
    AgentSpec, ControllerContext, LearnerChoice, LearnerContext, Registry, RegistryError,
};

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
    /// The model, or a part it names, is not registered.
    #[error(transparent)]
    Part(#[from] RegistryError),
}

/// The world of a condition of an experiment: arena, physics, sensors, time step and rules.
pub fn world(exp: &Experiment, cond: &ConditionSection) -> World {
    let a = &exp.arena;
    let v = |p: [f64; 2]| DVec2::new(p[0], p[1]);
    let s = &exp.sensors;
    let pair = |deg: f64, noise| PairParams {
        angle: deg.to_radians(),
        noise,
    };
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
        // The game's emitter kinds (both games declare the Battle of the Exes' three), each
        // with its configured pair.
        sensors: SensorParams::new(
            s.range,
            &[
                pair(s.high_angle_deg, s.spot_noise),
                pair(s.low_angle_deg, s.spot_noise),
                pair(s.agent_angle_deg, s.agent_noise),
            ],
        ),
        emitters: emitters(exp.game.rule.emitters()),
        dt: exp.body.dt,
        max_steps: exp.max_steps(),
        payoffs: cond.payoff,
        rule: exp.game.rule,
        timeout_policy: exp.rounds.timeout_policy,
        max_replays: exp.rounds.max_replays,
    }
}

/// The parts of a condition's agents: its model's [`AgentSpec`] from the registry, with the
/// parts the condition names itself (`reactive`, `bridge`, `launch`) in place of the model's,
/// each checked to be registered.
pub fn resolve(cond: &ConditionSection, registry: &Registry) -> Result<AgentSpec, RegistryError> {
    let mut spec = registry.model(cond.model.as_str())?.clone();
    let over = |part: &mut String, given: &Option<String>| {
        if let Some(name) = given {
            part.clone_from(name);
        }
    };
    over(&mut spec.controller, &cond.reactive);
    over(&mut spec.bridge, &cond.bridge);
    over(&mut spec.launch, &cond.launch);
    registry.check_parts(&spec)?;
    Ok(spec)
}

/// Build the two agents of a condition's model: the model's [`AgentSpec`] from the registry,
/// each part built by its name, so an ablation is a registered value, not a branch here or in
/// the loop.
pub fn build_agents(
    exp: &Experiment,
    cond: &ConditionSection,
    registry: &Registry,
) -> Result<[Agent; 2], ComposeError> {
    let spec = resolve(cond, registry)?;
    let names = exp.learners_for(cond);
    let mk = |player: usize| -> Result<Agent, ComposeError> {
        let cx = ControllerContext {
            params: BraitenbergParams {
                wiring: exp.game.wiring(player),
                ..exp.reactive.params()
            },
            payoff_scale: exp.reactive.payoff_scale(&cond.payoff),
        };
        let learner: Box<dyn Learner> = match spec.learner {
            LearnerChoice::Off => Box::new(NoLearner),
            LearnerChoice::Configured => registry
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
        Ok(Agent {
            learner,
            controller: registry.make_controller(&spec.controller, &cx)?,
            inhibitor: registry.make_bridge(&spec.bridge)?,
            launch: registry.launch(&spec.launch)?,
        })
    };
    Ok([mk(0)?, mk(1)?])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crl_inhibitor::Inhibitor;
    use crl_reactive::Controller;
    use crl_sim::Launch;

    fn experiment(model: &str) -> Experiment {
        let text = format!(
            "[[condition]]\nname = \"c\"\nmodel = \"{model}\"\npayoff = {{ high = 4, low = 1 }}\nrounds = 3\ndyads = 1\n"
        );
        Experiment::from_str_at(&text, std::path::Path::new("t.toml"), &[]).unwrap()
    }

    fn agents(model: &str, registry: &Registry) -> Result<[Agent; 2], ComposeError> {
        let exp = experiment(model);
        build_agents(&exp, &exp.conditions[0], registry)
    }

    #[test]
    fn the_models_are_their_registered_parts() {
        let reg = Registry::builtin();
        let go_high = crl_adaptive::Action::GoHigh;
        for (model, braitenberg, learner, launch) in [
            ("crl", true, "actor-critic", Launch::FromStart),
            ("td-learning", false, "actor-critic", Launch::AimAtChoice),
            ("reactive-only", true, "none", Launch::FromStart),
            ("adaptive-only", false, "actor-critic", Launch::AimAtChoice),
        ] {
            for a in agents(model, &reg).unwrap() {
                assert_eq!(
                    matches!(a.controller, Controller::Braitenberg(_)),
                    braitenberg,
                    "{model}"
                );
                assert_eq!(a.learner.name(), learner, "{model}");
                assert_eq!(a.launch, launch, "{model}");
                // The paper's bridge: go-high inhibits low seeking.
                assert!(a.inhibitor.inhibition(go_high).seek_low, "{model}");
            }
        }
    }

    #[test]
    fn a_model_is_a_value_in_the_registry() {
        // Re-registering `crl` without a bridge: the same model name, other parts.
        let mut reg = Registry::builtin();
        reg.register_model(
            "crl",
            AgentSpec {
                controller: "braitenberg".into(),
                learner: LearnerChoice::Configured,
                bridge: "none".into(),
                launch: "from-start".into(),
            },
        );
        for a in agents("crl", &reg).unwrap() {
            assert_eq!(
                a.inhibitor.inhibition(crl_adaptive::Action::GoHigh),
                ().inhibition(crl_adaptive::Action::GoHigh)
            );
        }
        reg.register_model(
            "crl",
            AgentSpec {
                controller: "wobbly".into(),
                learner: LearnerChoice::Configured,
                bridge: "paper".into(),
                launch: "from-start".into(),
            },
        );
        let e = agents("crl", &reg).err().unwrap();
        assert_eq!(
            e.to_string(),
            "unknown controller `wobbly`; registered: braitenberg, forward-only"
        );
    }

    #[test]
    fn a_condition_names_its_parts_in_place_of_its_models() {
        let reg = Registry::builtin();
        let mut exp = experiment("td-learning");
        let cond = &mut exp.conditions[0];
        assert_eq!(
            resolve(cond, &reg).unwrap(),
            AgentSpec::new(
                "forward-only",
                LearnerChoice::Configured,
                "paper",
                "aim-at-choice"
            )
        );
        cond.reactive = Some("braitenberg".into());
        cond.bridge = Some("none".into());
        cond.launch = Some("from-start".into());
        assert_eq!(
            resolve(cond, &reg).unwrap(),
            AgentSpec::new(
                "braitenberg",
                LearnerChoice::Configured,
                "none",
                "from-start"
            )
        );
        cond.bridge = Some("loose".into());
        assert_eq!(
            resolve(cond, &reg).unwrap_err().to_string(),
            "unknown bridge `loose`; registered: none, paper"
        );
        cond.model = crate::config::Model::new("mine");
        assert_eq!(
            resolve(cond, &reg).unwrap_err().to_string(),
            "unknown model `mine`; registered: adaptive-only, crl, reactive-only, td-learning"
        );
    }
}
