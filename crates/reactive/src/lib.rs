//! The reactive layer of CRL (the paper's methods, Reactive Layer): pre-wired Braitenberg behaviours that map the six
//! proximity sensors to the two wheels within a round. Three behaviours: seeking the high spot,
//! seeking the low spot (crossed excitatory, direct inhibitory wiring), and avoiding the other
//! agent (direct excitatory, crossed inhibitory).
//!
//! Key types: the [`ReactiveController`] trait, its implementation [`Braitenberg`] built from
//! [`BraitenbergParams`] (with the two named [`Preset`]s), the no-op [`ForwardOnly`] controller
//! used when the reactive layer is switched off, and [`Inhibition`], the only input the layers
//! above may give.
//!
//! This crate knows nothing of learning, actions, payoffs or rounds: it never depends on the
//! adaptive layer. What to inhibit is decided elsewhere (the inhibitor bridge).

use crl_body::lanes::{PerceptLanes, WheelLanes};
use crl_body::{Kind, MAX_KINDS, Percept, Reads, SensorPair, WheelCommand};

use serde::{Deserialize, Serialize};

pub mod lanes;

/// Which reactive behaviours are switched off for the current round. `true` means inhibited.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Inhibition {
    /// High-spot seeking is off.
    pub seek_high: bool,
    /// Low-spot seeking is off.
    pub seek_low: bool,
    /// Collision avoidance is off (the paper's bridge never sets this).
    pub avoid: bool,
}

/// The inhibition of each of `W` lanes (`true`: inhibited): [`Inhibition`] in the
/// structure-of-arrays form of [`lanes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InhibitionLanes<const W: usize> {
    /// High-spot seeking is off.
    pub seek_high: [bool; W],
    /// Low-spot seeking is off.
    pub seek_low: [bool; W],
    /// Collision avoidance is off.
    pub avoid: [bool; W],
}

impl<const W: usize> Default for InhibitionLanes<W> {
    fn default() -> Self {
        Self {
            seek_high: [false; W],
            seek_low: [false; W],
            avoid: [false; W],
        }
    }
}

impl<const W: usize> InhibitionLanes<W> {
    /// The inhibition of lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> Inhibition {
        Inhibition {
            seek_high: self.seek_high[l],
            seek_low: self.seek_low[l],
            avoid: self.avoid[l],
        }
    }
    /// Set the inhibition of lane `l`.
    pub fn set(&mut self, l: usize, i: Inhibition) {
        self.seek_high[l] = i.seek_high;
        self.seek_low[l] = i.seek_low;
        self.avoid[l] = i.avoid;
    }
}

/// A within-round sensorimotor controller.
///
/// Implementations must be pure functions of their inputs (no hidden state, no randomness), so the
/// trajectory depends only on the percept stream, which carries the seeded noise.
pub trait ReactiveController: Send + Sync {
    /// Wheel commands for this step's percept under the round's inhibition.
    fn wheels(&self, percept: &Percept, inhibition: Inhibition) -> WheelCommand;

    /// Which sensor pairs [`wheels`](Self::wheels) reads under `inhibition`. The simulator
    /// computes (and draws noise for) only these; the others arrive as 0. The default, all six,
    /// is always correct; naming fewer saves their work. It must not claim fewer than `wheels`
    /// reads.
    fn reads(&self, _inhibition: Inhibition) -> Reads {
        Reads::ALL
    }

    /// [`wheels`](Self::wheels) of `W` agents at once, one per lane, all with this controller
    /// (the simulator's step loop calls this, with `W = 1` for one dyad). Lane `l` of `out` must
    /// be bit for bit `wheels` of lane `l`'s percept and inhibition. The default calls `wheels`
    /// lane by lane with the pairs it does not read set to 0, exactly as one body at a time
    /// sees them, so any controller runs in lanes; a controller overrides it to compute the
    /// lanes together in SIMD ([`Braitenberg`] does).
    #[inline]
    fn wheels_lanes<const W: usize>(
        &self,
        p: &PerceptLanes<W>,
        inh: &InhibitionLanes<W>,
        out: &mut WheelLanes<W>,
    ) where
        Self: Sized,
    {
        for l in 0..W {
            let i = inh.get(l);
            let r = self.reads(i);
            let mut percept = p.get(l);
            for k in 0..MAX_KINDS {
                if !r.has(k) {
                    percept[k] = SensorPair::default();
                }
            }
            let c = self.wheels(&percept, i);
            out.left[l] = c.left;
            out.right[l] = c.right;
        }
    }
}

/// A boxed controller is a controller (lanes by the default method, through `wheels`).
impl ReactiveController for Box<dyn ReactiveController> {
    fn wheels(&self, percept: &Percept, inhibition: Inhibition) -> WheelCommand {
        (**self).wheels(percept, inhibition)
    }
    fn reads(&self, inhibition: Inhibition) -> Reads {
        (**self).reads(inhibition)
    }
}

/// The reactive layer switched off: both wheels at the forward constant, whatever is sensed.
/// The body goes straight along its heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardOnly {
    /// Forward constant `f`. Default 0.3 (paper).
    pub forward: f64,
}

impl ReactiveController for ForwardOnly {
    fn wheels(&self, _: &Percept, _: Inhibition) -> WheelCommand {
        WheelCommand {
            left: self.forward,
            right: self.forward,
        }
    }
    fn reads(&self, _: Inhibition) -> Reads {
        Reads::NONE
    }
    #[inline(always)]
    fn wheels_lanes<const W: usize>(
        &self,
        _: &PerceptLanes<W>,
        _: &InhibitionLanes<W>,
        out: &mut WheelLanes<W>,
    ) {
        out.left = [self.forward; W];
        out.right = [self.forward; W];
    }
}

/// A reactive layer chosen at run time: the built-in controllers by value, so that the
/// simulator's step loop calls their lane methods statically (inlined, in SIMD: a lane method
/// is generic over the lane width, so it cannot be called through `dyn`), and any other
/// [`ReactiveController`] boxed, which runs in lanes through the default lane method.
pub enum Controller {
    /// The Braitenberg layer.
    Braitenberg(Braitenberg),
    /// The reactive layer switched off.
    ForwardOnly(ForwardOnly),
    /// Any other controller.
    Custom(Box<dyn ReactiveController>),
}

impl ReactiveController for Controller {
    #[inline(always)]
    fn wheels(&self, percept: &Percept, inhibition: Inhibition) -> WheelCommand {
        match self {
            Controller::Braitenberg(c) => c.wheels(percept, inhibition),
            Controller::ForwardOnly(c) => c.wheels(percept, inhibition),
            Controller::Custom(c) => c.wheels(percept, inhibition),
        }
    }
    fn reads(&self, inhibition: Inhibition) -> Reads {
        match self {
            Controller::Braitenberg(c) => c.reads(inhibition),
            Controller::ForwardOnly(c) => c.reads(inhibition),
            Controller::Custom(c) => c.reads(inhibition),
        }
    }
    #[inline(always)]
    fn wheels_lanes<const W: usize>(
        &self,
        p: &PerceptLanes<W>,
        inh: &InhibitionLanes<W>,
        out: &mut WheelLanes<W>,
    ) {
        match self {
            Controller::Braitenberg(c) => c.wheels_lanes(p, inh, out),
            Controller::ForwardOnly(c) => c.wheels_lanes(p, inh, out),
            Controller::Custom(c) => c.wheels_lanes(p, inh, out),
        }
    }
}

impl Controller {
    /// A bound on `|m_l + m_r|` of this controller's wheel commands, whatever it senses, when
    /// every reading of kind `k` is at most `reading[k]` in magnitude: what the simulator's early
    /// exit needs to bound a body's speed (docs/model.md, "Exact early exits"). `None` for a
    /// custom controller, which promises nothing.
    pub fn wheel_sum_bound(&self, reading: [f64; MAX_KINDS]) -> Option<f64> {
        match self {
            Controller::Braitenberg(c) => Some(c.wheel_sum_bound(reading)),
            // Both wheels are `f`: the sum `2f` is exact.
            Controller::ForwardOnly(c) => Some(2.0 * c.forward.abs()),
            Controller::Custom(_) => None,
        }
    }

    /// Whether agents with `self` and agents with `other` may share lanes: the same built-in
    /// controller with the same parameters (a lane method computes every lane with one
    /// controller). A custom controller shares with none, so each of its dyads runs alone.
    pub fn shares_lanes(&self, other: &Controller) -> bool {
        match (self, other) {
            (Controller::Braitenberg(a), Controller::Braitenberg(b)) => a == b,
            (Controller::ForwardOnly(a), Controller::ForwardOnly(b)) => a == b,
            _ => false,
        }
    }
}

impl From<Braitenberg> for Controller {
    fn from(c: Braitenberg) -> Self {
        Controller::Braitenberg(c)
    }
}

impl From<ForwardOnly> for Controller {
    fn from(c: ForwardOnly) -> Self {
        Controller::ForwardOnly(c)
    }
}

impl From<Box<dyn ReactiveController>> for Controller {
    fn from(c: Box<dyn ReactiveController>) -> Self {
        Controller::Custom(c)
    }
}

/// How a sensor value becomes a behaviour's drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Transfer {
    /// `g(s) = c * s` (the paper's equations have `c = 1`).
    Linear,
    /// `g(s) = c * exp(k * s)` [ref-2017].
    Exp,
}

/// How the active behaviours' commands combine into one wheel command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Combine {
    /// Mean of the three behaviours' commands, each `f + differential`; an inhibited behaviour
    /// still contributes its `f` [ref-2017].
    Mean,
    /// `f` plus the sum of the active behaviours' differential terms (the paper as printed).
    Sum,
}

/// Parameters of one behaviour's transfer `g`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BehaviourParams {
    /// Transfer shape.
    pub transfer: Transfer,
    /// Gain `c` (multiplied by the payoff scale when `scales_with_payoff`).
    pub c: f64,
    /// Exponent `k` of the `exp` transfer (unused by `linear`).
    pub k: f64,
    /// Whether `c` is multiplied by the condition's high payoff (ref-2017 does this for high-spot
    /// seeking and for avoidance), or by the fixed reference payoff when stakes scaling is off.
    pub scales_with_payoff: bool,
}

impl BehaviourParams {
    /// `[g(s.left), g(s.right)]`, both lanes at once.
    #[inline(always)]
    fn g2(&self, c: f64, s: SensorPair) -> [f64; 2] {
        match self.transfer {
            Transfer::Linear => [c * s.left, c * s.right],
            Transfer::Exp => fast_exp2([self.k * s.left, self.k * s.right]).map(|e| c * e),
        }
    }
}

/// `e^x` to within 1e-14 relative error on `|x| < 700`, without a libm call (libm's `exp` was a
/// fifth of a step in the profile). `x = n ln 2 + r` with `|r| <= ln 2 / 2` (ln 2 split in two
/// parts so the reduction is exact), `e^r` by its Taylor series to degree 11 evaluated by
/// Estrin's scheme, scaled by `2^n` through the exponent bits. Outside `|x| < 700`, and for NaN,
/// it defers to `f64::exp`.
#[inline]
pub fn fast_exp(x: f64) -> f64 {
    if outside_core(x) {
        return x.exp();
    }
    exp_core(x)
}

/// `|x| >= 700` or NaN: where [`fast_exp`] defers to libm. A float comparison (the compiler
/// folds the two into one unordered compare), which the lane loops make in SIMD.
#[inline(always)]
fn outside_core(x: f64) -> bool {
    x.abs() >= 700.0 || x.is_nan()
}

/// `[e^a, e^b]` by [`fast_exp`]'s method, written lane by lane so that the compiler evaluates the
/// two in one pair of SIMD lanes; bit for bit equal to `[fast_exp(a), fast_exp(b)]`.
#[inline(always)]
pub fn fast_exp2(x: [f64; 2]) -> [f64; 2] {
    if outside_core(x[0]) | outside_core(x[1]) {
        return [fast_exp(x[0]), fast_exp(x[1])];
    }
    [exp_core(x[0]), exp_core(x[1])]
}

/// The reduction and polynomial of [`fast_exp`] for `|x| < 700`, branch-free.
#[inline(always)]
fn exp_core(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // Round to nearest by the 1.5 * 2^52 trick: exact for |x log2 e| < 2^51. The low bits of
    // `shifted` then hold n, so 2^n is built from them with integer adds and a shift (no
    // float-to-int conversion).
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let shifted = x * std::f64::consts::LOG2_E + SHIFT;
    let n = shifted - SHIFT;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let c = |k: usize| INV_FACT[k];
    let p01 = c(0) + c(1) * r;
    let p23 = c(2) + c(3) * r;
    let p45 = c(4) + c(5) * r;
    let p67 = c(6) + c(7) * r;
    let p89 = c(8) + c(9) * r;
    let pab = c(10) + c(11) * r;
    let p = (p01 + r2 * p23) + r4 * (p45 + r2 * p67) + r8 * (p89 + r2 * pab);
    let n_bits = shifted.to_bits().wrapping_sub(SHIFT.to_bits());
    p * f64::from_bits(n_bits.wrapping_add(1023) << 52)
}

/// `1 / k!` for `k = 0..=11`.
const INV_FACT: [f64; 12] = [
    1.0,
    1.0,
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
    1.0 / 39916800.0,
];

/// How a behaviour's wheels are wired to its sensor pair (Braitenberg's vehicles 2b and 2a).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Response {
    /// Crossed excitatory, direct inhibitory: turns towards the emitter (the paper's spot
    /// seeking).
    Seek,
    /// Direct excitatory, crossed inhibitory: turns away from it (the paper's collision
    /// avoidance).
    Avoid,
}

impl Response {
    /// The transfers `[g(s.left), g(s.right)]` as seeking reads them: avoidance is seeking with
    /// the sides exchanged (`(g_l - g_r, g_r - g_l)`), so one formula serves both, bit for bit.
    #[inline(always)]
    fn orient(self, [gl, gr]: [f64; 2]) -> [f64; 2] {
        match self {
            Response::Seek => [gl, gr],
            Response::Avoid => [gr, gl],
        }
    }
}

/// One behaviour's sensor pair: the emitter kind it senses (its index in the game's
/// declaration) and how its wheels respond.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tap {
    /// The emitter kind read.
    pub kind: Kind,
    /// The wiring.
    pub response: Response,
}

/// Which emitter kind each behaviour senses and how it responds: the only place the reactive
/// layer meets a game's emitters. The default is the Battle of the Exes' (the paper's): seek the
/// high spot (kind 0), seek the low spot (kind 1), avoid the other agent (kind 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wiring {
    /// The behaviour that inhibition's `seek_high` switches off.
    pub seek_high: Tap,
    /// The behaviour that inhibition's `seek_low` switches off.
    pub seek_low: Tap,
    /// The behaviour that inhibition's `avoid` switches off.
    pub avoid: Tap,
}

impl Default for Wiring {
    fn default() -> Self {
        let tap = |kind, response| Tap { kind, response };
        Self {
            seek_high: tap(0, Response::Seek),
            seek_low: tap(1, Response::Seek),
            avoid: tap(2, Response::Avoid),
        }
    }
}

/// All parameters of the Braitenberg reactive layer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BraitenbergParams {
    /// Forward constant `f`, motor units. Default 0.3 (paper).
    pub forward: f64,
    /// High-spot seeking.
    pub seek_high: BehaviourParams,
    /// Low-spot seeking.
    pub seek_low: BehaviourParams,
    /// Collision avoidance.
    pub avoid: BehaviourParams,
    /// Combination rule.
    pub combine: Combine,
    /// Which emitter kind each behaviour senses, and how it responds. Default: the paper's.
    #[serde(default)]
    pub wiring: Wiring,
}

/// The two named reactive presets: the 2017 simulator's and the paper's printed equations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Preset {
    /// The authors' 2017 code: exponential transfers, mean combination, gains scaled by stakes.
    #[default]
    #[serde(rename = "ref-2017")]
    Ref2017,
    /// The paper's printed equations: linear, gain 1, summed.
    #[serde(rename = "paper-linear")]
    PaperLinear,
}

impl Preset {
    /// The full parameter set of this preset with forward constant `f = 0.3`.
    pub fn params(self) -> BraitenbergParams {
        match self {
            Preset::Ref2017 => BraitenbergParams {
                forward: 0.3,
                seek_high: BehaviourParams {
                    transfer: Transfer::Exp,
                    c: 0.8,
                    k: 2.2,
                    scales_with_payoff: true,
                },
                seek_low: BehaviourParams {
                    transfer: Transfer::Exp,
                    c: 0.8,
                    k: 2.2,
                    scales_with_payoff: false,
                },
                avoid: BehaviourParams {
                    transfer: Transfer::Exp,
                    c: 0.6,
                    k: 4.0,
                    scales_with_payoff: true,
                },
                combine: Combine::Mean,
                wiring: Wiring::default(),
            },
            Preset::PaperLinear => {
                let lin = BehaviourParams {
                    transfer: Transfer::Linear,
                    c: 1.0,
                    k: 0.0,
                    scales_with_payoff: false,
                };
                BraitenbergParams {
                    forward: 0.3,
                    seek_high: lin,
                    seek_low: lin,
                    avoid: lin,
                    combine: Combine::Sum,
                    wiring: Wiring::default(),
                }
            }
        }
    }
}

/// The Braitenberg reactive layer with its gains resolved for one condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Braitenberg {
    params: BraitenbergParams,
    c_high: f64,
    c_low: f64,
    c_avoid: f64,
}

impl Braitenberg {
    /// Resolve the gains for a condition. `payoff_scale` is the condition's high payoff (ref-2017)
    /// or the fixed reference payoff when stakes scaling is off.
    pub fn new(params: BraitenbergParams, payoff_scale: f64) -> Self {
        let eff = |b: &BehaviourParams| {
            if b.scales_with_payoff {
                b.c * payoff_scale
            } else {
                b.c
            }
        };
        Self {
            c_high: eff(&params.seek_high),
            c_low: eff(&params.seek_low),
            c_avoid: eff(&params.avoid),
            params,
        }
    }

    /// The parameters this controller was built from.
    pub fn params(&self) -> &BraitenbergParams {
        &self.params
    }

    /// A bound on `|m_l + m_r|` of [`ReactiveController::wheels`] (and of its lane method, the
    /// same bits) for any percept and inhibition whose readings of kind `k` are at most
    /// `reading[k]` in magnitude.
    ///
    /// Every behaviour adds `(x, -x)` to the differential terms (`seek`: `(g_r - g_l, g_l -
    /// g_r)`, and IEEE subtraction and addition are exactly odd), so the summed terms are
    /// `(d, -d)` bit for bit and the commands are `f + y` and `f - y` with `y = d / 3` (mean)
    /// or `d` (sum), each rounded once: `|m_l + m_r| <= 2|f| + 2u(|f| + |y|)` before the
    /// final rounding, with `u = 2^-53`. `|y|` is bounded by the transfers' largest values on the
    /// readings' range (`|g| <= |c| e^(|k| s)` or `|c| s`, `fast_exp` within 1e-14), with a
    /// relative slack of `1e-9` for every rounding of the bound itself. Infinite (no bound)
    /// when a transfer can overflow.
    pub fn wheel_sum_bound(&self, reading: [f64; MAX_KINDS]) -> f64 {
        let q = &self.params;
        let w = &q.wiring;
        let g = |b: &BehaviourParams, c: f64, t: Tap| {
            let s = reading[t.kind].abs();
            match b.transfer {
                Transfer::Linear => c.abs() * s,
                Transfer::Exp => c.abs() * (b.k.abs() * s).exp(),
            }
        };
        // |d| <= sum over behaviours of |g_r - g_l| <= 2 max |g|.
        let d = 2.0
            * (g(&q.seek_high, self.c_high, w.seek_high)
                + g(&q.seek_low, self.c_low, w.seek_low)
                + g(&q.avoid, self.c_avoid, w.avoid));
        let y = match q.combine {
            Combine::Mean => d / 3.0,
            Combine::Sum => d,
        };
        let f = q.forward.abs();
        let u = f64::EPSILON / 2.0;
        (2.0 * f + 2.0 * u * (f + y)) * (1.0 + 1e-9)
    }

    /// Seeking: crossed excitatory, direct inhibitory. The `(dl, dr)` differential terms of a
    /// pair's transfers `[g(s.left), g(s.right)]` (avoidance: the same of the sides exchanged,
    /// [`Response::orient`]).
    #[inline(always)]
    fn seek([gl, gr]: [f64; 2]) -> (f64, f64) {
        (gr - gl, gl - gr)
    }

    /// The running sum `d` plus one behaviour's terms.
    #[inline(always)]
    fn add(d: (f64, f64), terms: (f64, f64)) -> (f64, f64) {
        (d.0 + terms.0, d.1 + terms.1)
    }

    /// The wheel command from the summed differential terms `(dl, dr)`.
    #[inline(always)]
    fn command(&self, (dl, dr): (f64, f64)) -> WheelCommand {
        let f = self.params.forward;
        match self.params.combine {
            // mean over the three behaviours of (f + d_i) = f + sum(d_i) / 3
            Combine::Mean => WheelCommand {
                left: f + dl * (1.0 / 3.0),
                right: f + dr * (1.0 / 3.0),
            },
            Combine::Sum => WheelCommand {
                left: f + dl,
                right: f + dr,
            },
        }
    }
}

impl ReactiveController for Braitenberg {
    /// In SIMD: every lane's transfers, the inhibited behaviours left out by selects.
    #[inline(always)]
    fn wheels_lanes<const W: usize>(
        &self,
        p: &PerceptLanes<W>,
        inh: &InhibitionLanes<W>,
        out: &mut WheelLanes<W>,
    ) {
        self.braitenberg_lanes(p, inh, out);
    }

    /// An inhibited behaviour's sensor pair is not read.
    fn reads(&self, inh: Inhibition) -> Reads {
        let w = &self.params.wiring;
        Reads::NONE
            .with(w.seek_high.kind, !inh.seek_high)
            .with(w.seek_low.kind, !inh.seek_low)
            .with(w.avoid.kind, !inh.avoid)
    }

    #[inline(always)]
    fn wheels(&self, p: &Percept, inh: Inhibition) -> WheelCommand {
        // An inhibited behaviour's transfers are not computed.
        let q = &self.params;
        let w = &q.wiring;
        let term =
            |b: &BehaviourParams, c: f64, t: Tap| Self::seek(t.response.orient(b.g2(c, p[t.kind])));
        let mut d = (0.0, 0.0);
        if !inh.seek_high {
            d = Self::add(d, term(&q.seek_high, self.c_high, w.seek_high));
        }
        if !inh.seek_low {
            d = Self::add(d, term(&q.seek_low, self.c_low, w.seek_low));
        }
        if !inh.avoid {
            d = Self::add(d, term(&q.avoid, self.c_avoid, w.avoid));
        }
        self.command(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(left: f64, right: f64) -> SensorPair {
        SensorPair { left, right }
    }

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} != {b}");
    }

    #[test]
    fn fast_exp_matches_libm() {
        for i in -20000..=20000 {
            let x = i as f64 * 0.001;
            let (a, b) = (fast_exp(x), x.exp());
            assert!(((a - b) / b).abs() < 1e-14, "{x}: {a} vs {b}");
        }
        assert_eq!(fast_exp(800.0), f64::INFINITY);
        assert_eq!(fast_exp(-800.0), 0.0);
        assert!(fast_exp(f64::NAN).is_nan());
    }

    #[test]
    fn fast_exp2_is_fast_exp_lane_by_lane() {
        let xs = [
            -800.0,
            -700.0,
            -699.9,
            -3.3,
            -0.0,
            0.0,
            1e-300,
            0.25,
            4.4,
            699.9,
            700.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let bits = |v: [f64; 2]| v.map(f64::to_bits);
        for &a in &xs {
            for &b in &xs {
                let want = [fast_exp(a), fast_exp(b)];
                assert_eq!(bits(fast_exp2([a, b])), bits(want), "{a} {b}");
            }
        }
        for i in -5000..5000 {
            let (a, b) = (i as f64 * 0.0137, i as f64 * -0.0071);
            assert_eq!(bits(fast_exp2([a, b])), bits([fast_exp(a), fast_exp(b)]));
        }
    }

    #[test]
    fn paper_linear_is_the_printed_equations() {
        let b = Braitenberg::new(Preset::PaperLinear.params(), 4.0);
        let p = Percept::of(&[pair(0.5, 0.2), pair(0.1, 0.3), pair(0.4, 0.0)]);
        let w = b.wheels(&p, Inhibition::default());
        // m_l = f + (sH_r - sH_l) + (sL_r - sL_l) + (sA_l - sA_r)
        close(w.left, 0.3 + (0.2 - 0.5) + (0.3 - 0.1) + (0.4 - 0.0));
        close(w.right, 0.3 + (0.5 - 0.2) + (0.1 - 0.3) + (0.0 - 0.4));
    }

    #[test]
    fn ref_2017_is_mean_of_exp_transfers_scaled_by_stakes() {
        let b = Braitenberg::new(Preset::Ref2017.params(), 4.0);
        let p = Percept::of(&[pair(0.5, 0.2), pair(0.1, 0.3), pair(0.4, 0.0)]);
        let w = b.wheels(&p, Inhibition::default());
        let g = |c: f64, k: f64, s: f64| c * (k * s).exp();
        let (ch, cl, ca) = (0.8 * 4.0, 0.8, 0.6 * 4.0);
        let left = [
            0.3 + g(ch, 2.2, 0.2) - g(ch, 2.2, 0.5),
            0.3 + g(cl, 2.2, 0.3) - g(cl, 2.2, 0.1),
            0.3 + g(ca, 4.0, 0.4) - g(ca, 4.0, 0.0),
        ];
        close(w.left, left.iter().sum::<f64>() / 3.0);
        // Inhibiting high seeking leaves its f in the mean.
        let inh = Inhibition {
            seek_high: true,
            ..Default::default()
        };
        let w = b.wheels(&p, inh);
        close(w.left, (0.3 + left[1] + left[2]) / 3.0);
    }

    #[test]
    fn wheels_do_not_depend_on_the_pairs_it_does_not_read() {
        let b = Braitenberg::new(Preset::Ref2017.params(), 4.0);
        let p = Percept::of(&[pair(0.5, 0.2), pair(0.1, 0.3), pair(0.4, 0.0)]);
        for bits in 0..8u8 {
            let inh = Inhibition {
                seek_high: bits & 1 != 0,
                seek_low: bits & 2 != 0,
                avoid: bits & 4 != 0,
            };
            let r = b.reads(inh);
            let mut blanked = p;
            for k in 0..MAX_KINDS {
                if !r.has(k) {
                    blanked[k] = pair(9.0, -9.0);
                }
            }
            assert_eq!(b.wheels(&p, inh), b.wheels(&blanked, inh), "{inh:?}");
        }
    }

    #[test]
    fn the_wheel_sum_stays_within_its_bound_whatever_is_sensed() {
        // A small deterministic generator: readings anywhere in [-bound, bound].
        let mut z: u64 = 3;
        let mut next = move || {
            z = z
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let reading = [1.4, 1.4, 1.7];
        for (preset, scale) in [
            (Preset::Ref2017, 4.0),
            (Preset::Ref2017, 32.0),
            (Preset::PaperLinear, 1.0),
        ] {
            let b = Braitenberg::new(preset.params(), scale);
            let bound = Controller::from(b).wheel_sum_bound(reading).unwrap();
            // Just above 2f: the sum is 2f up to the rounding of the two commands.
            assert!((0.6..0.6 + 1e-6).contains(&bound), "{bound}");
            for i in 0..20000 {
                let p = Percept::of(&std::array::from_fn::<_, 3, _>(|k| {
                    pair(reading[k] * next(), reading[k] * next())
                }));
                let inh = Inhibition {
                    seek_high: i % 2 == 0,
                    seek_low: i % 3 == 0,
                    avoid: i % 5 == 0,
                };
                let w = b.wheels(&p, inh);
                assert!((w.left + w.right).abs() <= bound, "{preset:?} {p:?}: {w:?}");
            }
        }
        // The switched-off layer drives at exactly 2f; a custom controller promises nothing.
        let f = Controller::from(ForwardOnly { forward: -0.3 });
        assert_eq!(f.wheel_sum_bound(reading), Some(0.6));
        // A transfer that can overflow has no bound.
        let mut p = Preset::Ref2017.params();
        p.avoid.k = 800.0;
        let b = Braitenberg::new(p, 4.0);
        assert_eq!(b.wheel_sum_bound(reading), f64::INFINITY);
    }

    #[test]
    fn no_stimulus_goes_straight_at_f() {
        for preset in [Preset::Ref2017, Preset::PaperLinear] {
            let b = Braitenberg::new(preset.params(), 4.0);
            let w = b.wheels(&Percept::default(), Inhibition::default());
            close(w.left, 0.3);
            close(w.right, 0.3);
        }
    }

    #[test]
    fn the_wiring_names_the_kind_each_behaviour_reads_and_its_response() {
        // Attraction to the other agent (kind 2), and the two seeking behaviours' kinds swapped.
        let tap = |kind, response| Tap { kind, response };
        let params = BraitenbergParams {
            wiring: Wiring {
                seek_high: tap(1, Response::Seek),
                seek_low: tap(0, Response::Seek),
                avoid: tap(2, Response::Seek),
            },
            ..Preset::PaperLinear.params()
        };
        let b = Braitenberg::new(params, 4.0);
        assert_eq!(b.reads(Inhibition::default()), Reads::of(&[0, 1, 2]));
        let only_avoid = Inhibition {
            seek_high: true,
            seek_low: true,
            avoid: false,
        };
        assert_eq!(b.reads(only_avoid), Reads::of(&[2]));
        // Agent on the left: now the right wheel is faster (turn left, towards it), by hand
        // m_l = f + (sA_r - sA_l), m_r = f + (sA_l - sA_r).
        let p = Percept::of(&[pair(0.0, 0.0), pair(0.0, 0.0), pair(0.6, 0.2)]);
        let w = b.wheels(&p, only_avoid);
        close(w.left, 0.3 + (0.2 - 0.6));
        close(w.right, 0.3 + (0.6 - 0.2));
        // Kind 1 drives high seeking; with low seeking off, kind 0 is not read at all.
        let only_high = Inhibition {
            seek_high: false,
            seek_low: true,
            avoid: true,
        };
        assert_eq!(b.reads(only_high), Reads::of(&[1]));
        let mut q = Percept::default();
        q[1] = pair(0.5, 0.1);
        q[0] = pair(9.0, -9.0);
        let w = b.wheels(&q, only_high);
        close(w.left, 0.3 + (0.1 - 0.5));
        close(w.right, 0.3 + (0.5 - 0.1));
    }

    #[test]
    fn seeking_turns_towards_and_avoidance_away() {
        let b = Braitenberg::new(Preset::PaperLinear.params(), 4.0);
        // Spot on the left: right wheel faster (turn left, towards it).
        let p = Percept::of(&[pair(0.6, 0.2)]);
        let w = b.wheels(&p, Inhibition::default());
        assert!(w.right > w.left);
        // Agent on the left: left wheel faster (turn right, away).
        let p = Percept::of(&[pair(0.0, 0.0), pair(0.0, 0.0), pair(0.6, 0.2)]);
        let w = b.wheels(&p, Inhibition::default());
        assert!(w.left > w.right);
        let off = Inhibition {
            avoid: true,
            ..Default::default()
        };
        let w = b.wheels(&p, off);
        close(w.left, w.right);
    }
}
