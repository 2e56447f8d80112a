//! One agent (the layers and its launch rule) and the observers of a round's steps.

use crl_adaptive::{Action, Learner};
use crl_body::Pose;
use crl_game::Layout;
use crl_inhibitor::Inhibitor;
use crl_reactive::Controller;

use crate::world::Launch;

/// One agent: the three layers and how it launches.
pub struct Agent {
    /// Adaptive layer.
    pub learner: Box<dyn Learner>,
    /// Reactive layer (`Controller::Custom` holds any other [`ReactiveController`]).
    pub controller: Controller,
    /// Inhibitor bridge.
    pub inhibitor: Box<dyn Inhibitor>,
    /// Launch rule.
    pub launch: Launch,
}

/// Watches a round step by step (trajectory recording, golden hashes). `()` watches nothing.
pub trait StepObserver {
    /// Called once per round before the first step with the start poses.
    fn round_start(&mut self, _layout: &Layout, _actions: [Action; 2], _poses: &[Pose; 2]) {}
    /// Called after every step with the poses after contact resolution.
    fn step(&mut self, _step: u32, _poses: &[Pose; 2]) {}
    /// Called when a play ends: `counted` is false for a play that is replayed.
    fn round_end(&mut self, _round: u32, _counted: bool) {}
    /// Whether this observer looks at the steps (its [`step`](Self::step) does anything): if
    /// not, a play whose timeout is already certain may stop stepping (the loop's exact early
    /// exit, `docs/model.md`), and `step` is not called for the steps it skips. Every observer
    /// watches by default; `()` does not.
    fn watches_steps(&self) -> bool {
        true
    }
}

/// Records every pose of every counted round (replayed plays are dropped).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrajectoryRecorder {
    /// `(round, step, poses)`; step 0 is the launch pose.
    pub rows: Vec<(u32, u32, [Pose; 2])>,
    pending: Vec<(u32, [Pose; 2])>,
}

impl StepObserver for TrajectoryRecorder {
    fn round_start(&mut self, _: &Layout, _: [Action; 2], poses: &[Pose; 2]) {
        self.pending.clear();
        self.pending.push((0, *poses));
    }
    fn step(&mut self, step: u32, poses: &[Pose; 2]) {
        self.pending.push((step, *poses));
    }
    fn round_end(&mut self, round: u32, counted: bool) {
        if counted {
            self.rows
                .extend(self.pending.drain(..).map(|(s, p)| (round, s, p)));
        }
        self.pending.clear();
    }
}

impl StepObserver for () {
    fn watches_steps(&self) -> bool {
        false
    }
}

/// An observer borrowed is an observer (the one-lane loop holds `&mut` the caller's).
impl<O: StepObserver + ?Sized> StepObserver for &mut O {
    fn round_start(&mut self, layout: &Layout, actions: [Action; 2], poses: &[Pose; 2]) {
        (**self).round_start(layout, actions, poses)
    }
    fn step(&mut self, step: u32, poses: &[Pose; 2]) {
        (**self).step(step, poses)
    }
    fn round_end(&mut self, round: u32, counted: bool) {
        (**self).round_end(round, counted)
    }
    fn watches_steps(&self) -> bool {
        (**self).watches_steps()
    }
}
