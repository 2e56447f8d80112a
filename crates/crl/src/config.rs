//! The experiment file: every parameter of SPEC with its default, parsed at the edge, validated,
//! and resolved into the typed parameter structs of the layer crates.
//!
//! Only this module reads TOML. Unknown keys are refused (with toml's line and column), every
//! number is range-checked with its dotted key, and `--set KEY=VALUE` overrides work on the
//! default-filled document, so any parameter can be overridden by its path.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crl_adaptive::ActorCriticParams;
use crl_game::{Mode, Payoffs, TimeoutPolicy};
use crl_reactive::{BehaviourParams, BraitenbergParams, Combine, Preset, Transfer};
use serde::{Deserialize, Serialize};

/// What can go wrong with an experiment file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Read {
        /// The file.
        file: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The TOML is malformed or has an unknown key or a value of the wrong type.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: PathBuf,
        /// toml's message, with line, column and the expected keys.
        message: String,
    },
    /// A value is out of its allowed range.
    #[error("{file}{at}: `{key}` = {value}: {allowed}")]
    Invalid {
        /// The file.
        file: PathBuf,
        /// `:LINE:COLUMN` of the key in the file when it is there (not for `--set` values).
        at: String,
        /// Dotted key.
        key: String,
        /// The value found.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A `--set` override is malformed or names no parameter.
    #[error("--set {arg}: {reason}")]
    Override {
        /// The argument as given.
        arg: String,
        /// Why it was refused.
        reason: String,
    },
}

/// `[experiment]`: name and seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentSection {
    /// Name written to `summary.json`.
    pub name: String,
    /// Experiment seed; every dyad's seed derives from it. Default 1.
    pub seed: u64,
}

impl Default for ExperimentSection {
    fn default() -> Self {
        Self {
            name: "experiment".into(),
            seed: 1,
        }
    }
}

/// An array of exactly `N` elements: serde's own array impl ignores extra elements, so
/// `top = [0.0, 5.2, 1.0]` would silently lose one.
fn exactly<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    let v = Vec::<T>::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| serde::de::Error::invalid_length(n, &format!("exactly {N} elements").as_str()))
}

/// [`exactly`] for an optional array.
fn exactly_some<'de, D, T, const N: usize>(d: D) -> Result<Option<[T; N]>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    exactly(d).map(Some)
}

/// `[arena]`: geometry, all [ref-2017].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArenaSection {
    /// Top spot centre. Default [0, 5.2].
    #[serde(deserialize_with = "exactly")]
    pub top: [f64; 2],
    /// Bottom spot centre. Default [0, 0.2].
    #[serde(deserialize_with = "exactly")]
    pub bottom: [f64; 2],
    /// Player 1 start. Default [-4, 2.7].
    #[serde(deserialize_with = "exactly")]
    pub start_1: [f64; 2],
    /// Player 1 heading, degrees (0 = +x). Default 0.
    pub heading_1_deg: f64,
    /// Player 2 start. Default [4, 2.7].
    #[serde(deserialize_with = "exactly")]
    pub start_2: [f64; 2],
    /// Player 2 heading, degrees. Default 180.
    pub heading_2_deg: f64,
    /// Body radius. Default 0.48.
    pub body_radius: f64,
    /// Reach radius. Default 0.675.
    pub reach_radius: f64,
    /// Tie radius. Default 1.5.
    pub tie_radius: f64,
}

impl Default for ArenaSection {
    fn default() -> Self {
        Self {
            top: [0.0, 5.2],
            bottom: [0.0, 0.2],
            start_1: [-4.0, 2.7],
            heading_1_deg: 0.0,
            start_2: [4.0, 2.7],
            heading_2_deg: 180.0,
            body_radius: 0.48,
            reach_radius: 0.675,
            tie_radius: 1.5,
        }
    }
}

/// `[body]`: drive gains and the time step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodySection {
    /// Linear gain, units/s per motor unit. Default 19.7.
    pub k_v: f64,
    /// Angular gain, rad/s per motor unit. Default 20.
    pub k_w: f64,
    /// Time step, seconds. Default 0.002 (ref-2017's 500 steps/s).
    pub dt: f64,
}

impl Default for BodySection {
    fn default() -> Self {
        Self {
            k_v: 19.7,
            k_w: 20.0,
            dt: 0.002,
        }
    }
}

/// `[sensors]`: geometry and noise, all [ref-2017].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// Range R. Default 6.5.
    pub range: f64,
    /// Agent pair half-angle, degrees. Default 22.5.
    pub agent_angle_deg: f64,
    /// High-spot pair half-angle, degrees. Default 22.5.
    pub high_angle_deg: f64,
    /// Low-spot pair half-angle, degrees. Default 67.5.
    pub low_angle_deg: f64,
    /// Noise sigma on agent sensors. Default 0.05.
    pub agent_noise: f64,
    /// Noise sigma on spot sensors. Default 0.025.
    pub spot_noise: f64,
}

impl Default for SensorSection {
    fn default() -> Self {
        Self {
            range: 6.5,
            agent_angle_deg: 22.5,
            high_angle_deg: 22.5,
            low_angle_deg: 67.5,
            agent_noise: 0.05,
            spot_noise: 0.025,
        }
    }
}

/// `[reactive]`: the preset, then the values that override it. After loading every override is
/// filled with the preset's value, so the resolved file shows every gain in force.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReactiveSection {
    /// `ref-2017` (default) or `paper-linear`.
    pub preset: Preset,
    /// Forward constant f. Default 0.3.
    pub forward: Option<f64>,
    /// `mean` or `sum`. Default from the preset.
    pub combine: Option<Combine>,
    /// Gains scale with the condition's high payoff (ref-2017). Default true.
    pub scale_with_stakes: bool,
    /// The fixed payoff used instead when `scale_with_stakes = false`. Default 4.
    pub reference_payoff: f64,
    /// High-spot seeking overrides.
    pub seek_high: BehaviourSection,
    /// Low-spot seeking overrides.
    pub seek_low: BehaviourSection,
    /// Avoidance overrides.
    pub avoid: BehaviourSection,
}

impl Default for ReactiveSection {
    fn default() -> Self {
        Self {
            preset: Preset::Ref2017,
            forward: None,
            combine: None,
            scale_with_stakes: true,
            reference_payoff: 4.0,
            seek_high: BehaviourSection::default(),
            seek_low: BehaviourSection::default(),
            avoid: BehaviourSection::default(),
        }
    }
}

/// Per-behaviour overrides of the preset.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BehaviourSection {
    /// `linear` or `exp`.
    pub transfer: Option<Transfer>,
    /// Gain c.
    pub c: Option<f64>,
    /// Exponent k.
    pub k: Option<f64>,
    /// Whether c scales with the payoff.
    pub scales_with_payoff: Option<bool>,
}

impl BehaviourSection {
    fn apply(&self, base: BehaviourParams) -> BehaviourParams {
        BehaviourParams {
            transfer: self.transfer.unwrap_or(base.transfer),
            c: self.c.unwrap_or(base.c),
            k: self.k.unwrap_or(base.k),
            scales_with_payoff: self.scales_with_payoff.unwrap_or(base.scales_with_payoff),
        }
    }
    fn filled(p: BehaviourParams) -> Self {
        Self {
            transfer: Some(p.transfer),
            c: Some(p.c),
            k: Some(p.k),
            scales_with_payoff: Some(p.scales_with_payoff),
        }
    }
}

impl ReactiveSection {
    /// The resolved Braitenberg parameters.
    pub fn params(&self) -> BraitenbergParams {
        let base = self.preset.params();
        BraitenbergParams {
            forward: self.forward.unwrap_or(base.forward),
            seek_high: self.seek_high.apply(base.seek_high),
            seek_low: self.seek_low.apply(base.seek_low),
            avoid: self.avoid.apply(base.avoid),
            combine: self.combine.unwrap_or(base.combine),
        }
    }
    fn fill(&mut self) {
        let p = self.params();
        self.forward = Some(p.forward);
        self.combine = Some(p.combine);
        self.seek_high = BehaviourSection::filled(p.seek_high);
        self.seek_low = BehaviourSection::filled(p.seek_low);
        self.avoid = BehaviourSection::filled(p.avoid);
    }
    /// The payoff scale for a condition's reactive gains.
    pub fn payoff_scale(&self, payoffs: &Payoffs) -> f64 {
        if self.scale_with_stakes {
            payoffs.high
        } else {
            self.reference_payoff
        }
    }
}

/// `[adaptive]`: the default learner pair and each learner's parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptiveSection {
    /// Learner names for player 1 and player 2 (registry names). Default actor-critic for both.
    #[serde(deserialize_with = "exactly")]
    pub learners: [String; 2],
    /// The paper's actor-critic constants.
    #[serde(rename = "actor-critic")]
    pub actor_critic: ActorCriticParams,
    /// Parameters of other learners, by registry name (tables passed to their factories).
    pub params: BTreeMap<String, toml::Table>,
}

impl Default for AdaptiveSection {
    fn default() -> Self {
        Self {
            learners: ["actor-critic".into(), "actor-critic".into()],
            actor_critic: ActorCriticParams::default(),
            params: BTreeMap::new(),
        }
    }
}

/// `[rounds]`: time limit and timeout policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoundsSection {
    /// Simulated seconds before a round times out. Default 4.8 [ref-2017].
    pub timeout_s: f64,
    /// `tie` (default) or `replay` [ref-2017].
    pub timeout_policy: TimeoutPolicy,
    /// Consecutive replays after which a timeout counts as a tie. Default 10.
    pub max_replays: u32,
}

impl Default for RoundsSection {
    fn default() -> Self {
        Self {
            timeout_s: 4.8,
            timeout_policy: TimeoutPolicy::Tie,
            max_replays: 10,
        }
    }
}

/// The model a condition runs (SPEC section 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Model {
    /// Both layers, dynamic.
    Crl,
    /// Adaptive layer alone, ballistic.
    TdLearning,
    /// Dynamic, adaptive layer off.
    ReactiveOnly,
    /// Dynamic arena, reactive layer off.
    AdaptiveOnly,
}

impl Model {
    /// The condition's mode.
    pub fn mode(self) -> Mode {
        match self {
            Model::TdLearning => Mode::Ballistic,
            _ => Mode::Dynamic,
        }
    }
    /// Name as written in outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            Model::Crl => "crl",
            Model::TdLearning => "td-learning",
            Model::ReactiveOnly => "reactive-only",
            Model::AdaptiveOnly => "adaptive-only",
        }
    }
}

/// One `[[condition]]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionSection {
    /// Unique name, for example `high-dynamic`.
    pub name: String,
    /// The model.
    pub model: Model,
    /// Spot payoffs.
    pub payoff: Payoffs,
    /// Counted rounds per dyad.
    pub rounds: u32,
    /// Dyads.
    pub dyads: u32,
    /// Learner names for this condition, overriding `[adaptive].learners`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[serde(deserialize_with = "exactly_some")]
    pub learners: Option<[String; 2]>,
    /// Another condition of this file this one is compared with by Mann-Whitney on every metric
    /// (the ablation compares each ablated model with full CRL).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baseline: Option<String>,
    /// The human condition this one is compared with (`human-high-dynamic`, ...), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub human: Option<String>,
}

/// `[humans]`: where the human benchmark comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumansSection {
    /// The compact per-round table (as written by `crl humans`), relative to the experiment file.
    pub table: PathBuf,
}

/// The whole experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name and seed.
    #[serde(default)]
    pub experiment: ExperimentSection,
    /// Geometry.
    #[serde(default)]
    pub arena: ArenaSection,
    /// Drive and dt.
    #[serde(default)]
    pub body: BodySection,
    /// Sensors.
    #[serde(default)]
    pub sensors: SensorSection,
    /// Reactive layer.
    #[serde(default)]
    pub reactive: ReactiveSection,
    /// Adaptive layer.
    #[serde(default)]
    pub adaptive: AdaptiveSection,
    /// Round timing.
    #[serde(default)]
    pub rounds: RoundsSection,
    /// The human benchmark, if the experiment compares with it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub humans: Option<HumansSection>,
    /// The conditions, in output order.
    #[serde(rename = "condition", default)]
    pub conditions: Vec<ConditionSection>,
    /// The folder of the experiment file: relative paths in it are resolved against this.
    #[serde(skip)]
    pub base_dir: PathBuf,
}

impl Experiment {
    /// Read, parse, apply `--set` overrides, fill defaults and validate an experiment file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            file: path.to_owned(),
            source,
        })?;
        let mut exp = Self::from_str_at(&text, path, overrides)?;
        exp.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(exp)
    }

    /// The human table's path, resolved against the experiment file's folder.
    pub fn human_table(&self) -> Option<PathBuf> {
        self.humans.as_ref().map(|h| self.base_dir.join(&h.table))
    }

    /// As [`Experiment::load`] for text already read; `path` names it in messages.
    pub fn from_str_at(text: &str, path: &Path, overrides: &[String]) -> Result<Self, ConfigError> {
        let parse_err = |e: toml::de::Error| ConfigError::Parse {
            file: path.to_owned(),
            message: e.to_string().trim_end().to_string(),
        };
        let mut exp: Experiment = toml::from_str(text).map_err(parse_err)?;
        if !overrides.is_empty() {
            // Keys are checked against the default-filled document (so every parameter can be
            // named) but written into the file as given, so that `reactive.preset=paper-linear`
            // still re-fills the gains that the file did not set.
            let to_doc = |e: &Experiment| {
                toml::Value::try_from(e).map_err(|err| ConfigError::Parse {
                    file: path.to_owned(),
                    message: err.to_string(),
                })
            };
            let mut filled = exp.clone();
            filled.reactive.fill();
            let filled = to_doc(&filled)?;
            let mut doc = to_doc(&exp)?;
            for o in overrides {
                apply_override(&filled, &mut doc, o)?;
            }
            exp = doc
                .try_into()
                .map_err(|e: toml::de::Error| ConfigError::Override {
                    arg: overrides.join(" "),
                    reason: e.to_string().trim_end().to_string(),
                })?;
        }
        exp.reactive.fill();
        exp.validate_text(path, Some(text))?;
        Ok(exp)
    }

    /// Override the dyad count of every condition.
    pub fn set_dyads(&mut self, dyads: u32) {
        for c in &mut self.conditions {
            c.dyads = dyads;
        }
    }

    /// The resolved file, every default filled in, as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Check every value against its allowed range.
    pub fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        self.validate_text(file, None)
    }

    /// As [`Experiment::validate`], locating the offending key in `text` (the file's contents).
    pub fn validate_text(&self, file: &Path, text: Option<&str>) -> Result<(), ConfigError> {
        let mut v = Validator {
            file,
            text,
            err: None,
        };
        let a = &self.arena;
        for (k, p) in [
            ("arena.top", a.top),
            ("arena.bottom", a.bottom),
            ("arena.start_1", a.start_1),
            ("arena.start_2", a.start_2),
        ] {
            v.finite(k, p[0]);
            v.finite(k, p[1]);
        }
        v.finite("arena.heading_1_deg", a.heading_1_deg);
        v.finite("arena.heading_2_deg", a.heading_2_deg);
        v.positive("arena.body_radius", a.body_radius);
        v.positive("arena.reach_radius", a.reach_radius);
        v.non_negative("arena.tie_radius", a.tie_radius);
        if a.top == a.bottom {
            v.fail(
                "arena.bottom",
                format!("{:?}", a.bottom),
                "must differ from arena.top",
            );
        }
        v.positive("body.k_v", self.body.k_v);
        v.non_negative("body.k_w", self.body.k_w);
        v.positive("body.dt", self.body.dt);
        let s = &self.sensors;
        v.positive("sensors.range", s.range);
        for (k, x) in [
            ("sensors.agent_angle_deg", s.agent_angle_deg),
            ("sensors.high_angle_deg", s.high_angle_deg),
            ("sensors.low_angle_deg", s.low_angle_deg),
        ] {
            v.range(k, x, 0.0, 180.0);
        }
        v.non_negative("sensors.agent_noise", s.agent_noise);
        v.non_negative("sensors.spot_noise", s.spot_noise);
        let r = self.reactive.params();
        v.finite("reactive.forward", r.forward);
        v.positive("reactive.reference_payoff", self.reactive.reference_payoff);
        for (name, b) in [
            ("seek_high", r.seek_high),
            ("seek_low", r.seek_low),
            ("avoid", r.avoid),
        ] {
            v.non_negative(&format!("reactive.{name}.c"), b.c);
            v.finite(&format!("reactive.{name}.k"), b.k);
        }
        let ac = &self.adaptive.actor_critic;
        v.range("adaptive.actor-critic.gamma", ac.gamma, 0.0, 1.0);
        v.range("adaptive.actor-critic.eta", ac.eta, 0.0, 1.0);
        v.non_negative("adaptive.actor-critic.delta", ac.delta);
        v.positive("rounds.timeout_s", self.rounds.timeout_s);
        if self.rounds.timeout_s / self.body.dt > 1e9 {
            v.fail(
                "rounds.timeout_s",
                self.rounds.timeout_s.to_string(),
                "timeout_s / dt must stay below 1e9 steps",
            );
        }
        if self.conditions.is_empty() {
            v.fail(
                "condition",
                "[]".into(),
                "at least one [[condition]] is required",
            );
        }
        let mut seen = std::collections::BTreeSet::new();
        for (i, c) in self.conditions.iter().enumerate() {
            let key = |f: &str| format!("condition[{i}] ({}).{f}", c.name);
            if c.name.is_empty()
                || !c
                    .name
                    .chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || ch == '-' || ch == '_')
            {
                v.fail(
                    &key("name"),
                    format!("{:?}", c.name),
                    "a non-empty name of letters, digits, '-' and '_'",
                );
            }
            if !seen.insert(c.name.clone()) {
                v.fail(
                    &key("name"),
                    format!("{:?}", c.name),
                    "condition names must be unique",
                );
            }
            v.positive(&key("payoff.low"), c.payoff.low);
            if !(c.payoff.high.is_finite() && c.payoff.high >= c.payoff.low) {
                v.fail(
                    &key("payoff.high"),
                    c.payoff.high.to_string(),
                    "a finite number >= payoff.low",
                );
            }
            if c.rounds == 0 {
                v.fail(&key("rounds"), "0".into(), "at least 1 round");
            }
            if c.dyads == 0 {
                v.fail(&key("dyads"), "0".into(), "at least 1 dyad");
            }
            if let Some(b) = &c.baseline
                && (b == &c.name || !self.conditions.iter().any(|o| &o.name == b))
            {
                v.fail(
                    &key("baseline"),
                    format!("{b:?}"),
                    "the name of another condition of this file",
                );
            }
            if let Some(h) = &c.human {
                if crate::humans::HumanCondition::parse(h).is_none() {
                    v.fail(&key("human"), format!("{h:?}"), "one of human-high-ballistic, human-high-dynamic, human-low-ballistic, human-low-dynamic");
                } else if self.humans.is_none() {
                    v.fail(
                        &key("human"),
                        format!("{h:?}"),
                        "needs a [humans] section with the table",
                    );
                }
            }
        }
        match v.err {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// The learner names in force for a condition.
    pub fn learners_for<'a>(&'a self, c: &'a ConditionSection) -> &'a [String; 2] {
        c.learners.as_ref().unwrap_or(&self.adaptive.learners)
    }

    /// Simulation steps before a timeout.
    pub fn max_steps(&self) -> u32 {
        (self.rounds.timeout_s / self.body.dt).round().max(1.0) as u32
    }
}

struct Validator<'a> {
    file: &'a Path,
    text: Option<&'a str>,
    err: Option<ConfigError>,
}

/// Where a dotted key (as the validator names it) stands in a TOML text: 1-based line and column.
/// `condition[i] (name).field` is looked up under the i-th `[[condition]]`; `a.b.c` under the
/// longest table header that is a prefix (`[a.b]`, then `[a]`), an inline table by its own key.
pub fn locate(text: &str, key: &str) -> Option<(usize, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let find_in = |start: usize, name: &str| -> Option<(usize, usize)> {
        for (i, l) in lines.iter().enumerate().skip(start) {
            let t = l.trim_start();
            if t.starts_with('[') {
                return None;
            }
            if let Some(rest) = t.strip_prefix(name)
                && rest.trim_start().starts_with('=')
            {
                return Some((i + 1, l.len() - t.len() + 1));
            }
        }
        None
    };
    if let Some(rest) = key.strip_prefix("condition[") {
        let (idx, rest) = rest.split_once(']')?;
        let idx: usize = idx.parse().ok()?;
        let field = rest
            .split_once(").")
            .map(|(_, f)| f)
            .unwrap_or(rest.trim_start_matches('.'));
        let first = field.split('.').next()?;
        let header = lines
            .iter()
            .enumerate()
            .filter(|(_, l)| l.trim() == "[[condition]]")
            .nth(idx)?
            .0;
        return find_in(header + 1, first);
    }
    let parts: Vec<&str> = key.split('.').collect();
    for k in (1..parts.len()).rev() {
        let header = format!("[{}]", parts[..k].join("."));
        if let Some(h) = lines.iter().position(|l| l.trim() == header) {
            return find_in(h + 1, parts[k]);
        }
    }
    None
}

impl Validator<'_> {
    fn fail(&mut self, key: &str, value: String, allowed: &str) {
        if self.err.is_none() {
            let at = self
                .text
                .and_then(|t| locate(t, key))
                .map(|(l, c)| format!(":{l}:{c}"))
                .unwrap_or_default();
            self.err = Some(ConfigError::Invalid {
                at,
                file: self.file.to_owned(),
                key: key.to_owned(),
                value,
                allowed: allowed.to_owned(),
            });
        }
    }
    fn finite(&mut self, key: &str, x: f64) {
        if !x.is_finite() {
            self.fail(key, x.to_string(), "a finite number");
        }
    }
    fn positive(&mut self, key: &str, x: f64) {
        if !(x.is_finite() && x > 0.0) {
            self.fail(key, x.to_string(), "a finite number > 0");
        }
    }
    fn non_negative(&mut self, key: &str, x: f64) {
        if !(x.is_finite() && x >= 0.0) {
            self.fail(key, x.to_string(), "a finite number >= 0");
        }
    }
    fn range(&mut self, key: &str, x: f64, lo: f64, hi: f64) {
        if !(x.is_finite() && x >= lo && x <= hi) {
            self.fail(key, x.to_string(), &format!("a number in [{lo}, {hi}]"));
        }
    }
}

/// Apply one `KEY=VALUE`. The key is a dotted path checked against `schema` (the default-filled
/// document); array elements are addressed by index (`condition.0.dyads`). The value is parsed as a
/// TOML value, falling back to a bare string (`reactive.preset=paper-linear`), and written into
/// `target`, creating tables that the file left out.
pub fn apply_override(
    schema: &toml::Value,
    target: &mut toml::Value,
    arg: &str,
) -> Result<(), ConfigError> {
    let bad = |reason: String| ConfigError::Override {
        arg: arg.to_owned(),
        reason,
    };
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected KEY=VALUE".into()))?;
    let mut value = parse_value(raw.trim());
    let parts: Vec<&str> = key.trim().split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(bad("empty key".into()));
    }
    let mut node = schema;
    for (i, part) in parts.iter().enumerate() {
        node = match node {
            toml::Value::Table(t) => t.get(*part).ok_or_else(|| {
                let allowed: Vec<&str> = t.keys().map(String::as_str).collect();
                bad(format!(
                    "unknown key `{part}`; allowed here: {}",
                    allowed.join(", ")
                ))
            })?,
            toml::Value::Array(a) => {
                let n = a.len();
                let idx = part.parse::<usize>().ok().filter(|&j| j < n);
                idx.map(|j| &a[j])
                    .ok_or_else(|| bad(format!("`{part}` is not an index below {n}")))?
            }
            _ => {
                return Err(bad(format!(
                    "`{}` is a value, not a section",
                    parts[..i].join(".")
                )));
            }
        };
    }
    if node.is_table() {
        return Err(bad(format!("`{key}` is a section, not a value")));
    }
    // Keep floats floats: `body.dt=1` means 1.0.
    if let (toml::Value::Float(_), toml::Value::Integer(i)) = (node, &value) {
        value = toml::Value::Float(*i as f64);
    }
    let mut t = target;
    for part in &parts[..parts.len() - 1] {
        t = match t {
            toml::Value::Table(tab) => tab
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            toml::Value::Array(a) => {
                &mut a[part.parse::<usize>().expect("checked against the schema")]
            }
            _ => return Err(bad(format!("`{key}` cannot be set"))),
        };
    }
    match t {
        toml::Value::Table(tab) => {
            tab.insert(parts[parts.len() - 1].to_string(), value);
            Ok(())
        }
        _ => Err(bad(format!("`{key}` cannot be set"))),
    }
}

fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.to_owned())),
        Err(_) => toml::Value::String(raw.to_owned()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = r#"
[[condition]]
name = "high-dynamic"
model = "crl"
payoff = { high = 4, low = 1 }
rounds = 50
dyads = 50
"#;

    fn load(text: &str, overrides: &[&str]) -> Result<Experiment, ConfigError> {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Experiment::from_str_at(text, Path::new("test.toml"), &o)
    }

    #[test]
    fn defaults_are_spec() {
        let e = load(MIN, &[]).unwrap();
        assert_eq!(e.arena, ArenaSection::default());
        assert_eq!(e.reactive.params(), Preset::Ref2017.params());
        assert_eq!(
            e.adaptive.actor_critic,
            ActorCriticParams {
                gamma: 0.4,
                eta: 0.15,
                delta: 0.45
            }
        );
        assert_eq!(e.max_steps(), 2400);
        assert_eq!(e.conditions[0].model.mode(), Mode::Dynamic);
    }

    #[test]
    fn unknown_key_names_file_line_and_allowed() {
        let err = load(&format!("{MIN}\n[body]\nspeed = 2\n"), &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("test.toml"), "{err}");
        assert!(err.contains("speed"), "{err}");
        assert!(err.contains("line"), "{err}");
        assert!(err.contains("dt"), "{err}");
    }

    #[test]
    fn out_of_range_values_are_refused_by_key() {
        let cases = [
            ("[arena]\nreach_radius = -1.0", "arena.reach_radius"),
            ("[body]\ndt = 0.0", "body.dt"),
            (
                "[adaptive.actor-critic]\ngamma = 1.5",
                "adaptive.actor-critic.gamma",
            ),
        ];
        for (extra, key) in cases {
            let err = load(&format!("{MIN}\n{extra}\n"), &[])
                .unwrap_err()
                .to_string();
            assert!(err.contains(key), "{err}");
            assert!(err.contains("test.toml"), "{err}");
        }
        let err = load(&MIN.replace("dyads = 50", "dyads = 0"), &[])
            .unwrap_err()
            .to_string();
        assert!(err.contains("dyads") && err.contains("at least 1"), "{err}");
        let err = load("", &[]).unwrap_err().to_string();
        assert!(err.contains("condition"), "{err}");
    }

    #[test]
    fn out_of_range_values_are_located() {
        let text = format!("[arena]\ntop = [0.0, 5.2]\nreach_radius = -1.0\n{MIN}");
        let err = load(&text, &[]).unwrap_err().to_string();
        assert!(
            err.starts_with("test.toml:3:1: `arena.reach_radius`"),
            "{err}"
        );
        let text = format!("{MIN}\n[adaptive.actor-critic]\n  gamma = 3.0\n");
        let err = load(&text, &[]).unwrap_err().to_string();
        assert!(err.contains("test.toml:10:3:"), "{err}");
        let err = load(&MIN.replace("dyads = 50", "dyads = 0"), &[])
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("test.toml:7:1:"), "{err}");
        // A --set value has no line.
        let err = load(MIN, &["body.dt=-1"]).unwrap_err().to_string();
        assert!(err.starts_with("test.toml: `body.dt`"), "{err}");
    }

    #[test]
    fn overrides_by_dotted_path() {
        let e = load(
            MIN,
            &[
                "body.dt=0.001",
                "reactive.preset=paper-linear",
                "condition.0.dyads=3",
            ],
        )
        .unwrap();
        assert_eq!(e.body.dt, 0.001);
        assert_eq!(e.conditions[0].dyads, 3);
        assert_eq!(e.reactive.preset, Preset::PaperLinear);
        assert_eq!(e.reactive.params(), Preset::PaperLinear.params());
        let e = load(MIN, &["reactive.seek_high.c=1.5", "body.k_w=10"]).unwrap();
        assert_eq!(e.reactive.params().seek_high.c, 1.5);
        assert_eq!(e.body.k_w, 10.0);
        let err = load(MIN, &["body.speed=1"]).unwrap_err().to_string();
        assert!(err.contains("speed") && err.contains("dt"), "{err}");
        let err = load(MIN, &["body.dt=-1"]).unwrap_err().to_string();
        assert!(err.contains("body.dt"), "{err}");
        let err = load(MIN, &["body.dt=fast"]).unwrap_err().to_string();
        assert!(err.contains("dt"), "{err}");
    }
}
