//! The side-by-side loop (`crl_sim::lanes`) against the one-dyad loop: every dyad's record must be
//! bit for bit what `simulate_dyad` gives, whatever the condition, the overrides, the chunk or
//! the mix of controllers in it.

use std::path::Path;

use crl::Experiment;
use crl::compose::{build_agents, world};
use crl::registry::Registry;
use crl_reactive::Controller;
use crl_sim::lanes::{Isa, LANES, simulate_dyads, simulate_dyads_on};
use crl_sim::simulate_dyad;

fn load(file: &str, overrides: &[&str]) -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../experiments")
        .join(file);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Experiment::load(&path, &o).unwrap()
}

/// Every condition of `exp`, `dyads` dyads of `rounds` rounds each, both ways.
fn same_records(exp: &Experiment, dyads: u32, rounds: u32) {
    let reg = Registry::builtin();
    for c in &exp.conditions {
        let world = world(exp, c);
        let list: Vec<(u32, u64)> = (0..dyads)
            .map(|d| {
                (
                    d,
                    crl_sim::seed::dyad_seed(exp.experiment.seed, &c.name, d as u64),
                )
            })
            .collect();
        let mut make = |_: u32| build_agents(exp, c, &reg).unwrap();
        let side = simulate_dyads(&world, &list, rounds, &mut make);
        assert_eq!(side.len(), list.len());
        // Every build of the loop this processor can run.
        for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
            let other = simulate_dyads_on(isa, &world, &list, rounds, &mut make);
            assert_eq!(side, other, "{}: {isa:?}", c.name);
        }
        for (rec, &(d, seed)) in side.iter().zip(&list) {
            let one = simulate_dyad(&world, make(d), rounds, d, seed, &mut ());
            assert_eq!(*rec, one, "{}: dyad {d}", c.name);
        }
    }
}

#[test]
fn paper_conditions_side_by_side_equal_one_by_one() {
    // More dyads than lanes, so lanes are refilled; ballistic conditions take the one-by-one
    // path inside the same call.
    same_records(&load("paper.toml", &[]), 2 * LANES as u32 + 3, 20);
}

#[test]
fn ablation_and_partner_conditions_side_by_side_equal_one_by_one() {
    same_records(&load("ablation.toml", &[]), LANES as u32 + 1, 15);
    same_records(&load("partners.toml", &[]), LANES as u32 + 1, 15);
}

#[test]
fn timeouts_replays_and_the_paper_equations_side_by_side_equal_one_by_one() {
    // Short rounds: many timeouts, replayed up to twice.
    let exp = load(
        "paper.toml",
        &[
            "rounds.timeout_s=0.3",
            "rounds.timeout_policy=replay",
            "rounds.max_replays=2",
        ],
    );
    same_records(&exp, LANES as u32 + 2, 12);
    // Linear transfers, summed.
    let exp = load("paper.toml", &["reactive.preset=paper-linear"]);
    same_records(&exp, LANES as u32 + 2, 12);
    // A coarse step (fast turns take libm's sin_cos) and zero rounds.
    same_records(&load("paper.toml", &["body.dt=0.05"]), LANES as u32, 12);
    same_records(&load("paper.toml", &[]), 3, 0);
}

#[test]
fn a_chunk_mixing_controllers_keeps_every_record() {
    // Every third dyad's controllers behind `Controller::Custom`: those run one by one, the
    // others side by side, all in one call, records in the order given.
    let exp = load("paper.toml", &[]);
    let c = exp
        .conditions
        .iter()
        .find(|c| c.name == "high-dynamic")
        .unwrap();
    let world = world(&exp, c);
    let reg = Registry::builtin();
    let make = |d: u32| {
        let mut a = build_agents(&exp, c, &reg).unwrap();
        if d.is_multiple_of(3) {
            for x in &mut a {
                let Controller::Braitenberg(b) = x.controller else {
                    panic!("a dynamic condition builds Braitenberg agents");
                };
                x.controller = Controller::Custom(Box::new(b));
            }
        }
        a
    };
    let list: Vec<(u32, u64)> = (0..20).rev().map(|d| (d, 77 + d as u64)).collect();
    let side = simulate_dyads(&world, &list, 10, &mut { make });
    for (rec, &(d, seed)) in side.iter().zip(&list) {
        assert_eq!(rec.dyad, d);
        assert_eq!(*rec, simulate_dyad(&world, make(d), 10, d, seed, &mut ()));
    }
}

/// The timed-out rounds of `exp`'s dynamic conditions, both ways: `(escapes, standoffs)`, after
/// checking that each loop classifies every timeout, and only timeouts, the same way.
fn timeout_kinds(exp: &Experiment, dyads: u32, rounds: u32) -> (usize, usize) {
    use crl_game::TimeoutKind;
    same_records(exp, dyads, rounds);
    let reg = Registry::builtin();
    let (mut escapes, mut standoffs) = (0, 0);
    for c in &exp.conditions {
        let world = world(exp, c);
        let list: Vec<(u32, u64)> = (0..dyads).map(|d| (d, 1000 + d as u64)).collect();
        let mut make = |_: u32| build_agents(exp, c, &reg).unwrap();
        let side = simulate_dyads(&world, &list, rounds, &mut make);
        for (rec, &(d, seed)) in side.iter().zip(&list) {
            let one = simulate_dyad(&world, make(d), rounds, d, seed, &mut ());
            assert_eq!(*rec, one, "{}: dyad {d}", c.name);
            for r in &rec.rounds {
                assert_eq!(r.timeout, r.timeout_kind.is_some(), "{}: {r:?}", c.name);
                match r.timeout_kind {
                    Some(TimeoutKind::Escape) => escapes += 1,
                    Some(TimeoutKind::Standoff) => standoffs += 1,
                    Some(TimeoutKind::NonFinite) => panic!("{}: non-finite {r:?}", c.name),
                    None => {}
                }
            }
        }
    }
    (escapes, standoffs)
}

#[test]
fn timeout_kinds_side_by_side_equal_one_by_one() {
    // The paper's timeout: the dynamic timeouts are escapes.
    let (e, _) = timeout_kinds(&load("paper.toml", &[]), LANES as u32 + 2, 30);
    assert!(e > 0, "no escape in the paper's conditions");
    // Rounds of 0.3 s: time runs out while the bodies are still near their starts, standoffs;
    // with replays, plays are classified and then replayed.
    let (_, s) = timeout_kinds(
        &load(
            "paper.toml",
            &[
                "rounds.timeout_s=0.3",
                "rounds.timeout_policy=replay",
                "rounds.max_replays=1",
            ],
        ),
        LANES as u32 + 2,
        12,
    );
    assert!(s > 0, "no standoff in 0.3 s rounds");
}

#[test]
fn the_damped_drive_side_by_side_equals_one_by_one() {
    // The damped drive (with push-apart on the open plane) has a lane version: each dyad's
    // record is bit for bit the one-dyad loop's, in every build; with short rounds and replays
    // too, and with a coarse step whose fast turns take libm's sin_cos.
    let exp = load("paper.toml", &["body.drive=damped"]);
    for c in &exp.conditions {
        let p = world(&exp, c).physics;
        assert!(p.open_push_apart() && !p.is_settled_open());
    }
    same_records(&exp, 2 * LANES as u32 + 3, 20);
    let exp = load(
        "paper.toml",
        &[
            "body.drive=damped",
            "rounds.timeout_s=0.3",
            "rounds.timeout_policy=replay",
            "rounds.max_replays=2",
        ],
    );
    same_records(&exp, LANES as u32 + 2, 12);
    // The preset fixes `body.drive` and `body.dt`, so the damped drive and the coarse step are
    // set on the loaded experiment.
    let mut exp = load("paper.toml", &["reactive.preset=paper-linear"]);
    exp.body.drive = crl::config::DriveKind::Damped;
    exp.body.dt = 0.05;
    same_records(&exp, LANES as u32, 12);
}

#[test]
fn walls_and_the_impulse_side_by_side_equal_one_by_one() {
    // Walls and the impulse contact: the lane loop resolves their contacts lane by lane with the
    // one-body function, for the same records in every build; with short rounds and replays too.
    let walls = "arena.walls={ x = [-5.6, 5.6], y = [-1.35, 6.85] }";
    for set in [
        &[walls][..],
        &["body.drive=damped", walls][..],
        &["body.drive=damped", "body.contact=impulse"][..],
        &[
            "body.drive=damped",
            "body.contact=impulse",
            "body.impulse.restitution=0.8",
            walls,
        ][..],
        // A box two bodies wide: contacts with the walls, in the corners and between the bodies.
        &[
            "body.drive=damped",
            "body.contact=impulse",
            "arena.walls={ x = [-4.5, 4.5], y = [-0.2, 5.6] }",
            "arena.start_1=[-3.5, 2.7]",
            "arena.start_2=[3.5, 2.7]",
            "rounds.timeout_s=0.6",
            "rounds.timeout_policy=replay",
            "rounds.max_replays=2",
        ][..],
    ] {
        let exp = load("paper.toml", set);
        for c in &exp.conditions {
            assert!(!world(&exp, c).physics.open_push_apart(), "{set:?}");
        }
        same_records(&exp, LANES as u32 + 1, 8);
    }
    // The defaults' contacts are resolved in SIMD lanes.
    let exp = load("paper.toml", &[]);
    assert!(world(&exp, &exp.conditions[1]).physics.is_settled_open());
}
