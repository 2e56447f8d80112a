//! The in-memory path against the files: the same jobs run through the runner into the
//! in-memory sink give, serialised, the very bytes of the `summary.json` that a run into a
//! results directory writes (which is made from the written tables), for the paper, the
//! ablation and the sweep, on a pool of threads or on the calling thread alone.

use std::path::{Path, PathBuf};

use crl::{Experiment, Registry, RunOptions, Threads, jobs_of};

fn experiments() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crl-memory-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `summary.json` of a run into a directory, and the in-memory summary of the same jobs
/// serialised, on `threads`.
fn both(file: &str, set: &[String], dyads: u32, threads: &Threads) -> (Vec<u8>, Vec<u8>) {
    let mut exp = Experiment::load(&experiments().join(file), set).unwrap();
    exp.set_dyads(dyads);
    let reg = Registry::builtin();
    let out = scratch(&format!(
        "{file}-{}",
        set.join("-").replace(['/', ' '], "_")
    ));
    let mut ro = RunOptions::new(&out);
    ro.threads = 2;
    crl::run_experiment(&exp, &reg, &ro).unwrap();
    let written = std::fs::read(out.join("summary.json")).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    let humans = exp
        .human_table()
        .map(|t| crl::read_human_table(&t).unwrap());
    let s = crl::run_in_memory(
        &exp.experiment.name,
        exp.experiment.seed,
        &jobs_of(&exp),
        humans.as_ref(),
        &reg,
        threads,
    )
    .unwrap();
    (written, crl::summary_json(&s).unwrap())
}

#[test]
fn in_memory_summaries_are_the_files() {
    let pool = Threads::pool(2).unwrap();
    for (file, threads) in [
        ("paper.toml", &Threads::Caller),
        ("ablation.toml", &pool),
        ("sweep.toml", &Threads::Caller),
    ] {
        let (written, memory) = both(file, &[], 4, threads);
        assert!(written.len() > 1000, "{file}");
        assert!(
            written == memory,
            "{file}: the in-memory summary differs from summary.json"
        );
    }
}

#[test]
fn in_memory_summaries_are_the_files_with_timeouts_replays_and_another_drive() {
    // Short rounds that time out, replayed, under the damped drive: the counts of timeouts,
    // escapes, standoffs and replays are compared too.
    let set: Vec<String> = [
        "rounds.timeout_s=0.3",
        "rounds.timeout_policy=replay",
        "rounds.max_replays=2",
        "body.drive=damped",
    ]
    .map(String::from)
    .to_vec();
    let (written, memory) = both("paper.toml", &set, 3, &Threads::Caller);
    let json: serde_json::Value = serde_json::from_slice(&written).unwrap();
    let sum = |key: &str| -> u64 {
        json["conditions"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["model"] != "human")
            .map(|c| c[key].as_u64().unwrap())
            .sum()
    };
    assert!(sum("timeouts") > 0 && sum("replays") > 0, "{json}");
    assert!(
        written == memory,
        "the in-memory summary differs from summary.json"
    );
}
