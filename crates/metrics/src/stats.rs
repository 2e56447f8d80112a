//! Rank tests for comparing conditions (as in Hawkins & Goldstone's analysis), computed as scipy computes them so that
//! numbers match the usual analysis scripts.
//!
//! - [`kruskal_wallis`]: H with the tie correction, p from chi-squared with `groups - 1` degrees
//!   of freedom (`scipy.stats.kruskal`).
//! - [`mann_whitney`]: two-sided, normal approximation with tie and continuity corrections,
//!   reporting U of the first group (`scipy.stats.mannwhitneyu(..., method="asymptotic")`).
//! - [`cliffs_delta`]: Cliff's delta, the effect size of a Mann-Whitney comparison, with
//!   Cliff's asymmetric confidence interval (as R's `effsize::cliff.delta` computes it by
//!   default).
//! - [`holm`]: Holm's step-down adjustment of a family of p-values (`p.adjust(p, "holm")` in R).
//!
//! The distributions come from statrs. The rank statistics are written here rather than taken
//! from statrs because we need U of the first group with scipy's exact correction terms and a
//! defined answer for degenerate input (all values equal), documented below.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF, Normal, StudentsT};

/// Which test a [`TestResult`] is of, as named in outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TestKind {
    /// [`kruskal_wallis`].
    KruskalWallis,
    /// [`mann_whitney`].
    MannWhitney,
}

impl TestKind {
    /// The name as written in outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            TestKind::KruskalWallis => "kruskal-wallis",
            TestKind::MannWhitney => "mann-whitney",
        }
    }
}

/// A test's statistic and p-value.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TestResult {
    /// H for Kruskal-Wallis, U of the first group for Mann-Whitney.
    pub statistic: f64,
    /// p-value in `[0, 1]`; NaN when the test is undefined (see each function).
    pub p: f64,
}

/// Average ranks (1-based) of the pooled values and the tie term `sum(t^3 - t)` over tie groups.
fn rank(pooled: &[f64]) -> (Vec<f64>, f64) {
    let mut idx: Vec<usize> = (0..pooled.len()).collect();
    idx.sort_by(|&a, &b| pooled[a].total_cmp(&pooled[b]));
    let mut ranks = vec![0.0; pooled.len()];
    let mut ties = 0.0;
    let mut i = 0;
    while i < idx.len() {
        let mut j = i + 1;
        while j < idx.len() && pooled[idx[j]] == pooled[idx[i]] {
            j += 1;
        }
        // positions i..j (0-based) share the average of ranks i+1..=j
        let avg = (i + 1 + j) as f64 / 2.0;
        for &k in &idx[i..j] {
            ranks[k] = avg;
        }
        let t = (j - i) as f64;
        ties += t * t * t - t;
        i = j;
    }
    (ranks, ties)
}

/// Kruskal-Wallis H test, tie-corrected, p from chi-squared with `groups - 1` degrees of freedom.
///
/// Needs at least two non-empty groups; otherwise, or when every value is equal (H undefined),
/// the statistic and p are NaN.
pub fn kruskal_wallis(groups: &[&[f64]]) -> TestResult {
    let nan = TestResult {
        statistic: f64::NAN,
        p: f64::NAN,
    };
    if groups.len() < 2 || groups.iter().any(|g| g.is_empty()) {
        return nan;
    }
    let pooled: Vec<f64> = groups.iter().flat_map(|g| g.iter().copied()).collect();
    let n = pooled.len() as f64;
    let (ranks, ties) = rank(&pooled);
    let mut h = 0.0;
    let mut start = 0;
    for g in groups {
        let r: f64 = ranks[start..start + g.len()].iter().sum();
        h += r * r / g.len() as f64;
        start += g.len();
    }
    h = 12.0 / (n * (n + 1.0)) * h - 3.0 * (n + 1.0);
    let correction = 1.0 - ties / (n * n * n - n);
    if correction <= 0.0 {
        return nan;
    }
    h /= correction;
    let df = (groups.len() - 1) as f64;
    let p = ChiSquared::new(df).map(|d| d.sf(h)).unwrap_or(f64::NAN);
    TestResult { statistic: h, p }
}

/// Two-sided Mann-Whitney U test, normal approximation with tie and continuity corrections.
///
/// Returns U of the first sample, `U1 = R1 - n1 (n1 + 1) / 2`. With
/// `mu = n1 n2 / 2` and `sigma^2 = n1 n2 / 12 * ((n + 1) - sum(t^3 - t) / (n (n - 1)))`,
/// `z = (|U1 - mu| - 1/2) / sigma` and `p = min(1, 2 sf(z))`. Empty samples give NaN; when every
/// value is equal (`sigma = 0`) p is 1, since the samples cannot be told apart.
pub fn mann_whitney(a: &[f64], b: &[f64]) -> TestResult {
    if a.is_empty() || b.is_empty() {
        return TestResult {
            statistic: f64::NAN,
            p: f64::NAN,
        };
    }
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    let pooled: Vec<f64> = a.iter().chain(b).copied().collect();
    let n = n1 + n2;
    let (ranks, ties) = rank(&pooled);
    let r1: f64 = ranks[..a.len()].iter().sum();
    let u1 = r1 - n1 * (n1 + 1.0) / 2.0;
    let mu = n1 * n2 / 2.0;
    let var = n1 * n2 / 12.0 * ((n + 1.0) - ties / (n * (n - 1.0)));
    if var <= 0.0 {
        return TestResult {
            statistic: u1,
            p: 1.0,
        };
    }
    let z = ((u1 - mu).abs() - 0.5) / var.sqrt();
    let std_normal = Normal::new(0.0, 1.0).expect("the standard normal is valid");
    let p = (2.0 * std_normal.sf(z)).min(1.0);
    TestResult { statistic: u1, p }
}

/// Confidence level of the intervals of [`cliffs_delta`] in outputs.
pub const CI_LEVEL: f64 = 0.95;

/// Cliff's delta of two samples with its confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CliffsDelta {
    /// `P(a > b) - P(a < b)` over all pairs, in `[-1, 1]`; positive when the first sample tends
    /// to be larger. Equal to the rank-biserial correlation `2 U1 / (n1 n2) - 1`.
    pub estimate: f64,
    /// Lower end of the interval; NaN when undefined (see [`cliffs_delta`]).
    pub ci_low: f64,
    /// Upper end of the interval; NaN when undefined.
    pub ci_high: f64,
    /// Confidence level of the interval.
    pub level: f64,
}

/// Cliff's delta of `a` against `b` with a `level` confidence interval.
///
/// With `d_ij = sign(a_i - b_j)`, `d` their mean, `d_i.` and `d_.j` the row and column means
/// and `SSR = sum (d_ij - d)^2`, the variance of `d` is Cliff's (1993) unbiased estimate
/// `s^2 = (n2^2 sum (d_i. - d)^2 + n1^2 sum (d_.j - d)^2 - SSR) / (n1 n2 (n1 - 1) (n2 - 1))`,
/// kept at least `(1 - d^2) / (n1 n2 - 1)` (Cliff's lower bound, so it is never negative).
/// The interval is Cliff's asymmetric one (Feng & Cliff 2004), with `z` the Student t quantile
/// of `n1 + n2 - 2` degrees of freedom:
/// `(d - d^3 -+ z s sqrt((1 - d^2)^2 + z^2 s^2)) / (1 - d^2 + z^2 s^2)`. These are the defaults
/// of R's `effsize::cliff.delta` (`use.unbiased = TRUE, use.normal = FALSE`), except the lower
/// bound on the variance, which effsize does not apply.
///
/// Empty samples give NaN throughout. The interval is NaN when a sample has fewer than two
/// values, and when the samples are completely separated (`|d| = 1`: every `d_ij` is the same
/// sign, the variance estimate is 0 and the interval's formula is 0 / 0).
/// Runs in `O((n1 + n2) log(n1 + n2))` (sorting and binary search, no dominance matrix), so
/// the pooled windows of a large run cost little.
pub fn cliffs_delta(a: &[f64], b: &[f64], level: f64) -> CliffsDelta {
    let undefined = CliffsDelta {
        estimate: f64::NAN,
        ci_low: f64::NAN,
        ci_high: f64::NAN,
        level,
    };
    if a.is_empty() || b.is_empty() {
        return undefined;
    }
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    let sorted = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v
    };
    let (sa, sb) = (sorted(a), sorted(b));
    // (#other below x, #other above x) for x against a sorted sample.
    let split = |x: f64, other: &[f64]| {
        let below = other.partition_point(|&y| y < x);
        let not_above = other.partition_point(|&y| y <= x);
        (below as f64, (other.len() - not_above) as f64)
    };
    let mut rows = Vec::with_capacity(a.len());
    let mut untied = 0.0;
    for &x in a {
        let (below, above) = split(x, &sb);
        rows.push((below - above) / n2);
        untied += below + above;
    }
    let cols: Vec<f64> = b
        .iter()
        .map(|&y| {
            let (below, above) = split(y, &sa);
            (above - below) / n1
        })
        .collect();
    let d = rows.iter().sum::<f64>() / n1;
    let estimate = CliffsDelta {
        estimate: d,
        ..undefined
    };
    if a.len() < 2 || b.len() < 2 || d.abs() >= 1.0 {
        return estimate;
    }
    let ss = |v: &[f64]| v.iter().map(|x| (x - d) * (x - d)).sum::<f64>();
    // sum (d_ij - d)^2 = (untied pairs) - n1 n2 d^2, since d_ij^2 is 1 off ties and sum d_ij = n1 n2 d.
    let ssr = untied - n1 * n2 * d * d;
    let unbiased =
        (n2 * n2 * ss(&rows) + n1 * n1 * ss(&cols) - ssr) / (n1 * n2 * (n1 - 1.0) * (n2 - 1.0));
    let s2 = unbiased.max((1.0 - d * d) / (n1 * n2 - 1.0));
    let z = StudentsT::new(0.0, 1.0, n1 + n2 - 2.0)
        .map(|t| t.inverse_cdf(1.0 - (1.0 - level) / 2.0))
        .unwrap_or(f64::NAN);
    let (centre, half) = (
        d - d * d * d,
        z * s2.sqrt() * ((1.0 - d * d).powi(2) + z * z * s2).sqrt(),
    );
    let denom = 1.0 - d * d + z * z * s2;
    CliffsDelta {
        ci_low: (centre - half) / denom,
        ci_high: (centre + half) / denom,
        ..estimate
    }
}

/// Holm's (1979) step-down adjustment of a family of p-values, in the order given.
///
/// With the `m` p-values sorted, `p_(1) <= ... <= p_(m)`, the adjusted `p_(k)` is
/// `max over j <= k of min(1, (m - j + 1) p_(j))`: rejecting where the adjusted p is below
/// `alpha` keeps the family-wise error rate at `alpha`. A NaN p (an undefined test) is not a
/// member of the family: it stays NaN and does not count in `m`.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running: f64 = 0.0;
    for (k, &i) in order.iter().enumerate() {
        running = running.max(((m - k) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() < tol, "{a} != {b}");
    }

    #[test]
    fn ranks_average_ties() {
        let (r, t) = rank(&[3.0, 1.0, 3.0, 2.0]);
        assert_eq!(r, vec![3.5, 1.0, 3.5, 2.0]);
        assert_eq!(t, 6.0);
    }

    #[test]
    fn kruskal_wallis_by_hand_without_ties() {
        // Groups {1,2,3}, {4,5,6}, {7,8,9}: rank sums 6, 15, 24, N = 9.
        // H = 12/(9*10) * (36/3 + 225/3 + 576/3) - 3*10 = 12/90 * 279 - 30 = 7.2
        let r = kruskal_wallis(&[&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0], &[7.0, 8.0, 9.0]]);
        close(r.statistic, 7.2, 1e-12);
        // chi-squared sf with 2 df is exp(-x/2).
        close(r.p, (-3.6f64).exp(), 1e-12);
    }

    #[test]
    fn kruskal_wallis_tie_correction_by_hand() {
        // {1, 2, 2}, {2, 3, 3}: pooled ranks 1, 3, 3, 3, 5.5, 5.5. R1 = 7, R2 = 14, N = 6.
        // H0 = 12/42 * (49/3 + 196/3) - 21 = 12/42 * 81.6667 - 21 = 2.3333...
        // ties: t=3 -> 24, t=2 -> 6; C = 1 - 30/210 = 6/7; H = 2.3333 * 7/6 = 2.7222...
        let r = kruskal_wallis(&[&[1.0, 2.0, 2.0], &[2.0, 3.0, 3.0]]);
        let h0 = 12.0 / 42.0 * (49.0 / 3.0 + 196.0 / 3.0) - 21.0;
        close(r.statistic, h0 * 7.0 / 6.0, 1e-12);
        assert!(kruskal_wallis(&[&[1.0, 1.0], &[1.0]]).statistic.is_nan());
        assert!(kruskal_wallis(&[&[1.0, 2.0]]).p.is_nan());
    }

    #[test]
    fn mann_whitney_by_hand() {
        // a = {1, 2, 3}, b = {4, 5, 6, 7}: R1 = 6, U1 = 0, mu = 6, var = 12/12 * 8 = 8.
        // z = (6 - 0.5) / sqrt(8); p = 2 * sf(z).
        let r = mann_whitney(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0, 7.0]);
        close(r.statistic, 0.0, 1e-12);
        let z = 5.5 / 8f64.sqrt();
        let sf = Normal::new(0.0, 1.0).unwrap().sf(z);
        close(r.p, 2.0 * sf, 1e-12);
        // Swapping the groups reports U of the new first group: n1 n2 - U.
        let r2 = mann_whitney(&[4.0, 5.0, 6.0, 7.0], &[1.0, 2.0, 3.0]);
        close(r2.statistic, 12.0, 1e-12);
        close(r2.p, r.p, 1e-12);
        // Identical samples: p = 1.
        assert_eq!(mann_whitney(&[1.0, 1.0], &[1.0, 1.0]).p, 1.0);
    }

    #[test]
    fn agree_with_scipy_on_tied_samples() {
        // scipy.stats.kruskal(a, b, c) and
        // scipy.stats.mannwhitneyu(x, y, alternative="two-sided", method="asymptotic") (scipy 1.x).
        let a = [2.9, 3.0, 2.5, 2.6, 3.2, 3.0, 2.5];
        let b = [3.8, 2.7, 4.0, 2.4, 3.0];
        let c = [2.8, 3.4, 3.7, 2.2, 2.0, 3.4];
        let r = kruskal_wallis(&[&a, &b, &c]);
        close(r.statistic, 0.7997725362211358, 1e-12);
        close(r.p, 0.6703962871364392, 1e-12);
        let x = [19.0, 22.0, 16.0, 29.0, 24.0, 22.0];
        let y = [20.0, 11.0, 17.0, 12.0, 16.0, 17.0, 11.0];
        let r = mann_whitney(&x, &y);
        close(r.statistic, 37.5, 1e-12);
        close(r.p, 0.021540306163080523, 1e-12);
    }

    #[test]
    fn cliffs_delta_of_a_hand_made_pair_of_samples() {
        // The example of R's effsize tests: treatment against control.
        let t = [10.0, 10.0, 20.0, 20.0, 20.0, 30.0, 30.0, 30.0, 40.0, 50.0];
        let c = [10.0, 20.0, 30.0, 40.0, 40.0, 50.0];
        // Dominance by hand, each row of t against c (10 20 30 40 40 50), and its sum:
        // 10 (twice): 0 - - - - - (-5); 20 (three times): + 0 - - - - (-3);
        // 30 (three times): + + 0 - - - (-1); 40: + + + 0 0 - (+2); 50: + + + + + 0 (+5).
        // Sum -10 - 9 - 3 + 2 + 5 = -15 over 60 pairs: d = -0.25.
        let r = cliffs_delta(&t, &c, 0.95);
        close(r.estimate, -0.25, 1e-12);
        let u = mann_whitney(&t, &c).statistic;
        close(r.estimate, 2.0 * u / 60.0 - 1.0, 1e-12);
        // By hand with fractions: sum (d_i. - d)^2 = 173/72, sum (d_.j - d)^2 = 447/200,
        // SSR = (60 - 9 ties) - 60/16 = 181/4, so
        // s^2 = (36 * 173/72 + 100 * 447/200 - 181/4) / (60 * 9 * 5) = 353/3600.
        let s2: f64 = 353.0 / 3600.0;
        let z = StudentsT::new(0.0, 1.0, 14.0).unwrap().inverse_cdf(0.975);
        let d: f64 = -0.25;
        let half = z * s2.sqrt() * ((1.0 - d * d).powi(2) + z * z * s2).sqrt();
        let denom = 1.0 - d * d + z * z * s2;
        close(r.ci_low, (d - d.powi(3) - half) / denom, 1e-12);
        close(r.ci_high, (d - d.powi(3) + half) / denom, 1e-12);
        // And the interval effsize prints for this example (its documented output).
        close(r.ci_low, -0.7265846, 1e-7);
        close(r.ci_high, 0.3890062, 1e-7);
        assert_eq!(r.level, 0.95);
        // Swapping the samples flips the sign and the interval.
        let s = cliffs_delta(&c, &t, 0.95);
        close(s.estimate, 0.25, 1e-12);
        close(s.ci_low, -r.ci_high, 1e-12);
        close(s.ci_high, -r.ci_low, 1e-12);
    }

    #[test]
    fn cliffs_delta_at_the_edges() {
        // Completely separated: d = 1, interval undefined.
        let r = cliffs_delta(&[3.0, 4.0], &[1.0, 2.0], 0.95);
        assert_eq!(r.estimate, 1.0);
        assert!(r.ci_low.is_nan() && r.ci_high.is_nan());
        // All equal: d = 0; the unbiased estimate is 0 and Cliff's lower bound
        // (1 - 0) / (2 * 2 - 1) = 1/3 is used.
        let r = cliffs_delta(&[1.0, 1.0], &[1.0, 1.0], 0.95);
        assert_eq!(r.estimate, 0.0);
        let z = StudentsT::new(0.0, 1.0, 2.0).unwrap().inverse_cdf(0.975);
        let s2: f64 = 1.0 / 3.0;
        let half = z * s2.sqrt() * (1.0 + z * z * s2).sqrt();
        close(r.ci_high, half / (1.0 + z * z * s2), 1e-12);
        close(r.ci_low, -r.ci_high, 1e-12);
        assert!(r.ci_low > -1.0 && r.ci_high < 1.0);
        // One value in a sample: the estimate only.
        let r = cliffs_delta(&[2.0], &[1.0, 3.0], 0.95);
        assert_eq!(r.estimate, 0.0);
        assert!(r.ci_low.is_nan());
        assert!(cliffs_delta(&[], &[1.0], 0.95).estimate.is_nan());
    }

    #[test]
    fn holm_by_hand() {
        // Sorted: 0.005 * 4 = 0.02, 0.01 * 3 = 0.03, 0.03 * 2 = 0.06, 0.04 * 1 = 0.04 -> 0.06
        // (never below the step before). R: p.adjust(c(0.01, 0.04, 0.03, 0.005), "holm").
        let h = holm(&[0.01, 0.04, 0.03, 0.005]);
        for (a, b) in h.iter().zip([0.03, 0.06, 0.06, 0.02]) {
            close(*a, b, 1e-15);
        }
        // A NaN is no member of the family (m = 2 here): 0.2 * 2 = 0.4, then 0.6 * 1 = 0.6.
        let h = holm(&[0.6, f64::NAN, 0.2]);
        close(h[0], 0.6, 1e-15);
        assert!(h[1].is_nan());
        close(h[2], 0.4, 1e-15);
        // Capped at 1: 0.6 * 2 = 1.2 -> 1, and 0.7 never falls below it.
        assert_eq!(holm(&[0.7, 0.6]), vec![1.0, 1.0]);
        assert!(holm(&[]).is_empty());
    }

    proptest::proptest! {
        #[test]
        fn cliffs_delta_is_the_rank_biserial_correlation_and_its_interval_holds_it(
            a in proptest::collection::vec(0u8..6, 2..30),
            b in proptest::collection::vec(0u8..6, 2..30),
        ) {
            // Small integers, so that ties are common.
            let a: Vec<f64> = a.into_iter().map(f64::from).collect();
            let b: Vec<f64> = b.into_iter().map(f64::from).collect();
            let r = cliffs_delta(&a, &b, CI_LEVEL);
            let (n1, n2) = (a.len() as f64, b.len() as f64);
            let u = mann_whitney(&a, &b).statistic;
            proptest::prop_assert!((r.estimate - (2.0 * u / (n1 * n2) - 1.0)).abs() < 1e-12);
            let s = cliffs_delta(&b, &a, CI_LEVEL);
            proptest::prop_assert!((s.estimate + r.estimate).abs() < 1e-12);
            if r.estimate.abs() < 1.0 {
                proptest::prop_assert!(-1.0 <= r.ci_low && r.ci_low <= r.estimate);
                proptest::prop_assert!(r.estimate <= r.ci_high && r.ci_high <= 1.0);
                proptest::prop_assert!((s.ci_low + r.ci_high).abs() < 1e-12);
            } else {
                proptest::prop_assert!(r.ci_low.is_nan() && r.ci_high.is_nan());
            }
        }

        #[test]
        fn holm_never_lowers_a_p_and_keeps_their_order(
            p in proptest::collection::vec(0.0f64..1.0, 0..20),
        ) {
            let h = holm(&p);
            let m = p.len() as f64;
            for i in 0..p.len() {
                proptest::prop_assert!(p[i] <= h[i] && h[i] <= (m * p[i]).min(1.0));
                for j in 0..p.len() {
                    if p[i] < p[j] {
                        proptest::prop_assert!(h[i] <= h[j]);
                    }
                }
            }
        }
    }
}
