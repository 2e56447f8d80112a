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
    /// The learners of player 1 and player 2 (empty for humans).
    pub learners: Vec<String>,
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
    /// Timeouts with both bodies beyond the sensor range from both spots.
    pub escapes: u64,
    /// The other timeouts.
    pub standoffs: u64,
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

impl ConditionSummary {
    /// An entry with every metric taken from the condition's accumulator (replay and timeout
    /// counts included), so the model and the humans are summarised by the same code.
    #[allow(clippy::too_many_arguments)]
    pub fn from_acc(
        name: String,
        model: String,
        mode: String,
        learners: Vec<String>,
        payoff: PayoffJson,
        rounds: u32,
        dyads: u32,
        acc: &ConditionAccumulator,
    ) -> Self {
        let m = acc.metrics();
        Self {
            name,
            model,
            mode,
            learners,
            payoff,
            rounds,
            dyads,
            efficiency: m.efficiency,
            fairness: m.fairness,
            stability: m.stability,
            adaptive_reliance: m.adaptive_reliance,
            replays: acc.replays,
            timeouts: acc.timeouts,
            escapes: acc.escapes,
            standoffs: acc.standoffs,
            direction_encoding_dyads: acc.direction_kept,
        }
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
        for (i, c) in conds.iter().enumerate() {
            if let Some(b) = &c.baseline
                && let Some(j) = conds.iter().position(|o| &o.name == b)
            {
                self.add_mann_whitney((&c.name, &accs[i]), (b, &accs[j]), &METRICS);
            }
        }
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

    /// The human comparison: Kruskal-Wallis over the human groups, Mann-Whitney of each model
    /// condition against the human condition it names, and ballistic vs dynamic within the
    /// humans at each payoff.
    pub fn add_human_tests(
        &mut self,
        conds: &[ConditionSection],
        accs: &[ConditionAccumulator],
        humans: &[ConditionSummary],
        haccs: &[ConditionAccumulator],
    ) {
        let hnames: Vec<&str> = humans.iter().map(|h| h.name.as_str()).collect();
        let hrefs: Vec<&ConditionAccumulator> = haccs.iter().collect();
        self.add_kruskal(&hnames, &hrefs, &METRICS);
        for (c, acc) in conds.iter().zip(accs) {
            if let Some(h) = &c.human
                && let Some(j) = hnames.iter().position(|n| n == h)
            {
                self.add_mann_whitney((&c.name, acc), (h, &haccs[j]), &METRICS);
            }
        }
        for (i, a) in humans.iter().enumerate() {
            for (j, b) in humans.iter().enumerate() {
                if a.payoff == b.payoff && a.mode == "ballistic" && b.mode == "dynamic" {
                    self.add_mann_whitney((&a.name, &haccs[i]), (&b.name, &haccs[j]), &METRICS);
                }
            }
        }
    }

    fn condition(&self, name: &str) -> Option<&ConditionSummary> {
        self.conditions.iter().find(|c| c.name == name)
    }

    /// The readable Markdown report: conditions, model beside human, and every test.
    pub fn report(&self) -> String {
        let ms = |m: &MeanSe| {
            if m.n == 0 {
                "–".to_string()
            } else {
                format!("{:.3} ± {:.3} (n={})", m.mean, m.se, m.n)
            }
        };
        let pv = |p: f64| {
            if p.is_nan() {
                "–".to_string()
            } else if p == 0.0 {
                "< 1e-300".to_string()
            } else if p < 0.001 {
                format!("{p:.1e}")
            } else {
                format!("{p:.3}")
            }
        };
        let mut s = format!(
            "# {} (seed {})

",
            self.experiment, self.seed
        );
        s += "Mean ± standard error (population std / sqrt(n), as in Hawkins & Goldstone's analysis). ";
        s += "Efficiency and fairness: n = dyads; stability: n = pooled surprisal values (bits, lower is more stable); ";
        s += "adaptive reliance: n = agents.

## Conditions

";
        s += "| condition | model | mode | payoff | dyads | rounds | efficiency | fairness | stability | adaptive reliance |
";
        s += "|---|---|---|---|---|---|---|---|---|---|
";
        for c in &self.conditions {
            s += &format!(
                "| {} | {} | {} | {}-{} | {} | {} | {} | {} | {} | {} |
",
                c.name,
                c.model,
                c.mode,
                c.payoff.high,
                c.payoff.low,
                c.dyads,
                c.rounds,
                ms(&c.efficiency),
                ms(&c.fairness),
                ms(&c.stability),
                ms(&c.adaptive_reliance)
            );
        }
        s += &self.timeout_section();
        let pairs: Vec<&TestEntry> = self
            .tests
            .iter()
            .filter(|t| t.test == "mann-whitney")
            .collect();
        let mut seen: Vec<(String, String)> = Vec::new();
        for t in &pairs {
            let key = (t.groups[0].clone(), t.groups[1].clone());
            if seen.contains(&key) {
                continue;
            }
            seen.push(key.clone());
            s += &format!(
                "
## {} vs {}

Mann-Whitney U (two-sided, normal approximation, tie and continuity corrected; U of {}).

",
                key.0, key.1, key.0
            );
            s += &format!(
                "| metric | {} | {} | U | p |
|---|---|---|---|---|
",
                key.0, key.1
            );
            for u in pairs
                .iter()
                .filter(|u| u.groups[0] == key.0 && u.groups[1] == key.1)
            {
                let get = |name: &str| {
                    self.condition(name).map(|c| match u.metric.as_str() {
                        "efficiency" => c.efficiency,
                        "fairness" => c.fairness,
                        "stability" => c.stability,
                        _ => c.adaptive_reliance,
                    })
                };
                let (a, b) = (get(&key.0), get(&key.1));
                s += &format!(
                    "| {} | {} | {} | {:.1} | {} |
",
                    u.metric,
                    a.map(|m| ms(&m)).unwrap_or_default(),
                    b.map(|m| ms(&m)).unwrap_or_default(),
                    u.statistic,
                    pv(u.p)
                );
            }
        }
        let kw: Vec<&TestEntry> = self
            .tests
            .iter()
            .filter(|t| t.test == "kruskal-wallis")
            .collect();
        if !kw.is_empty() {
            s += "
## Kruskal-Wallis

H, tie-corrected; p from chi-squared with groups - 1 degrees of freedom.

";
            s += "| groups | metric | H | p |
|---|---|---|---|
";
            for t in kw {
                s += &format!(
                    "| {} | {} | {:.3} | {} |
",
                    t.groups.join(", "),
                    t.metric,
                    t.statistic,
                    pv(t.p)
                );
            }
        }
        s
    }

    /// The report's table of timeouts, model conditions only (the human data has no timeouts):
    /// counted rounds that timed out, split into escapes and standoffs, and replays.
    fn timeout_section(&self) -> String {
        let model: Vec<&ConditionSummary> = self
            .conditions
            .iter()
            .filter(|c| c.model != "human")
            .collect();
        if model.is_empty() {
            return String::new();
        }
        let mut s = String::from(
            "\n## Timeouts\n\nCounted rounds that ran out of time: escapes (both agents beyond the sensor range from both spots) and standoffs (the others); replays are plays that timed out and were played again.\n\n| condition | timeouts | escapes | standoffs | replays |\n|---|---|---|---|---|\n",
        );
        for c in model {
            s += &format!(
                "| {} | {} | {} | {} | {} |\n",
                c.name, c.timeouts, c.escapes, c.standoffs, c.replays
            );
        }
        s
    }

    /// Write `summary.json` (atomically: a temporary file renamed into place).
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let mut text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        text.push('\n');
        crate::results::write_all(&dir.join("summary.json"), text.as_bytes())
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
            "{:<26} {:<14} {:<10} {:>6} {:>6} {:>15} {:>15} {:>15} {:>15}\n",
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
                "{:<26} {:<14} {:<10} {:>6} {:>6} {:>15} {:>15} {:>15} {:>15}\n",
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
