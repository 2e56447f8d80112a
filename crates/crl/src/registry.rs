//! The learner registry: learners chosen by name in the experiment file.
//!
//! An explicit map from names to factories. The built-ins are registered by
//! [`Registry::builtin`]; a researcher adds their own with one [`Registry::register`] call from
//! their own crate, with no link-time tricks, and passes the registry to the runner.

use std::collections::BTreeMap;

use crl_adaptive::{
    Action, ActorCritic, ActorCriticParams, Exploration, Fixed, Learner, QLearning,
    QLearningParams, TurnTaker, UniformRandom,
};
use crl_game::Payoffs;
use serde::Deserialize;

/// What a factory gets to build one learner.
#[derive(Clone, Copy, Debug)]
pub struct LearnerContext<'a> {
    /// The table `[adaptive.params.<name>]` of the experiment file, if any.
    pub params: Option<&'a toml::Table>,
    /// The `[adaptive.actor-critic]` constants.
    pub actor_critic: ActorCriticParams,
    /// The condition's payoffs.
    pub payoffs: Payoffs,
    /// 0 for player 1, 1 for player 2.
    pub player: usize,
}

impl LearnerContext<'_> {
    /// Deserialize the learner's parameter table into `T` (its defaults when absent); unknown keys
    /// are refused when `T` denies them.
    pub fn parse<T: for<'de> Deserialize<'de> + Default>(&self) -> Result<T, String> {
        match self.params {
            None => Ok(T::default()),
            Some(t) => toml::Value::Table(t.clone())
                .try_into()
                .map_err(|e: toml::de::Error| e.to_string().trim_end().to_string()),
        }
    }
}

/// Builds one fresh learner for one agent of one dyad.
pub type LearnerFactory =
    Box<dyn Fn(&LearnerContext<'_>) -> Result<Box<dyn Learner>, String> + Send + Sync>;

/// Learners by name.
pub struct Registry {
    factories: BTreeMap<String, LearnerFactory>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.factories.keys()).finish()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct SoftmaxParams {
    alpha: f64,
    gamma: f64,
    tau: f64,
}
impl Default for SoftmaxParams {
    fn default() -> Self {
        Self {
            alpha: 0.1,
            gamma: 0.4,
            tau: 1.0,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct EpsilonParams {
    alpha: f64,
    gamma: f64,
    epsilon: f64,
}
impl Default for EpsilonParams {
    fn default() -> Self {
        Self {
            alpha: 0.1,
            gamma: 0.4,
            epsilon: 0.1,
        }
    }
}

fn unit(name: &str, x: f64) -> Result<f64, String> {
    if (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(format!("`{name}` = {x}: a number in [0, 1]"))
    }
}

impl Registry {
    /// An empty registry.
    pub fn empty() -> Self {
        Self {
            factories: BTreeMap::new(),
        }
    }

    /// The built-in learners: `actor-critic` (the paper's), `q-softmax`, `q-epsilon-greedy`,
    /// `random`, `always-high`, `always-low`, `always-none`, `turn-taker`.
    pub fn builtin() -> Self {
        let mut r = Self::empty();
        r.register("actor-critic", |cx| {
            Ok(Box::new(ActorCritic::new(cx.actor_critic)))
        });
        r.register("q-softmax", |cx| {
            let p: SoftmaxParams = cx.parse()?;
            if !(p.tau.is_finite() && p.tau > 0.0) {
                return Err(format!("`tau` = {}: a finite number > 0", p.tau));
            }
            Ok(Box::new(QLearning::new(QLearningParams {
                alpha: unit("alpha", p.alpha)?,
                gamma: unit("gamma", p.gamma)?,
                exploration: Exploration::Softmax { tau: p.tau },
            })))
        });
        r.register("q-epsilon-greedy", |cx| {
            let p: EpsilonParams = cx.parse()?;
            Ok(Box::new(QLearning::new(QLearningParams {
                alpha: unit("alpha", p.alpha)?,
                gamma: unit("gamma", p.gamma)?,
                exploration: Exploration::EpsilonGreedy {
                    epsilon: unit("epsilon", p.epsilon)?,
                },
            })))
        });
        r.register("random", |_| Ok(Box::new(UniformRandom)));
        r.register("always-high", |_| Ok(Box::new(Fixed::new(Action::GoHigh))));
        r.register("always-low", |_| Ok(Box::new(Fixed::new(Action::GoLow))));
        r.register("always-none", |_| Ok(Box::new(Fixed::new(Action::None))));
        r.register("turn-taker", |_| Ok(Box::new(TurnTaker::default())));
        r
    }

    /// Register (or replace) a learner under `name`.
    pub fn register<F>(&mut self, name: &str, factory: F)
    where
        F: Fn(&LearnerContext<'_>) -> Result<Box<dyn Learner>, String> + Send + Sync + 'static,
    {
        self.factories.insert(name.to_owned(), Box::new(factory));
    }

    /// Whether `name` is registered.
    pub fn contains(&self, name: &str) -> bool {
        self.factories.contains_key(name)
    }

    /// The registered names, sorted.
    pub fn names(&self) -> Vec<&str> {
        self.factories.keys().map(String::as_str).collect()
    }

    /// Build a learner by name.
    pub fn make(&self, name: &str, cx: &LearnerContext<'_>) -> Result<Box<dyn Learner>, String> {
        let f = self.factories.get(name).ok_or_else(|| {
            format!(
                "unknown learner `{name}`; registered: {}",
                self.names().join(", ")
            )
        })?;
        f(cx).map_err(|e| format!("learner `{name}`: {e}"))
    }
}

impl Default for Registry {
    fn default() -> Self {
        Self::builtin()
    }
}
