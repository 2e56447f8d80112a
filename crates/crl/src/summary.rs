//! `summary.json`: the conditions' metrics and the statistical tests, in a stable schema, and the
//! readable table printed after a run.

use std::path::Path;

use crl_metrics::MeanSe;
use crl_metrics::stats::{kruskal_wallis, mann_whitney};
use serde::Serialize;

use crate::config::ConditionSection;
use crate::score::ConditionAccumulator;

/// Payoffs as written.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PayoffJson {
    /// High spot.
    pub high: f64,
    /// Low spot.
    pub low: f64,
}

/// One condition in `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConditionSummary {
    /// Condition name.
    pub name: String,
    /// `crl`, `td-learning`, `reactive-only`, `adaptive-only`, `human`, or a learner's name.
    pub model: String,
    /// `ballistic` or `dynamic`.
    pub mode: String,
    /// Payoffs.
    pub payoff: PayoffJson,
    /// Rounds per dyad (the most any dyad played, for humans).
    pub rounds: u32,
    /// Dyads.
    pub dyads: u32,
    /// Over dyads.
    pub efficiency: MeanSe,
    /// Over dyads.
    pub fairness: MeanSe,
    /// Over all kept surprisal values pooled.
    pub stability: MeanSe,
    /// Over agents.
    pub adaptive_reliance: MeanSe,
    /// Replays (timeout policy `replay`).
    pub replays: u64,
    /// Counted rounds ending by timeout.
    pub timeouts: u64,
    /// Dyads whose stability was kept in the direction encoding.
    pub direction_encoding_dyads: usize,
}

/// One statistical test in `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TestEntry {
    /// `efficiency`, `fairness`, `stability` or `adaptive_reliance`.
    pub metric: String,
    /// `kruskal-wallis` or `mann-whitney`.
    pub test: String,
    /// Condition names, in order (U is of the first).
    pub groups: Vec<String>,
    /// H or U.
    pub statistic: f64,
    /// p-value.
    pub p: f64,
}

/// The whole `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Experiment name.
    pub experiment: String,
    /// Experiment seed.
    pub seed: u64,
    /// How standard errors are computed.
    pub se_definition: String,
    /// Conditions in file order, then human conditions.
    pub conditions: Vec<ConditionSummary>,
    /// Tests.
    pub tests: Vec<TestEntry>,
}

/// Metric names and how to pull their samples out of an accumulator.
pub const METRICS: [&str; 4] = ["efficiency", "fairness", "stability", "adaptive_reliance"];

/// The sample of `metric` in `acc`.
pub fn sample<'a>(acc: &'a ConditionAccumulator, metric: &str) -> &'a [f64] {
    match metric {
        "efficiency" => &acc.efficiency,
        "fairness" => &acc.fairness,
        "stability" => &acc.stability,
        _ => &acc.reliance,
    }
}

impl Summary {
    /// A summary with no tests yet.
    pub fn new(experiment: &str, seed: u64, conditions: Vec<ConditionSummary>) -> Self {
        Self {
            experiment: experiment.to_owned(),
            seed,
            se_definition: "population standard deviation (ddof 0) / sqrt(n), as in Hawkins & Goldstone's analysis".into(),
            conditions,
            tests: Vec::new(),
        }
    }

    /// Kruskal-Wallis over a set of groups for every metric that has data in each.
    pub fn add_kruskal(
        &mut self,
        names: &[&str],
        accs: &[&ConditionAccumulator],
        metrics: &[&str],
    ) {
        if names.len() < 2 {
            return;
        }
        for m in metrics {
            let groups: Vec<&[f64]> = accs.iter().map(|a| sample(a, m)).collect();
            if groups.iter().any(|g| g.is_empty()) {
                continue;
            }
            let r = kruskal_wallis(&groups);
            self.tests.push(TestEntry {
                metric: m.to_string(),
                test: "kruskal-wallis".into(),
                groups: names.iter().map(|s| s.to_string()).collect(),
                statistic: r.statistic,
                p: r.p,
            });
        }
    }

    /// Mann-Whitney of two groups for every metric that has data in both.
    pub fn add_mann_whitney(
        &mut self,
        a: (&str, &ConditionAccumulator),
        b: (&str, &ConditionAccumulator),
        metrics: &[&str],
    ) {
        for m in metrics {
            let (x, y) = (sample(a.1, m), sample(b.1, m));
            if x.is_empty() || y.is_empty() {
                continue;
            }
            let r = mann_whitney(x, y);
            self.tests.push(TestEntry {
                metric: m.to_string(),
                test: "mann-whitney".into(),
                groups: vec![a.0.to_string(), b.0.to_string()],
                statistic: r.statistic,
                p: r.p,
            });
        }
    }

    /// The model's own tests: Kruskal-Wallis over all its conditions, and ballistic vs dynamic
    /// Mann-Whitney for every pair of conditions with the same payoffs and different modes.
    pub fn add_model_tests(&mut self, conds: &[ConditionSection], accs: &[ConditionAccumulator]) {
        let names: Vec<&str> = conds.iter().map(|c| c.name.as_str()).collect();
        let refs: Vec<&ConditionAccumulator> = accs.iter().collect();
        self.add_kruskal(&names, &refs, &METRICS);
        for (i, a) in conds.iter().enumerate() {
            for (j, b) in conds.iter().enumerate() {
                if a.payoff == b.payoff
                    && a.model.mode() == crl_game::Mode::Ballistic
                    && b.model.mode() == crl_game::Mode::Dynamic
                {
                    self.add_mann_whitney((&a.name, &accs[i]), (&b.name, &accs[j]), &METRICS);
                }
            }
        }
    }

    /// Write `summary.json` (atomically: a temporary file renamed into place).
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let mut text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        text.push('\n');
        crate::run::write_all(&dir.join("summary.json"), text.as_bytes())
    }

    /// A readable table of the conditions.
    pub fn table(&self) -> String {
        let f = |m: &MeanSe| {
            if m.n == 0 {
                "-".to_string()
            } else {
                format!("{:.3} ± {:.3}", m.mean, m.se)
            }
        };
        let mut s = format!(
            "{:<22} {:<14} {:<10} {:>6} {:>6} {:>15} {:>15} {:>15} {:>15}\n",
            "condition",
            "model",
            "mode",
            "payoff",
            "dyads",
            "efficiency",
            "fairness",
            "stability",
            "reliance"
        );
        for c in &self.conditions {
            s += &format!(
                "{:<22} {:<14} {:<10} {:>6} {:>6} {:>15} {:>15} {:>15} {:>15}\n",
                c.name,
                c.model,
                c.mode,
                format!("{}-{}", c.payoff.high, c.payoff.low),
                c.dyads,
                f(&c.efficiency),
                f(&c.fairness),
                f(&c.stability),
                f(&c.adaptive_reliance)
            );
        }
        s += "mean ± SE (population std / sqrt(n)); stability in bits (lower is more stable)\n";
        s
    }
}
