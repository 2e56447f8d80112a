//! Properties of the metrics: in range, and unchanged when the two players are swapped.

use crl_metrics::*;
use proptest::prelude::*;

fn code(i: u8) -> Code {
    [Code::A, Code::B, Code::T][i as usize % 3]
}

fn swap(c: Code) -> Code {
    match c {
        Code::A => Code::B,
        Code::B => Code::A,
        Code::T => Code::T,
    }
}

proptest! {
    #[test]
    fn metrics_in_range_and_symmetric(seq in prop::collection::vec(0u8..3, 0..80), dir in prop::collection::vec(0u8..3, 0..80)) {
        let n = seq.len().min(dir.len());
        let out: Vec<Code> = seq[..n].iter().map(|&i| code(i)).collect();
        let dr: Vec<Code> = dir[..n].iter().map(|&i| code(i)).collect();
        let n1 = out.iter().filter(|c| **c == Code::A).count();
        let n2 = out.iter().filter(|c| **c == Code::B).count();
        let f = fairness(n1, n2);
        prop_assert!((0.0..=1.0).contains(&f));
        prop_assert_eq!(f, fairness(n2, n1));
        if n > 0 {
            let points = (n1 + n2) as f64 * 5.0;
            let e = efficiency(points, 4.0, 1.0, n);
            prop_assert!((0.0..=1.0).contains(&e));
        }
        let s = surprisals(&out);
        prop_assert_eq!(s.len(), n.saturating_sub(3));
        for v in &s {
            // Smallest possible: -log2((c + 1/3) / (c + 1)) > 0; largest: -log2((1/3) / (n + 1)).
            prop_assert!(v.is_finite() && *v > 0.0 && *v <= ((n as f64 + 1.0) * 3.0).log2() + 1e-12);
        }
        let st = DyadStability::new(&out, &dr);
        let swapped = DyadStability::new(&out.iter().map(|c| swap(*c)).collect::<Vec<_>>(), &dr.iter().map(|c| swap(*c)).collect::<Vec<_>>());
        prop_assert_eq!(st.encoding, swapped.encoding);
        for (a, b) in st.values.iter().zip(&swapped.values) {
            prop_assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn rank_tests_stay_in_range(a in prop::collection::vec(0.0f64..10.0, 1..30), b in prop::collection::vec(0.0f64..10.0, 1..30)) {
        let mw = stats::mann_whitney(&a, &b);
        prop_assert!((0.0..=1.0).contains(&mw.p));
        prop_assert!(mw.statistic >= 0.0 && mw.statistic <= (a.len() * b.len()) as f64);
        let kw = stats::kruskal_wallis(&[&a, &b]);
        prop_assert!(kw.p.is_nan() || (0.0..=1.0).contains(&kw.p));
    }
}
