//! Environments from Python: one dyad of a condition played round by round
//! (`crl_sim::Session`), each player's adaptive choice given from Python or made by a built-in
//! (or registered) learner inside Rust. Everything else is the model: the spot draw, the
//! inhibitor turning the action into inhibition, the reactive layer steering the body, the
//! rules, replays and timeouts as the experiment configures them.
//!
//! `crl.env.BattleOfTheExes` (a PettingZoo `ParallelEnv`) and `crl.env.SingleAgent` (a
//! Gymnasium `Env`) are written in Python over the class [`Dyad`].

use std::sync::{Mutex, MutexGuard};

use crl::Experiment;
use crl::compose::{ComposeError, build_agents, world};
use crl::config::ConditionSection;
use crl::registry::Registry;
use crl_adaptive::{Action, NoLearner, State};
use crl_sim::{RoundRecord, Session, TrajectoryRecorder, World, seed};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// One dyad of a condition, played one counted round per `step`.
///
/// `Dyad(config=None, *, toml=None, json=None, set=[], condition=None, learners=None,
/// external=(True, True), rounds=None, trajectories=False)`: the experiment is the file
/// `config`, or the text `toml`, or a JSON document of the same shape (what `crl.env` makes of a
/// dict); `set` takes `--set KEY=VALUE` strings; `condition` names one of its conditions (the
/// first by default). A player whose `external` is true takes its action from `step` (its
/// learner is switched off); the other's learner chooses, by the names in `learners` if given,
/// else the condition's. `rounds` overrides the condition's counted rounds; with
/// `trajectories`, every pose of the last counted round is kept for `trajectory()`.
#[pyclass(module = "crl._crl")]
pub struct Dyad {
    exp: Experiment,
    cond: ConditionSection,
    world: World,
    registry: Registry,
    external: [bool; 2],
    rounds: u32,
    keep_trajectories: bool,
    /// In a mutex only because a Python class must be shareable between threads and a learner
    /// is not (`&mut self` methods reach it without locking).
    session: Mutex<Option<Session<'static>>>,
    recorder: TrajectoryRecorder,
    experiment_seed: u64,
    dyad: u32,
    dyad_seed: u64,
}

/// A bad experiment, condition or learner, raised as `crl.ConfigError` (a `crl.CrlError`).
fn crl_err(e: impl std::fmt::Display) -> PyErr {
    crate::errors::config_error(e.to_string())
}

/// A pair of agents that cannot be built: a learner (an unknown name, parameters it refuses) as
/// `crl.LearnerError`, as `crl.run` raises it; a part of the model as `crl.ConfigError`.
fn compose_err(e: ComposeError) -> PyErr {
    match e {
        ComposeError::Learner { .. } => crate::errors::learner_error(e.to_string()),
        ComposeError::Part(_) => crl_err(e),
    }
}

fn action_of(i: Option<usize>) -> PyResult<Option<Action>> {
    match i {
        None => Ok(None),
        Some(i) if i < Action::ALL.len() => Ok(Some(Action::from_index(i))),
        Some(i) => Err(PyValueError::new_err(format!(
            "action {i}: 0 (go-high), 1 (go-low) or 2 (none)"
        ))),
    }
}

fn record_dict<'py>(
    py: Python<'py>,
    r: &RoundRecord,
    next: [State; 2],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("round", r.round)?;
    d.set_item("high_at", r.high_at.as_str())?;
    d.set_item("actions", r.actions.map(Action::index))?;
    d.set_item("action_names", r.actions.map(Action::as_str))?;
    d.set_item("states", r.states.map(State::index))?;
    d.set_item("next_states", next.map(State::index))?;
    d.set_item("outcomes", next.map(State::as_str))?;
    d.set_item("payoffs", r.payoffs)?;
    d.set_item("high_winner", r.high_winner)?;
    d.set_item("top_taker", r.top_taker)?;
    d.set_item("steps", r.steps)?;
    d.set_item("replays", r.replays)?;
    d.set_item("timeout", r.timeout)?;
    d.set_item("timeout_kind", r.timeout_kind.map(|k| k.as_str()))?;
    Ok(d)
}

impl Dyad {
    fn session(&self) -> MutexGuard<'_, Option<Session<'static>>> {
        self.session.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn session_mut(&mut self) -> &mut Option<Session<'static>> {
        self.session.get_mut().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl Dyad {
    #[new]
    #[pyo3(signature = (config, *, set=Vec::new(), condition=None, learners=None, external=(true, true), rounds=None, trajectories=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        config: &Bound<'_, PyAny>,
        set: Vec<String>,
        condition: Option<String>,
        learners: Option<(String, String)>,
        external: (bool, bool),
        rounds: Option<u32>,
        trajectories: bool,
    ) -> PyResult<Self> {
        // A path or a dict, loaded as `crl.run` loads it (crate::convert::Source).
        let exp = crate::convert::Source::of(config)?
            .load(None, &set)
            .map_err(|e| crate::errors::to_py(config.py(), &e))?;
        let mut cond = match &condition {
            None => exp
                .conditions
                .first()
                .cloned()
                .ok_or_else(|| crl_err("the experiment has no condition"))?,
            Some(name) => exp
                .conditions
                .iter()
                .find(|c| &c.name == name)
                .cloned()
                .ok_or_else(|| {
                    let names: Vec<&str> = exp.conditions.iter().map(|c| c.name.as_str()).collect();
                    crl_err(format!(
                        "no condition `{name}` in the experiment; its conditions: {}",
                        names.join(", ")
                    ))
                })?,
        };
        if let Some((a, b)) = learners {
            cond.learners = Some([a, b]);
        }
        let rounds = rounds.unwrap_or(cond.rounds);
        if rounds == 0 || rounds > crl::config::bounds::MAX_ROUNDS {
            return Err(PyValueError::new_err(format!(
                "rounds {rounds}: 1..={}",
                crl::config::bounds::MAX_ROUNDS
            )));
        }
        let registry = crate::learners::registry();
        // Build one pair now, so that a bad learner name is an error here, not at `reset`.
        build_agents(&exp, &cond, &registry).map_err(compose_err)?;
        let world = world(&exp, &cond);
        let experiment_seed = exp.experiment.seed;
        Ok(Self {
            exp,
            cond,
            world,
            registry,
            external: [external.0, external.1],
            rounds,
            keep_trajectories: trajectories,
            session: Mutex::new(None),
            recorder: TrajectoryRecorder::default(),
            experiment_seed,
            dyad: 0,
            dyad_seed: 0,
        })
    }

    /// Start dyad `dyad` of the condition afresh, its streams derived from the experiment seed
    /// `seed` (the file's by default) as `crl run` derives them: with both players' learners
    /// choosing, the rounds are those of dyad `dyad` of `crl run --seed SEED`.
    #[pyo3(signature = (seed=None, dyad=0))]
    fn reset(&mut self, seed: Option<u64>, dyad: u32) -> PyResult<()> {
        let experiment_seed = seed.unwrap_or(self.exp.experiment.seed);
        let mut agents =
            build_agents(&self.exp, &self.cond, &self.registry).map_err(compose_err)?;
        for (agent, external) in agents.iter_mut().zip(self.external) {
            if external {
                agent.learner = Box::new(NoLearner);
            }
        }
        let s = seed::dyad_seed(experiment_seed, &self.cond.name, dyad as u64);
        *self.session_mut() = Some(Session::owned(self.world, agents, self.rounds, dyad, s));
        self.recorder = TrajectoryRecorder::default();
        self.experiment_seed = experiment_seed;
        self.dyad = dyad;
        self.dyad_seed = s;
        Ok(())
    }

    /// Play the next counted round: `a1`, `a2` are the players' actions as indices (0 go-high,
    /// 1 go-low, 2 none), `None` for a player whose learner chooses. Returns the round's record
    /// as a dict.
    #[pyo3(signature = (a1=None, a2=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        a1: Option<usize>,
        a2: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let actions = [action_of(a1)?, action_of(a2)?];
        for (i, (a, external)) in actions.iter().zip(self.external).enumerate() {
            if external && a.is_none() {
                return Err(PyValueError::new_err(format!(
                    "player {} is external: its action is needed",
                    i + 1
                )));
            }
        }
        let keep = self.keep_trajectories;
        let recorder = &mut self.recorder;
        let session = self
            .session
            .get_mut()
            .unwrap_or_else(|e| e.into_inner())
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("call reset() before step()"))?;
        if session.done() {
            return Err(PyRuntimeError::new_err(format!(
                "the dyad's {} rounds are played: call reset()",
                session.rounds()
            )));
        }
        recorder.rows.clear();
        let played = py.detach(|| {
            if keep {
                session.play(actions, recorder)
            } else {
                session.play(actions, &mut ())
            }
        });
        let r = played.expect("a dyad with a round left plays it");
        record_dict(py, &r, session.states())
    }

    /// Every pose of the last counted round (kept with `trajectories=True`): a dict of lists,
    /// `step` (0 is the launch pose), `x`, `y`, `heading` (radians), each pose a pair (player 1,
    /// player 2).
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows = &self.recorder.rows;
        let d = PyDict::new(py);
        d.set_item("step", rows.iter().map(|r| r.1).collect::<Vec<_>>())?;
        d.set_item(
            "x",
            rows.iter()
                .map(|r| r.2.map(|p| p.position.x))
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "y",
            rows.iter()
                .map(|r| r.2.map(|p| p.position.y))
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "heading",
            rows.iter()
                .map(|r| r.2.map(|p| p.heading_rad()))
                .collect::<Vec<_>>(),
        )?;
        Ok(d)
    }

    /// Each player's state as an index (0 high, 1 low, 2 tie): its last round's outcome.
    fn states(&self) -> (usize, usize) {
        let s = self
            .session()
            .as_ref()
            .map_or([State::Tie; 2], |s| s.states());
        (s[0].index(), s[1].index())
    }

    /// Whether the dyad's rounds are all played (true before the first `reset`).
    #[getter]
    fn done(&self) -> bool {
        self.session().as_ref().is_none_or(|s| s.done())
    }

    /// The next round to play, 1-based.
    #[getter]
    fn round(&self) -> u32 {
        self.session().as_ref().map_or(1, |s| s.round())
    }

    /// The counted rounds of a dyad.
    #[getter]
    fn rounds(&self) -> u32 {
        self.rounds
    }

    /// The condition's name.
    #[getter]
    fn condition(&self) -> String {
        self.cond.name.clone()
    }

    /// The condition's payoffs `(high, low)`.
    #[getter]
    fn payoffs(&self) -> (f64, f64) {
        (self.cond.payoff.high, self.cond.payoff.low)
    }

    /// The experiment seed of the dyad being played (the file's before the first `reset`).
    #[getter]
    fn seed(&self) -> u64 {
        self.experiment_seed
    }

    /// The index of the dyad being played.
    #[getter]
    fn dyad(&self) -> u32 {
        self.dyad
    }

    /// The dyad's own seed (derived from the experiment seed, the condition and the index).
    #[getter]
    fn dyad_seed(&self) -> u64 {
        self.dyad_seed
    }

    /// Each player's learner name (`none` for an external player).
    #[getter]
    fn learners(&self) -> (String, String) {
        let names = self.exp.learners_for(&self.cond);
        let name = |i: usize| {
            if self.external[i] {
                "none".to_owned()
            } else {
                names[i].clone()
            }
        };
        (name(0), name(1))
    }

    /// `P(a|s)` of each player's learner, indexed `[player][state][action]`.
    fn policies(&self) -> Vec<[[f64; 3]; 3]> {
        match &*self.session() {
            None => Vec::new(),
            Some(s) => s
                .agents()
                .iter()
                .map(|a| State::ALL.map(|st| a.learner.policy(st)))
                .collect(),
        }
    }
}

/// Register this module's classes.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Dyad>()?;
    Ok(())
}
