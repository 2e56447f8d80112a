//! The loop's exact early exit (docs/model.md, "Exact early exits"): a play whose timeout is
//! proven certain stops stepping, its remaining noise drawn without the physics. Every case is
//! run both ways and the records compared byte for byte (their `Debug` text, which tells `-0.0`
//! from `0.0`), in every build of the lane loop, one dyad at a time and side by side; an
//! observer that does not watch the steps counts the steps stepped, to show the exit is taken;
//! a recorded dyad keeps every step of its trajectory.

use std::path::Path;

use crl::Experiment;
use crl::compose::{build_agents, world};
use crl::registry::Registry;
use crl_game::TimeoutKind;
use crl_sim::lanes::{EarlyExit, Isa, LANES, simulate_dyads_exiting, simulate_dyads_watched};
use crl_sim::{DyadRecord, StepObserver, TrajectoryRecorder, simulate_dyad};

fn load(overrides: &[&str]) -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml");
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Experiment::load(&path, &o).unwrap()
}

/// Counts the steps it is shown, and does not watch them (so the exit applies to its lane).
#[derive(Default)]
struct Stepped(u64);
impl StepObserver for Stepped {
    fn step(&mut self, _: u32, _: &[crl_body::Pose; 2]) {
        self.0 += 1;
    }
    fn watches_steps(&self) -> bool {
        false
    }
}

fn bytes(recs: &[DyadRecord]) -> String {
    format!("{recs:?}")
}

/// What running every condition of `exp` both ways found.
#[derive(Debug, Default)]
struct Found {
    /// Steps the records count, and steps actually stepped with the exit on.
    counted: u64,
    stepped: u64,
    escapes: usize,
    standoffs: usize,
}

/// Every condition of `exp`, `dyads` dyads of `rounds` rounds, with the exit on and off: the
/// same bytes in every build, side by side and one at a time.
fn both_ways(exp: &Experiment, dyads: u32, rounds: u32) -> Found {
    let reg = Registry::builtin();
    let mut found = Found::default();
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
        let off = simulate_dyads_exiting(
            Isa::Baseline,
            EarlyExit::Off,
            &world,
            &list,
            rounds,
            &mut make,
        );
        let want = bytes(&off);
        for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
            for exit in [EarlyExit::On, EarlyExit::Off] {
                let got = simulate_dyads_exiting(isa, exit, &world, &list, rounds, &mut make);
                assert_eq!(bytes(&got), want, "{}: {isa:?} {exit:?}", c.name);
            }
        }
        // Side by side in the baseline build, each lane's steps counted.
        let mut lanes: [Stepped; LANES] = Default::default();
        let watched = simulate_dyads_watched(&world, &list, rounds, &mut make, lanes.each_mut());
        assert_eq!(bytes(&watched), want, "{}: watched lanes", c.name);
        let stepped_before = found.stepped;
        // One dyad at a time: exit on (the no-op observer, and one that does not watch), and
        // off (an observer that watches), the same record.
        for (rec, &(d, seed)) in off.iter().zip(&list) {
            let mut count = Stepped::default();
            let on = simulate_dyad(&world, make(d), rounds, d, seed, &mut count);
            let quiet = simulate_dyad(&world, make(d), rounds, d, seed, &mut ());
            let mut trail = TrajectoryRecorder::default();
            let recorded = simulate_dyad(&world, make(d), rounds, d, seed, &mut trail);
            let one = bytes(std::slice::from_ref(rec));
            for (how, r) in [("on", &on), ("no-op", &quiet), ("recorded", &recorded)] {
                assert_eq!(
                    bytes(std::slice::from_ref(r)),
                    one,
                    "{}: dyad {d} {how}",
                    c.name
                );
            }
            // A recorded dyad is never cut short: its launch pose and every step of every
            // counted round.
            let counted: u64 = rec.rounds.iter().map(|r| u64::from(r.steps)).sum();
            assert_eq!(trail.rows.len() as u64, counted + rec.rounds.len() as u64);
            found.counted += counted;
            found.stepped += count.0;
            for r in &rec.rounds {
                match r.timeout_kind {
                    Some(TimeoutKind::Escape) => found.escapes += 1,
                    Some(TimeoutKind::Standoff) => found.standoffs += 1,
                    Some(TimeoutKind::NonFinite) => panic!("a non-finite round: {r:?}"),
                    None => {}
                }
            }
        }
        // Each dyad stops at the same step whichever lane it runs in.
        let side: u64 = lanes.iter().map(|s| s.0).sum();
        assert_eq!(side, found.stepped - stepped_before, "{}", c.name);
    }
    found
}

#[test]
fn escapes_stop_early_with_the_same_bytes() {
    // The paper's conditions (their dynamic timeouts are escapes), over three experiment seeds
    // and more dyads than lanes, so lanes are refilled after early exits.
    for seed in ["1", "2", "3"] {
        let exp = load(&[&format!("experiment.seed={seed}")]);
        let f = both_ways(&exp, LANES as u32 + 3, 40);
        assert!(f.escapes > 0, "seed {seed}: no escape: {f:?}");
        // Most of an escape is skipped: far fewer steps stepped than counted.
        assert!(
            f.stepped < f.counted,
            "seed {seed}: the exit was never taken: {f:?}"
        );
    }
}

#[test]
fn short_rounds_stop_early_as_standoffs_and_replay_the_same() {
    // Rounds of 0.3 s (150 steps) end while the bodies still sense the spots: the proven
    // timeouts are standoffs.
    let f = both_ways(&load(&["rounds.timeout_s=0.3"]), LANES as u32 + 2, 20);
    assert!(f.standoffs > 0, "{f:?}");
    assert!(f.stepped < f.counted, "no standoff stopped early: {f:?}");
    // Replayed up to twice: an exited play is replayed too (the replayed plays' steps are
    // stepped but not counted, so only the bytes are compared).
    let exp = load(&[
        "rounds.timeout_s=0.3",
        "rounds.timeout_policy=replay",
        "rounds.max_replays=2",
    ]);
    both_ways(&exp, LANES as u32 + 2, 20);
}

#[test]
fn every_other_model_gives_the_same_bytes_with_the_exit_on_or_off() {
    // The printed equations (linear, summed), a coarse step (fast turns by libm's sin_cos), the
    // Battle of the Sexes' rule; and where the proof does not hold, so nothing may exit: the
    // damped drive, walls, the impulse.
    let walls = "arena.walls={ x = [-5.6, 5.6], y = [-1.35, 6.85] }";
    let sets: [&[&str]; 6] = [
        &["reactive.preset=paper-linear"],
        &["body.dt=0.02"],
        &["rounds.timeout_s=1.2", "sensors.agent_noise=0.3"],
        &["body.drive=damped"],
        &[walls],
        &["body.drive=damped", "body.contact=impulse", walls],
    ];
    for set in sets {
        let f = both_ways(&load(set), LANES as u32 + 1, 12);
        let exits = f.stepped < f.counted;
        if set
            .iter()
            .any(|s| s.contains("damped") || s.contains("walls"))
        {
            assert!(
                !exits,
                "{set:?}: stopped early where the proof does not hold: {f:?}"
            );
        }
    }
    let sexes =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/battle-of-the-sexes.toml");
    both_ways(
        &Experiment::load(&sexes, &[]).unwrap(),
        LANES as u32 + 1,
        12,
    );
}
