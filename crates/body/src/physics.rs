//! The physics choices the paper leaves open, each an option: how a body responds to its wheel
//! commands ([`Drive`]: settled or damped), whether the arena has walls ([`Walls`]), and how
//! bodies in contact are separated ([`Contact`]: the half-overlap push-apart or an impulse with
//! restitution and friction).
//!
//! The damped drive and the impulse are the rigid-body dynamics of the authors' 2017 simulator
//! (Python + Box2D, github IsmaelTito/PythonRobot2DSim): a disc of density 1 pushed by a force
//! along its heading and turned by a torque, with Box2D's linear and angular damping and its
//! semi-implicit Euler step (`b2Island::Solve`). `docs/model.md` gives every equation and source.

use glam::DVec2;

use crate::{DriveParams, Pose, WheelCommand, resolve_contact, small_sin_cos, step_drive};

/// The constants of the damped drive, all [ref-2017] (`isma_epuck.py`, `Box2DWorld.py`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DampedParams {
    /// Density of the disc: mass `density * pi r^2`, inertia `m r^2 / 2`. Default 1 (Box2D
    /// `createCircle`'s default density).
    pub density: f64,
    /// Force along the heading per motor unit: `F = force_gain (m_l + m_r)`. Default 1000.
    pub force_gain: f64,
    /// Torque per motor unit: `T = torque_gain (m_r - m_l)`. Default 50.
    pub torque_gain: f64,
    /// Linear damping `c_lin`, 1/s, isotropic. Default 70 (`createCircle` when `|gravity| <= 1`).
    pub linear_damping: f64,
    /// Angular damping `c_ang`, 1/s. Default 30.
    pub angular_damping: f64,
}

impl Default for DampedParams {
    fn default() -> Self {
        Self {
            density: 1.0,
            force_gain: 1000.0,
            torque_gain: 50.0,
            linear_damping: 70.0,
            angular_damping: 30.0,
        }
    }
}

/// A damped disc: its constants and the mass and inertia they give for its radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DampedBody {
    /// The constants.
    pub params: DampedParams,
    /// Mass `density * pi r^2`.
    pub mass: f64,
    /// Moment of inertia about the centre, `m r^2 / 2` (a uniform disc).
    pub inertia: f64,
}

impl DampedBody {
    /// The disc of radius `radius`.
    pub fn new(params: DampedParams, radius: f64) -> Self {
        let mass = params.density * std::f64::consts::PI * radius * radius;
        Self {
            params,
            mass,
            inertia: 0.5 * mass * radius * radius,
        }
    }

    /// The settled linear gain, `v* / (m_l + m_r) = force_gain / (m c_lin)`.
    pub fn settled_k_v(&self) -> f64 {
        self.params.force_gain / (self.mass * self.params.linear_damping)
    }

    /// The settled angular gain, `omega* / (m_r - m_l) = torque_gain / (I c_ang)`.
    pub fn settled_k_w(&self) -> f64 {
        self.params.torque_gain / (self.inertia * self.params.angular_damping)
    }
}

/// How a body responds to its wheel commands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// The commands set the velocities at once: `v = k_v (m_l + m_r)`, `omega = k_w (m_r - m_l)`
    /// ([`step_drive`]).
    Settled(DriveParams),
    /// The commands give a force and a torque on a damped disc whose velocities carry over from
    /// step to step ([`step_damped`]).
    Damped(DampedBody),
}

/// A body's velocity, carried across the steps of a play by the damped drive.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Velocity {
    /// Linear velocity, arena units/s (any direction: the body can skid sideways).
    pub linear: DVec2,
    /// Angular velocity, rad/s, counter-clockwise positive.
    pub angular: f64,
}

/// One step of the damped drive (Box2D's semi-implicit Euler, `b2Island::Solve`):
/// `v <- (v + dt F h / m) / (1 + dt c_lin)`, `omega <- (omega + dt T / I) / (1 + dt c_ang)`
/// with `F = force_gain (m_l + m_r)` along the heading `h` at the start of the step and
/// `T = torque_gain (m_r - m_l)`; then the position moves by `dt v` and the heading turns by
/// `dt omega`, both with the new velocities.
#[inline]
pub fn step_damped(
    pose: &mut Pose,
    vel: &mut Velocity,
    cmd: WheelCommand,
    body: &DampedBody,
    dt: f64,
) {
    *vel = damped_velocity(*vel, pose.heading, cmd, body, dt);
    pose.position += vel.linear * dt;
    if vel.angular != 0.0 {
        pose.heading = turned(pose.heading, small_sin_cos(vel.angular * dt));
    }
}

/// The velocity update of [`step_damped`] (shared with the lane version).
#[inline(always)]
pub(crate) fn damped_velocity(
    vel: Velocity,
    heading: DVec2,
    cmd: WheelCommand,
    body: &DampedBody,
    dt: f64,
) -> Velocity {
    let p = &body.params;
    let force = p.force_gain * (cmd.left + cmd.right);
    let torque = p.torque_gain * (cmd.right - cmd.left);
    Velocity {
        linear: (vel.linear + heading * (dt * force / body.mass)) / (1.0 + dt * p.linear_damping),
        angular: (vel.angular + dt * torque / body.inertia) / (1.0 + dt * p.angular_damping),
    }
}

/// `heading` rotated by the angle whose `(sin, cos)` is given, renormalised as in
/// [`crate::step_drive`].
#[inline(always)]
pub(crate) fn turned(heading: DVec2, (s, c): (f64, f64)) -> DVec2 {
    let h = DVec2::new(c, s).rotate(heading);
    h * (1.5 - 0.5 * h.length_squared())
}

/// A step of either drive. The settled drive leaves `vel` alone.
#[inline]
pub fn step_body(pose: &mut Pose, vel: &mut Velocity, cmd: WheelCommand, drive: &Drive, dt: f64) {
    match drive {
        Drive::Settled(p) => step_drive(pose, cmd, p, dt),
        Drive::Damped(b) => step_damped(pose, vel, cmd, b, dt),
    }
}

/// A rectangular arena boundary: the inner faces of its four walls. A body's disc stays inside,
/// so its centre stays within `[min + r, max - r]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walls {
    /// Lower-left corner (left wall's x, bottom wall's y).
    pub min: DVec2,
    /// Upper-right corner (right wall's x, top wall's y).
    pub max: DVec2,
}

impl Walls {
    /// The box a centre of a disc of radius `r` must stay in.
    fn shrunk(&self, r: f64) -> (DVec2, DVec2) {
        (self.min + DVec2::splat(r), self.max - DVec2::splat(r))
    }

    /// Whether a disc of radius `r` centred at `p` is inside (touching allowed).
    pub fn contains(&self, p: DVec2, r: f64) -> bool {
        let (lo, hi) = self.shrunk(r);
        p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y
    }
}

/// The constants of the impulse contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpulseParams {
    /// Coefficient of restitution `e` in [0, 1]: the normal relative velocity after a hit is
    /// `-e` times the one before. Default 0 (ref-2017: the e-pucks' `restitution=0`).
    pub restitution: f64,
    /// Coulomb friction coefficient between the bodies. Default 200 (ref-2017: `createCircle`'s
    /// friction 200 for both, Box2D mixing `sqrt(200 * 200)`).
    pub friction: f64,
    /// Coulomb friction coefficient between a body and a wall. Default `sqrt(200 * 0.3)` (ref-2017:
    /// the walls' fixture friction 0.3, Box2D mixing).
    pub wall_friction: f64,
}

impl Default for ImpulseParams {
    fn default() -> Self {
        Self {
            restitution: 0.0,
            friction: 200.0,
            wall_friction: (200.0f64 * 0.3).sqrt(),
        }
    }
}

/// How bodies in contact (with each other or a wall) are resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Contact {
    /// Positions only: each body is pushed back by half the overlap (a wall pushes a body back
    /// by all of it).
    PushApart,
    /// First an impulse on the velocities (restitution and friction, momentum conserved), then
    /// the push-apart of the positions. Needs velocities: only with the damped drive.
    Impulse(ImpulseParams),
}

/// Everything the step needs to move two bodies and resolve their contacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Physics {
    /// The drive.
    pub drive: Drive,
    /// The contact model.
    pub contact: Contact,
    /// The walls, if any.
    pub walls: Option<Walls>,
    /// Body radius (both bodies).
    pub radius: f64,
}

impl Physics {
    /// Whether this is today's model: settled drive, push-apart, no walls (the defaults).
    pub fn is_settled_open(&self) -> bool {
        matches!(self.drive, Drive::Settled(_)) && self.open_push_apart()
    }

    /// Whether the contacts are the push-apart on the open plane, which the lane loop resolves in
    /// SIMD lanes (`lanes::contact_lanes`; walls and the impulse go lane by lane).
    pub fn open_push_apart(&self) -> bool {
        self.contact == Contact::PushApart && self.walls.is_none()
    }
}

/// Resolve the contacts of two bodies after they have moved: between them and with the walls.
///
/// With [`Contact::Impulse`] and the damped drive, an impulse first changes the velocities of
/// bodies that touch or overlap and approach each other (or a wall). Then the positions: with no
/// walls, [`resolve_contact`]; with walls, each centre is clamped into the walls, and two
/// overlapping bodies are pushed apart along the line between them, half the overlap each where
/// the walls allow it and the rest by the other; where the walls leave no room along that line
/// (both in a corner), they are set side by side along x (a deterministic fallback, needs the
/// walls at least four radii wide, which the config checks). After the call no two bodies overlap
/// and no body crosses a wall (up to rounding).
pub fn resolve_bodies(pos: &mut [DVec2; 2], vel: &mut [Velocity; 2], physics: &Physics) {
    let r = physics.radius;
    if let (Contact::Impulse(ip), Drive::Damped(body)) = (physics.contact, physics.drive) {
        impulses(pos, vel, &body, &ip, physics.walls, r);
    }
    let [a, b] = pos;
    match physics.walls {
        None => {
            resolve_contact(a, b, 2.0 * r);
        }
        Some(w) => separate_within(a, b, &w, r),
    }
}

/// The velocity response of [`Contact::Impulse`]: body-body first, then each body with each wall
/// it touches or crosses.
fn impulses(
    pos: &[DVec2; 2],
    vel: &mut [Velocity; 2],
    body: &DampedBody,
    ip: &ImpulseParams,
    walls: Option<Walls>,
    r: f64,
) {
    let inv_m = 1.0 / body.mass;
    let inv_i = 1.0 / body.inertia;
    let d = pos[1] - pos[0];
    let dist2 = d.length_squared();
    if dist2 <= 4.0 * r * r {
        let dist = dist2.sqrt();
        let n = if dist > 0.0 { d / dist } else { DVec2::X };
        let [va, vb] = vel;
        contact_impulse(
            va,
            (inv_m, inv_i),
            Some((vb, (inv_m, inv_i))),
            n,
            r,
            ip.restitution,
            ip.friction,
        );
    }
    let Some(w) = walls else { return };
    let (lo, hi) = w.shrunk(r);
    for (p, v) in pos.iter().zip(vel.iter_mut()) {
        for (crossed, n) in [
            (p.x <= lo.x, DVec2::NEG_X),
            (p.x >= hi.x, DVec2::X),
            (p.y <= lo.y, DVec2::NEG_Y),
            (p.y >= hi.y, DVec2::Y),
        ] {
            if crossed {
                contact_impulse(
                    v,
                    (inv_m, inv_i),
                    None,
                    n,
                    r,
                    ip.restitution,
                    ip.wall_friction,
                );
            }
        }
    }
}

/// The impulse between body `a` and body `b` (`None`: a static wall) touching at `a + r n`, `n`
/// the unit normal from `a` towards `b`. `inv` = (1/m, 1/I). Nothing happens unless they
/// approach. The normal impulse `j_n = -(1 + e) v_n / (1/m_a + 1/m_b)` makes the normal relative
/// velocity `-e v_n`; the friction impulse stops the tangential slip at the contact point,
/// `j_t = -v_t / (1/m_a + r^2/I_a + 1/m_b + r^2/I_b)`, clamped to `|j_t| <= mu j_n` (Coulomb),
/// and turns both bodies. The linear momentum of the pair is conserved.
fn contact_impulse(
    a: &mut Velocity,
    (inv_ma, inv_ia): (f64, f64),
    b: Option<(&mut Velocity, (f64, f64))>,
    n: DVec2,
    r: f64,
    e: f64,
    mu: f64,
) {
    let t = n.perp();
    // Contact-point velocities: v + omega x offset, offsets r n (a) and -r n (b); the
    // tangential part of omega x (r n) is omega r along t.
    let pa = a.linear + t * (a.angular * r);
    let (pb, inv_mb, inv_ib) = match &b {
        Some((vb, (m, i))) => (vb.linear - t * (vb.angular * r), *m, *i),
        None => (DVec2::ZERO, 0.0, 0.0),
    };
    let rel = pb - pa;
    let vn = rel.dot(n);
    if vn >= 0.0 {
        return;
    }
    let jn = -(1.0 + e) * vn / (inv_ma + inv_mb);
    let vt = rel.dot(t);
    let kt = inv_ma + r * r * inv_ia + inv_mb + r * r * inv_ib;
    // max/min rather than clamp: never a panic, whatever the constants.
    let jt = (-vt / kt).max(-mu * jn).min(mu * jn);
    let impulse = n * jn + t * jt;
    a.linear -= impulse * inv_ma;
    a.angular -= r * jt * inv_ia;
    if let Some((vb, _)) = b {
        vb.linear += impulse * inv_mb;
        vb.angular -= r * jt * inv_ib;
    }
}

/// Clamp a centre into `[lo, hi]`.
fn clamp_into(p: DVec2, lo: DVec2, hi: DVec2) -> DVec2 {
    DVec2::new(p.x.max(lo.x).min(hi.x), p.y.max(lo.y).min(hi.y))
}

/// How far `p` (inside `[lo, hi]`) can move along the unit vector `d` and stay inside.
fn room(p: DVec2, d: DVec2, lo: DVec2, hi: DVec2) -> f64 {
    let axis = |p: f64, d: f64, lo: f64, hi: f64| {
        if d > 0.0 {
            (hi - p) / d
        } else if d < 0.0 {
            (lo - p) / d
        } else {
            f64::INFINITY
        }
    };
    axis(p.x, d.x, lo.x, hi.x)
        .min(axis(p.y, d.y, lo.y, hi.y))
        .max(0.0)
}

/// The positional part of [`resolve_bodies`] with walls.
fn separate_within(a: &mut DVec2, b: &mut DVec2, w: &Walls, r: f64) {
    let (lo, hi) = w.shrunk(r);
    *a = clamp_into(*a, lo, hi);
    *b = clamp_into(*b, lo, hi);
    let min_distance = 2.0 * r;
    let d = *b - *a;
    let dist2 = d.length_squared();
    if dist2 >= min_distance * min_distance {
        return;
    }
    let dist = dist2.sqrt();
    let n = if dist > 0.0 { d / dist } else { DVec2::X };
    let overlap = min_distance - dist;
    let (room_a, room_b) = (room(*a, -n, lo, hi), room(*b, n, lo, hi));
    if room_a + room_b >= overlap {
        let push_a = (0.5 * overlap)
            .max(overlap - room_b)
            .min(room_a)
            .min(overlap);
        let push_b = overlap - push_a;
        *a = clamp_into(*a - n * push_a, lo, hi);
        *b = clamp_into(*b + n * push_b, lo, hi);
        return;
    }
    // No room along n (a corner): side by side along x, centred where they were.
    let c = (0.5 * (a.x + b.x)).max(lo.x + r).min(hi.x - r);
    let (left, right) = if a.x <= b.x { (a, b) } else { (b, a) };
    left.x = c - r;
    right.x = c + r;
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn body() -> DampedBody {
        DampedBody::new(DampedParams::default(), 0.48)
    }

    #[test]
    fn mass_and_inertia_of_the_ref_2017_disc() {
        let b = body();
        assert_eq!(b.mass, PI * 0.48 * 0.48);
        assert_eq!(b.inertia, 0.5 * b.mass * 0.48 * 0.48);
        // Settled gains, by hand: 1000 / (pi 0.2304 * 70) = 19.7365..., 50 / (pi 0.2304^2 / 2 * 30)
        // = 19.9878...: the 19.7 and 20 of the settled drive.
        assert!(
            (b.settled_k_v() - 19.736_476).abs() < 1e-5,
            "{}",
            b.settled_k_v()
        );
        assert!(
            (b.settled_k_w() - 19.987_751).abs() < 1e-5,
            "{}",
            b.settled_k_w()
        );
    }

    #[test]
    fn damped_drive_settles_to_the_settled_gains_under_constant_commands() {
        let b = body();
        let dt = 0.002;
        // Straight: v -> k_v (m_l + m_r) along the heading.
        let mut pose = Pose::new(DVec2::ZERO, 0.0);
        let mut vel = Velocity::default();
        let cmd = WheelCommand {
            left: 0.3,
            right: 0.3,
        };
        for _ in 0..2000 {
            step_damped(&mut pose, &mut vel, cmd, &b, dt);
        }
        let v_star = 1000.0 * 0.6 / (b.mass * 70.0);
        assert!((vel.linear.x - v_star).abs() < 1e-9, "{:?}", vel);
        assert_eq!(vel.linear.y, 0.0);
        assert!((v_star - 0.6 * 19.7).abs() < 0.6 * 0.05);
        // The first step, by hand: v1 = dt F / m / (1 + dt c) from rest.
        let mut p1 = Pose::new(DVec2::ZERO, 0.0);
        let mut v1 = Velocity::default();
        step_damped(&mut p1, &mut v1, cmd, &b, dt);
        let want = dt * 600.0 / b.mass / (1.0 + dt * 70.0);
        assert!((v1.linear.x - want).abs() < 1e-12);
        assert!((p1.position.x - dt * want).abs() < 1e-15);
        // Turning on the spot: omega -> k_w (m_r - m_l).
        let mut pose = Pose::new(DVec2::ZERO, 0.0);
        let mut vel = Velocity::default();
        let cmd = WheelCommand {
            left: -0.01,
            right: 0.01,
        };
        for _ in 0..2000 {
            step_damped(&mut pose, &mut vel, cmd, &b, dt);
        }
        let w_star = 50.0 * 0.02 / (b.inertia * 30.0);
        assert!((vel.angular - w_star).abs() < 1e-9, "{:?}", vel);
        assert!((w_star - 0.02 * 20.0).abs() < 0.02 * 0.05);
        assert!(vel.linear.length() == 0.0 && pose.position.length() == 0.0);
        assert!((pose.heading.length() - 1.0).abs() < 4.0 * f64::EPSILON);
    }

    #[test]
    fn a_turning_damped_body_skids_sideways() {
        // Velocity is not tied to the heading: after a turn the old velocity decays while the
        // new force builds up, so the body moves partly sideways for a few steps.
        let b = body();
        let mut pose = Pose::new(DVec2::ZERO, 0.0);
        let mut vel = Velocity {
            linear: DVec2::new(0.0, 5.0),
            angular: 0.0,
        };
        let cmd = WheelCommand {
            left: 0.3,
            right: 0.3,
        };
        step_damped(&mut pose, &mut vel, cmd, &b, 0.002);
        assert!(vel.linear.y > 0.0 && vel.linear.x > 0.0);
        assert_eq!(vel.linear.y, 5.0 / (1.0 + 0.002 * 70.0));
    }

    #[test]
    fn head_on_impulse_conserves_momentum_and_reverses_with_restitution() {
        let b = body();
        for e in [0.0, 0.5, 1.0] {
            let ip = ImpulseParams {
                restitution: e,
                ..ImpulseParams::default()
            };
            let mut pos = [DVec2::new(0.0, 1.0), DVec2::new(0.9, 1.0)];
            let mut vel = [
                Velocity {
                    linear: DVec2::new(3.0, 0.0),
                    angular: 0.0,
                },
                Velocity {
                    linear: DVec2::new(-1.0, 0.0),
                    angular: 0.0,
                },
            ];
            let physics = Physics {
                drive: Drive::Damped(b),
                contact: Contact::Impulse(ip),
                walls: None,
                radius: 0.48,
            };
            resolve_bodies(&mut pos, &mut vel, &physics);
            // Equal masses, by hand: centre-of-mass velocity 1, relative velocity -4 -> 4 e.
            // v_a' = 1 - 2 e, v_b' = 1 + 2 e.
            let close = |x: f64, y: f64| assert!((x - y).abs() < 1e-12, "{x} != {y} (e = {e})");
            close(vel[0].linear.x, 1.0 - 2.0 * e);
            close(vel[1].linear.x, 1.0 + 2.0 * e);
            close(vel[0].linear.x + vel[1].linear.x, 2.0);
            assert_eq!(vel[0].linear.y, 0.0);
            assert_eq!(vel[0].angular, 0.0);
            close(pos[0].distance(pos[1]), 0.96);
        }
    }

    #[test]
    fn oblique_impulse_friction_is_coulomb_limited_and_conserves_momentum() {
        let b = body();
        let ip = ImpulseParams {
            restitution: 0.0,
            friction: 0.1,
            wall_friction: 0.0,
        };
        let mut vel = [
            Velocity {
                linear: DVec2::new(2.0, 3.0),
                angular: 0.0,
            },
            Velocity::default(),
        ];
        let before = vel[0].linear + vel[1].linear;
        let (inv_m, inv_i) = (1.0 / b.mass, 1.0 / b.inertia);
        let [va, vb] = &mut vel;
        contact_impulse(
            va,
            (inv_m, inv_i),
            Some((vb, (inv_m, inv_i))),
            DVec2::X,
            0.48,
            0.0,
            ip.friction,
        );
        // Normal: relative normal velocity -2 -> 0, j_n = 2 / (2 / m) = m.
        // Tangential slip 3 wants j_t = 3 / (6 / m) = m / 2 > mu j_n = 0.1 m: clamped to 0.1 m.
        let close = |x: f64, y: f64| assert!((x - y).abs() < 1e-12, "{x} != {y}");
        close(vel[0].linear.x, 1.0);
        close(vel[1].linear.x, 1.0);
        close(vel[0].linear.y, 3.0 - 0.1);
        close(vel[1].linear.y, 0.1);
        close((vel[0].linear + vel[1].linear - before).length(), 0.0);
        // Both spin the same way (friction on opposite sides in opposite directions).
        close(vel[0].angular, -0.48 * 0.1 * b.mass / b.inertia);
        close(vel[1].angular, vel[0].angular);
    }

    #[test]
    fn separating_bodies_take_no_impulse() {
        let b = body();
        let mut vel = [
            Velocity {
                linear: DVec2::new(-1.0, 0.0),
                angular: 0.0,
            },
            Velocity::default(),
        ];
        let want = vel;
        let [va, vb] = &mut vel;
        let inv = (1.0 / b.mass, 1.0 / b.inertia);
        contact_impulse(va, inv, Some((vb, inv)), DVec2::X, 0.48, 1.0, 200.0);
        assert_eq!(vel, want);
    }

    #[test]
    fn a_wall_stops_a_body_and_keeps_it_inside() {
        let b = body();
        let walls = Walls {
            min: DVec2::new(-5.6, -1.35),
            max: DVec2::new(5.6, 6.85),
        };
        let physics = Physics {
            drive: Drive::Damped(b),
            contact: Contact::Impulse(ImpulseParams::default()),
            walls: Some(walls),
            radius: 0.48,
        };
        let mut pos = [DVec2::new(5.3, 2.0), DVec2::new(0.0, 2.0)];
        let mut vel = [
            Velocity {
                linear: DVec2::new(4.0, 0.0),
                angular: 0.0,
            },
            Velocity::default(),
        ];
        resolve_bodies(&mut pos, &mut vel, &physics);
        assert_eq!(pos[0], DVec2::new(5.6 - 0.48, 2.0));
        assert!(vel[0].linear.length() < 1e-12, "{:?}", vel[0]);
        assert!(walls.contains(pos[0], 0.48));
    }

    #[test]
    fn two_bodies_in_a_corner_end_apart_and_inside() {
        let walls = Walls {
            min: DVec2::new(0.0, 0.0),
            max: DVec2::new(2.0, 2.0),
        };
        let physics = Physics {
            drive: Drive::Settled(DriveParams::default()),
            contact: Contact::PushApart,
            walls: Some(walls),
            radius: 0.48,
        };
        // Both pressed into the lower-left corner, on the diagonal: no room along their line.
        let mut pos = [DVec2::new(0.3, 0.3), DVec2::new(0.5, 0.5)];
        let mut vel = [Velocity::default(); 2];
        resolve_bodies(&mut pos, &mut vel, &physics);
        assert!(pos[0].distance(pos[1]) >= 0.96 - 1e-12, "{pos:?}");
        assert!(pos.iter().all(|p| walls.contains(*p, 0.48)), "{pos:?}");
    }
}
