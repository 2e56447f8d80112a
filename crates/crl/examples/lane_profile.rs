//! Step one condition's dyads through the lane loop in a chosen build, with the early exit on
//! or off, and print the steps counted, the steps stepped with the exit on, and the time: the driver of the instruction profiles in
//! `docs/performance.md`. valgrind cannot run the `crl` binary's AVX2 build of the loop (an
//! instruction it does not decode), so the profiles run its baseline build through this:
//!
//! ```sh
//! cargo build --release -p crl --example lane_profile
//! valgrind --tool=callgrind target/release/examples/lane_profile high-dynamic 16 baseline off
//! ```
//!
//! Arguments: a condition of `experiments/paper.toml`, the number of dyads, the build
//! (`baseline`, `avx2`, `avx512f`) and the early exit (`on` or `off`).

use std::path::Path;
use std::process::exit;

use crl::compose::{build_agents, world};
use crl::{Experiment, Registry};
use crl_sim::StepObserver;
use crl_sim::lanes::{EarlyExit, Isa, LANES, simulate_dyads_exiting, simulate_dyads_watched};

/// Counts the steps stepped (it does not watch them, so the early exit applies).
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

fn usage(why: &str) -> ! {
    eprintln!("lane_profile: {why}");
    eprintln!("usage: lane_profile CONDITION DYADS baseline|avx2|avx512f on|off");
    exit(2)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [name, dyads, isa, early] = args.as_slice() else {
        usage("four arguments expected");
    };
    let Ok(dyads) = dyads.parse::<u32>() else {
        usage(&format!("DYADS must be a whole number, not {dyads:?}"));
    };
    let Some(isa) = Isa::ALL.into_iter().find(|i| i.as_str() == isa) else {
        usage(&format!("no build {isa:?}"));
    };
    let exit_rule = match early.as_str() {
        "on" => EarlyExit::On,
        "off" => EarlyExit::Off,
        other => usage(&format!("the early exit is on or off, not {other:?}")),
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml");
    let exp = match Experiment::load(&path, &[]) {
        Ok(e) => e,
        Err(e) => usage(&e.to_string()),
    };
    let Some(c) = exp.conditions.iter().find(|c| c.name == *name) else {
        let names: Vec<&str> = exp.conditions.iter().map(|c| c.name.as_str()).collect();
        usage(&format!(
            "no condition {name:?} (there are {})",
            names.join(", ")
        ));
    };
    let reg = Registry::builtin();
    let mut make = |_: u32| match build_agents(&exp, c, &reg) {
        Ok(a) => a,
        Err(e) => usage(&e.to_string()),
    };
    let w = world(&exp, c);
    let list: Vec<(u32, u64)> = (0..dyads)
        .map(|d| {
            (
                d,
                crl_sim::seed::dyad_seed(exp.experiment.seed, &c.name, d.into()),
            )
        })
        .collect();
    let t = std::time::Instant::now();
    let recs = simulate_dyads_exiting(isa, exit_rule, &w, &list, c.rounds, &mut make);
    let secs = t.elapsed().as_secs_f64();
    let steps: u64 = recs
        .iter()
        .flat_map(|r| &r.rounds)
        .map(|r| u64::from(r.steps))
        .sum();
    // Untimed: the steps the exit leaves to step (the same dyads, the baseline build).
    let mut lanes: [Stepped; LANES] = Default::default();
    simulate_dyads_watched(&w, &list, c.rounds, &mut make, lanes.each_mut());
    let stepped: u64 = lanes.iter().map(|s| s.0).sum();
    println!(
        "{name}: {dyads} dyads, {} build, exit {early}: {steps} steps counted, {stepped} stepped \
         with the exit on, {secs:.3} s, {:.1} million agent-steps/s",
        isa.as_str(),
        2.0 * steps as f64 / secs / 1e6
    );
}
