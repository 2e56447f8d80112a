//! `--format parquet` end to end: the same rows as the CSV tables, the same summary, the same
//! bytes at any thread count, after an interrupted finish and `--resume`, and after `--shard` and
//! `crl merge`; `crl verify` re-checks the Parquet files like the CSV ones.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crl::results::rows;
use crl::results::schema::{DyadRow, PolicyRow, RoundRow};

mod support;
use support::{ok, same_files, text, wait_for_checkpoint};

fn paper() -> PathBuf {
    support::experiment("paper")
}

fn tmp(name: &str) -> PathBuf {
    support::tmp("crl-parquet", name)
}

/// `crl run experiments/paper.toml --dyads 3 --quiet --out OUT EXTRA...`.
fn run(out: &Path, extra: &[&str]) -> Command {
    let mut c = support::crl();
    c.arg("run")
        .arg(paper())
        .args(["--dyads", "3", "--quiet", "--out"])
        .arg(out)
        .args(extra);
    c
}

fn crl(args: &[&str]) -> Output {
    support::crl().args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const PARQUET: [&str; 5] = [
    "rounds.parquet",
    "dyads.parquet",
    "policies.parquet",
    "summary.json",
    "report.md",
];

/// The files of a complete Parquet directory: its outputs and manifest, no CSV, no temporary.
fn only_parquet(d: &Path) {
    let mut names: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != ".crl.lock" && n != "trajectories")
        .collect();
    names.sort();
    let mut want: Vec<String> = PARQUET
        .iter()
        .map(|s| s.to_string())
        .chain(["manifest.json".to_string()])
        .collect();
    want.sort();
    assert_eq!(names, want, "{}", d.display());
}

/// Rows of a table in either format, as text (a NaN equals itself there).
fn table<T: serde::de::DeserializeOwned + std::fmt::Debug + 'static>(p: &Path) -> Vec<String> {
    rows::<T>(p)
        .unwrap()
        .map(|r| format!("{:?}", r.unwrap()))
        .collect()
}

#[test]
fn parquet_tables_hold_the_csv_rows_and_give_the_same_summary() {
    let (c, p) = (tmp("csv"), tmp("pq"));
    ok(run(&c, &[]).output().unwrap());
    ok(run(&p, &["--format", "parquet"]).output().unwrap());
    only_parquet(&p);
    // The summary and report are made from the same journal.
    same_files(&c, &p, &["summary.json", "report.md"]);
    let rounds = table::<RoundRow>(&p.join("rounds.parquet"));
    assert_eq!(rounds, table::<RoundRow>(&c.join("rounds.csv")));
    let dyads: Vec<DyadRow> = rows::<DyadRow>(&p.join("dyads.parquet"))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(dyads.len(), 4 * 3, "4 conditions of 3 dyads");
    assert_eq!(rounds.len(), dyads.iter().map(|d| d.rounds).sum::<usize>());
    assert_eq!(
        table::<DyadRow>(&p.join("dyads.parquet")),
        table::<DyadRow>(&c.join("dyads.csv"))
    );
    assert_eq!(
        table::<PolicyRow>(&p.join("policies.parquet")),
        table::<PolicyRow>(&c.join("policies.csv"))
    );
    let v = ok(crl(&["verify", s(&p)]));
    assert!(text(&v).contains("rounds.parquet"), "{}", text(&v));
    // A complete Parquet directory is not taken for the CSV run of the same command.
    let o = run(&p, &["--resume"]).output().unwrap();
    assert!(
        !o.status.success() && text(&o).contains("--format") && text(&o).contains("parquet"),
        "{}",
        text(&o)
    );
    // ... and `--resume` with the same format prints the stored summary.
    ok(run(&p, &["--resume", "--format", "parquet"])
        .output()
        .unwrap());
    // A CSV run over it replaces it whole.
    ok(run(&p, &["--force"]).output().unwrap());
    same_files(&c, &p, &["rounds.csv", "dyads.csv", "policies.csv"]);
    assert!(!p.join("rounds.parquet").exists());
    for d in [c, p] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn parquet_files_are_the_same_bytes_at_any_thread_count() {
    let (a, b) = (tmp("t1"), tmp("t2"));
    ok(run(&a, &["--format", "parquet", "--threads", "1"])
        .output()
        .unwrap());
    ok(run(
        &b,
        &["--format", "parquet", "--threads", "2", "--batch", "1"],
    )
    .output()
    .unwrap());
    same_files(&a, &b, &PARQUET);
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Killed or out of disk while converting or committing, `--resume --format parquet` finishes
/// with the bytes of an uninterrupted run, and no CSV journal is left.
#[test]
fn an_interrupted_parquet_finish_resumes_to_the_same_bytes() {
    let reference = tmp("ref");
    ok(run(&reference, &["--format", "parquet"]).output().unwrap());
    for point in [
        "fail:rounds.parquet.part",
        "abort:dyads.parquet.part",
        "fail:policies.parquet.part",
        "abort:committed",
        "abort:renamed:rounds.parquet",
    ] {
        let d = tmp(&format!("fault-{}", point.replace(':', "-")));
        let o = run(&d, &["--format", "parquet"])
            .env("CRL_FAULT", point)
            .output()
            .unwrap();
        assert!(!o.status.success(), "{point}: {}", text(&o));
        assert!(!d.join("manifest.json").exists(), "{point}");
        let committed = point.contains("committed") || point.contains("renamed");
        // Before the commit the CSV journal is whole, so the finish can be redone.
        assert!(d.join("rounds.csv.part").exists(), "{point}");
        assert_eq!(d.join("manifest.json.part").exists(), committed, "{point}");
        ok(run(&d, &["--resume", "--format", "parquet"])
            .output()
            .unwrap());
        only_parquet(&d);
        same_files(&reference, &d, &PARQUET);
        ok(crl(&["verify", s(&d)]));
        let _ = std::fs::remove_dir_all(&d);
    }
    let _ = std::fs::remove_dir_all(&reference);
}

#[test]
fn merged_parquet_shards_are_the_single_run() {
    let (single, single_csv) = (tmp("single"), tmp("single-csv"));
    ok(run(&single, &["--format", "parquet"]).output().unwrap());
    ok(run(&single_csv, &[]).output().unwrap());
    let (s1, s2, s2csv) = (tmp("s1"), tmp("s2"), tmp("s2csv"));
    ok(run(&s1, &["--format", "parquet", "--shard", "1/2"])
        .output()
        .unwrap());
    ok(run(&s2, &["--format", "parquet", "--shard", "2/2"])
        .output()
        .unwrap());
    ok(run(&s2csv, &["--shard", "2/2"]).output().unwrap());
    let merged = tmp("merged");
    ok(crl(&["merge", s(&merged), s(&s2), s(&s1)]));
    only_parquet(&merged);
    same_files(&single, &merged, &PARQUET);
    ok(crl(&["verify", s(&merged)]));
    // Shards of both formats merge, into the format asked.
    let mixed = tmp("mixed");
    ok(crl(&[
        "merge",
        s(&mixed),
        s(&s1),
        s(&s2csv),
        "--format",
        "csv",
    ]));
    same_files(
        &single_csv,
        &mixed,
        &[
            "rounds.csv",
            "dyads.csv",
            "policies.csv",
            "summary.json",
            "report.md",
        ],
    );
    for d in [single, single_csv, s1, s2, s2csv, merged, mixed] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn verify_and_merge_refuse_a_changed_parquet_byte() {
    let d = tmp("changed");
    ok(run(&d, &["--format", "parquet", "--shard", "1/1"])
        .output()
        .unwrap());
    let p = d.join("dyads.parquet");
    let mut bytes = std::fs::read(&p).unwrap();
    let at = bytes.len() / 2;
    bytes[at] ^= 1;
    std::fs::write(&p, &bytes).unwrap();
    let o = crl(&["verify", s(&d)]);
    assert!(
        !o.status.success() && text(&o).contains("dyads.parquet") && text(&o).contains("SHA-256"),
        "{}",
        text(&o)
    );
    let out = tmp("changed-merge");
    let o = crl(&["merge", s(&out), s(&d)]);
    assert!(
        !o.status.success() && text(&o).contains("not a valid shard"),
        "{}",
        text(&o)
    );
    for d in [d, out] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_recorded_dyad_of_a_parquet_run_replays() {
    let d = tmp("replay");
    ok(
        run(&d, &["--format", "parquet", "--record", "high-dynamic:1"])
            .output()
            .unwrap(),
    );
    let page = d.join("replay.html");
    ok(crl(&[
        "replay",
        s(&d),
        "--condition",
        "high-dynamic",
        "--dyad",
        "1",
        "--out",
        s(&page),
    ]));
    assert!(std::fs::metadata(&page).unwrap().len() > 1000);
    let _ = std::fs::remove_dir_all(&d);
}

/// Killed (kill -9) between two batches, a Parquet run resumed with `--resume --format parquet`
/// at another thread count gives the bytes of an uninterrupted one.
#[test]
fn a_parquet_run_killed_mid_run_resumes_to_the_same_bytes() {
    let scaling = support::experiment("scaling");
    let scaling_run = |out: &Path, extra: &[&str]| {
        let mut c = support::crl();
        c.arg("run")
            .arg(&scaling)
            .args(["--dyads", "40", "--quiet", "--format", "parquet", "--out"])
            .arg(out)
            .args(extra);
        c
    };
    let reference = tmp("mid-ref");
    ok(scaling_run(&reference, &[]).output().unwrap());
    let out = tmp("mid-killed");
    let mut child = scaling_run(&out, &["--batch", "2", "--threads", "1"])
        .spawn()
        .unwrap();
    wait_for_checkpoint(&out, 4);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.join("manifest.json").exists());
    assert!(!out.join("rounds.parquet").exists());
    assert!(out.join("rounds.csv.part").exists());
    ok(scaling_run(&out, &["--resume", "--threads", "2"])
        .output()
        .unwrap());
    only_parquet(&out);
    same_files(&reference, &out, &PARQUET);
    for d in [reference, out] {
        let _ = std::fs::remove_dir_all(d);
    }
}
