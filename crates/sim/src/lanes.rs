//! Many dyads side by side: the step loop of [`crate::dyad`] run for [`LANES`] dyads at once, one
//! per SIMD lane, for conditions whose two agents both have the Braitenberg reactive layer (every
//! dynamic condition and reactive-only), under every drive, contact and walls option (the
//! contact with walls and the impulse lane by lane, `resolve_lanes`).
//!
//! Each lane holds one dyad with its own random streams; when a lane's play ends, that dyad's
//! round is judged, learnt from and recorded exactly as [`simulate_dyad`] does it, its next play
//! starts in the same lane, and a finished dyad makes room for the next one waiting. The body and
//! reactive layers' lane functions compute, lane by lane, the same floating-point operations as
//! their one-body versions, so each dyad's record is bit for bit the record [`simulate_dyad`]
//! gives; tests check this over whole conditions. Nothing in a dyad depends on which lane, batch
//! or thread it ran in.
//!
//! On x86-64 the loop is compiled three times, for the baseline instruction set, AVX2 and
//! AVX-512F ([`Isa`]), and the widest the processor has is chosen at run time: the same
//! operations, so the same bits, on wider registers.

use crl_body::lanes::{
    PerceptLanes, PointLanes, PoseLanes, VelocityLanes, WheelLanes, contact_lanes, damped_lanes,
    drive_lanes, resolve_lanes, sense_lanes,
};
use crl_body::{Drive, Velocity, noise_terms};
use crl_game::{Resolution, judge};
use crl_reactive::lanes::InhibitionLanes;
use crl_reactive::{Braitenberg, Controller};

use crate::agent::Agent;
use crate::dyad::{DyadRecord, DyadRun, Play, simulate_dyad};
use crate::world::World;

/// Dyads stepped side by side.
pub const LANES: usize = 8;

/// The two Braitenberg controllers of a dyad, if both agents have one.
fn braitenbergs(agents: &[Agent; 2]) -> Option<[Braitenberg; 2]> {
    match (&agents[0].controller, &agents[1].controller) {
        (Controller::Braitenberg(a), Controller::Braitenberg(b)) => Some([*a, *b]),
        _ => None,
    }
}

/// A build of the lane loop: the same operations in the same order, on wider registers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// The target's baseline instruction set (SSE2 on x86-64).
    Baseline,
    /// AVX2: four lanes per register.
    Avx2,
    /// AVX-512F: eight lanes per register.
    Avx512,
}

impl Isa {
    /// Every build, baseline first.
    pub const ALL: [Isa; 3] = [Isa::Baseline, Isa::Avx2, Isa::Avx512];

    /// Whether this processor can run the build.
    pub fn available(self) -> bool {
        match self {
            Isa::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest build this processor can run.
    pub fn best() -> Isa {
        *Isa::ALL
            .iter()
            .rev()
            .find(|i| i.available())
            .unwrap_or(&Isa::Baseline)
    }

    /// Its name, as the benchmark prints it.
    pub fn as_str(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512f",
        }
    }
}

/// Simulate the dyads `(index, seed)` with fresh agents from `make(index)`, side by side where
/// their controllers allow it: the records, in the order given, each equal to what
/// [`simulate_dyad`] gives for it with the no-op observer. Runs the widest build the processor
/// has ([`Isa::best`]); where that is the baseline (two lanes per register on x86-64, measured
/// slower than one dyad at a time in `docs/performance.md`), runs the dyads one at a time.
pub fn simulate_dyads(
    world: &World,
    dyads: &[(u32, u64)],
    rounds: u32,
    make: &mut dyn FnMut(u32) -> [Agent; 2],
) -> Vec<DyadRecord> {
    match Isa::best() {
        Isa::Baseline => dyads
            .iter()
            .map(|&(d, seed)| simulate_dyad(world, make(d), rounds, d, seed, &mut ()))
            .collect(),
        isa => simulate_dyads_on(isa, world, dyads, rounds, make),
    }
}

/// [`simulate_dyads`] in the build `isa`, or in the baseline build where the processor lacks
/// it: the same records whichever runs (the tests run every build the processor has).
pub fn simulate_dyads_on(
    isa: Isa,
    world: &World,
    dyads: &[(u32, u64)],
    rounds: u32,
    make: &mut dyn FnMut(u32) -> [Agent; 2],
) -> Vec<DyadRecord> {
    #[cfg(target_arch = "x86_64")]
    if isa != Isa::Baseline && isa.available() {
        #[allow(unsafe_code)]
        // SAFETY: the only requirement of calling a `target_feature` function is that the
        // processor has the features it enables, which `available` has just checked.
        return unsafe {
            match isa {
                Isa::Avx512 => run_avx512(world, dyads, rounds, make),
                _ => run_avx2(world, dyads, rounds, make),
            }
        };
    }
    let _ = isa;
    Batch::new(world, dyads, rounds, make).run()
}

/// A build of the lane loop for a target feature: the one-line body of each, which the
/// `target_feature` attribute compiles for wider registers.
macro_rules! lane_build {
    ($(#[$doc:meta])* $name:ident, $feature:literal) => {
        $(#[$doc])*
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feature)]
        fn $name(
            world: &World,
            dyads: &[(u32, u64)],
            rounds: u32,
            make: &mut dyn FnMut(u32) -> [Agent; 2],
        ) -> Vec<DyadRecord> {
            Batch::new(world, dyads, rounds, make).run()
        }
    };
}

lane_build!(
    /// The lane loop compiled for AVX2. No FMA: every product and sum is rounded as in the
    /// baseline build.
    run_avx2,
    "avx2"
);
lane_build!(
    /// The lane loop compiled for AVX-512F (Rust never contracts a product and a sum into an
    /// FMA, so the rounding is the baseline build's).
    run_avx512,
    "avx512f"
);

/// A dyad in a lane.
struct Lane<'w> {
    run: DyadRun<'w>,
    play: Play,
    step: u32,
    /// Where its record goes in the output.
    slot: usize,
}

/// The state of all lanes, structure of arrays, and the dyads waiting.
struct Batch<'w, 'm> {
    world: &'w World,
    dyads: &'w [(u32, u64)],
    rounds: u32,
    make: &'m mut dyn FnMut(u32) -> [Agent; 2],
    next: usize,
    out: Vec<Option<DyadRecord>>,
    controllers: Option<[Braitenberg; 2]>,
    lanes: [Option<Lane<'w>>; LANES],
    poses: [PoseLanes<LANES>; 2],
    /// The damped drive's velocities (unused by the settled drive).
    vel: [VelocityLanes<LANES>; 2],
    high: PointLanes<LANES>,
    low: PointLanes<LANES>,
    inhibition: [InhibitionLanes<LANES>; 2],
}

impl<'w, 'm> Batch<'w, 'm> {
    fn new(
        world: &'w World,
        dyads: &'w [(u32, u64)],
        rounds: u32,
        make: &'m mut dyn FnMut(u32) -> [Agent; 2],
    ) -> Self {
        Self {
            world,
            dyads,
            rounds,
            make,
            next: 0,
            out: (0..dyads.len()).map(|_| None).collect(),
            controllers: None,
            lanes: std::array::from_fn(|_| None),
            poses: Default::default(),
            vel: Default::default(),
            high: Default::default(),
            low: Default::default(),
            inhibition: Default::default(),
        }
    }

    /// Put the next waiting dyad that can go side by side into lane `l` (running the others
    /// one by one on the way), or leave the lane empty.
    fn fill(&mut self, l: usize) {
        while self.next < self.dyads.len() {
            let slot = self.next;
            self.next += 1;
            let (dyad, seed) = self.dyads[slot];
            let agents = (self.make)(dyad);
            let lane_ready = self.world.max_steps > 0
                && match (braitenbergs(&agents), self.controllers) {
                    (Some(c), None) => {
                        self.controllers = Some(c);
                        true
                    }
                    (Some(c), Some(k)) => c == k,
                    (None, _) => false,
                };
            if !lane_ready {
                self.out[slot] = Some(simulate_dyad(
                    self.world,
                    agents,
                    self.rounds,
                    dyad,
                    seed,
                    &mut (),
                ));
                continue;
            }
            let mut run = DyadRun::new(self.world, agents, self.rounds, dyad, seed);
            if run.done() {
                self.out[slot] = Some(run.finish());
                continue;
            }
            let play = run.start_play();
            self.launch(l, &play);
            self.lanes[l] = Some(Lane {
                run,
                play,
                step: 0,
                slot,
            });
            return;
        }
        self.lanes[l] = None;
    }

    /// Set lane `l`'s arrays for the start of `play`.
    fn launch(&mut self, l: usize, play: &Play) {
        for i in 0..2 {
            self.poses[i].set(l, play.poses[i]);
            // At rest at every launch (ref-2017's `restart`), as in the one-dyad loop.
            self.vel[i].set(l, Velocity::default());
            self.inhibition[i].set(l, play.inhibition[i]);
        }
        self.high.set(l, play.layout.high);
        self.low.set(l, play.layout.low);
    }

    #[inline(always)]
    fn run(mut self) -> Vec<DyadRecord> {
        for l in 0..LANES {
            self.fill(l);
        }
        let mut noise: [PerceptLanes<LANES>; 2] = Default::default();
        let mut percepts: [PerceptLanes<LANES>; 2] = Default::default();
        let mut wheels: [WheelLanes<LANES>; 2] = Default::default();
        while self.lanes.iter().any(Option::is_some) {
            let world = self.world;
            let [c0, c1] = self
                .controllers
                .expect("a lane is filled only once they are known");
            // Noise, lane by lane from each dyad's stream: player 1's draws, then player 2's.
            for (l, lane) in self.lanes.iter_mut().enumerate() {
                let Some(lane) = lane else { continue };
                for (i, n) in noise.iter_mut().enumerate() {
                    let reads = lane.play.reads[i];
                    n.set(l, noise_terms(reads, &world.sensors, &mut lane.run.noise));
                }
            }
            // Both bodies sense where both are at the start of the step.
            for i in 0..2 {
                sense_lanes(
                    &self.poses[i],
                    [&self.high, &self.low, &self.poses[1 - i].position],
                    &world.sensors,
                    &noise[i],
                    &mut percepts[i],
                );
            }
            c0.wheels_lanes(&percepts[0], &self.inhibition[0], &mut wheels[0]);
            c1.wheels_lanes(&percepts[1], &self.inhibition[1], &mut wheels[1]);
            match &world.physics.drive {
                Drive::Settled(_) => {
                    for (poses, cmd) in self.poses.iter_mut().zip(&wheels) {
                        drive_lanes(poses, cmd, &world.drive, world.dt);
                    }
                }
                Drive::Damped(body) => {
                    for ((poses, vel), cmd) in self.poses.iter_mut().zip(&mut self.vel).zip(&wheels)
                    {
                        damped_lanes(poses, vel, cmd, body, world.dt);
                    }
                }
            }
            let [a, b] = &mut self.poses;
            if world.physics.open_push_apart() {
                contact_lanes(&mut a.position, &mut b.position, world.contact_distance);
            } else {
                resolve_lanes(
                    &mut a.position,
                    &mut b.position,
                    &mut self.vel,
                    &world.physics,
                );
            }
            let mut near = [false; LANES];
            for (l, n) in near.iter_mut().enumerate() {
                *n = world.arena.within_reach(a.position.get(l))
                    | world.arena.within_reach(b.position.get(l));
            }
            for (l, near) in near.into_iter().enumerate() {
                let Some(lane) = &mut self.lanes[l] else {
                    continue;
                };
                lane.step += 1;
                let pos = [self.poses[0].position.get(l), self.poses[1].position.get(l)];
                let end = match near
                    .then(|| judge(pos, &lane.play.layout, &world.arena, &world.payoffs))
                    .flatten()
                {
                    Some(r) => (r, lane.step),
                    None if lane.step == world.max_steps => (
                        Resolution::timed_out(pos, &world.arena, world.sensors.range),
                        world.max_steps,
                    ),
                    None => continue,
                };
                lane.run.end_play(&lane.play, end.0, end.1, &mut ());
                if lane.run.done() {
                    let lane = self.lanes[l].take().expect("the lane is filled");
                    self.out[lane.slot] = Some(lane.run.finish());
                    self.fill(l);
                } else {
                    lane.play = lane.run.start_play();
                    lane.step = 0;
                    let play = lane.play;
                    self.launch(l, &play);
                }
            }
        }
        self.out
            .into_iter()
            .map(|r| r.expect("every dyad was simulated"))
            .collect()
    }
}
