//! The body of a CRL agent: a differential-drive disc (Braitenberg vehicle) in the plane, its six
//! proximity sensors with seeded Gaussian noise, and the body-body contact that keeps two discs
//! from interpenetrating.
//!
//! Key types: [`Pose`] (position and unit heading), [`DriveParams`] with [`step_drive`],
//! [`SensorParams`] with [`sense`] producing a [`Percept`], and [`resolve_contact`].
//!
//! This crate knows nothing of reward spots as game objects, payoffs, behaviours or learning: a
//! sensor sees an emitter position, a wheel sees a command. See docs/model.md, section 2.

use glam::DVec2;
use rand::Rng;
use rand_distr::StandardNormal;

pub mod lanes;
pub mod physics;

pub use physics::{
    Contact, DampedBody, DampedParams, Drive, ImpulseParams, Physics, Velocity, Walls,
    resolve_bodies, step_body, step_damped,
};

/// Position and heading of a body.
///
/// The heading is kept as a unit vector rather than an angle: mirrored starts then stay exactly
/// mirrored in floating point (no `cos(pi - a) != -cos(a)` rounding), which the ballistic
/// equivalence test relies on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Centre of the disc, arena units.
    pub position: DVec2,
    /// Unit vector the body faces.
    pub heading: DVec2,
}

impl Pose {
    /// A pose from a position and a heading angle in radians (0 = +x, counter-clockwise).
    pub fn new(position: DVec2, heading_rad: f64) -> Self {
        let (s, c) = heading_rad.sin_cos();
        Self {
            position,
            heading: DVec2::new(c, s),
        }
    }

    /// A pose at `position` facing `target` (keeps `fallback` heading if they coincide).
    pub fn facing(position: DVec2, target: DVec2, fallback: DVec2) -> Self {
        let d = target - position;
        let heading = d.try_normalize().unwrap_or(fallback);
        Self { position, heading }
    }

    /// Heading angle in radians in (-pi, pi].
    pub fn heading_rad(&self) -> f64 {
        self.heading.y.atan2(self.heading.x)
    }
}

/// Left and right wheel commands of the differential drive (dimensionless motor units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelCommand {
    /// Left motor `m_l`.
    pub left: f64,
    /// Right motor `m_r`.
    pub right: f64,
}

/// Differential-drive gains: `v = k_v (m_l + m_r)`, `omega = k_w (m_r - m_l)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveParams {
    /// Linear gain, arena units per second per motor unit. Default 19.7 [ref-2017, settled Box2D].
    pub k_v: f64,
    /// Angular gain, radians per second per motor unit. Default 20 [ref-2017, settled Box2D].
    pub k_w: f64,
}

impl Default for DriveParams {
    fn default() -> Self {
        Self {
            k_v: 19.7,
            k_w: 20.0,
        }
    }
}

/// Advance a pose by one step of `dt` seconds under wheel command `cmd`.
///
/// Midpoint integration: turn half the step's rotation, translate the full step along the new
/// heading, turn the other half. For a constant command this follows the arc to second order; with
/// `m_l == m_r` it is an exact straight line. The heading is renormalised every step so that
/// rounding never lets it drift off the unit circle: the rotation keeps its length within a few
/// ulps of 1, so one Newton step for `1/|h|`, `h (3 - |h|^2) / 2`, restores it to rounding
/// without a square root or a division.
#[inline]
pub fn step_drive(pose: &mut Pose, cmd: WheelCommand, p: &DriveParams, dt: f64) {
    let v = p.k_v * (cmd.left + cmd.right);
    let omega = p.k_w * (cmd.right - cmd.left);
    if omega == 0.0 {
        pose.position += pose.heading * (v * dt);
        return;
    }
    turn_and_move(pose, v, dt, small_sin_cos(0.5 * omega * dt));
}

/// The turning step of [`step_drive`] given `(sin, cos)` of half the step's rotation.
#[inline(always)]
fn turn_and_move(pose: &mut Pose, v: f64, dt: f64, (s, c): (f64, f64)) {
    let rot = DVec2::new(c, s);
    let mid = rot.rotate(pose.heading);
    pose.position += mid * (v * dt);
    let h = rot.rotate(mid);
    pose.heading = h * (1.5 - 0.5 * h.length_squared());
}

/// One left/right sensor pair reading.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorPair {
    /// The sensor at `+alpha` from the heading.
    pub left: f64,
    /// The sensor at `-alpha` from the heading.
    pub right: f64,
}

/// The most emitter kinds a body senses: one sensor pair per kind. Fixed, so a percept is a
/// plain array and the per-step loop allocates nothing; a game declares up to this many kinds
/// (the Battle of the Exes, and the Battle of the Sexes in the same arena, declare three: the
/// high spot, the low spot, the other agent). Three, not more: a fourth, never-read kind cost a
/// tenth of a step in the lane loop (measured, `docs/performance.md`); a game with more kinds
/// raises it (and the one written-out draw per kind in [`noise_terms`]).
pub const MAX_KINDS: usize = 3;

/// An emitter kind, by its index in the game's declaration (`0..MAX_KINDS`).
pub type Kind = usize;

/// What a body's sensors read: one left/right pair per emitter kind, indexed by kind. The kinds
/// a game does not declare, and the pairs not read, are 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Percept {
    /// The pair of each kind.
    pub pairs: [SensorPair; MAX_KINDS],
}

impl Percept {
    /// A percept from the pairs of the first kinds (the others 0).
    pub fn of(pairs: &[SensorPair]) -> Self {
        let mut p = Self::default();
        p.pairs[..pairs.len()].copy_from_slice(pairs);
        p
    }
}

impl std::ops::Index<Kind> for Percept {
    type Output = SensorPair;
    #[inline(always)]
    fn index(&self, k: Kind) -> &SensorPair {
        &self.pairs[k]
    }
}

impl std::ops::IndexMut<Kind> for Percept {
    #[inline(always)]
    fn index_mut(&mut self, k: Kind) -> &mut SensorPair {
        &mut self.pairs[k]
    }
}

/// The sensor pair of one emitter kind: its geometry and noise.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairParams {
    /// Half-angle `alpha` of the pair, radians: the left sensor points at `+alpha` from the
    /// heading, the right at `-alpha`.
    pub angle: f64,
    /// Standard deviation of the Gaussian noise on each sensor of the pair.
    pub noise: f64,
}

/// Sensor geometry and noise, one pair per emitter kind the game declares. Angles in radians
/// here; the experiment file gives degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorParams {
    /// Range `R`, arena units: activation falls linearly to 0 at this distance. Default 6.5 [ref-2017].
    pub range: f64,
    /// How many emitter kinds the game declares (at most [`MAX_KINDS`]): the pairs of the kinds
    /// from this one on are never computed nor given noise, whatever a controller reads.
    pub kinds: usize,
    /// The pair of each kind, in the game's order. Default: the 2017 simulator's three pairs,
    /// 22.5 deg with noise 0.025, 67.5 deg with noise 0.025, 22.5 deg with noise 0.05 (the
    /// Battle of the Exes' high spot, low spot and other agent).
    pub pairs: [PairParams; MAX_KINDS],
}

impl Default for SensorParams {
    fn default() -> Self {
        let pair = |deg: f64, noise| PairParams {
            angle: deg.to_radians(),
            noise,
        };
        Self::new(
            6.5,
            &[pair(22.5, 0.025), pair(67.5, 0.025), pair(22.5, 0.05)],
        )
    }
}

impl SensorParams {
    /// The sensors of a game declaring one kind per element of `pairs`, in that order.
    ///
    /// # Panics
    /// With more than [`MAX_KINDS`] pairs (the configuration refuses more before this).
    pub fn new(range: f64, pairs: &[PairParams]) -> Self {
        assert!(
            pairs.len() <= MAX_KINDS,
            "at most {MAX_KINDS} emitter kinds"
        );
        let mut all = [PairParams::default(); MAX_KINDS];
        all[..pairs.len()].copy_from_slice(pairs);
        Self {
            range,
            kinds: pairs.len(),
            pairs: all,
        }
    }
}

/// Activation of one sensor for an emitter at distance `d` and angle `phi` (radians, any sign)
/// between the sensor's direction and the direction to the emitter:
/// `s = max(0, 1 - d / R) * (1 - |phi| / pi)`. `phi` must lie in `[-pi, pi]`.
#[inline]
pub fn activation(d: f64, phi: f64, range: f64) -> f64 {
    activation_inv(d, phi, range.recip())
}

/// [`activation`] with the reciprocal of the range precomputed (the same bits).
#[inline(always)]
fn activation_inv(d: f64, phi: f64, inv_range: f64) -> f64 {
    let prox = 1.0 - d * inv_range;
    let s = prox * (1.0 - phi.abs() * std::f64::consts::FRAC_1_PI);
    if prox <= 0.0 { 0.0 } else { s }
}

/// Wrap an angle into `[-pi, pi]`.
#[inline(always)]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > PI {
        a - TAU
    } else if a < -PI {
        a + TAU
    } else {
        a
    }
}

/// `atan2(y, x)` to within 1e-8 rad, without a libm call.
///
/// Range reduction to `[0, 1]` and an odd least-squares polynomial of degree 17 fitted on
/// Chebyshev nodes (maximum error 6.3e-9 rad on `[0, 1]`), evaluated by Estrin's scheme to keep
/// the dependency chain short. A sensor's activation depends on the angle through `|phi| / pi`,
/// so the error is below 3e-9 in activation units, six orders of magnitude under the sensor
/// noise. Profiling put libm's `atan2` at a fifth of a step (`docs/performance.md`).
#[inline(always)]
pub fn fast_atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    const C: [f64; 9] = [
        0.9999999055457105,
        -0.333326578525958,
        0.19986537489138684,
        -0.1416433337508705,
        0.10507319786920057,
        -0.07247950662104494,
        0.03989956003880088,
        -0.014458697067324444,
        0.002468246624679835,
    ];
    let (ax, ay) = (x.abs(), y.abs());
    // Selects rather than branches: fewer instructions in the step loop (docs/performance.md).
    let swap = ay > ax;
    let num = if swap { ax } else { ay };
    let den = if swap { ay } else { ax };
    // den = 0 only at the origin: t = 0 gives +-0 or +-pi by the sign rules below, as libm.
    let t = if den == 0.0 { 0.0 } else { num / den };
    let z = t * t;
    let z2 = z * z;
    let z4 = z2 * z2;
    // Estrin: P(z) = (c0 + c1 z) + z^2 (c2 + c3 z) + z^4 ((c4 + c5 z) + z^2 (c6 + c7 z)) + z^8 c8
    let p01 = C[0] + C[1] * z;
    let p23 = C[2] + C[3] * z;
    let p45 = C[4] + C[5] * z;
    let p67 = C[6] + C[7] * z;
    let p = (p01 + z2 * p23) + z4 * ((p45 + z2 * p67) + z4 * C[8]);
    let a = p * t;
    let a = if swap { FRAC_PI_2 - a } else { a };
    let a = if x.is_sign_negative() { PI - a } else { a };
    if y.is_sign_negative() { -a } else { a }
}

/// `(sin a, cos a)`, by its Taylor series for the small angles of one time step (|a| < 0.25:
/// truncation error below 1e-13), by libm otherwise. The series' coefficients are constants
/// (`1/k!`), so no division is left in the step (divisions were a tenth of a step's time).
#[inline]
pub fn small_sin_cos(a: f64) -> (f64, f64) {
    if a.abs() >= 0.25 {
        return a.sin_cos();
    }
    sin_cos_series(a)
}

/// The series of [`small_sin_cos`], for `|a| < 0.25`.
#[inline(always)]
fn sin_cos_series(a: f64) -> (f64, f64) {
    const S: [f64; 4] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0];
    const C: [f64; 5] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
    ];
    let a2 = a * a;
    let s = a + a * a2 * (S[0] + a2 * (S[1] + a2 * (S[2] + a2 * S[3])));
    let c = 1.0 + a2 * (C[0] + a2 * (C[1] + a2 * (C[2] + a2 * (C[3] + a2 * C[4]))));
    (s, c)
}

/// Noiseless reading of a left/right pair at half-angle `alpha` for an emitter at `emitter`.
///
/// The emitter's bearing relative to the heading (positive = to the left) is computed once; the
/// left sensor points at `+alpha`, so its angle to the emitter is `bearing - alpha`, the right's
/// `bearing + alpha`.
#[inline]
pub fn sense_pair(pose: &Pose, emitter: DVec2, alpha: f64, range: f64) -> SensorPair {
    pair_reading(pose, emitter, alpha, range, range.recip())
}

/// [`sense_pair`] with `1 / range` given. Out of range is decided on the squared distance, so
/// the square root is only taken for an emitter in range.
#[inline(always)]
fn pair_reading(pose: &Pose, emitter: DVec2, alpha: f64, range: f64, inv_range: f64) -> SensorPair {
    let w = emitter - pose.position;
    let d2 = w.length_squared();
    if d2 >= range * range {
        return SensorPair::default();
    }
    in_range_reading(pose.heading, w, d2, alpha, inv_range)
}

/// [`pair_reading`] for an emitter at offset `w` (squared length `d2`, within range) from a body
/// with heading `h`.
#[inline(always)]
fn in_range_reading(h: DVec2, w: DVec2, d2: f64, alpha: f64, inv_range: f64) -> SensorPair {
    let d = d2.sqrt();
    let bearing = fast_atan2(h.perp_dot(w), h.dot(w));
    SensorPair {
        left: activation_inv(d, wrap_angle(bearing - alpha), inv_range),
        right: activation_inv(d, wrap_angle(bearing + alpha), inv_range),
    }
}

/// Which emitter kinds' sensor pairs a controller reads this round, one bit per kind. A pair
/// that is not read is neither computed nor given noise: its reading in the [`Percept`] is 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Reads(u8);

impl Reads {
    /// Every pair (of the kinds the game declares: the others are never read).
    pub const ALL: Self = Self((1 << MAX_KINDS) - 1);
    /// No sensor (a controller that ignores its percept).
    pub const NONE: Self = Self(0);

    /// The pairs of `kinds`.
    pub fn of(kinds: &[Kind]) -> Self {
        kinds.iter().fold(Self::NONE, |r, &k| r.with(k, true))
    }

    /// These pairs, with kind `k`'s read or not as `read` says.
    #[inline(always)]
    pub const fn with(self, k: Kind, read: bool) -> Self {
        let bit = 1 << k;
        Self(if read { self.0 | bit } else { self.0 & !bit })
    }

    /// Whether kind `k`'s pair is read.
    #[inline(always)]
    pub const fn has(self, k: Kind) -> bool {
        self.0 & (1 << k) != 0
    }

    /// Whether any pair is read.
    pub fn any(self) -> bool {
        self.0 != 0
    }

    /// The pairs read by either.
    #[inline(always)]
    pub fn union(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }

    /// These pairs among the first `kinds` kinds (the kinds a game declares).
    #[inline(always)]
    pub fn within(self, kinds: usize) -> Self {
        Self(self.0 & ((1u8 << kinds) - 1))
    }
}

/// Read the sensor pairs in `reads`, each sensor with fresh Gaussian noise drawn from `rng`;
/// `emitters[k]` is where kind `k`'s emitter stands (only the declared kinds' are looked at).
///
/// Noise is added to every read sensor every step, also when the emitter is out of range, and
/// the reading is not clipped at 0 (our choice, `docs/model.md`): the noise stays unbiased.
/// Draw order is fixed (kind by kind in the game's order, left then right, skipping the pairs
/// not read) so a seed gives one trajectory. Pairs not read are 0 and take no draws.
///
/// Always inlined: left to the compiler, whether the step loop inlines it (and the sampler in
/// it) changed with unrelated edits, by a tenth of a step's instructions.
#[inline(always)]
pub fn sense<R: Rng + ?Sized>(
    pose: &Pose,
    emitters: &[DVec2; MAX_KINDS],
    reads: Reads,
    p: &SensorParams,
    rng: &mut R,
) -> Percept {
    let reads = reads.within(p.kinds);
    let inv_range = p.range.recip();
    let mut noiseless = Percept::default();
    for k in 0..MAX_KINDS {
        if reads.has(k) {
            noiseless[k] = pair_reading(pose, emitters[k], p.pairs[k].angle, p.range, inv_range);
        }
    }
    let n = noise_terms(reads, p, rng);
    let mut out = Percept::default();
    for k in 0..MAX_KINDS {
        out[k] = SensorPair {
            left: noiseless[k].left + n[k].left,
            right: noiseless[k].right + n[k].right,
        };
    }
    out
}

/// The noise [`sense`] adds to each read sensor, `sigma * n` with `n` standard normal, drawn
/// kind by kind in the game's order, left then right; 0 for the pairs not read (which take no
/// draws). `reads` names only declared kinds (it is [`Reads::within`] `p.kinds`, as [`sense`]
/// and the simulator give it): this is the per-step path, so it is not masked again here.
#[inline(always)]
pub fn noise_terms<R: Rng + ?Sized>(reads: Reads, p: &SensorParams, rng: &mut R) -> Percept {
    debug_assert_eq!(reads, reads.within(p.kinds), "an undeclared kind is read");
    // Written out kind by kind (not a loop): each draw then has its kind's offsets as constants,
    // as the three pairs had before the kinds were a list (a tenth of a step's instructions).
    let mut draw = |k: Kind| {
        if reads.has(k) {
            let sigma = p.pairs[k].noise;
            let nl: f64 = rng.sample(StandardNormal);
            let nr: f64 = rng.sample(StandardNormal);
            SensorPair {
                left: sigma * nl,
                right: sigma * nr,
            }
        } else {
            SensorPair::default()
        }
    };
    const _: () = assert!(MAX_KINDS == 3, "one draw per kind below");
    let pairs = [draw(0), draw(1), draw(2)];
    Percept { pairs }
}

/// The largest magnitude a standard normal draw of [`noise_terms`] can have: 12.25 (the sampler's
/// own bound is 12.226). rand_distr's ziggurat returns `|x| < 3.911` from its boxes; in the tail it
/// returns `R - x` with `R = 3.6542` and `x = ln(u) / R`, `u` an `Open01` float (at least
/// `2^-53`), accepted only if `-2 ln(v) >= x^2` for a second `Open01` `v`, so
/// `x^2 <= 2 * 53 ln 2` and `|R - x| <= 3.6542 + 8.5716 = 12.2258`. Sensor noise is therefore
/// bounded, `|sigma n| <= 12.25 sigma`: the early exit of the simulator's loop bounds the wheel
/// commands with it (docs/model.md, "Exact early exits"); a test drives the sampler to the bound.
pub const NORMAL_BOUND: f64 = 12.25;

/// Separate two discs whose centres are closer than `min_distance` (the sum of their radii).
///
/// Each centre moves half the overlap along the line between them, so after the call they touch
/// and do not overlap. Coincident centres are pushed apart along x (a deterministic choice).
/// Returns whether there was contact.
#[inline]
pub fn resolve_contact(a: &mut DVec2, b: &mut DVec2, min_distance: f64) -> bool {
    let d = *b - *a;
    let dist2 = d.length_squared();
    if dist2 >= min_distance * min_distance {
        return false;
    }
    (*a, *b) = separated(*a, *b, d, dist2, min_distance);
    true
}

/// The positions [`resolve_contact`] moves two overlapping centres to (`d = b - a`, `dist2` its
/// squared length).
#[inline(always)]
fn separated(a: DVec2, b: DVec2, d: DVec2, dist2: f64, min_distance: f64) -> (DVec2, DVec2) {
    let dist = dist2.sqrt();
    let n = if dist > 0.0 { d / dist } else { DVec2::X };
    let push = 0.5 * (min_distance - dist);
    (a - n * push, b + n * push)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg as SimRng;
    use std::f64::consts::PI;

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} != {b}");
    }

    #[test]
    fn fast_atan2_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            for j in 0..50 {
                let a = i as f64 / 2000.0 * std::f64::consts::TAU - PI;
                let r = 0.01 + j as f64;
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((fast_atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 1e-8, "{worst}");
        for (y, x) in [
            (0.0, 1.0),
            (0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 0.0),
            (-0.0, -1.0),
        ] {
            assert!(
                (fast_atan2(y, x) - f64::atan2(y, x)).abs() < 1e-12,
                "{y} {x}"
            );
        }
    }

    #[test]
    fn small_sin_cos_matches_libm() {
        for i in -1000..=1000 {
            let a = i as f64 * 0.0005;
            let (s, c) = small_sin_cos(a);
            assert!(
                (s - a.sin()).abs() < 1e-13 && (c - a.cos()).abs() < 1e-13,
                "{a}"
            );
        }
    }

    #[test]
    fn activation_at_known_geometry() {
        // On axis at half range: 0.5 * 1.
        close(activation(3.25, 0.0, 6.5), 0.5);
        // Directly behind at distance 0: 1 * 0.
        close(activation(0.0, PI, 6.5), 0.0);
        // 90 degrees off at a quarter range: 0.75 * 0.5.
        close(activation(6.5 / 4.0, PI / 2.0, 6.5), 0.375);
        // Out of range.
        close(activation(7.0, 0.0, 6.5), 0.0);
    }

    #[test]
    fn pair_sees_emitter_on_the_left_more_with_left_sensor() {
        let pose = Pose::new(DVec2::ZERO, 0.0);
        let alpha = 22.5f64.to_radians();
        // Emitter straight ahead at distance 2: both sensors are alpha off.
        let p = sense_pair(&pose, DVec2::new(2.0, 0.0), alpha, 6.5);
        let expect = (1.0 - 2.0 / 6.5) * (1.0 - alpha / PI);
        close(p.left, expect);
        close(p.right, expect);
        // Emitter at 90 degrees to the left at distance 2.
        let p = sense_pair(&pose, DVec2::new(0.0, 2.0), alpha, 6.5);
        close(p.left, (1.0 - 2.0 / 6.5) * (1.0 - (PI / 2.0 - alpha) / PI));
        close(p.right, (1.0 - 2.0 / 6.5) * (1.0 - (PI / 2.0 + alpha) / PI));
        assert!(p.left > p.right);
        // Directly behind: angle wraps, both sensors pi - alpha away.
        let p = sense_pair(&pose, DVec2::new(-2.0, 0.0), alpha, 6.5);
        close(p.left, (1.0 - 2.0 / 6.5) * (alpha / PI));
        close(p.right, p.left);
    }

    #[test]
    fn noise_has_the_configured_spread_and_comes_from_the_rng() {
        let pose = Pose::new(DVec2::ZERO, 0.0);
        let far = DVec2::new(100.0, 0.0);
        let params = SensorParams::default();
        let mut rng = SimRng::seed_from_u64(7);
        let n = 20_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let p = sense(&pose, &[far; MAX_KINDS], Reads::ALL, &params, &mut rng);
            s1 += p[2].left;
            s2 += p[2].left * p[2].left;
        }
        let mean = s1 / n as f64;
        let sd = (s2 / n as f64 - mean * mean).sqrt();
        assert!(mean.abs() < 0.002, "mean {mean}");
        assert!((sd - 0.05).abs() < 0.002, "sd {sd}");
        let mut a = SimRng::seed_from_u64(3);
        let mut b = SimRng::seed_from_u64(3);
        assert_eq!(
            sense(&pose, &[far; MAX_KINDS], Reads::ALL, &params, &mut a),
            sense(&pose, &[far; MAX_KINDS], Reads::ALL, &params, &mut b)
        );
    }

    /// A generator that returns the words it is given, in order.
    struct Script(Vec<u64>);
    impl rand::RngCore for Script {
        fn next_u32(&mut self) -> u32 {
            self.next_u64() as u32
        }
        fn next_u64(&mut self) -> u64 {
            self.0.remove(0)
        }
        fn fill_bytes(&mut self, _: &mut [u8]) {
            unreachable!("the normal sampler draws words")
        }
    }

    #[test]
    fn a_normal_draw_is_within_its_bound_and_the_bound_is_nearly_reached() {
        use rand_distr::StandardNormal;
        // Box 0 (low byte 0) with |u| near 1: beyond box 1's edge, so the tail. The tail's first
        // Open01 word 112 << 12 gives u = 112.5 * 2^-52, x = ln(u) / R = -8.57; the second, 0,
        // gives v = 2^-53, the smallest, which accepts the largest |x|: -2 ln v = 73.48 >= x^2.
        let mut rng = Script(vec![0xFFFF_F000_0000_0000 & !0xFF, 112 << 12, 0]);
        let n: f64 = rng.sample(StandardNormal);
        assert!(n.abs() <= NORMAL_BOUND, "{n}");
        assert!(n.abs() > 12.2, "{n}: the tail's largest value is 12.2258");
        // A larger |x| in the tail (the first Open01 word 100 << 12, x = -8.60) is refused by the test
        // -2 ln v >= x^2 and drawn again: the bound is the sampler's, not a guess.
        let mut rng = Script(vec![
            0xFFFF_F000_0000_0000 & !0xFF,
            100 << 12,
            0,
            1 << 40,
            0,
        ]);
        let n: f64 = rng.sample(StandardNormal);
        assert!(n.abs() <= NORMAL_BOUND, "{n}");
        // Many draws from the simulator's generator stay within it.
        let mut rng = SimRng::seed_from_u64(5);
        let worst = (0..1_000_000)
            .map(|_| rng.sample::<f64, _>(StandardNormal).abs())
            .fold(0.0, f64::max);
        assert!(worst < NORMAL_BOUND, "{worst}");
    }

    #[test]
    fn unread_pairs_are_zero_and_take_no_draws() {
        let pose = Pose::new(DVec2::ZERO, 0.0);
        let near = DVec2::new(1.0, 0.5);
        let params = SensorParams::default();
        let only_low = Reads::of(&[1]);
        let mut a = SimRng::seed_from_u64(11);
        let p = sense(&pose, &[near; MAX_KINDS], only_low, &params, &mut a);
        assert_eq!(p[0], SensorPair::default());
        assert_eq!(p[2], SensorPair::default());
        // The low pair took exactly the first two draws of the stream.
        let mut b = SimRng::seed_from_u64(11);
        let nl: f64 = b.sample(StandardNormal);
        let nr: f64 = b.sample(StandardNormal);
        let clean = sense_pair(&pose, near, params.pairs[1].angle, params.range);
        assert_eq!(p[1].left, clean.left + params.pairs[1].noise * nl);
        assert_eq!(p[1].right, clean.right + params.pairs[1].noise * nr);
        assert_eq!(a, b);
        let mut c = SimRng::seed_from_u64(11);
        assert_eq!(
            sense(&pose, &[near; MAX_KINDS], Reads::NONE, &params, &mut c),
            Percept::default()
        );
        assert_eq!(c, SimRng::seed_from_u64(11));
    }

    #[test]
    fn kinds_the_game_does_not_declare_are_never_read() {
        let pose = Pose::new(DVec2::ZERO, 0.0);
        let near = DVec2::new(1.0, 0.5);
        // Two kinds declared: reading all draws four normals, the third pair stays 0.
        let d = SensorParams::default();
        let two = SensorParams::new(d.range, &d.pairs[..2]);
        assert_eq!(two.kinds, 2);
        let mut a = SimRng::seed_from_u64(4);
        let p = sense(&pose, &[near; MAX_KINDS], Reads::ALL, &two, &mut a);
        assert_eq!(p[2], SensorPair::default());
        let mut b = SimRng::seed_from_u64(4);
        for _ in 0..4 {
            let _: f64 = b.sample(StandardNormal);
        }
        assert_eq!(a, b);
        // Three declared: the third is read with its own angle and noise, drawn last.
        let mut c = SimRng::seed_from_u64(4);
        let q = sense(&pose, &[near; MAX_KINDS], Reads::ALL, &d, &mut c);
        assert_eq!(&q.pairs[..2], &p.pairs[..2]);
        let n = c.clone();
        let mut e = SimRng::seed_from_u64(4);
        for _ in 0..4 {
            let _: f64 = e.sample(StandardNormal);
        }
        let nl: f64 = e.sample(StandardNormal);
        let nr: f64 = e.sample(StandardNormal);
        let clean = sense_pair(&pose, near, d.pairs[2].angle, d.range);
        assert_eq!(q[2].left, clean.left + d.pairs[2].noise * nl);
        assert_eq!(q[2].right, clean.right + d.pairs[2].noise * nr);
        assert_eq!(n, e);
    }

    #[test]
    fn heading_stays_unit_over_a_million_turning_steps() {
        let mut pose = Pose::new(DVec2::ZERO, 0.3);
        let p = DriveParams::default();
        for i in 0..1_000_000u32 {
            let turn = [0.05, -0.2, 0.7, 0.0, 15.0][(i % 5) as usize];
            let cmd = WheelCommand {
                left: 0.3,
                right: 0.3 + turn,
            };
            step_drive(&mut pose, cmd, &p, 0.002);
        }
        assert!((pose.heading.length() - 1.0).abs() < 4.0 * f64::EPSILON);
    }

    #[test]
    fn straight_drive_covers_v_dt() {
        let mut pose = Pose::new(DVec2::ZERO, 0.0);
        let p = DriveParams::default();
        let cmd = WheelCommand {
            left: 0.3,
            right: 0.3,
        };
        for _ in 0..100 {
            step_drive(&mut pose, cmd, &p, 0.002);
        }
        close(pose.position.x, 19.7 * 0.6 * 0.2);
        close(pose.position.y, 0.0);
    }

    #[test]
    fn pure_rotation_turns_by_omega_dt_and_keeps_unit_heading() {
        let mut pose = Pose::new(DVec2::ZERO, 0.0);
        let p = DriveParams::default();
        let cmd = WheelCommand {
            left: -0.01,
            right: 0.01,
        };
        for _ in 0..250 {
            step_drive(&mut pose, cmd, &p, 0.002);
        }
        // omega = 20 * 0.02 = 0.4 rad/s for 0.5 s.
        assert!((pose.heading_rad() - 0.2).abs() < 1e-9);
        close(pose.heading.length(), 1.0);
        close(pose.position.length(), 0.0);
    }

    #[test]
    fn positive_right_minus_left_turns_left() {
        let mut pose = Pose::new(DVec2::ZERO, 0.0);
        let cmd = WheelCommand {
            left: 0.2,
            right: 0.4,
        };
        step_drive(&mut pose, cmd, &DriveParams::default(), 0.01);
        assert!(pose.heading.y > 0.0 && pose.position.y > 0.0);
    }

    #[test]
    fn contact_separates_to_exact_touch() {
        let mut a = DVec2::new(0.0, 0.0);
        let mut b = DVec2::new(0.5, 0.0);
        assert!(resolve_contact(&mut a, &mut b, 0.96));
        close(a.distance(b), 0.96);
        close(a.x, -0.23);
        let mut c = DVec2::new(0.0, 0.0);
        let mut d = DVec2::new(2.0, 0.0);
        assert!(!resolve_contact(&mut c, &mut d, 0.96));
    }
}
