//! The one step loop: dyads stepped side by side, one per lane, generic over the lane width
//! `W`. [`LANES`] lanes (one per SIMD lane) for the dyads of a chunk whose agents share their
//! controllers (every dyad of a condition), one lane for a dyad watched by a [`StepObserver`]
//! ([`simulate_dyad`]), a single play ([`crate::play_round`]), a dyad whose controllers are
//! custom, and builds without wide SIMD registers. Every drive, contact and walls option is
//! stepped here (the contact with walls and the impulse lane by lane, `resolve_lanes`).
//!
//! Each lane holds one dyad with its own random streams; when a lane's play ends, that dyad's
//! round is judged, learnt from and recorded by the between-play code of [`crate::dyad`], its
//! next play starts in the same lane, and a finished dyad makes room for the next one waiting.
//! The body and reactive layers' lane functions compute, lane by lane, the same floating-point
//! operations as their one-body versions, so a dyad's record does not depend on the lane width,
//! its lane, batch or thread; tests check this over whole conditions.
//!
//! On x86-64 the loop is compiled three times, for the baseline instruction set, AVX2 and
//! AVX-512F ([`Isa`]), and the widest the processor has is chosen at run time: the same
//! operations, so the same bits, on wider registers. The per-step loop does not allocate.

use crl_adaptive::Action;
use crl_body::lanes::{
    PerceptLanes, PointLanes, PoseLanes, VelocityLanes, WheelLanes, contact_lanes, damped_lanes,
    drive_lanes, resolve_lanes, sense_lanes,
};
use crl_body::{Drive, MAX_KINDS, NORMAL_BOUND, Percept, Reads, Velocity, noise_terms};
use crl_game::{Emitter, Layout, Resolution, Rule, TimeoutKind};
use crl_reactive::ReactiveController;
use crl_reactive::lanes::InhibitionLanes;

use crate::agent::{Agent, StepObserver};
use crate::dyad::{DyadRecord, DyadRun, Play};
use crate::seed::SimRng;
use crate::world::World;

/// Dyads stepped side by side.
pub const LANES: usize = 8;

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
/// slower than one dyad at a time in `docs/performance.md`), runs the loop one lane wide.
pub fn simulate_dyads(
    world: &World,
    dyads: &[(u32, u64)],
    rounds: u32,
    make: &mut dyn FnMut(u32) -> [Agent; 2],
) -> Vec<DyadRecord> {
    match Isa::best() {
        Isa::Baseline => Batch::<1, ()>::new(world, dyads, rounds, make, [()], EarlyExit::On).run(),
        isa => simulate_dyads_on(isa, world, dyads, rounds, make),
    }
}

/// Whether a play whose timeout is already certain stops stepping (docs/model.md, "Exact early
/// exits"): the records are the same either way, bit for bit (tested); `Off` steps every play
/// to its end, for the tests that compare the two.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EarlyExit {
    /// Stop a play once its timeout and its kind are proven (the default everywhere).
    On,
    /// Step every play to its end.
    Off,
}

/// [`simulate_dyads`] [`LANES`] wide in the build `isa`, or in the baseline build where the
/// processor lacks it: the same records whichever runs (the tests run every build the
/// processor has).
pub fn simulate_dyads_on(
    isa: Isa,
    world: &World,
    dyads: &[(u32, u64)],
    rounds: u32,
    make: &mut dyn FnMut(u32) -> [Agent; 2],
) -> Vec<DyadRecord> {
    simulate_dyads_exiting(isa, EarlyExit::On, world, dyads, rounds, make)
}

/// [`simulate_dyads_on`] with the early exit on or off: the same records either way.
pub fn simulate_dyads_exiting(
    isa: Isa,
    exit: EarlyExit,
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
                Isa::Avx512 => run_avx512(world, dyads, rounds, make, exit),
                _ => run_avx2(world, dyads, rounds, make, exit),
            }
        };
    }
    let _ = isa;
    Batch::<LANES, ()>::new(world, dyads, rounds, make, [(); LANES], exit).run()
}

/// [`simulate_dyads`] `W` lanes wide in the baseline build, lane `l` watched by `obs[l]`
/// (whichever dyad is in it): the records [`simulate_dyads`] gives. For tools and tests that
/// watch the side-by-side loop itself (`crates/crl/tests/alloc.rs` counts its allocations).
pub fn simulate_dyads_watched<const W: usize, O: StepObserver>(
    world: &World,
    dyads: &[(u32, u64)],
    rounds: u32,
    make: &mut dyn FnMut(u32) -> [Agent; 2],
    obs: [O; W],
) -> Vec<DyadRecord> {
    Batch::<W, O>::new(world, dyads, rounds, make, obs, EarlyExit::On).run()
}

/// One dyad in a single lane, watched by `obs` ([`simulate_dyad`]).
pub(crate) fn simulate_alone<O: StepObserver>(
    world: &World,
    agents: [Agent; 2],
    rounds: u32,
    dyad: u32,
    seed: u64,
    obs: &mut O,
) -> DyadRecord {
    let mut agents = Some(agents);
    let mut make = |_: u32| agents.take().expect("one dyad, made once");
    let mut out = Batch::<1, &mut O>::new(
        world,
        &[(dyad, seed)],
        rounds,
        &mut make,
        [obs],
        EarlyExit::On,
    )
    .run();
    out.pop().expect("one dyad, one record")
}

/// One play already launched (its start seen by `obs`), stepped to its end in a single lane
/// with the sensor noise of `noise` ([`crate::play_round`]).
fn play_alone<O: StepObserver>(
    world: &World,
    agents: &[Agent; 2],
    play: &Play,
    noise: &mut SimRng,
    obs: &mut O,
) -> (Resolution, u32) {
    let mut s = Steps::<1>::default();
    s.launch(0, play, world, agents, !obs.watches_steps());
    s.step_to_end(world, agents, play, noise, obs)
}

/// What a dyad does after [`turn`].
pub(crate) enum Turn {
    /// Step this play (launched in its lane).
    Step(Play),
    /// A round was counted (when asked to pause there).
    Counted,
    /// Every round has been played.
    Done,
}

/// The one sequence between a dyad's plays, wherever it is stepped (a lane of the lane loop, a
/// [`crate::Session`]): end the play that `ended` (if any: replayed, or counted, learnt from and
/// recorded), then, unless the dyad is done or `pause` asks to stop after a counted round, begin
/// its next play in lane `l` (the spots drawn, the actions `given` or chosen by the learners,
/// its start seen by `obs`). A play with no step allowed times out at its launch, as it stands,
/// and the sequence goes on.
#[allow(clippy::too_many_arguments)] // the lane, the dyad, what ended and the three choices
pub(crate) fn turn<const W: usize, O: StepObserver>(
    steps: &mut Steps<W>,
    l: usize,
    run: &mut DyadRun<'_>,
    mut ended: Option<(Play, (Resolution, u32))>,
    given: [Option<Action>; 2],
    obs: &mut O,
    exit: EarlyExit,
    pause: bool,
) -> Turn {
    loop {
        if let Some((play, (res, taken))) = ended.take() {
            let counted = run.records().len();
            run.end_play(&play, res, taken, obs);
            if pause && run.records().len() > counted {
                return Turn::Counted;
            }
        }
        if run.done() {
            return Turn::Done;
        }
        let play = run.start_play_with(given);
        obs.round_start(&play.layout, play.actions, &play.poses);
        let exits = exit == EarlyExit::On && !obs.watches_steps();
        steps.launch(l, &play, &run.world, &run.agents, exits);
        if run.world.max_steps > 0 {
            return Turn::Step(play);
        }
        ended = Some((play, (steps.timed_out(l, &run.world), 0)));
    }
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
            exit: EarlyExit,
        ) -> Vec<DyadRecord> {
            Batch::<LANES, ()>::new(world, dyads, rounds, make, [(); LANES], exit).run()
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

/// The bodies of `W` lanes, structure of arrays, and one step of all of them.
pub(crate) struct Steps<const W: usize> {
    poses: [PoseLanes<W>; 2],
    /// The damped drive's velocities (unused by the settled drive).
    vel: [VelocityLanes<W>; 2],
    /// Where each spot kind's emitter stands in each lane this play (unused for the other
    /// agent's kind, which is the other body's position).
    spots: [PointLanes<W>; MAX_KINDS],
    inhibition: [InhibitionLanes<W>; 2],
    /// The pairs each player of each lane reads this play.
    reads: [[Reads; W]; 2],
    noise: [PerceptLanes<W>; 2],
    percepts: [PerceptLanes<W>; 2],
    wheels: [WheelLanes<W>; 2],
    /// A bound on how far either body of each lane can move in one step this play (its drive
    /// alone, [`step_bound`]); infinite where the early exit does not apply.
    speed: [f64; W],
    /// How each lane's play ended, from the step it ended until its lane is refilled.
    end: [Option<(Resolution, u32)>; W],
}

/// A lane's part in one step: its dyad's noise stream, its play and the steps it has taken.
struct Going<'a> {
    noise: &'a mut SimRng,
    play: &'a Play,
    step: &'a mut u32,
}

/// How often (in steps) a lane checks whether its play's timeout is certain: a few operations
/// per check, and at most this many steps stepped past the first step it could have stopped at.
const EXIT_EVERY: u32 = 16;

impl<const W: usize> Default for Steps<W> {
    fn default() -> Self {
        Self {
            poses: Default::default(),
            vel: Default::default(),
            spots: Default::default(),
            inhibition: Default::default(),
            reads: [[Reads::NONE; W]; 2],
            noise: Default::default(),
            percepts: Default::default(),
            wheels: Default::default(),
            speed: [f64::INFINITY; W],
            end: [None; W],
        }
    }
}

impl<const W: usize> Steps<W> {
    /// Set lane `l` for the start of `play` by `agents`; `exit`: whether its play may stop
    /// once its timeout is certain (its observer does not watch the steps).
    #[inline(always)]
    fn launch(&mut self, l: usize, play: &Play, world: &World, agents: &[Agent; 2], exit: bool) {
        self.speed[l] = if exit {
            step_bound(world, agents)
        } else {
            f64::INFINITY
        };
        self.end[l] = None;
        for i in 0..2 {
            self.poses[i].set(l, play.poses[i]);
            // At rest at every launch (ref-2017's `restart` stops both bodies before a round).
            self.vel[i].set(l, Velocity::default());
            self.inhibition[i].set(l, play.inhibition[i]);
            self.reads[i][l] = play.reads[i];
            // A player that reads no pair has no noise all play long: zero once here, and
            // `draw_noise` skips it (it would write these zeros every step and draw nothing).
            self.noise[i].set(l, Percept::default());
        }
        for (spots, e) in self.spots.iter_mut().zip(&world.emitters) {
            if let Some(at) = e.and_then(|e| play.layout.spot(e)) {
                spots.set(l, at);
            }
        }
    }

    /// This step's sensor noise of lane `l` from its dyad's stream: player 1's draws, then
    /// player 2's, only for the pairs each reads.
    #[inline(always)]
    fn draw_noise(&mut self, l: usize, rng: &mut SimRng, world: &World) {
        for (i, n) in self.noise.iter_mut().enumerate() {
            let reads = self.reads[i][l];
            // The ballistic conditions' forward-only bodies read nothing: no draws, and their
            // zeros were written at the launch.
            if reads != Reads::NONE {
                n.set(l, noise_terms(reads, &world.sensors, rng));
            }
        }
    }

    /// One step of every lane, with the controllers of `agents` (shared by every lane): both
    /// bodies sense where both are at the start of the step, both controllers give wheel
    /// commands, both bodies move, contacts are resolved.
    #[inline(always)]
    fn step(&mut self, world: &World, agents: &[Agent; 2]) {
        for i in 0..2 {
            // Only the pairs some lane reads are computed.
            let compute = self.reads[i].iter().fold(Reads::NONE, |a, r| a.union(*r));
            let other = &self.poses[1 - i].position;
            let emitters = std::array::from_fn(|k| match world.emitters[k] {
                Some(Emitter::OtherAgent) => other,
                _ => &self.spots[k],
            });
            sense_lanes(
                &self.poses[i],
                emitters,
                &world.sensors,
                compute,
                &self.noise[i],
                &mut self.percepts[i],
            );
        }
        for (i, agent) in agents.iter().enumerate() {
            agent.controller.wheels_lanes(
                &self.percepts[i],
                &self.inhibition[i],
                &mut self.wheels[i],
            );
        }
        match &world.physics.drive {
            Drive::Settled(_) => {
                for (poses, cmd) in self.poses.iter_mut().zip(&self.wheels) {
                    drive_lanes(poses, cmd, &world.drive, world.dt);
                }
            }
            Drive::Damped(body) => {
                for ((poses, vel), cmd) in
                    self.poses.iter_mut().zip(&mut self.vel).zip(&self.wheels)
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
    }

    /// One step of the lanes in `going` (the others idle): the one definition of a step's
    /// sequence. Each lane's noise from its own stream (player 1's draws, then player 2's),
    /// the step of every lane ([`Steps::step`]), then lane by lane its observer's view and the
    /// rules: a reach ends the play, so does the last step, and so does a timeout proven certain
    /// (checked every [`EXIT_EVERY`] steps, [`Steps::certain_timeout`]), whose remaining steps'
    /// noise is drawn, as stepping would draw it, without the physics. The lanes whose play
    /// ended, one bit each; how it ended is in `end`.
    #[inline(always)]
    fn advance<O: StepObserver>(
        &mut self,
        world: &World,
        agents: &[Agent; 2],
        going: &mut [Option<Going<'_>>; W],
        obs: &mut [O; W],
    ) -> u64 {
        const { assert!(W <= 64, "one bit per lane") };
        for (l, g) in going.iter_mut().enumerate() {
            if let Some(g) = g {
                self.draw_noise(l, g.noise, world);
            }
        }
        self.step(world, agents);
        let mut ended = 0;
        for (l, g) in going.iter_mut().enumerate() {
            let Some(g) = g else {
                continue;
            };
            *g.step += 1;
            let step = *g.step;
            obs[l].step(step, &self.poses_of(l));
            self.end[l] = if let Some(end) = self.judge(l, step, g.play, world) {
                Some(end)
            } else if step == world.max_steps {
                Some((self.timed_out(l, world), step))
            } else if step % EXIT_EVERY == 0
                && let Some(kind) = self.certain_timeout(l, step, world)
            {
                for _ in step..world.max_steps {
                    self.draw_noise(l, g.noise, world);
                }
                let timed_out = Resolution {
                    timeout_kind: Some(kind),
                    ..Resolution::tie(true)
                };
                Some((timed_out, world.max_steps))
            } else {
                continue;
            };
            ended |= 1 << l;
        }
        ended
    }

    /// Whether lane `l`'s play, after its step `step`, must time out, and how: the proof of
    /// docs/model.md ("Exact early exits") with its conditions. Each body moves at most
    /// `speed[l]` per step by its drive (a bound on the commands' sum, whatever is sensed)
    /// and at most as much again by a push-apart; if neither can come within reach of a
    /// spot in the steps left, the play times out, and if both stay beyond the sensor range
    /// of both spots it is an escape, if one stays within it a standoff. Every comparison
    /// fails on NaN, so a lane with a non-finite value never exits.
    #[inline(always)]
    fn certain_timeout(&self, l: usize, step: u32, world: &World) -> Option<TimeoutKind> {
        let s = self.speed[l];
        if !s.is_finite() {
            return None;
        }
        let left = f64::from(world.max_steps - step);
        let [a, b] = self.positions(l);
        let cd = world.contact_distance;
        // Every coordinate stays below `far` in magnitude for the steps left; `slack` covers,
        // per step, the rounding of the drive, the push-apart and these distances (each a few
        // ulps of `far`, under a billionth of it).
        let far = a.abs().max_element().max(b.abs().max_element()) + left * (2.0 * s + 1.0) + 1.0;
        let bounded = far < 1e9; // false on NaN, as every test below
        if !bounded {
            return None;
        }
        let slack = 1e-9 * (1.0 + cd + far);
        let apart = a.distance(b);
        // The push-apart leaves the bodies `cd` apart (to rounding); closer, no proof.
        let touching_at_most = apart >= cd - slack;
        if !touching_at_most {
            return None;
        }
        // Bodies too far apart to touch in the steps left move by their drive alone; otherwise a
        // push moves each by at most half the overlap one step makes, at most `s` more.
        let never_touch = apart - 2.0 * left * (s + slack) > cd + slack;
        let per_step = if never_touch { s } else { 2.0 * s } + slack;
        let travel = left * per_step;
        let arena = &world.arena;
        let range = world.sensors.range;
        let mut blind = true;
        let mut sees = false;
        for p in [a, b] {
            for spot in [arena.top, arena.bottom] {
                let d = p.distance(spot);
                let out_of_reach = d - travel > arena.reach_radius + slack;
                if !out_of_reach {
                    return None;
                }
                blind &= d - travel > range + slack;
                sees |= d + travel < range - slack;
            }
        }
        if blind {
            Some(TimeoutKind::Escape)
        } else if sees {
            Some(TimeoutKind::Standoff)
        } else {
            None
        }
    }

    /// Both poses of lane `l`.
    #[inline(always)]
    fn poses_of(&self, l: usize) -> [crl_body::Pose; 2] {
        [self.poses[0].get(l), self.poses[1].get(l)]
    }

    /// Both positions of lane `l`.
    #[inline(always)]
    fn positions(&self, l: usize) -> [glam::DVec2; 2] {
        [self.poses[0].position.get(l), self.poses[1].position.get(l)]
    }

    /// Whether either body of lane `l` is within reach of a spot (only then can a play end
    /// before its time runs out).
    #[inline(always)]
    fn near(&self, l: usize, world: &World) -> bool {
        let [a, b] = self.positions(l);
        world.arena.within_reach(a) | world.arena.within_reach(b)
    }

    /// The end of lane `l`'s play after its step `step`, if the rules end it: the resolution and
    /// the steps taken.
    #[inline(always)]
    fn judge(&self, l: usize, step: u32, play: &Play, world: &World) -> Option<(Resolution, u32)> {
        if !self.near(l, world) {
            return None;
        }
        world
            .rule
            .judge(
                self.positions(l),
                &play.layout,
                &world.arena,
                &world.payoffs,
            )
            .map(|r| (r, step))
    }

    /// Lane `l`'s play ended by its time running out, where the bodies stand.
    #[inline(always)]
    fn timed_out(&self, l: usize, world: &World) -> Resolution {
        Resolution::timed_out(self.positions(l), &world.arena, world.sensors.range)
    }
}

impl Steps<1> {
    /// Lane 0's play, launched, stepped to its end with the noise of `noise` (the one-lane
    /// loop of a single play and of a [`crate::Session`]): how it ended and the steps taken.
    pub(crate) fn step_to_end<O: StepObserver>(
        &mut self,
        world: &World,
        agents: &[Agent; 2],
        play: &Play,
        noise: &mut SimRng,
        obs: &mut O,
    ) -> (Resolution, u32) {
        if world.max_steps == 0 {
            return (self.timed_out(0, world), 0);
        }
        let mut obs = [obs];
        let mut step = 0;
        loop {
            let mut going = [Some(Going {
                noise: &mut *noise,
                play,
                step: &mut step,
            })];
            if self.advance(world, agents, &mut going, &mut obs) & 1 != 0 {
                return self.end[0].take().expect("the play ended");
            }
        }
    }
}

/// A bound on how far a body of `world` driven by either of `agents` moves in one step by its
/// drive, whatever it senses; infinite where the early exit's proof does not hold
/// (docs/model.md, "Exact early exits"): the settled drive on the open plane with the
/// push-apart, a rule that ends a play only by a reach, and controllers whose commands'
/// sum is bounded (the built-ins). A reading is an activation in `[0, 1]` plus noise of at
/// most `NORMAL_BOUND` standard deviations; the speed is `k_v (m_l + m_r)`, the step
/// `v dt` along a unit heading.
fn step_bound(world: &World, agents: &[Agent; 2]) -> f64 {
    // Both rules end a play only when a body is within reach of a spot (`Arena::within_reach`
    // comes first in `judge` and `judge_sexes`); a new rule must be checked here.
    match world.rule {
        Rule::BattleOfTheExes | Rule::BattleOfTheSexes => {}
    }
    if !(matches!(world.physics.drive, Drive::Settled(_)) && world.physics.open_push_apart()) {
        return f64::INFINITY;
    }
    let reading = std::array::from_fn(|k| {
        (1.0 + world.sensors.pairs[k].noise.abs() * NORMAL_BOUND) * (1.0 + 1e-9)
    });
    let mut sum: f64 = 0.0;
    for a in agents {
        match a.controller.wheel_sum_bound(reading) {
            Some(m) if m.is_finite() => sum = sum.max(m),
            _ => return f64::INFINITY,
        }
    }
    let s = world.drive.k_v.abs() * sum * world.dt.abs() * (1.0 + 1e-9);
    if s.is_finite() { s } else { f64::INFINITY }
}

/// A dyad in a lane.
struct Lane<'w> {
    run: DyadRun<'w>,
    play: Play,
    step: u32,
    /// Where its record goes in the output.
    slot: usize,
}

/// The dyads of a batch: `W` lanes, each with its observer, and the dyads waiting.
struct Batch<'w, 'm, const W: usize, O: StepObserver> {
    world: &'w World,
    dyads: &'w [(u32, u64)],
    rounds: u32,
    make: &'m mut dyn FnMut(u32) -> [Agent; 2],
    next: usize,
    out: Vec<Option<DyadRecord>>,
    lanes: [Option<Lane<'w>>; W],
    /// Lane `l`'s observer watches whichever dyad is in lane `l`.
    obs: [O; W],
    steps: Steps<W>,
    exit: EarlyExit,
}

impl<'w, 'm, const W: usize, O: StepObserver> Batch<'w, 'm, W, O> {
    fn new(
        world: &'w World,
        dyads: &'w [(u32, u64)],
        rounds: u32,
        make: &'m mut dyn FnMut(u32) -> [Agent; 2],
        obs: [O; W],
        exit: EarlyExit,
    ) -> Self {
        Self {
            world,
            dyads,
            rounds,
            make,
            next: 0,
            out: (0..dyads.len()).map(|_| None).collect(),
            lanes: std::array::from_fn(|_| None),
            obs,
            steps: Steps::default(),
            exit,
        }
    }

    /// The agents of the first filled lane: every filled lane's controllers are theirs.
    #[inline(always)]
    fn lead(&self) -> Option<&[Agent; 2]> {
        self.lanes.iter().flatten().next().map(|l| &l.run.agents)
    }

    /// Whether `agents` may join the filled lanes: one lane takes anyone; wider, the same
    /// built-in controllers as the lanes already filled.
    fn shares(&self, agents: &[Agent; 2]) -> bool {
        W == 1
            || match self.lead() {
                None => true,
                Some(lead) => {
                    (0..2).all(|i| lead[i].controller.shares_lanes(&agents[i].controller))
                }
            }
    }

    /// Put the next waiting dyad that can go side by side into lane `l` (running the others
    /// alone on the way), or leave the lane empty.
    fn fill(&mut self, l: usize) {
        while self.next < self.dyads.len() {
            let slot = self.next;
            self.next += 1;
            let (dyad, seed) = self.dyads[slot];
            let agents = (self.make)(dyad);
            if !self.shares(&agents) {
                self.out[slot] = Some(simulate_alone(
                    self.world,
                    agents,
                    self.rounds,
                    dyad,
                    seed,
                    &mut (),
                ));
                continue;
            }
            let run = DyadRun::new(self.world, agents, self.rounds, dyad, seed);
            if let Some(lane) = self.start(l, run, slot, None) {
                self.lanes[l] = Some(lane);
                return;
            }
        }
        self.lanes[l] = None;
    }

    /// End lane `l`'s play that just `ended` (if any) and start `run`'s next play there
    /// ([`turn`]): the lane, or `None` when the dyad has no round left (its record is then in
    /// the output).
    fn start(
        &mut self,
        l: usize,
        mut run: DyadRun<'w>,
        slot: usize,
        ended: Option<(Play, (Resolution, u32))>,
    ) -> Option<Lane<'w>> {
        let turned = turn(
            &mut self.steps,
            l,
            &mut run,
            ended,
            [None; 2],
            &mut self.obs[l],
            self.exit,
            false,
        );
        match turned {
            Turn::Step(play) => Some(Lane {
                run,
                play,
                step: 0,
                slot,
            }),
            Turn::Counted | Turn::Done => {
                self.out[slot] = Some(run.finish());
                None
            }
        }
    }

    #[inline(always)]
    fn run(mut self) -> Vec<DyadRecord> {
        for l in 0..W {
            self.fill(l);
        }
        let world = self.world;
        while self.lanes.iter().any(Option::is_some) {
            let ended = {
                // Each filled lane's part, and the controllers every filled lane shares.
                let mut lead = None;
                let mut going: [Option<Going<'_>>; W] = std::array::from_fn(|_| None);
                for (g, lane) in going.iter_mut().zip(self.lanes.iter_mut()) {
                    if let Some(Lane {
                        run, play, step, ..
                    }) = lane
                    {
                        lead.get_or_insert(&run.agents);
                        *g = Some(Going {
                            noise: &mut run.noise,
                            play,
                            step,
                        });
                    }
                }
                let lead = lead.expect("a lane is filled");
                self.steps.advance(world, lead, &mut going, &mut self.obs)
            };
            if ended == 0 {
                continue;
            }
            for l in 0..W {
                if ended & (1 << l) == 0 {
                    continue;
                }
                let end = self.steps.end[l].take().expect("the play ended");
                let Lane {
                    run, play, slot, ..
                } = self.lanes[l].take().expect("the lane is filled");
                match self.start(l, run, slot, Some((play, end))) {
                    Some(lane) => self.lanes[l] = Some(lane),
                    None => self.fill(l),
                }
            }
        }
        self.out
            .into_iter()
            .map(|r| r.expect("every dyad was simulated"))
            .collect()
    }
}

/// Play one round to its end: the resolution and the number of steps taken. The play is
/// stepped by the one step loop (this module) in a single lane.
pub fn play_round<O: StepObserver>(
    world: &World,
    agents: &[Agent; 2],
    layout: &Layout,
    actions: [Action; 2],
    game_rng: &mut SimRng,
    noise_rng: &mut SimRng,
    obs: &mut O,
) -> (Resolution, u32) {
    let play = Play::new(world, agents, *layout, actions, game_rng);
    obs.round_start(layout, actions, &play.poses);
    play_alone(world, agents, &play, noise_rng, obs)
}

/// Play a dyad's rounds with fresh agents, watched by `obs`: the one step loop
/// (this module) with a single lane.
pub fn simulate_dyad<O: StepObserver>(
    world: &World,
    agents: [Agent; 2],
    rounds: u32,
    dyad: u32,
    dyad_seed: u64,
    obs: &mut O,
) -> DyadRecord {
    simulate_alone(world, agents, rounds, dyad, dyad_seed, obs)
}
