//! Nothing lost, nothing silently wrong: interrupted runs, resume, shards and merge, manifests.

use std::path::PathBuf;
use std::time::{Duration, Instant};

mod support;

use support::{crl, ok, run, same_outputs, text, wait_for_checkpoint};

fn scaling() -> PathBuf {
    support::experiment("scaling")
}

fn paper() -> PathBuf {
    support::experiment("paper")
}

fn tmp(name: &str) -> PathBuf {
    support::tmp("crl-robust", name)
}

#[test]
fn a_killed_run_is_visibly_incomplete_and_resumes_to_the_same_bytes() {
    let reference = tmp("ref");
    ok(run(&scaling(), &reference, &["--dyads", "40"])
        .output()
        .unwrap());
    assert!(reference.join("manifest.json").exists());

    let out = tmp("killed");
    let mut child = run(
        &scaling(),
        &out,
        &["--dyads", "40", "--batch", "2", "--threads", "1"],
    )
    .spawn()
    .unwrap();
    // Wait for a few checkpoints, then kill -9.
    wait_for_checkpoint(&out, 6);
    child.kill().unwrap();
    child.wait().unwrap();
    // Visibly incomplete: no manifest, no summary, no finished-looking CSV.
    assert!(!out.join("manifest.json").exists());
    assert!(!out.join("summary.json").exists());
    assert!(
        !out.join("rounds.csv").exists(),
        "an interrupted run must not leave rounds.csv"
    );
    assert!(out.join("rounds.csv.part").exists());
    // The same command without --resume refuses to throw the interrupted run away.
    let o = run(&scaling(), &out, &["--dyads", "40"]).output().unwrap();
    assert!(
        !o.status.success()
            && text(&o).contains("holds an interrupted run")
            && text(&o).contains("--resume added")
            && !text(&o).contains("cannot resume"),
        "{}",
        text(&o)
    );
    // With --resume it carries on, at another thread count.
    let o = ok(run(
        &scaling(),
        &out,
        &[
            "--dyads",
            "40",
            "--batch",
            "2",
            "--threads",
            "2",
            "--resume",
        ],
    )
    .output()
    .unwrap());
    assert!(text(&o).contains("high-dynamic"));
    same_outputs(&reference, &out);
    assert!(!out.join("checkpoint.json").exists());
    // A finished directory is not overwritten without --force.
    let o = run(&scaling(), &out, &["--dyads", "40"]).output().unwrap();
    assert!(
        !o.status.success() && text(&o).contains("--force"),
        "{}",
        text(&o)
    );
    // Resuming with another configuration is refused.
    let other = tmp("other");
    let mut child = run(
        &scaling(),
        &other,
        &["--dyads", "40", "--batch", "2", "--threads", "1"],
    )
    .spawn()
    .unwrap();
    let t = Instant::now();
    while !other.join("checkpoint.json").exists() {
        assert!(t.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let o = run(
        &scaling(),
        &other,
        &["--dyads", "40", "--seed", "9", "--resume"],
    )
    .output()
    .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("cannot resume"),
        "{}",
        text(&o)
    );
    for d in [reference, out, other] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn shards_merge_to_the_bytes_of_a_single_run() {
    let single = tmp("single");
    ok(run(&paper(), &single, &["--dyads", "7"]).output().unwrap());
    let shards: Vec<PathBuf> = (1..=3).map(|i| tmp(&format!("shard{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        ok(run(
            &paper(),
            s,
            &["--dyads", "7", "--shard", &format!("{}/3", i + 1)],
        )
        .output()
        .unwrap());
    }
    let merged = tmp("merged");
    // Any order of shard directories.
    ok(crl()
        .args([
            "merge",
            merged.to_str().unwrap(),
            shards[2].to_str().unwrap(),
            shards[0].to_str().unwrap(),
            shards[1].to_str().unwrap(),
        ])
        .output()
        .unwrap());
    same_outputs(&single, &merged);
    ok(crl()
        .args(["verify", merged.to_str().unwrap()])
        .output()
        .unwrap());
    // Missing and duplicated shards are refused by name.
    let o = crl()
        .args([
            "merge",
            tmp("m2").to_str().unwrap(),
            shards[0].to_str().unwrap(),
            shards[1].to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("missing shard(s) 3/3"),
        "{}",
        text(&o)
    );
    let o = crl()
        .args([
            "merge",
            tmp("m3").to_str().unwrap(),
            shards[0].to_str().unwrap(),
            shards[1].to_str().unwrap(),
            shards[1].to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("twice"),
        "{}",
        text(&o)
    );
    // Shards of another seed are refused.
    let odd = tmp("odd");
    ok(run(
        &paper(),
        &odd,
        &["--dyads", "7", "--shard", "3/3", "--seed", "5"],
    )
    .output()
    .unwrap());
    let o = crl()
        .args([
            "merge",
            tmp("m4").to_str().unwrap(),
            shards[0].to_str().unwrap(),
            shards[1].to_str().unwrap(),
            odd.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("seed differs"),
        "{}",
        text(&o)
    );
    for d in shards.iter().chain([&single, &merged, &odd]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn the_manifest_records_the_run_and_verify_catches_a_changed_file() {
    let out = tmp("manifest");
    ok(run(&scaling(), &out, &["--dyads", "3", "--threads", "2"])
        .output()
        .unwrap());
    let m = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    for key in [
        "crl_version",
        "git_commit",
        "resolved_config",
        "config_hash",
        "\"seed\": 1",
        "\"threads\": 2",
        "\"shard\"",
        "start_unix",
        "end_unix",
        "host",
        "rounds.csv",
        "summary.json",
    ] {
        assert!(m.contains(key), "{key} missing from the manifest");
    }
    // The resolved config has every default filled in.
    assert!(m.contains("tie_radius") && m.contains("noise") && m.contains("gamma"));
    ok(crl()
        .args(["verify", out.to_str().unwrap()])
        .output()
        .unwrap());
    let p = out.join("dyads.csv");
    let mut t = std::fs::read_to_string(&p).unwrap();
    t.push_str("tampered\n");
    std::fs::write(&p, t).unwrap();
    let o = crl()
        .args(["verify", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        !o.status.success()
            && text(&o).contains("dyads.csv")
            && text(&o).contains("does not match"),
        "{}",
        text(&o)
    );
    let o = crl()
        .args(["verify", tmp("nothing").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        !o.status.success() && text(&o).contains("incomplete"),
        "{}",
        text(&o)
    );
    let _ = std::fs::remove_dir_all(out);
}
