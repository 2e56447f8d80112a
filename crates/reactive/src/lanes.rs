//! The Braitenberg layer of `W` independent agents at once, one per lane (see `crl_body::lanes`):
//! lane `l` of [`Braitenberg::wheels_lanes`] is bit for bit [`ReactiveController::wheels`] of
//! lane `l`'s percept and inhibition, the behaviours' branches written as selects so the loops
//! become SIMD instructions.

use crl_body::lanes::{PairLanes, PerceptLanes, WheelLanes};

#[cfg(doc)]
use crate::ReactiveController;
use crate::{BehaviourParams, Braitenberg, Response, Tap, Transfer, exp_core, outside_core};

pub use crate::InhibitionLanes;

/// `g` of both sensors of every lane (`BehaviourParams::g2`, libm's `exp` only for the lanes
/// outside `fast_exp`'s core).
#[inline(always)]
fn g_lanes<const W: usize>(b: &BehaviourParams, c: f64, s: &PairLanes<W>) -> PairLanes<W> {
    let mut g = PairLanes::<W>::default();
    match b.transfer {
        Transfer::Linear => {
            for l in 0..W {
                g.left[l] = c * s.left[l];
                g.right[l] = c * s.right[l];
            }
        }
        Transfer::Exp => {
            let mut x = PairLanes::<W>::default();
            let mut outside = false;
            for l in 0..W {
                x.left[l] = b.k * s.left[l];
                x.right[l] = b.k * s.right[l];
                outside |= outside_core(x.left[l]) | outside_core(x.right[l]);
            }
            for l in 0..W {
                g.left[l] = exp_core(x.left[l]);
                g.right[l] = exp_core(x.right[l]);
            }
            if outside {
                for l in 0..W {
                    if outside_core(x.left[l]) {
                        g.left[l] = x.left[l].exp();
                    }
                    if outside_core(x.right[l]) {
                        g.right[l] = x.right[l].exp();
                    }
                }
            }
            for l in 0..W {
                g.left[l] *= c;
                g.right[l] *= c;
            }
        }
    }
    g
}

impl Braitenberg {
    /// [`ReactiveController::wheels`] of every lane (its lane method). A lane's inhibited
    /// behaviours are not added, so their sensor pairs (not read, see
    /// [`ReactiveController::reads`]) may hold anything.
    #[inline(always)]
    pub(crate) fn braitenberg_lanes<const W: usize>(
        &self,
        p: &PerceptLanes<W>,
        inh: &InhibitionLanes<W>,
        out: &mut WheelLanes<W>,
    ) {
        let q = &self.params;
        let w = &q.wiring;
        let high = g_lanes(&q.seek_high, self.c_high, &p.pairs[w.seek_high.kind]);
        let low = g_lanes(&q.seek_low, self.c_low, &p.pairs[w.seek_low.kind]);
        let avoid = g_lanes(&q.avoid, self.c_avoid, &p.pairs[w.avoid.kind]);
        let g = [&high, &low, &avoid];
        // Avoidance is seeking of the sides exchanged (`Response::orient`), the same for every
        // lane: chosen here once, so the loop is compiled for each choice with no select in it.
        let ex = |t: Tap| t.response == Response::Avoid;
        match (ex(w.seek_high), ex(w.seek_low), ex(w.avoid)) {
            (false, false, true) => self.sum_lanes::<false, false, true, W>(g, inh, out),
            (false, false, false) => self.sum_lanes::<false, false, false, W>(g, inh, out),
            (false, true, false) => self.sum_lanes::<false, true, false, W>(g, inh, out),
            (false, true, true) => self.sum_lanes::<false, true, true, W>(g, inh, out),
            (true, false, false) => self.sum_lanes::<true, false, false, W>(g, inh, out),
            (true, false, true) => self.sum_lanes::<true, false, true, W>(g, inh, out),
            (true, true, false) => self.sum_lanes::<true, true, false, W>(g, inh, out),
            (true, true, true) => self.sum_lanes::<true, true, true, W>(g, inh, out),
        }
    }

    /// The behaviours' transfers `g` summed into every lane's command, each behaviour's sides
    /// exchanged where its `EX_*` says (`Response::orient`), in `wheels`' order.
    #[inline(always)]
    fn sum_lanes<const EX_HIGH: bool, const EX_LOW: bool, const EX_AVOID: bool, const W: usize>(
        &self,
        [high, low, avoid]: [&PairLanes<W>; 3],
        inh: &InhibitionLanes<W>,
        out: &mut WheelLanes<W>,
    ) {
        for l in 0..W {
            // Every lane's transfers are computed; an inhibited behaviour's are left out by a
            // select, in `wheels`' order.
            let g = |s: &PairLanes<W>, ex: bool| {
                let (gl, gr) = (s.left[l], s.right[l]);
                if ex { [gr, gl] } else { [gl, gr] }
            };
            let mut d = (0.0, 0.0);
            d = if inh.seek_high[l] {
                d
            } else {
                Self::add(d, Self::seek(g(high, EX_HIGH)))
            };
            d = if inh.seek_low[l] {
                d
            } else {
                Self::add(d, Self::seek(g(low, EX_LOW)))
            };
            d = if inh.avoid[l] {
                d
            } else {
                Self::add(d, Self::seek(g(avoid, EX_AVOID)))
            };
            let c = self.command(d);
            out.left[l] = c.left;
            out.right[l] = c.right;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Inhibition, Preset, ReactiveController};
    use crl_body::{Percept, SensorPair};

    const W: usize = 8;

    #[test]
    fn each_lane_is_what_wheels_gives() {
        // A small deterministic generator: the test needs spread, not statistics.
        let mut z: u64 = 7;
        let mut next = move || {
            z = z
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (z >> 11) as f64 / (1u64 << 53) as f64 * 2.4 - 0.7
        };
        // The paper's wiring; attraction to the other agent; the kinds permuted.
        let tap = |kind, response| crate::Tap { kind, response };
        let wirings = [
            crate::Wiring::default(),
            crate::Wiring {
                avoid: tap(2, Response::Seek),
                ..Default::default()
            },
            crate::Wiring {
                seek_high: tap(2, Response::Avoid),
                seek_low: tap(0, Response::Seek),
                avoid: tap(1, Response::Seek),
            },
        ];
        for (preset, scale, wiring) in [Preset::Ref2017, Preset::PaperLinear]
            .into_iter()
            .flat_map(|p| [1.0, 4.0, 32.0].map(|s| (p, s)))
            .flat_map(|(p, s)| wirings.map(|w| (p, s, w)))
        {
            let b = Braitenberg::new(
                crate::BraitenbergParams {
                    wiring,
                    ..preset.params()
                },
                scale,
            );
            for round in 0..200 {
                let mut p = PerceptLanes::<W>::default();
                let mut inh = InhibitionLanes::<W>::default();
                for l in 0..W {
                    for pair in &mut p.pairs {
                        pair.left[l] = next();
                        pair.right[l] = next();
                    }
                    // Now and then a reading far outside exp's core.
                    if round % 5 == 0 && l == 3 {
                        p.pairs[2].left[l] = 400.0;
                    }
                    let k = (round + l) % 4;
                    inh.set(
                        l,
                        Inhibition {
                            seek_high: k == 1,
                            seek_low: k == 2,
                            avoid: k == 3 && round % 2 == 0,
                        },
                    );
                }
                let mut out = WheelLanes::<W>::default();
                b.wheels_lanes(&p, &inh, &mut out);
                for l in 0..W {
                    let percept = p.get(l);
                    let i = Inhibition {
                        seek_high: inh.seek_high[l],
                        seek_low: inh.seek_low[l],
                        avoid: inh.avoid[l],
                    };
                    let want = b.wheels(&percept, i);
                    assert_eq!(out.left[l].to_bits(), want.left.to_bits());
                    assert_eq!(out.right[l].to_bits(), want.right.to_bits());
                }
            }
        }
    }

    /// Reads the high pair only, but would show any other pair in its command.
    struct HighOnly;
    impl ReactiveController for HighOnly {
        fn wheels(&self, p: &Percept, inh: Inhibition) -> crl_body::WheelCommand {
            let k = if inh.seek_high { 2.0 } else { 1.0 };
            crl_body::WheelCommand {
                left: k * p[0].left + 10.0 * p[1].left + 100.0 * p[2].left,
                right: k * p[0].right + 10.0 * p[1].right + 100.0 * p[2].right,
            }
        }
        fn reads(&self, _: Inhibition) -> crl_body::Reads {
            crl_body::Reads::of(&[0])
        }
    }

    #[test]
    fn the_default_lane_method_is_wheels_lane_by_lane_with_the_unread_pairs_zero() {
        let mut p = PerceptLanes::<3>::default();
        let mut inh = InhibitionLanes::<3>::default();
        for l in 0..3 {
            let x = l as f64;
            let pair = |left, right| SensorPair { left, right };
            p.set(
                l,
                Percept::of(&[pair(0.5 + x, 0.25 - x), pair(3.0, 4.0), pair(5.0, 6.0)]),
            );
            inh.seek_high[l] = l == 1;
        }
        let mut out = WheelLanes::<3>::default();
        HighOnly.wheels_lanes(&p, &inh, &mut out);
        // Hand-computed: k * high, the low and agent pairs not read (0), k = 2 in lane 1.
        assert_eq!(out.left, [0.5, 2.0 * 1.5, 2.5]);
        assert_eq!(out.right, [0.25, 2.0 * -0.75, -1.75]);
        // A boxed controller runs in lanes through the same default.
        let boxed: Box<dyn ReactiveController> = Box::new(HighOnly);
        let mut again = WheelLanes::<3>::default();
        boxed.wheels_lanes(&p, &inh, &mut again);
        assert_eq!(again, out);
    }
}
