//! The estimators against functions whose indices are known analytically.

use crl_sensitivity::functions::{GFunction, Ishigami, TestFunction};
use crl_sensitivity::{Factor, Method, analyze, check_function, design, estimate};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

fn errors(f: &dyn TestFunction, n: usize, seed: u64) -> (f64, f64, bool) {
    let (_, _, ix) = check_function(f, Method::Sobol { samples: n }, 500, seed).unwrap();
    let (s, t) = (f.first_order(), f.total());
    let mut e1: f64 = 0.0;
    let mut et: f64 = 0.0;
    let mut covered = true;
    for (i, x) in ix.iter().enumerate() {
        let o = x.sobol.unwrap();
        e1 = e1.max((o.s1 - s[i]).abs());
        et = et.max((o.st - t[i]).abs());
        eprintln!(
            "{} x{}: S1 {:.4} [{:.4}, {:.4}] (true {:.4}); ST {:.4} [{:.4}, {:.4}] (true {:.4})",
            f.name(),
            i + 1,
            o.s1,
            o.s1_lo,
            o.s1_hi,
            s[i],
            o.st,
            o.st_lo,
            o.st_hi,
            t[i]
        );
        covered &= o.s1_lo <= s[i] && s[i] <= o.s1_hi && o.st_lo <= t[i] && t[i] <= o.st_hi;
    }
    (e1, et, covered)
}

// Tolerances. At N = 4096 base rows the 95% bootstrap intervals of the Ishigami indices are
// +-0.015 to +-0.045 wide (the bootstrap treats the rows as independent, so for a scrambled Sobol
// sequence, whose error shrinks faster than 1/sqrt(N), they are conservative). So we ask for
// every analytic value inside its interval, and every estimate within 0.015 of the analytic
// value: half the smallest interval half-width of the large indices, and half the 0.03 that
// `cargo xtask sensitivity --function ishigami --method sobol --samples 4096` promises.

#[test]
fn ishigami_sobol_indices_within_their_tolerance() {
    for seed in [1, 2, 3] {
        let (e1, et, covered) = errors(&Ishigami::default(), 4096, seed);
        eprintln!("seed {seed}: max |S1 error| {e1:.4}, max |ST error| {et:.4}");
        assert!(e1 < 0.015 && et < 0.015, "seed {seed}: {e1} {et}");
        assert!(
            covered,
            "seed {seed}: an analytic index outside its interval"
        );
    }
}

#[test]
fn gfunction_sobol_indices_within_their_tolerance() {
    for seed in [1, 2, 3] {
        let (e1, et, covered) = errors(&GFunction::default(), 4096, seed);
        eprintln!("seed {seed}: max |S1 error| {e1:.4}, max |ST error| {et:.4}");
        assert!(e1 < 0.015 && et < 0.015, "seed {seed}: {e1} {et}");
        assert!(
            covered,
            "seed {seed}: an analytic index outside its interval"
        );
    }
}

#[test]
fn sobol_errors_shrink_with_the_sample() {
    // A wrong estimator can be right by chance at one N, not at every N: the error at N = 256
    // is larger than at 16384 (at every seed tried).
    for seed in [1, 2] {
        let (s, _, _) = errors(&Ishigami::default(), 256, seed);
        let (l, _, _) = errors(&Ishigami::default(), 16384, seed);
        assert!(l < s, "seed {seed}: {l} >= {s}");
        assert!(l < 0.01, "seed {seed}: {l}");
    }
}

#[test]
fn morris_on_a_linear_function_gives_its_coefficients() {
    // y = sum c_j x_j with x_j on [lo_j, hi_j]: every elementary effect in unit coordinates is
    // c_j (hi_j - lo_j), so mu = c_j (hi_j - lo_j), mu* = |mu| and sigma = 0.
    let c = [3.0, -2.0, 0.0, 0.5];
    let f = vec![
        Factor::linear("a", 0.0, 1.0),
        Factor::linear("b", 2.0, 6.0),
        Factor::linear("c", -1.0, 1.0),
        Factor::linear("d", 10.0, 30.0),
    ];
    let width = [1.0, 4.0, 2.0, 20.0];
    for levels in [4, 6] {
        let d = design::morris(f.clone(), 12, levels, &mut Pcg64Mcg::seed_from_u64(7)).unwrap();
        let y: Vec<f64> = d
            .points
            .iter()
            .map(|p| p.iter().zip(&c).map(|(v, c)| c * v.num().unwrap()).sum())
            .collect();
        let ix = estimate::morris_indices(&d, &y).unwrap();
        for j in 0..4 {
            let e = c[j] * width[j];
            assert!((ix[j].mu - e).abs() < 1e-9, "{j}: {:?}", ix[j]);
            assert!((ix[j].mu_star - e.abs()).abs() < 1e-9, "{j}: {:?}", ix[j]);
            assert!(ix[j].sigma.abs() < 1e-9, "{j}: {:?}", ix[j]);
            assert_eq!(ix[j].r, 12);
        }
    }
}

#[test]
fn morris_ranks_the_gfunction_factors_by_importance() {
    // The g-function's factors matter less as a_i grows (0, 1, 4.5, 9, then 99 four times);
    // mu* orders them so, and interactions make sigma > 0 for the important ones.
    let g = GFunction::default();
    let (_, _, ix) = check_function(
        &g,
        Method::Morris {
            trajectories: 50,
            levels: 4,
        },
        0,
        3,
    )
    .unwrap();
    let m: Vec<f64> = ix.iter().map(|i| i.morris.unwrap().mu_star).collect();
    assert!(m[0] > m[1] && m[1] > m[2] && m[2] > m[3], "{m:?}");
    assert!(m[4..].iter().all(|&x| x < m[3]), "{m:?}");
    assert!(ix[0].morris.unwrap().sigma > 0.0);
}

#[test]
fn indices_of_an_output_that_does_not_vary_are_undefined() {
    let d = design::saltelli(vec![Factor::linear("a", 0.0, 1.0)], 64, 1).unwrap();
    let y = vec![2.0; d.len()];
    let ix = analyze(&d, &y, 50, 1).unwrap();
    assert!(ix[0].sobol.unwrap().s1.is_nan() && ix[0].sobol.unwrap().st_hi.is_nan());
    let row = crl_sensitivity::indices_rows("y", &d.factors, &ix);
    assert_eq!(row, "y,a,,,,,,,,,\n");
    // A sample has no indices, and outputs must match the design.
    let s = design::sobol_sample(vec![Factor::linear("a", 0.0, 1.0)], 8, 1).unwrap();
    assert!(analyze(&s, &[0.0; 8], 10, 1).is_err());
    assert!(analyze(&d, &[0.0; 3], 10, 1).is_err());
}

#[test]
fn designs_and_intervals_repeat_for_a_seed() {
    let m = Method::Sobol { samples: 128 };
    let a = check_function(&Ishigami::default(), m, 100, 5).unwrap();
    let b = check_function(&Ishigami::default(), m, 100, 5).unwrap();
    assert_eq!(a.0, b.0);
    assert_eq!(a.2, b.2);
    let c = check_function(&Ishigami::default(), m, 100, 6).unwrap();
    assert_ne!(a.0, c.0);
}
