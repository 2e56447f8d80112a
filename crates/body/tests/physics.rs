//! Properties of the contact resolution: whatever the positions and velocities, after
//! `resolve_bodies` no two bodies overlap and no body crosses a wall, under both contact models;
//! the impulse conserves the pair's linear momentum.

use crl_body::{
    Contact, DampedBody, DampedParams, Drive, DriveParams, ImpulseParams, Physics, Velocity, Walls,
    resolve_bodies,
};
use glam::DVec2;
use proptest::prelude::*;

const R: f64 = 0.48;

fn physics(impulse: bool, walls: Option<Walls>, e: f64, mu: f64) -> Physics {
    Physics {
        drive: if impulse {
            Drive::Damped(DampedBody::new(DampedParams::default(), R))
        } else {
            Drive::Settled(DriveParams::default())
        },
        contact: if impulse {
            Contact::Impulse(ImpulseParams {
                restitution: e,
                friction: mu,
                wall_friction: mu,
            })
        } else {
            Contact::PushApart
        },
        walls,
        radius: R,
    }
}

fn vel(x: f64, y: f64, w: f64) -> Velocity {
    Velocity {
        linear: DVec2::new(x, y),
        angular: w,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    #[test]
    fn bodies_never_overlap_nor_leave_the_walls(
        // Positions anywhere in and around a box that may be as narrow as four radii.
        w in 4.0 * R..12.0, h in 4.0 * R..9.0,
        ax in -7.0f64..7.0, ay in -3.0f64..9.0, bx in -7.0f64..7.0, by in -3.0f64..9.0,
        // Often near each other, sometimes coincident.
        near in 0usize..3, dx in -1.0f64..1.0, dy in -1.0f64..1.0,
        va in (-20.0f64..20.0, -20.0f64..20.0, -30.0f64..30.0),
        vb in (-20.0f64..20.0, -20.0f64..20.0, -30.0f64..30.0),
        impulse in any::<bool>(), with_walls in any::<bool>(), e in 0.0f64..=1.0, mu in 0.0f64..300.0,
    ) {
        let walls = with_walls.then(|| Walls { min: DVec2::new(-w / 2.0, -1.0), max: DVec2::new(w / 2.0, h - 1.0) });
        let p = physics(impulse, walls, e, mu);
        let a = DVec2::new(ax, ay);
        let b = match near {
            0 => DVec2::new(bx, by),
            1 => a + DVec2::new(dx, dy),
            _ => a,
        };
        let mut pos = [a, b];
        let mut v = [vel(va.0, va.1, va.2), vel(vb.0, vb.1, vb.2)];
        let momentum = v[0].linear + v[1].linear;
        resolve_bodies(&mut pos, &mut v, &p);
        prop_assert!(pos[0].distance(pos[1]) >= 2.0 * R - 1e-9, "{pos:?}");
        if let Some(w) = walls {
            // Inside up to rounding.
            let grown = Walls { min: w.min - DVec2::splat(1e-9), max: w.max + DVec2::splat(1e-9) };
            prop_assert!(pos.iter().all(|q| grown.contains(*q, R)), "{pos:?} {w:?}");
        } else if impulse {
            // Only the pair: its momentum is conserved.
            prop_assert!((v[0].linear + v[1].linear - momentum).length() < 1e-9);
        }
        prop_assert!(v.iter().all(|x| x.linear.is_finite() && x.angular.is_finite()));
    }
}
