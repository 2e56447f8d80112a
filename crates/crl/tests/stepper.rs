//! A dyad played round by round (`crl_sim::stepper::Session`) against a normal run of the same
//! dyad: the same records, trajectories and final policies, whether the session's learners
//! choose or the actions the run's learners chose are given from outside.

use std::path::Path;

use crl::Experiment;
use crl::compose::{build_agents, world};
use crl::registry::Registry;
use crl::simulate::simulate_one;
use crl_adaptive::NoLearner;
use crl_sim::{Session, TrajectoryRecorder, seed};

fn load(file: &str, overrides: &[&str]) -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../experiments")
        .join(file);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Experiment::load(&path, &o).unwrap()
}

/// Dyads `0..dyads` of every condition of `exp`, `rounds` rounds each, three ways. Returns the
/// replays seen, so a caller can check that its overrides exercised them.
fn sessions_equal_runs(exp: &mut Experiment, dyads: u32, rounds: u32) -> u32 {
    let reg = Registry::builtin();
    for c in &mut exp.conditions {
        c.rounds = rounds;
    }
    let mut replays = 0;
    for c in &exp.conditions {
        let world = world(exp, c);
        for d in 0..dyads {
            let s = seed::dyad_seed(exp.experiment.seed, &c.name, d as u64);
            let mut ran_obs = TrajectoryRecorder::default();
            let ran = simulate_one(exp, c, &reg, d, &mut ran_obs).unwrap();
            assert_eq!(ran.rounds.len(), rounds as usize);
            replays += ran.rounds.iter().map(|r| r.replays).sum::<u32>();

            // The session's own learners choose: the whole record, trajectories included.
            let agents = build_agents(exp, c, &reg).unwrap();
            let mut session = Session::new(&world, agents, c.rounds, d, s);
            let mut obs = TrajectoryRecorder::default();
            for r in &ran.rounds {
                assert_eq!(session.play([None; 2], &mut obs).as_ref(), Some(r));
            }
            assert!(session.done());
            assert_eq!(session.finish(), ran, "{}: dyad {d}", c.name);
            assert_eq!(obs, ran_obs, "{}: dyad {d}", c.name);

            // The actions the run's learners chose, given from outside to agents that do not
            // learn: the same rounds, wherever no replay let a learner choose again.
            if ran.rounds.iter().all(|r| r.replays == 0) {
                let mut agents = build_agents(exp, c, &reg).unwrap();
                for a in &mut agents {
                    a.learner = Box::new(NoLearner);
                }
                let mut session = Session::owned(world, agents, c.rounds, d, s);
                for r in &ran.rounds {
                    let played = session.play(r.actions.map(Some), &mut ());
                    assert_eq!(played.as_ref(), Some(r), "{}: dyad {d}", c.name);
                }
            }
        }
    }
    replays
}

#[test]
fn a_session_plays_the_paper_conditions_as_a_run_does() {
    sessions_equal_runs(&mut load("paper.toml", &[]), 3, 20);
}

#[test]
fn a_session_replays_timed_out_rounds_as_a_run_does() {
    // Half a second of play: most rounds time out and are replayed.
    let mut exp = load(
        "paper.toml",
        &[
            "rounds.timeout_policy=\"replay\"",
            "rounds.timeout_s=0.5",
            "rounds.max_replays=3",
        ],
    );
    let replays = sessions_equal_runs(&mut exp, 2, 8);
    assert!(replays > 0, "the overrides made no replay");
}

#[test]
fn a_session_plays_the_ablations_and_the_damped_body_as_a_run_does() {
    sessions_equal_runs(&mut load("ablation.toml", &[]), 2, 10);
    sessions_equal_runs(
        &mut load(
            "paper.toml",
            &["body.drive=\"damped\"", "body.contact=\"impulse\""],
        ),
        2,
        10,
    );
}
