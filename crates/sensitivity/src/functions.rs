//! Test functions with analytic indices, to check the designs and estimators on their own.
//!
//! - Ishigami & Homma (1990): `f = sin x1 + a sin^2 x2 + b x3^4 sin x1`, `x_i ~ U(-pi, pi)`,
//!   here with `a = 7`, `b = 0.1`. Partial variances (Sobol' & Levitan 1999): `V1 = (1 + b pi^4
//!   / 5)^2 / 2`, `V2 = a^2 / 8`, `V13 = 8 b^2 pi^8 / 225`, `V = V1 + V2 + V13`; so
//!   `S = (V1, V2, 0) / V` and `ST = (V1 + V13, V2, V13) / V`.
//! - Sobol's g-function (Saltelli & Sobol' 1995): `f = prod (|4 x_i - 2| + a_i) / (1 + a_i)`,
//!   `x_i ~ U(0, 1)`; `V_i = 1 / (3 (1 + a_i)^2)`, `V = prod (1 + V_i) - 1`,
//!   `S_i = V_i / V`, `ST_i = V_i prod_{j != i} (1 + V_j) / V`.

use std::f64::consts::PI;

use crate::space::Factor;

/// A function of its factors' values with known first-order and total indices.
pub trait TestFunction {
    /// Its name on the command line.
    fn name(&self) -> &'static str;
    /// Its factors.
    fn factors(&self) -> Vec<Factor>;
    /// Its value at `x` (factor values, in factor order).
    fn eval(&self, x: &[f64]) -> f64;
    /// Analytic first-order indices.
    fn first_order(&self) -> Vec<f64>;
    /// Analytic total indices.
    fn total(&self) -> Vec<f64>;
}

/// The Ishigami function.
#[derive(Clone, Copy, Debug)]
pub struct Ishigami {
    /// `a` (7 in the usual benchmark).
    pub a: f64,
    /// `b` (0.1).
    pub b: f64,
}

impl Default for Ishigami {
    fn default() -> Self {
        Self { a: 7.0, b: 0.1 }
    }
}

impl Ishigami {
    fn parts(&self) -> (f64, f64, f64) {
        let (a, b) = (self.a, self.b);
        let v1 = (1.0 + b * PI.powi(4) / 5.0).powi(2) / 2.0;
        let v2 = a * a / 8.0;
        let v13 = 8.0 * b * b * PI.powi(8) / 225.0;
        (v1, v2, v13)
    }
}

impl TestFunction for Ishigami {
    fn name(&self) -> &'static str {
        "ishigami"
    }
    fn factors(&self) -> Vec<Factor> {
        (1..=3)
            .map(|i| Factor::linear(format!("x{i}"), -PI, PI))
            .collect()
    }
    fn eval(&self, x: &[f64]) -> f64 {
        x[0].sin() + self.a * x[1].sin().powi(2) + self.b * x[2].powi(4) * x[0].sin()
    }
    fn first_order(&self) -> Vec<f64> {
        let (v1, v2, v13) = self.parts();
        let v = v1 + v2 + v13;
        vec![v1 / v, v2 / v, 0.0]
    }
    fn total(&self) -> Vec<f64> {
        let (v1, v2, v13) = self.parts();
        let v = v1 + v2 + v13;
        vec![(v1 + v13) / v, v2 / v, v13 / v]
    }
}

/// Sobol's g-function.
#[derive(Clone, Debug)]
pub struct GFunction {
    /// The `a_i`: small is important (0: `V_i = 1/3`), large unimportant.
    pub a: Vec<f64>,
}

impl Default for GFunction {
    /// The usual eight factors, `a = (0, 1, 4.5, 9, 99, 99, 99, 99)` (Saltelli et al. 2010).
    fn default() -> Self {
        Self {
            a: vec![0.0, 1.0, 4.5, 9.0, 99.0, 99.0, 99.0, 99.0],
        }
    }
}

impl GFunction {
    fn partial(&self) -> Vec<f64> {
        self.a
            .iter()
            .map(|a| 1.0 / (3.0 * (1.0 + a).powi(2)))
            .collect()
    }
}

impl TestFunction for GFunction {
    fn name(&self) -> &'static str {
        "gfunction"
    }
    fn factors(&self) -> Vec<Factor> {
        (1..=self.a.len())
            .map(|i| Factor::linear(format!("x{i}"), 0.0, 1.0))
            .collect()
    }
    fn eval(&self, x: &[f64]) -> f64 {
        x.iter()
            .zip(&self.a)
            .map(|(x, a)| ((4.0 * x - 2.0).abs() + a) / (1.0 + a))
            .product()
    }
    fn first_order(&self) -> Vec<f64> {
        let vi = self.partial();
        let v = vi.iter().map(|x| 1.0 + x).product::<f64>() - 1.0;
        vi.iter().map(|x| x / v).collect()
    }
    fn total(&self) -> Vec<f64> {
        let vi = self.partial();
        let all = vi.iter().map(|x| 1.0 + x).product::<f64>();
        let v = all - 1.0;
        vi.iter().map(|x| x * all / (1.0 + x) / v).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ishigami_indices_match_the_published_values() {
        // Saltelli et al. (2008), Global Sensitivity Analysis: The Primer, table 4.1 (a = 7,
        // b = 0.1): S = 0.314, 0.442, 0; ST = 0.558, 0.442, 0.244.
        let f = Ishigami::default();
        let s = f.first_order();
        let t = f.total();
        for (x, e) in s.iter().zip([0.3139, 0.4424, 0.0]) {
            assert!((x - e).abs() < 1e-4, "{x} vs {e}");
        }
        for (x, e) in t.iter().zip([0.5576, 0.4424, 0.2437]) {
            assert!((x - e).abs() < 1e-4, "{x} vs {e}");
        }
        assert!((f.eval(&[0.0, PI / 2.0, 1.0]) - 7.0).abs() < 1e-12);
    }

    #[test]
    fn gfunction_indices_by_hand() {
        // One factor with a = 0: V1 = 1/3 = V, so S1 = ST1 = 1.
        let g = GFunction { a: vec![0.0] };
        assert!((g.first_order()[0] - 1.0).abs() < 1e-15);
        assert!((g.total()[0] - 1.0).abs() < 1e-15);
        // Two factors a = (0, 1): V1 = 1/3, V2 = 1/12, V = (4/3)(13/12) - 1 = 4/9;
        // S = (3/4, 3/16), ST1 = (1/3)(13/12)/(4/9) = 13/16, ST2 = (1/12)(4/3)/(4/9) = 1/4.
        let g = GFunction { a: vec![0.0, 1.0] };
        let s = g.first_order();
        let t = g.total();
        assert!((s[0] - 0.75).abs() < 1e-12 && (s[1] - 3.0 / 16.0).abs() < 1e-12);
        assert!((t[0] - 13.0 / 16.0).abs() < 1e-12 && (t[1] - 0.25).abs() < 1e-12);
        assert_eq!(g.eval(&[0.0, 0.5]), 1.0);
    }
}
