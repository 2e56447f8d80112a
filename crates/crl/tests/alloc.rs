//! The per-step loop does not allocate: a counting global allocator (the second documented
//! exception to the workspace's `unsafe_code = "deny"`, see the root `Cargo.toml`) counts this
//! thread's allocations, and an observer reads the count at every step. Between two steps of a
//! round nothing may be allocated, one lane wide (`simulate_dyad`, a recorded dyad's path) and
//! `LANES` wide (the side-by-side loop), in every model of the paper and its ablation.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

use crl::Experiment;
use crl::compose::{build_agents, world};
use crl::registry::Registry;
use crl_body::Pose;
use crl_sim::agent::StepObserver;
use crl_sim::lanes::{LANES, simulate_dyads_watched};
use crl_sim::simulate_dyad;

thread_local! {
    /// Allocations (and reallocations) made by this thread so far.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// The system allocator, counting each thread's allocations.
struct Counting;

// SAFETY: every call is passed on unchanged to the system allocator, which upholds
// `GlobalAlloc`'s contract; the count is a thread-local `Cell` of a `Copy` integer, which has no
// destructor and never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's guarantees for `alloc` are passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's guarantees for `realloc` are passed on.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's guarantees for `dealloc` are passed on.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// Reads the allocation count at every step: `inside` counts those made between two steps of
/// one round, `pairs` the pairs of steps counted (so a test sees that it watched something).
/// The last pair of a round is left out: side by side, the lanes before this one end the same
/// round between its last two steps, and a round's end records it (the per-dyad allocation).
#[derive(Default)]
struct Watch {
    last: Option<(u32, u64)>,
    /// The allocations of the latest pair, counted once the round goes on past it.
    pending: Option<u64>,
    inside: u64,
    pairs: u64,
}

impl StepObserver for Watch {
    fn step(&mut self, step: u32, _: &[Pose; 2]) {
        let now = allocations();
        if let Some(n) = self.pending.take() {
            self.inside += n;
            self.pairs += 1;
        }
        if let Some((prev, then)) = self.last
            && step == prev + 1
        {
            self.pending = Some(now - then);
        }
        // Read again, so that the observer's own work is not counted.
        self.last = Some((step, allocations()));
    }
    fn round_end(&mut self, _: u32, _: bool) {
        self.pending = None;
        self.last = None;
    }
}

fn load(file: &str) -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../experiments")
        .join(file);
    Experiment::load(&path, &[]).unwrap()
}

#[test]
fn the_counter_counts_this_threads_allocations() {
    let before = allocations();
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    assert_eq!(allocations(), before + 1);
    drop(v);
    // And the watch sees an allocation made between two steps.
    let poses = [Pose::new(glam::DVec2::ZERO, 0.0); 2];
    let mut w = Watch::default();
    w.step(1, &poses);
    let b: Box<u64> = std::hint::black_box(Box::new(7));
    w.step(2, &poses);
    w.step(3, &poses);
    drop(b);
    assert_eq!((w.inside, w.pairs), (1, 1));
    // The last pair of a round is not counted.
    let c: Box<u64> = std::hint::black_box(Box::new(8));
    w.step(4, &poses);
    w.round_end(1, true);
    w.step(1, &poses);
    drop(c);
    assert_eq!((w.inside, w.pairs), (1, 2));
}

#[test]
fn no_step_allocates_in_one_lane_or_side_by_side() {
    let reg = Registry::builtin();
    for file in ["paper.toml", "ablation.toml"] {
        let exp = load(file);
        for c in &exp.conditions {
            let world = world(&exp, c);
            let seed = crl_sim::seed::dyad_seed(exp.experiment.seed, &c.name, 0);
            // One lane wide.
            let mut one = Watch::default();
            simulate_dyad(
                &world,
                build_agents(&exp, c, &reg).unwrap(),
                5,
                0,
                seed,
                &mut one,
            );
            assert!(one.pairs > 100, "{}: {} pairs of steps", c.name, one.pairs);
            assert_eq!(
                one.inside, 0,
                "{}: allocations between steps, one lane",
                c.name
            );
            // LANES wide: the same dyad in every lane, so that every lane starts and ends its
            // rounds at the same step and no round's end (which records it) falls between two
            // steps of another lane.
            let dyads = [(0, seed); LANES];
            let mut watches: [Watch; LANES] = Default::default();
            let mut make = |_: u32| build_agents(&exp, c, &reg).unwrap();
            let records = simulate_dyads_watched(&world, &dyads, 5, &mut make, watches.each_mut());
            assert_eq!(records.len(), LANES);
            for (l, w) in watches.iter().enumerate() {
                assert_eq!(
                    w.pairs, one.pairs,
                    "{}: lane {l} steps as one lane does",
                    c.name
                );
                assert_eq!(
                    w.inside, 0,
                    "{}: allocations between steps, lane {l}",
                    c.name
                );
            }
        }
    }
}
