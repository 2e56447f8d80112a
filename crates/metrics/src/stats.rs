//! Rank tests for comparing conditions (as in Hawkins & Goldstone's analysis), computed as scipy computes them so that
//! numbers match the usual analysis scripts.
//!
//! - [`kruskal_wallis`]: H with the tie correction, p from chi-squared with `groups - 1` degrees
//!   of freedom (`scipy.stats.kruskal`).
//! - [`mann_whitney`]: two-sided, normal approximation with tie and continuity corrections,
//!   reporting U of the first group (`scipy.stats.mannwhitneyu(..., method="asymptotic")`).
//!
//! The distributions come from statrs. The rank statistics are written here rather than taken
//! from statrs because we need U of the first group with scipy's exact correction terms and a
//! defined answer for degenerate input (all values equal), documented below.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF, Normal};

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
}
