//! The side-by-side loop (`crl::lanes`) against the one-dyad loop: every dyad's record must be
//! bit for bit what `simulate_dyad` gives, whatever the condition, the overrides, the chunk or
//! the mix of controllers in it.

use std::path::Path;

use crl::Experiment;
use crl::lanes::{Isa, LANES, simulate_dyads, simulate_dyads_on};
use crl::registry::Registry;
use crl::sim::{World, build_agents, simulate_dyad};
use crl_reactive::Controller;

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
        let world = World::new(exp, c);
        let list: Vec<(u32, u64)> = (0..dyads)
            .map(|d| {
                (
                    d,
                    crl::seed::dyad_seed(exp.experiment.seed, &c.name, d as u64),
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
    let world = World::new(&exp, c);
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
        let world = World::new(exp, c);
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
