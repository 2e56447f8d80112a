//! The files of a results directory read back through their schema types: factor columns and
//! split seeds in `dyads.csv`, plain-CSV trajectories, the humans' `dyads.csv` in the model's
//! schema, and the typed errors of `verify` and `replay`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crl::Registry;
use crl::replay::ReplayError;
use crl::results::schema::{DyadRow, RoundRow, TrajectoryRow, columns, join_seed};
use crl::results::{ResultsError, read_trajectory, trajectory_path, verify};
use crl::run::{RunOptions, run_experiment};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crl-schema-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn experiment() -> crl::Experiment {
    let mut exp = crl::Experiment::load(&root().join("experiments/paper.toml"), &[]).unwrap();
    exp.humans = None;
    for c in &mut exp.conditions {
        c.human = None;
        c.rounds = 5;
    }
    exp.set_dyads(2);
    exp
}

/// One run, shared by the tests that only read it.
fn run() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let out = tmp("run");
        let mut o = RunOptions::new(&out);
        o.threads = 1;
        o.record = vec![("high-dynamic".into(), 1)];
        run_experiment(&experiment(), &Registry::builtin(), &o).unwrap();
        out
    })
}

fn rows<T: serde::de::DeserializeOwned>(path: &Path) -> Vec<T> {
    csv::Reader::from_path(path)
        .unwrap()
        .deserialize()
        .collect::<Result<_, _>>()
        .unwrap()
}

#[test]
fn dyads_csv_carries_each_conditions_factors_and_the_seed_in_halves() {
    let exp = experiment();
    let dyads: Vec<DyadRow> = rows(&run().join("dyads.csv"));
    assert_eq!(dyads.len(), 2 * exp.conditions.len());
    for d in &dyads {
        let c = exp
            .conditions
            .iter()
            .find(|c| c.name == d.condition)
            .unwrap();
        assert_eq!(d.model, c.model.as_str());
        assert_eq!(d.mode, c.mode().as_str());
        assert_eq!((d.payoff_high, d.payoff_low), (c.payoff.high, c.payoff.low));
        assert_eq!(
            [d.learner_1.as_ref(), d.learner_2.as_ref()],
            ["actor-critic", "actor-critic"]
        );
        assert_eq!(d.game_id, "");
        let seed = crl_sim::seed::dyad_seed(exp.experiment.seed, &c.name, d.dyad as u64);
        assert_eq!(d.seed(), Some(seed));
        assert_eq!(join_seed(d.seed_hi.unwrap(), d.seed_lo.unwrap()), seed);
        assert_eq!(d.high_1 + d.high_2 + d.ties, d.rounds);
    }
    // The seeds are the 64-bit ones: some of them are above what a double holds exactly.
    assert!(dyads.iter().any(|d| d.seed().unwrap() > 1 << 53));
}

#[test]
fn a_trajectory_is_a_plain_csv_that_reads_back_with_rounds_csv() {
    let p = trajectory_path(run(), "high-dynamic", 1);
    let text = std::fs::read_to_string(&p).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(header, columns::<TrajectoryRow>().join(","));
    let raw: Vec<TrajectoryRow> = rows(&p);
    let t = read_trajectory(&p).unwrap();
    assert_eq!(t.rows.len(), raw.len());
    assert_eq!((t.top, t.dt), ([raw[0].top_x, raw[0].top_y], raw[0].dt));
    // Every counted round of the dyad has its steps, each starting at the launch pose.
    let rounds: Vec<RoundRow> = rows(&run().join("rounds.csv"));
    let mine: Vec<&RoundRow> = rounds
        .iter()
        .filter(|r| r.condition == "high-dynamic" && r.dyad == 1)
        .collect();
    assert_eq!(mine.len(), 5);
    for r in mine {
        let steps: Vec<&TrajectoryRow> = raw.iter().filter(|t| t.round == r.round).collect();
        assert_eq!(steps.first().map(|s| s.step), Some(0));
        assert_eq!(steps.len() as u32, r.steps + 1, "round {}", r.round);
    }
    let page = tmp("page").with_extension("html");
    crl::replay::write_replay(run(), "high-dynamic", 1, &page).unwrap();
    assert!(std::fs::metadata(&page).unwrap().len() > 0);
    std::fs::remove_file(&page).unwrap();
}

#[test]
fn a_changed_file_is_a_hash_mismatch_not_an_io_error() {
    let d = tmp("changed");
    std::fs::create_dir_all(d.join("trajectories")).unwrap();
    for f in std::fs::read_dir(run()).unwrap() {
        let f = f.unwrap();
        if f.path().is_file() {
            std::fs::copy(f.path(), d.join(f.file_name())).unwrap();
        }
    }
    let t = trajectory_path(run(), "high-dynamic", 1);
    let t2 = trajectory_path(&d, "high-dynamic", 1);
    std::fs::copy(&t, &t2).unwrap();
    verify(&d).unwrap();
    let mut text = std::fs::read_to_string(&t2).unwrap();
    let last = text.lines().last().unwrap().to_owned();
    text.push_str(&last);
    text.push('\n');
    std::fs::write(&t2, &text).unwrap();
    let e = verify(&d).unwrap_err();
    assert!(
        matches!(&e, ResultsError::HashMismatch { path, .. } if *path == t2),
        "{e}"
    );
    let page = d.join("page.html");
    let e = crl::replay::write_replay(&d, "high-dynamic", 1, &page).unwrap_err();
    assert!(matches!(e, ReplayError::HashMismatch(_)), "{e}");
    let e = crl::replay::write_replay(&d, "high-dynamic", 0, &page).unwrap_err();
    assert!(matches!(e, ReplayError::NotRecorded { dyad: 0, .. }), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn humans_write_dyads_csv_in_the_models_schema() {
    let table = root().join("experiments/human/hawkins-goldstone-2016-rounds.csv");
    let data = crl::humans::read_table(&table).unwrap();
    let (sums, accs) = crl::humans::summarise(&data);
    let mut summary = crl::summary::Summary::new("humans", 0, Vec::new());
    summary.add_human_tests(&[], &[], &sums, &accs);
    summary.conditions = sums;
    let d = tmp("humans");
    crl::results::write_humans(&d, &data, &summary, &table, false).unwrap();
    verify(&d).unwrap();
    // The same header as a run's dyads.csv.
    let model = std::fs::read_to_string(run().join("dyads.csv")).unwrap();
    let text = std::fs::read_to_string(d.join("dyads.csv")).unwrap();
    assert_eq!(text.lines().next(), model.lines().next());
    let rows: Vec<DyadRow> = rows(&d.join("dyads.csv"));
    assert_eq!(rows.len(), 223);
    for r in &rows {
        assert_eq!(r.model, "human");
        assert_eq!((r.learner_1.as_ref(), r.learner_2.as_ref()), ("", ""));
        assert_eq!((r.seed(), r.reliance_1, r.timeouts), (None, None, None));
        assert!(r.game_id.starts_with("game_"), "{}", r.game_id);
        assert_eq!(r.payoff_low, 1.0);
        assert_eq!(r.high_1 + r.high_2 + r.ties, r.rounds);
    }
    // Each condition's dyads are numbered from 0, its mode and stakes in the factor columns.
    let hd: Vec<&DyadRow> = rows
        .iter()
        .filter(|r| r.condition == "human-high-dynamic")
        .collect();
    assert_eq!(hd.len(), 69);
    assert!(
        hd.iter()
            .enumerate()
            .all(|(i, r)| r.dyad == i as u32 && r.mode == "dynamic" && r.payoff_high == 4.0)
    );
    // The per-dyad scores are the ones the summary pools: the mean efficiency of a condition.
    let mean = hd.iter().map(|r| r.efficiency).sum::<f64>() / hd.len() as f64;
    let s = summary
        .conditions
        .iter()
        .find(|c| c.name == "human-high-dynamic")
        .unwrap();
    assert!((mean - s.efficiency.mean).abs() < 1e-12);
    std::fs::remove_dir_all(&d).unwrap();
}
