//! Micro-benchmarks of the parts of one dynamic step, and of whole dyads per agent-step
//! (`cargo bench -p crl --bench step`). `cargo xtask bench` is the benchmark of record; these
//! say where its time goes, in time, beside the instruction profile of `docs/performance.md`.

use std::path::Path;

use crl::compose::{build_agents, world};
use crl::config::ConditionSection;
use crl::{Experiment, Registry};
use crl_body::{
    DriveParams, MAX_KINDS, Pose, Reads, SensorParams, WheelCommand, fast_atan2, sense, step_drive,
};
use crl_game::{Arena, Layout, Location, Payoffs, judge};
use crl_reactive::{Braitenberg, Inhibition, Preset, ReactiveController, fast_exp2};
use crl_sim::lanes::{Isa, simulate_dyads_on};
use crl_sim::{SimRng, World, simulate_dyad};
use divan::{Bencher, black_box, counter::ItemsCount};
use glam::DVec2;
use rand::SeedableRng;

fn main() {
    divan::main();
}

fn paper() -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml");
    Experiment::load(&path, &[]).expect("experiments/paper.toml loads")
}

/// The paper's high-dynamic condition: the experiment, the condition and its world.
fn high_dynamic() -> (Experiment, ConditionSection, World) {
    let exp = paper();
    let cond = exp
        .conditions
        .iter()
        .find(|c| c.name == "high-dynamic")
        .expect("paper.toml has high-dynamic")
        .clone();
    let world = world(&exp, &cond);
    (exp, cond, world)
}

/// A body between the spots, the other agent in range: every pair is in range.
fn scene() -> (Pose, [DVec2; MAX_KINDS]) {
    let arena = Arena::default();
    let pose = Pose::new(DVec2::new(-1.0, 2.0), -0.4);
    (pose, [arena.bottom, arena.top, DVec2::new(1.5, 2.5)])
}

/// One body's sensors: all three pairs (an uninhibited round) or two (one seeking inhibited).
#[divan::bench(args = [3, 2])]
fn sense_pairs(bencher: Bencher, pairs: usize) {
    let (pose, emitters) = scene();
    let reads = Reads::of(&[0, 2]).with(1, pairs == 3);
    let p = SensorParams::default();
    let mut rng = SimRng::seed_from_u64(1);
    bencher.bench_local(|| sense(black_box(&pose), black_box(&emitters), reads, &p, &mut rng));
}

/// The two Gaussian draws of one sensor pair (rand_distr's ziggurat on Pcg64Mcg).
#[divan::bench]
fn noise_pair(bencher: Bencher) {
    use rand::Rng;
    use rand_distr::StandardNormal;
    let mut rng = SimRng::seed_from_u64(1);
    bencher.bench_local(|| {
        let a: f64 = rng.sample(StandardNormal);
        let b: f64 = rng.sample(StandardNormal);
        (a, b)
    });
}

#[divan::bench]
fn bearing_fast_atan2(bencher: Bencher) {
    bencher.bench_local(|| fast_atan2(black_box(0.37), black_box(-1.2)));
}

#[divan::bench]
fn transfer_pair_fast_exp2(bencher: Bencher) {
    bencher.bench_local(|| fast_exp2(black_box([1.1, 2.3])));
}

/// One body's wheels from a percept, ref-2017 preset at 4-1, nothing inhibited.
#[divan::bench]
fn braitenberg_wheels(bencher: Bencher) {
    let (pose, emitters) = scene();
    let mut rng = SimRng::seed_from_u64(1);
    let percept = sense(
        &pose,
        &emitters,
        Reads::ALL,
        &SensorParams::default(),
        &mut rng,
    );
    let b = Braitenberg::new(Preset::Ref2017.params(), 4.0);
    bencher.bench_local(|| b.wheels(black_box(&percept), Inhibition::default()));
}

#[divan::bench]
fn drive(bencher: Bencher) {
    let p = DriveParams::default();
    let cmd = WheelCommand {
        left: 0.31,
        right: 0.52,
    };
    let mut pose = Pose::new(DVec2::ZERO, 0.3);
    bencher.bench_local(|| step_drive(black_box(&mut pose), black_box(cmd), &p, 0.002));
}

/// The rules on a step where no one has reached a spot (all but the last of a round).
#[divan::bench]
fn rules_no_reach(bencher: Bencher) {
    let arena = Arena::default();
    let layout = Layout::new(&arena, Location::Top);
    let payoffs = Payoffs {
        high: 4.0,
        low: 1.0,
    };
    let pos = [DVec2::new(-1.0, 2.0), DVec2::new(1.0, 2.5)];
    bencher.bench_local(|| judge(black_box(pos), &layout, &arena, &payoffs));
}

/// Whole high-dynamic dyads of the paper (50 rounds, learning included) one at a time, counted
/// per agent-step.
#[divan::bench(args = [0, 1, 2])]
fn dyad_per_agent_step(bencher: Bencher, dyad: u32) {
    let (exp, cond, world) = high_dynamic();
    let registry = Registry::builtin();
    let seed = crl_sim::seed::dyad_seed(exp.experiment.seed, &cond.name, dyad as u64);
    let run = || {
        let agents = build_agents(&exp, &cond, &registry).expect("built-in learners");
        simulate_dyad(&world, agents, cond.rounds, dyad, seed, &mut ())
    };
    let steps: u64 = run().rounds.iter().map(|r| u64::from(r.steps)).sum();
    bencher.counter(ItemsCount::new(2 * steps)).bench_local(run);
}

/// 64 high-dynamic dyads of the paper side by side (`crl_sim::lanes`, as `crl run` runs them),
/// counted per agent-step: the quantity `cargo xtask bench` reports as `agent_steps_per_sec`.
/// One run per build of the loop ([`Isa`]); a build the processor lacks runs the baseline.
#[divan::bench(args = ["baseline", "avx2", "avx512f"])]
fn dyads_side_by_side_per_agent_step(bencher: Bencher, isa: &str) {
    let isa = *Isa::ALL
        .iter()
        .find(|i| i.as_str() == isa)
        .expect("a build's name");
    let (exp, cond, world) = high_dynamic();
    let registry = Registry::builtin();
    let dyads: Vec<(u32, u64)> = (0..64)
        .map(|d| {
            (
                d,
                crl_sim::seed::dyad_seed(exp.experiment.seed, &cond.name, d as u64),
            )
        })
        .collect();
    let mut make = |_: u32| build_agents(&exp, &cond, &registry).expect("built-in learners");
    let steps: u64 = dyads
        .iter()
        .map(|&(d, s)| {
            let r = simulate_dyad(&world, make(d), cond.rounds, d, s, &mut ());
            r.rounds.iter().map(|r| u64::from(r.steps)).sum::<u64>()
        })
        .sum();
    bencher
        .counter(ItemsCount::new(2 * steps))
        .bench_local(|| simulate_dyads_on(isa, &world, &dyads, cond.rounds, &mut make));
}
