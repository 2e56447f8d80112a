//! The body of `W` independent bodies at once, one per lane: structure-of-arrays poses and
//! percepts, and the noiseless sensing, drive and contact of [`crate::sense`],
//! [`crate::step_drive`] and [`crate::resolve_contact`] written as loops over lanes that the
//! compiler turns into SIMD instructions.
//!
//! Every lane computes exactly the floating-point operations of the one-body functions, in the
//! same order (a branch there is a select here), so lane `l` of a result is bit for bit what the
//! one-body function gives for lane `l`'s inputs. The simulator's lane loop (`crl_sim::lanes`) relies
//! on this; `crl`'s tests check it over whole dyads.
//!
//! Noise is not drawn here: each lane has its own random stream, drawn lane by lane with
//! [`crate::noise_terms`] and handed to [`sense_lanes`].

use glam::DVec2;

use crate::physics::{DampedBody, Velocity, damped_velocity, step_damped, turned};
use crate::{
    DriveParams, MAX_KINDS, Percept, Pose, Reads, SensorPair, SensorParams, WheelCommand,
    in_range_reading, separated, sin_cos_series, step_drive, turn_and_move,
};

/// `W` points, x and y in separate arrays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLanes<const W: usize> {
    /// x coordinates.
    pub x: [f64; W],
    /// y coordinates.
    pub y: [f64; W],
}

impl<const W: usize> Default for PointLanes<W> {
    fn default() -> Self {
        Self {
            x: [0.0; W],
            y: [0.0; W],
        }
    }
}

impl<const W: usize> PointLanes<W> {
    /// The point of lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> DVec2 {
        DVec2::new(self.x[l], self.y[l])
    }
    /// Set the point of lane `l`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, p: DVec2) {
        self.x[l] = p.x;
        self.y[l] = p.y;
    }
}

/// `W` poses: positions and unit headings.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct PoseLanes<const W: usize> {
    /// Centres.
    pub position: PointLanes<W>,
    /// Unit headings.
    pub heading: PointLanes<W>,
}

impl<const W: usize> PoseLanes<W> {
    /// The pose of lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> Pose {
        Pose {
            position: self.position.get(l),
            heading: self.heading.get(l),
        }
    }
    /// Set the pose of lane `l`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, p: Pose) {
        self.position.set(l, p.position);
        self.heading.set(l, p.heading);
    }
}

/// `W` left/right pairs: sensors, or wheel commands ([`WheelLanes`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairLanes<const W: usize> {
    /// Left sensors.
    pub left: [f64; W],
    /// Right sensors.
    pub right: [f64; W],
}

impl<const W: usize> Default for PairLanes<W> {
    fn default() -> Self {
        Self {
            left: [0.0; W],
            right: [0.0; W],
        }
    }
}

impl<const W: usize> PairLanes<W> {
    /// The pair of lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> SensorPair {
        SensorPair {
            left: self.left[l],
            right: self.right[l],
        }
    }
    /// Set the pair of lane `l`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, n: SensorPair) {
        self.left[l] = n.left;
        self.right[l] = n.right;
    }
}

/// `W` percepts: the sensor pair of each emitter kind of each lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerceptLanes<const W: usize> {
    /// The pairs of each kind, indexed by kind.
    pub pairs: [PairLanes<W>; MAX_KINDS],
}

impl<const W: usize> Default for PerceptLanes<W> {
    fn default() -> Self {
        Self {
            pairs: [PairLanes::default(); MAX_KINDS],
        }
    }
}

impl<const W: usize> PerceptLanes<W> {
    /// The sensors of lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> Percept {
        Percept {
            pairs: std::array::from_fn(|k| self.pairs[k].get(l)),
        }
    }
    /// Set the sensors of lane `l`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, p: Percept) {
        for k in 0..MAX_KINDS {
            self.pairs[k].set(l, p.pairs[k]);
        }
    }
}

/// `W` wheel commands: `left` and `right` motors.
pub type WheelLanes<const W: usize> = PairLanes<W>;

/// The sensor pairs of every lane named in `compute` (the pairs any lane reads), each reading
/// plus the lane's `noise` (drawn by the caller, lane by lane, with [`crate::noise_terms`]):
/// for the pairs lane `l` reads, what [`crate::sense`] gives; `emitters[k]` holds where kind
/// `k`'s emitter stands in each lane. A pair in `compute` that a lane does not read holds its
/// noiseless reading (its noise term is 0) and is to be ignored; a pair not in `compute` is 0
/// in every lane, as [`crate::sense`] gives it. `compute` names only declared kinds
/// ([`Reads::within`] `p.kinds`), as for [`crate::noise_terms`].
#[inline(always)]
pub fn sense_lanes<const W: usize>(
    poses: &PoseLanes<W>,
    emitters: [&PointLanes<W>; MAX_KINDS],
    p: &SensorParams,
    compute: Reads,
    noise: &PerceptLanes<W>,
    out: &mut PerceptLanes<W>,
) {
    debug_assert_eq!(
        compute,
        compute.within(p.kinds),
        "an undeclared kind is read"
    );
    let inv_range = p.range.recip();
    for (k, (o, n)) in out.pairs.iter_mut().zip(&noise.pairs).enumerate() {
        if compute.has(k) {
            let alpha = p.pairs[k].angle;
            pair_lanes(poses, emitters[k], alpha, p.range, inv_range, n, o);
        } else {
            *o = PairLanes::default();
        }
    }
}

/// One sensor pair of every lane plus its noise (`pair_reading`, its range test a select).
#[inline(always)]
fn pair_lanes<const W: usize>(
    poses: &PoseLanes<W>,
    emitter: &PointLanes<W>,
    alpha: f64,
    range: f64,
    inv_range: f64,
    noise: &PairLanes<W>,
    out: &mut PairLanes<W>,
) {
    let r2 = range * range;
    for l in 0..W {
        let w = emitter.get(l) - poses.position.get(l);
        let d2 = w.length_squared();
        let r = in_range_reading(poses.heading.get(l), w, d2, alpha, inv_range);
        let outside = d2 >= r2;
        out.left[l] = (if outside { 0.0 } else { r.left }) + noise.left[l];
        out.right[l] = (if outside { 0.0 } else { r.right }) + noise.right[l];
    }
}

/// [`step_drive`] for every lane.
#[inline(always)]
pub fn drive_lanes<const W: usize>(
    poses: &mut PoseLanes<W>,
    cmd: &WheelLanes<W>,
    p: &DriveParams,
    dt: f64,
) {
    // A turn of a quarter radian or more in half a step takes libm's sin_cos: lane by lane.
    let mut fast_turn = false;
    let mut turning = false;
    for l in 0..W {
        let omega = p.k_w * (cmd.right[l] - cmd.left[l]);
        fast_turn |= (0.5 * omega * dt).abs() >= 0.25;
        turning |= omega != 0.0;
    }
    if !turning {
        // Every lane goes straight (the ballistic conditions' forward-only bodies): the values
        // the selects below give a lane that is still, without computing a turn for any.
        for l in 0..W {
            let v = p.k_v * (cmd.left[l] + cmd.right[l]);
            let pose = poses.get(l);
            let straight = pose.position + pose.heading * (v * dt);
            poses.position.x[l] = straight.x;
            poses.position.y[l] = straight.y;
        }
        return;
    }
    if fast_turn {
        for l in 0..W {
            let mut pose = poses.get(l);
            let c = WheelCommand {
                left: cmd.left[l],
                right: cmd.right[l],
            };
            step_drive(&mut pose, c, p, dt);
            poses.set(l, pose);
        }
        return;
    }
    for l in 0..W {
        let v = p.k_v * (cmd.left[l] + cmd.right[l]);
        let omega = p.k_w * (cmd.right[l] - cmd.left[l]);
        let pose = poses.get(l);
        let straight = pose.position + pose.heading * (v * dt);
        let mut turned = pose;
        turn_and_move(&mut turned, v, dt, sin_cos_series(0.5 * omega * dt));
        let still = omega == 0.0;
        poses.position.x[l] = if still { straight.x } else { turned.position.x };
        poses.position.y[l] = if still { straight.y } else { turned.position.y };
        poses.heading.x[l] = if still {
            pose.heading.x
        } else {
            turned.heading.x
        };
        poses.heading.y[l] = if still {
            pose.heading.y
        } else {
            turned.heading.y
        };
    }
}

/// `W` velocities of the damped drive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityLanes<const W: usize> {
    /// Linear velocities.
    pub linear: PointLanes<W>,
    /// Angular velocities.
    pub angular: [f64; W],
}

impl<const W: usize> Default for VelocityLanes<W> {
    fn default() -> Self {
        Self {
            linear: PointLanes::default(),
            angular: [0.0; W],
        }
    }
}

impl<const W: usize> VelocityLanes<W> {
    /// The velocity of lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> Velocity {
        Velocity {
            linear: self.linear.get(l),
            angular: self.angular[l],
        }
    }
    /// Set the velocity of lane `l`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, v: Velocity) {
        self.linear.set(l, v.linear);
        self.angular[l] = v.angular;
    }
}

/// [`step_damped`] for every lane.
#[inline(always)]
pub fn damped_lanes<const W: usize>(
    poses: &mut PoseLanes<W>,
    vel: &mut VelocityLanes<W>,
    cmd: &WheelLanes<W>,
    body: &DampedBody,
    dt: f64,
) {
    let command = |l: usize| WheelCommand {
        left: cmd.left[l],
        right: cmd.right[l],
    };
    let mut next = VelocityLanes::<W>::default();
    // A turn of a quarter radian or more in a step takes libm's sin_cos: lane by lane.
    let mut fast_turn = false;
    for l in 0..W {
        let v = damped_velocity(vel.get(l), poses.heading.get(l), command(l), body, dt);
        fast_turn |= (v.angular * dt).abs() >= 0.25;
        next.set(l, v);
    }
    if fast_turn {
        for l in 0..W {
            let (mut pose, mut v) = (poses.get(l), vel.get(l));
            step_damped(&mut pose, &mut v, command(l), body, dt);
            poses.set(l, pose);
            vel.set(l, v);
        }
        return;
    }
    *vel = next;
    for l in 0..W {
        let v = vel.get(l);
        let pose = poses.get(l);
        poses.position.set(l, pose.position + v.linear * dt);
        let h = turned(pose.heading, sin_cos_series(v.angular * dt));
        let still = v.angular == 0.0;
        poses.heading.x[l] = if still { pose.heading.x } else { h.x };
        poses.heading.y[l] = if still { pose.heading.y } else { h.y };
    }
}

/// [`crate::resolve_bodies`] for every lane, lane by lane (its contact with walls and the
/// impulse branch per body and per wall; the rest of the step stays in lanes): `vel` holds the
/// damped drive's velocities, which the impulse changes (the settled drive's are never read).
#[inline(always)]
pub fn resolve_lanes<const W: usize>(
    a: &mut PointLanes<W>,
    b: &mut PointLanes<W>,
    vel: &mut [VelocityLanes<W>; 2],
    physics: &crate::Physics,
) {
    for l in 0..W {
        let mut pos = [a.get(l), b.get(l)];
        let mut v = [vel[0].get(l), vel[1].get(l)];
        crate::resolve_bodies(&mut pos, &mut v, physics);
        a.set(l, pos[0]);
        b.set(l, pos[1]);
        vel[0].set(l, v[0]);
        vel[1].set(l, v[1]);
    }
}

/// [`crate::resolve_contact`] for every lane, between the bodies of lane `l` in `a` and in `b`.
#[inline(always)]
pub fn contact_lanes<const W: usize>(
    a: &mut PointLanes<W>,
    b: &mut PointLanes<W>,
    min_distance: f64,
) {
    let m2 = min_distance * min_distance;
    // Most steps no pair touches: then every lane keeps its positions, as the selects below
    // would keep them, and no lane computes a separation.
    let mut touching = false;
    for l in 0..W {
        // Negated as the selects test it: a lane they would not keep (NaN included) is touching.
        let apart = (b.get(l) - a.get(l)).length_squared() >= m2;
        touching |= !apart;
    }
    if !touching {
        return;
    }
    for l in 0..W {
        let (pa, pb) = (a.get(l), b.get(l));
        let d = pb - pa;
        let dist2 = d.length_squared();
        let (na, nb) = separated(pa, pb, d, dist2, min_distance);
        let apart = dist2 >= m2;
        a.x[l] = if apart { pa.x } else { na.x };
        a.y[l] = if apart { pa.y } else { na.y };
        b.x[l] = if apart { pb.x } else { nb.x };
        b.y[l] = if apart { pb.y } else { nb.y };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{noise_terms, resolve_contact, sense};
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg as SimRng;

    const W: usize = 8;

    fn random_poses(rng: &mut SimRng) -> PoseLanes<W> {
        let mut p = PoseLanes::<W>::default();
        for l in 0..W {
            let pos = DVec2::new(rng.random_range(-4.0..4.0), rng.random_range(-1.0..7.0));
            p.set(l, Pose::new(pos, rng.random_range(-3.2..3.2)));
        }
        p
    }

    #[test]
    fn each_lane_senses_what_sense_does() {
        let mut rng = SimRng::seed_from_u64(5);
        // The 2017 simulator's three kinds, and only two of them declared.
        let d = SensorParams::default();
        let two = SensorParams::new(d.range, &d.pairs[..2]);
        for params in [d, two] {
            for _ in 0..200 {
                let poses = random_poses(&mut rng);
                let emitters: [PointLanes<W>; MAX_KINDS] =
                    std::array::from_fn(|_| random_poses(&mut rng).position);
                // Each lane reads all pairs, or all but one of them, or none.
                let reads: [Reads; W] = std::array::from_fn(|l| {
                    (0..MAX_KINDS).fold(Reads::NONE, |r, k| r.with(k, l % 5 != k + 1))
                });
                let mut noise = PerceptLanes::<W>::default();
                for (l, r) in reads.iter().enumerate() {
                    noise.set(
                        l,
                        noise_terms(
                            r.within(params.kinds),
                            &params,
                            &mut SimRng::seed_from_u64(l as u64),
                        ),
                    );
                }
                let mut out = PerceptLanes::<W>::default();
                sense_lanes(
                    &poses,
                    std::array::from_fn(|k| &emitters[k]),
                    &params,
                    Reads::ALL.within(params.kinds),
                    &noise,
                    &mut out,
                );
                for (l, r) in reads.iter().enumerate() {
                    let mut a = SimRng::seed_from_u64(l as u64);
                    let emit = std::array::from_fn(|k| emitters[k].get(l));
                    let want = sense(&poses.get(l), &emit, *r, &params, &mut a);
                    for k in 0..MAX_KINDS {
                        if r.has(k) || k >= params.kinds {
                            let (g, w) = (out.pairs[k].get(l), want[k]);
                            assert_eq!(g.left.to_bits(), w.left.to_bits(), "lane {l}");
                            assert_eq!(g.right.to_bits(), w.right.to_bits(), "lane {l}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn each_lane_drives_the_damped_body_as_one_body_does() {
        let mut rng = SimRng::seed_from_u64(8);
        let body = DampedBody::new(crate::DampedParams::default(), 0.48);
        for round in 0..300 {
            let start = random_poses(&mut rng);
            let mut vel = VelocityLanes::<W>::default();
            let mut cmd = WheelLanes::<W>::default();
            for l in 0..W {
                let v = Velocity {
                    linear: DVec2::new(
                        rng.random_range(-12.0..12.0),
                        rng.random_range(-12.0..12.0),
                    ),
                    // Lane 2 at rest; now and then a turn too fast for the series (lane 1).
                    angular: match (l, round % 5) {
                        (2, _) => 0.0,
                        (1, 0) => 200.0,
                        _ => rng.random_range(-20.0..20.0),
                    },
                };
                vel.set(l, v);
                cmd.left[l] = rng.random_range(-0.5..1.0);
                cmd.right[l] = if l == 2 {
                    cmd.left[l]
                } else {
                    rng.random_range(-0.5..1.0)
                };
            }
            let (mut poses, mut v) = (start, vel);
            damped_lanes(&mut poses, &mut v, &cmd, &body, 0.002);
            for l in 0..W {
                let (mut one, mut ov) = (start.get(l), vel.get(l));
                let c = WheelCommand {
                    left: cmd.left[l],
                    right: cmd.right[l],
                };
                step_damped(&mut one, &mut ov, c, &body, 0.002);
                let (got, gv) = (poses.get(l), v.get(l));
                for (g, w) in [
                    (got.position.x, one.position.x),
                    (got.position.y, one.position.y),
                    (got.heading.x, one.heading.x),
                    (got.heading.y, one.heading.y),
                    (gv.linear.x, ov.linear.x),
                    (gv.linear.y, ov.linear.y),
                    (gv.angular, ov.angular),
                ] {
                    assert_eq!(g.to_bits(), w.to_bits(), "lane {l}");
                }
            }
        }
    }

    #[test]
    fn each_lane_drives_and_separates_as_one_body_does() {
        let mut rng = SimRng::seed_from_u64(6);
        let p = DriveParams::default();
        for round in 0..300 {
            let start = random_poses(&mut rng);
            let mut cmd = WheelLanes::<W>::default();
            for l in 0..W {
                cmd.left[l] = rng.random_range(-0.5..1.0);
                // Straight lanes, and now and then a turn too fast for the series; every fifth
                // round every lane straight and apart (the paths that skip the turn and the
                // separation for all lanes).
                let all_straight = round % 5 == 1;
                cmd.right[l] = match (l, round % 7) {
                    _ if all_straight => cmd.left[l],
                    (0, _) => cmd.left[l],
                    (1, 0) => cmd.left[l] + 30.0,
                    _ => rng.random_range(-0.5..1.0),
                };
            }
            let mut lanes = start;
            drive_lanes(&mut lanes, &cmd, &p, 0.001);
            let mut other = random_poses(&mut rng).position;
            for l in 0..W {
                // Put some bodies in contact.
                if round % 5 == 1 {
                    other.set(l, lanes.position.get(l) + DVec2::new(3.0, 0.1 * l as f64));
                } else if l % 2 == 0 {
                    other.set(l, lanes.position.get(l) + DVec2::new(0.3, 0.1 * l as f64));
                }
            }
            let mut b = other;
            contact_lanes(&mut lanes.position, &mut b, 0.96);
            for l in 0..W {
                let mut one = start.get(l);
                let c = WheelCommand {
                    left: cmd.left[l],
                    right: cmd.right[l],
                };
                step_drive(&mut one, c, &p, 0.001);
                let mut o = other.get(l);
                resolve_contact(&mut one.position, &mut o, 0.96);
                let got = lanes.get(l);
                for (g, w) in [
                    (got.position.x, one.position.x),
                    (got.position.y, one.position.y),
                    (got.heading.x, one.heading.x),
                    (got.heading.y, one.heading.y),
                    (b.x[l], o.x),
                    (b.y[l], o.y),
                ] {
                    assert_eq!(g.to_bits(), w.to_bits(), "lane {l}");
                }
            }
        }
    }
}
