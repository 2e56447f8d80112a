//! Factor spaces: what each factor of a design may take, and the map from the unit interval
//! onto it.
//!
//! Every design is built in the unit hypercube `[0, 1)^k`; a [`Factor`] turns one unit
//! coordinate into a value: linearly or log-uniformly within a range, or by equal strata onto a
//! list of discrete values (the values as text, e.g. what follows `KEY=` on a command line).

use serde::{Deserialize, Serialize};

use crate::SensitivityError;

/// How a factor's unit coordinate becomes a value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scale {
    /// `lo + u (hi - lo)`.
    Linear {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// `lo (hi / lo)^u`: uniform in `ln x`; needs `0 < lo < hi`.
    Log {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Value `floor(u n)` of `n` values (each a stratum of width `1/n`).
    Discrete(Vec<String>),
}

/// One factor: a name (for the model studies, a `--set` key) and its scale.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Factor {
    /// Name, e.g. `reactive.avoid.k`.
    pub name: String,
    /// Its values.
    pub scale: Scale,
}

/// A factor's value at one design point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// A number (linear and log factors, and numbers of an imported file).
    Num(f64),
    /// One of a discrete factor's values.
    Text(String),
}

impl Value {
    /// The value as text: numbers in Rust's shortest round-trip form.
    pub fn text(&self) -> String {
        match self {
            Value::Num(x) => format!("{x}"),
            Value::Text(s) => s.clone(),
        }
    }
    /// The number, if the value is one (a discrete value that parses as a number counts).
    pub fn num(&self) -> Option<f64> {
        match self {
            Value::Num(x) => Some(*x),
            Value::Text(s) => s.trim().parse().ok(),
        }
    }
}

impl Factor {
    /// A linear factor on `[lo, hi]`.
    pub fn linear(name: impl Into<String>, lo: f64, hi: f64) -> Self {
        Self {
            name: name.into(),
            scale: Scale::Linear { lo, hi },
        }
    }
    /// A log-uniform factor on `[lo, hi]`.
    pub fn log(name: impl Into<String>, lo: f64, hi: f64) -> Self {
        Self {
            name: name.into(),
            scale: Scale::Log { lo, hi },
        }
    }
    /// A discrete factor.
    pub fn discrete<S: Into<String>>(name: impl Into<String>, values: Vec<S>) -> Self {
        Self {
            name: name.into(),
            scale: Scale::Discrete(values.into_iter().map(Into::into).collect()),
        }
    }

    /// Check the scale: finite ends, `lo < hi` (and `lo > 0` for log), a non-empty list of
    /// distinct values.
    pub fn validate(&self) -> Result<(), SensitivityError> {
        let bad = |reason: String| {
            Err(SensitivityError::Factor {
                factor: self.name.clone(),
                reason,
            })
        };
        if self.name.trim().is_empty() {
            return bad("the factor has no name".into());
        }
        match &self.scale {
            Scale::Linear { lo, hi } | Scale::Log { lo, hi } => {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return bad(format!("range [{lo}, {hi}]: need finite lo < hi"));
                }
                if matches!(self.scale, Scale::Log { .. }) && *lo <= 0.0 {
                    return bad(format!("log range [{lo}, {hi}]: need 0 < lo"));
                }
            }
            Scale::Discrete(v) => {
                if v.is_empty() {
                    return bad("an empty list of values".into());
                }
                for (i, a) in v.iter().enumerate() {
                    if v[..i].contains(a) {
                        return bad(format!("value `{a}` is listed twice"));
                    }
                }
            }
        }
        Ok(())
    }

    /// The value at unit coordinate `u` (clamped to `[0, 1]`).
    pub fn value(&self, u: f64) -> Value {
        let u = u.clamp(0.0, 1.0);
        match &self.scale {
            Scale::Linear { lo, hi } => Value::Num(lo + u * (hi - lo)),
            // The ends exactly (exp(ln hi) may miss hi by a rounding).
            Scale::Log { lo, .. } if u == 0.0 => Value::Num(*lo),
            Scale::Log { hi, .. } if u == 1.0 => Value::Num(*hi),
            Scale::Log { lo, hi } => Value::Num((lo.ln() + u * (hi.ln() - lo.ln())).exp()),
            Scale::Discrete(v) => {
                let i = ((u * v.len() as f64) as usize).min(v.len() - 1);
                Value::Text(v[i].clone())
            }
        }
    }

    /// Whether `x` is a value this factor can take (within the range, or in the list; a number
    /// matches a discrete value that parses to the same number).
    pub fn admits(&self, x: &Value) -> bool {
        match &self.scale {
            Scale::Linear { lo, hi } | Scale::Log { lo, hi } => {
                x.num().is_some_and(|v| *lo <= v && v <= *hi)
            }
            Scale::Discrete(v) => v.iter().any(|a| {
                *a == x.text()
                    || matches!((a.trim().parse::<f64>(), x.num()), (Ok(p), Some(q)) if p == q)
            }),
        }
    }

    /// As [`Factor::admits`], returning the value in this factor's own spelling (a discrete
    /// factor's list entry).
    pub fn canonical(&self, x: &Value) -> Option<Value> {
        if !self.admits(x) {
            return None;
        }
        match &self.scale {
            Scale::Discrete(v) => v
                .iter()
                .find(|a| {
                    **a == x.text()
                        || matches!((a.trim().parse::<f64>(), x.num()), (Ok(p), Some(q)) if p == q)
                })
                .map(|a| Value::Text(a.clone())),
            _ => x.num().map(Value::Num),
        }
    }

    /// What the factor allows, for messages: `[lo, hi]` or the list.
    pub fn allowed(&self) -> String {
        match &self.scale {
            Scale::Linear { lo, hi } => format!("a number in [{lo}, {hi}]"),
            Scale::Log { lo, hi } => format!("a number in [{lo}, {hi}] (log scale)"),
            Scale::Discrete(v) => format!("one of {}", v.join(", ")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_map_the_unit_interval() {
        let f = Factor::linear("a", 2.0, 6.0);
        assert_eq!(f.value(0.0), Value::Num(2.0));
        assert_eq!(f.value(0.25), Value::Num(3.0));
        assert_eq!(f.value(1.0), Value::Num(6.0));
        let g = Factor::log("b", 1.0, 16.0);
        // ln-uniform: u = 1/2 is the geometric mean.
        assert!((g.value(0.5).num().unwrap() - 4.0).abs() < 1e-12);
        assert!((g.value(0.25).num().unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(g.value(1.0), Value::Num(16.0));
        assert_eq!(Factor::log("e", 2.0, 8.0).value(1.0), Value::Num(8.0));
        assert_eq!(g.value(0.0), Value::Num(1.0));
        let d = Factor::discrete("c", vec!["x", "y", "z"]);
        assert_eq!(d.value(0.0).text(), "x");
        assert_eq!(d.value(0.3333).text(), "x");
        assert_eq!(d.value(0.3334).text(), "y");
        assert_eq!(d.value(0.9999).text(), "z");
        assert_eq!(d.value(1.0).text(), "z");
    }

    #[test]
    fn validation_and_admission() {
        assert!(Factor::linear("a", 1.0, 1.0).validate().is_err());
        assert!(Factor::log("a", 0.0, 1.0).validate().is_err());
        assert!(Factor::linear("a", 0.0, f64::NAN).validate().is_err());
        assert!(Factor::discrete::<&str>("a", vec![]).validate().is_err());
        assert!(Factor::discrete("a", vec!["x", "x"]).validate().is_err());
        assert!(Factor::linear("", 0.0, 1.0).validate().is_err());
        let d = Factor::discrete("c", vec!["2", "4", "tie"]);
        assert!(d.validate().is_ok());
        assert_eq!(d.canonical(&Value::Num(4.0)), Some(Value::Text("4".into())));
        assert_eq!(
            d.canonical(&Value::Text("tie".into())),
            Some(Value::Text("tie".into()))
        );
        assert!(!d.admits(&Value::Num(3.0)));
        let f = Factor::linear("a", 2.0, 6.0);
        assert!(f.admits(&Value::Num(6.0)));
        assert!(!f.admits(&Value::Num(6.5)));
        assert!(!f.admits(&Value::Text("x".into())));
    }
}
