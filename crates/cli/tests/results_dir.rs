//! The results directory as a state machine: nothing of the user's overwritten without
//! `--force`, an atomic finish, resume and merge that refuse what does not fit, a lock, and a
//! `verify` that covers everything a manifest must.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crl::results::{Checkpoint, Manifest};

mod support;

use support::{OUTPUTS, crl, ok, same_outputs, text};

fn cfg(name: &str) -> PathBuf {
    support::experiment(name)
}

fn tmp(name: &str) -> PathBuf {
    support::tmp("crl-resdir", name)
}

/// Fails with exit code 1 (a clear refusal, not a panic or an abort) and says `what`.
fn refused(o: Output, what: &[&str]) -> String {
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    for w in what {
        assert!(t.contains(w), "`{w}` not in: {t}");
    }
    assert!(!t.contains("internal error"), "{t}");
    t
}

fn run(config: &str, out: &Path, extra: &[&str]) -> Command {
    support::run(&cfg(config), out, extra)
}

fn verify(dir: &Path) -> Output {
    crl()
        .args(["verify", dir.to_str().unwrap()])
        .output()
        .unwrap()
}

fn reseal(dir: &Path, edit: impl FnOnce(&mut Manifest)) {
    let mut m = Manifest::read(dir).unwrap();
    edit(&mut m);
    m.digest = m.compute_digest();
    std::fs::write(Manifest::path(dir), m.to_json().unwrap()).unwrap();
}

fn rehash(dir: &Path, name: &str) {
    let h = crl::results::file_hash(&dir.join(name)).unwrap();
    reseal(dir, |m| {
        m.files.insert(name.to_string(), h);
    });
}

#[test]
fn the_users_files_are_never_overwritten_without_force() {
    let d = tmp("users");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("report.md"), "my own report\n").unwrap();
    std::fs::write(d.join("notes.txt"), "mine\n").unwrap();
    refused(
        run("scaling", &d, &["--dyads", "2"]).output().unwrap(),
        &["report.md", "notes.txt", "--force"],
    );
    refused(
        run("scaling", &d, &["--dyads", "2", "--resume"])
            .output()
            .unwrap(),
        &["not crl results"],
    );
    assert_eq!(
        std::fs::read_to_string(d.join("report.md")).unwrap(),
        "my own report\n"
    );
    assert!(!d.join(".crl.lock").exists(), "a refusal creates nothing");
    // Humans into the same directory refuse too, and leave the table file alone.
    let table = d.join("table.csv");
    std::fs::write(&table, "my table\n").unwrap();
    let human = cfg("paper")
        .parent()
        .unwrap()
        .join("human/hawkins-goldstone-2016-rounds.csv");
    let humans = |extra: &[&str]| {
        crl()
            .args([
                "humans",
                "--data",
                human.to_str().unwrap(),
                "--out",
                d.to_str().unwrap(),
                "--table",
                table.to_str().unwrap(),
            ])
            .args(extra)
            .output()
            .unwrap()
    };
    refused(humans(&[]), &["table.csv", "--force"]);
    std::fs::remove_file(&table).unwrap();
    refused(humans(&[]), &["not crl results", "report.md"]);
    assert!(
        !table.exists(),
        "the table is not written when the command refuses"
    );
    assert_eq!(
        std::fs::read_to_string(d.join("report.md")).unwrap(),
        "my own report\n"
    );
    // With --force, ours are written beside the user's other files, which stay.
    ok(run("scaling", &d, &["--dyads", "2", "--force"])
        .output()
        .unwrap());
    assert_eq!(
        std::fs::read_to_string(d.join("notes.txt")).unwrap(),
        "mine\n"
    );
    ok(verify(&d));
    // The human table is never written over a file of a results directory, even with --force.
    let h2 = tmp("humans-into-results");
    refused(
        crl()
            .args([
                "humans",
                "--data",
                human.to_str().unwrap(),
                "--out",
                h2.to_str().unwrap(),
            ])
            .arg("--table")
            .arg(d.join("rounds.csv"))
            .arg("--force")
            .output()
            .unwrap(),
        &["rounds.csv", "results directory"],
    );
    assert!(!h2.exists());
    // A humans directory is a results directory like any other: complete, verified, refused.
    let h = tmp("humans");
    ok(crl()
        .args([
            "humans",
            "--data",
            human.to_str().unwrap(),
            "--out",
            h.to_str().unwrap(),
        ])
        .output()
        .unwrap());
    ok(verify(&h));
    refused(
        crl()
            .args([
                "humans",
                "--data",
                human.to_str().unwrap(),
                "--out",
                h.to_str().unwrap(),
            ])
            .output()
            .unwrap(),
        &["already holds results", "--force"],
    );
    // Merge into a directory of the user's refuses.
    let m = tmp("merge-users");
    std::fs::create_dir_all(&m).unwrap();
    std::fs::write(m.join("rounds.csv"), "mine\n").unwrap();
    refused(
        crl()
            .args(["merge", m.to_str().unwrap(), d.to_str().unwrap()])
            .output()
            .unwrap(),
        &["rounds.csv", "not crl results"],
    );
    assert_eq!(
        std::fs::read_to_string(m.join("rounds.csv")).unwrap(),
        "mine\n"
    );
    // Merge into one of its own shards refuses.
    refused(
        crl()
            .args(["merge", d.to_str().unwrap(), d.to_str().unwrap(), "--force"])
            .output()
            .unwrap(),
        &["is one of the shards"],
    );
    for x in [d, h, m] {
        let _ = std::fs::remove_dir_all(x);
    }
}

#[test]
fn replay_overwrites_nothing_and_reads_only_this_runs_trajectories() {
    let d = tmp("replay");
    ok(run(
        "scaling",
        &d,
        &["--dyads", "2", "--record", "high-dynamic:0", "--seed", "3"],
    )
    .output()
    .unwrap());
    let page = d.with_extension("html");
    let replay = |out: &Path, extra: &[&str]| {
        crl()
            .args([
                "replay",
                d.to_str().unwrap(),
                "--condition",
                "high-dynamic",
                "--dyad",
                "0",
                "--out",
                out.to_str().unwrap(),
            ])
            .args(extra)
            .output()
            .unwrap()
    };
    ok(replay(&page, &[]));
    refused(replay(&page, &[]), &["exists", "--force"]);
    ok(replay(&page, &["--force"]));
    let rounds = std::fs::read(d.join("rounds.csv")).unwrap();
    refused(
        replay(&d.join("rounds.csv"), &["--force"]),
        &["results directory"],
    );
    assert_eq!(std::fs::read(d.join("rounds.csv")).unwrap(), rounds);
    ok(verify(&d));
    // A --force rerun with another seed and no --record removes the old trajectories.
    ok(run("scaling", &d, &["--dyads", "2", "--force"])
        .output()
        .unwrap());
    assert!(!d.join("trajectories").exists());
    refused(replay(&page, &["--force"]), &["not found"]);
    // A trajectory the manifest does not list is refused by verify and by replay.
    std::fs::create_dir_all(d.join("trajectories")).unwrap();
    std::fs::write(d.join("trajectories/high-dynamic-dyad0.csv"), "old\n").unwrap();
    refused(verify(&d), &["trajectories", "not in the manifest"]);
    refused(replay(&page, &["--force"]), &["not in", "manifest"]);
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_file(&page);
}

/// Each window of the finish: killed (abort) or out of disk there, then `--resume` finishes
/// with the bytes of an uninterrupted run.
#[test]
fn the_finish_is_atomic_or_resumable_at_every_point() {
    let reference = tmp("fin-ref");
    ok(run("scaling", &reference, &["--dyads", "3"])
        .output()
        .unwrap());
    let points = [
        "fail:report.md.part",
        "fail:summary.json.part",
        "fail:manifest.json.tmp",
        "abort:report.md.part",
        "abort:manifest.json.tmp",
        "abort:committed",
        "abort:renamed:dyads.csv",
        "abort:renamed:rounds.csv",
        "abort:renamed:summary.json",
    ];
    for p in points {
        let d = tmp(&format!("fin-{}", p.replace(':', "-")));
        let o = run("scaling", &d, &["--dyads", "3"])
            .env("CRL_FAULT", p)
            .output()
            .unwrap();
        assert!(!o.status.success(), "{p}: {}", text(&o));
        if p.starts_with("fail") {
            refused(o, &["no space left"]);
        }
        assert!(!d.join("manifest.json").exists(), "{p}");
        let committed = p.contains("committed") || p.contains("renamed");
        assert_eq!(d.join("manifest.json.part").exists(), committed, "{p}");
        let v = verify(&d);
        refused(
            v,
            &[if committed {
                "interrupted"
            } else {
                "incomplete"
            }],
        );
        if !committed {
            // Nothing final-looking is left before the commit.
            for f in OUTPUTS {
                assert!(!d.join(f).exists(), "{p}: {f} looks final");
            }
            // A plain rerun asks for --resume (the run is interrupted, not lost).
            refused(
                run("scaling", &d, &["--dyads", "3"]).output().unwrap(),
                &["--resume"],
            );
        }
        ok(run("scaling", &d, &["--dyads", "3", "--resume"])
            .output()
            .unwrap());
        same_outputs(&reference, &d);
        ok(verify(&d));
        assert!(!d.join("checkpoint.json").exists());
        let _ = std::fs::remove_dir_all(&d);
    }
    let _ = std::fs::remove_dir_all(&reference);
}

#[test]
fn resume_of_a_complete_directory_refuses_another_configuration() {
    let d = tmp("resume-complete");
    ok(run("scaling", &d, &["--dyads", "3"]).output().unwrap());
    let before = std::fs::read(d.join("summary.json")).unwrap();
    for extra in [
        &["--dyads", "3", "--seed", "9"][..],
        &["--dyads", "4"],
        &["--dyads", "3", "--set", "body.dt=0.02"],
        &["--dyads", "3", "--shard", "1/2"],
    ] {
        let mut a = extra.to_vec();
        a.push("--resume");
        refused(
            run("scaling", &d, &a).output().unwrap(),
            &["is complete", "another configuration"],
        );
    }
    refused(
        run("paper", &d, &["--dyads", "3", "--resume"])
            .output()
            .unwrap(),
        &["another configuration"],
    );
    // The same command says it is complete, prints the stored summary, and changes nothing.
    let o = ok(run("scaling", &d, &["--dyads", "3", "--resume"])
        .output()
        .unwrap());
    assert!(
        text(&o).contains("high-dynamic") && text(&o).contains("already complete"),
        "{}",
        text(&o)
    );
    assert_eq!(std::fs::read(d.join("summary.json")).unwrap(), before);
    ok(verify(&d));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn merge_verifies_every_shard_and_empty_shards_merge() {
    let single = tmp("m-single");
    let rec = ["--record", "high-dynamic:1"];
    ok(run("paper", &single, &["--dyads", "2", rec[0], rec[1]])
        .output()
        .unwrap());
    // Three shards of two dyads: shard 1/3 holds no dyad at all.
    let shards: Vec<PathBuf> = (1..=3).map(|i| tmp(&format!("m-shard{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        ok(run(
            "paper",
            s,
            &[
                "--dyads",
                "2",
                "--shard",
                &format!("{}/3", i + 1),
                rec[0],
                rec[1],
            ],
        )
        .output()
        .unwrap());
    }
    let empty = &shards[0];
    for f in ["rounds.csv", "dyads.csv", "policies.csv"] {
        let t = std::fs::read_to_string(empty.join(f)).unwrap();
        assert!(
            t.starts_with("condition,dyad,"),
            "{f} of an empty shard: {t:?}"
        );
        assert_eq!(t.lines().count(), 1, "{f}: only the header");
    }
    ok(verify(empty));
    let merged = tmp("m-merged");
    let merge = |out: &Path, dirs: &[&PathBuf]| {
        let mut c = crl();
        c.arg("merge").arg(out);
        for d in dirs {
            c.arg(d);
        }
        c.output().unwrap()
    };
    let all: Vec<&PathBuf> = shards.iter().collect();
    ok(merge(&merged, &all));
    same_outputs(&single, &merged);
    // The recorded trajectory (of shard 3/3) comes along, listed and verified.
    let t = "trajectories/high-dynamic-dyad1.csv";
    assert_eq!(
        std::fs::read(single.join(t)).unwrap(),
        std::fs::read(merged.join(t)).unwrap()
    );
    ok(verify(&merged));
    // A merge killed before its commit leaves only temporaries: the same merge then succeeds.
    // Killed after the commit, the next command completes it (and, without --force, refuses
    // to replace it).
    let killed = tmp("m-killed");
    for (point, again_ok) in [
        ("abort:summary.json.part", true),
        ("abort:committed", false),
    ] {
        let _ = std::fs::remove_dir_all(&killed);
        let mut c = crl();
        c.arg("merge")
            .arg(&killed)
            .args(&shards)
            .env("CRL_FAULT", point);
        let o = c.output().unwrap();
        assert!(!o.status.success(), "{point}");
        assert!(!killed.join("manifest.json").exists(), "{point}");
        let o = merge(&killed, &all);
        if again_ok {
            ok(o);
        } else {
            refused(o, &["already holds results"]);
        }
        same_outputs(&single, &killed);
        ok(verify(&killed));
    }

    // A changed byte in a shard: refused, naming the shard and the file.
    let bad = tmp("m-bad");
    let copy = |to: &Path| {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(&shards[1]).unwrap() {
            let e = e.unwrap();
            if e.path().is_file() {
                std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
            }
        }
    };
    copy(&bad);
    let p = bad.join("dyads.csv");
    let mut t = std::fs::read(&p).unwrap();
    let at = t.len() - 3;
    t[at] = if t[at] == b'1' { b'2' } else { b'1' };
    std::fs::write(&p, &t).unwrap();
    let out = tmp("m-out");
    let shard_name = bad.to_str().unwrap().to_string();
    refused(
        merge(&out, &[&shards[0], &bad, &shards[2]]),
        &[&shard_name, "dyads.csv", "does not match"],
    );
    assert!(!out.join("manifest.json").exists());
    // A renamed condition, with the hashes made to match: the rows are refused.
    let _ = std::fs::remove_dir_all(&bad);
    copy(&bad);
    for f in ["rounds.csv", "dyads.csv", "policies.csv"] {
        let p = bad.join(f);
        let t = std::fs::read_to_string(&p)
            .unwrap()
            .replace("high-dynamic", "high-dynamix");
        std::fs::write(&p, t).unwrap();
        rehash(&bad, f);
    }
    refused(
        merge(&out, &[&shards[0], &bad, &shards[2]]),
        &[&shard_name, "dyads.csv", "high-dynamix"],
    );
    // A deleted dyad (all its rows), hashes made to match: refused as missing.
    let _ = std::fs::remove_dir_all(&bad);
    copy(&bad);
    for f in ["rounds.csv", "dyads.csv", "policies.csv"] {
        let p = bad.join(f);
        let t: String = std::fs::read_to_string(&p)
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with("low-dynamic,0,"))
            .map(|l| format!("{l}\n"))
            .collect();
        std::fs::write(&p, t).unwrap();
        rehash(&bad, f);
    }
    refused(
        merge(&out, &[&shards[0], &bad, &shards[2]]),
        &[&shard_name, "dyads.csv", "low-dynamic", "dyad 0"],
    );
    assert!(!out.exists() || !out.join("manifest.json").exists());
    for d in shards.iter().chain([&single, &merged, &bad, &out, &killed]) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn verify_covers_every_field_and_file_of_the_manifest() {
    let d = tmp("verify");
    ok(run(
        "scaling",
        &d,
        &["--dyads", "3", "--record", "high-dynamic:1", "--seed", "4"],
    )
    .output()
    .unwrap());
    let o = ok(verify(&d));
    assert!(
        text(&o).contains("trajectories/high-dynamic-dyad1.csv"),
        "{}",
        text(&o)
    );
    let m = std::fs::read(Manifest::path(&d)).unwrap();
    let restore = || std::fs::write(Manifest::path(&d), &m).unwrap();
    // Edits of any field, without resealing: the digest catches them.
    for (from, to) in [
        ("\"seed\": 4", "\"seed\": 5"),
        ("\"index\": 1", "\"index\": 2"),
        ("\"experiment\": \"scaling\"", "\"experiment\": \"other\""),
        ("\"humans_table\": null", "\"humans_table\": \"/tmp/x.csv\""),
    ] {
        let t = String::from_utf8(m.clone()).unwrap();
        assert!(t.contains(from), "{from}");
        std::fs::write(Manifest::path(&d), t.replace(from, to)).unwrap();
        refused(verify(&d), &["manifest.json", "digest"]);
        restore();
    }
    // Resealed edits: the rows and the resolved configuration still catch them.
    reseal(&d, |m| m.seed = 5);
    refused(verify(&d), &["seed 5"]);
    restore();
    reseal(&d, |m| m.shard = crl::results::Shard { index: 1, count: 2 });
    refused(verify(&d), &["dyads.csv", "beyond"]);
    restore();
    reseal(&d, |m| m.files.clear());
    refused(verify(&d), &["lists no `rounds.csv`"]);
    restore();
    reseal(&d, |m| {
        m.files.remove("summary.json");
    });
    refused(verify(&d), &["lists no `summary.json`"]);
    restore();
    reseal(&d, |m| {
        m.files.remove("trajectories/high-dynamic-dyad1.csv");
    });
    refused(
        verify(&d),
        &["high-dynamic-dyad1.csv", "not in the manifest"],
    );
    restore();
    // A changed trajectory byte.
    let tp = d.join("trajectories/high-dynamic-dyad1.csv");
    let mut t = std::fs::read(&tp).unwrap();
    let at = t.len() - 2;
    t[at] ^= 1;
    std::fs::write(&tp, &t).unwrap();
    refused(verify(&d), &["high-dynamic-dyad1.csv", "does not match"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_tampered_checkpoint_is_refused_clearly() {
    // An interrupted run: out of disk at the finish, every dyad written.
    let base = tmp("cp-base");
    let o = run("scaling", &base, &["--dyads", "4", "--batch", "2"])
        .env("CRL_FAULT", "fail:report.md.part")
        .output()
        .unwrap();
    refused(o, &["no space left"]);
    let cp = Checkpoint::read(&base).unwrap().unwrap();
    type Tamper = Box<dyn Fn(&Path)>;
    let cases: Vec<(&str, Tamper)> = vec![
        (
            "digest",
            Box::new(|d: &Path| {
                let p = d.join("checkpoint.json");
                let t = std::fs::read_to_string(&p)
                    .unwrap()
                    .replace("\"job\": 1", "\"job\": 0");
                std::fs::write(p, t).unwrap();
            }),
        ),
        (
            "out of range",
            Box::new(|d: &Path| {
                let mut c = Checkpoint::read(d).unwrap().unwrap();
                c.job = 7;
                let c = Checkpoint::new(&c.config_hash, c.seed, c.shard, 7, 0, c.lengths, c.hashes);
                c.write(d).unwrap();
            }),
        ),
        (
            "next_dyad 4000000000",
            Box::new(|d: &Path| {
                let c = Checkpoint::read(d).unwrap().unwrap();
                Checkpoint::new(
                    &c.config_hash,
                    c.seed,
                    c.shard,
                    0,
                    4_000_000_000,
                    c.lengths,
                    c.hashes,
                )
                .write(d)
                .unwrap();
            }),
        ),
        (
            "fewer than",
            Box::new(|d: &Path| {
                let c = Checkpoint::read(d).unwrap().unwrap();
                let mut l = c.lengths;
                l[1] = u64::MAX / 2;
                Checkpoint::new(
                    &c.config_hash,
                    c.seed,
                    c.shard,
                    c.job,
                    c.next_dyad,
                    l,
                    c.hashes,
                )
                .write(d)
                .unwrap();
            }),
        ),
        (
            "not the ones the checkpoint recorded",
            Box::new(|d: &Path| {
                let p = d.join("rounds.csv.part");
                let mut t = std::fs::read(&p).unwrap();
                let at = t.len() / 2;
                t[at] ^= 1;
                std::fs::write(p, t).unwrap();
            }),
        ),
        (
            "not a checkpoint",
            Box::new(|d: &Path| std::fs::write(d.join("checkpoint.json"), "{\"job\": ").unwrap()),
        ),
    ];
    assert_eq!(
        cp.job, 1,
        "the finish's checkpoint points past the last job"
    );
    for (what, tamper) in cases {
        let d = tmp(&format!("cp-{}", what.replace(' ', "-")));
        std::fs::create_dir_all(&d).unwrap();
        for e in std::fs::read_dir(&base).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), d.join(e.file_name())).unwrap();
        }
        tamper(&d);
        refused(
            run("scaling", &d, &["--dyads", "4", "--batch", "2", "--resume"])
                .output()
                .unwrap(),
            &[what],
        );
        assert!(!d.join("manifest.json").exists(), "{what}");
        assert!(!d.join("rounds.csv").exists(), "{what}");
        let _ = std::fs::remove_dir_all(&d);
    }
    // Untampered, it resumes.
    ok(run(
        "scaling",
        &base,
        &["--dyads", "4", "--batch", "2", "--resume"],
    )
    .output()
    .unwrap());
    ok(verify(&base));
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_second_writer_is_refused_by_the_lock_and_a_dead_ones_lock_is_not() {
    let d = tmp("lock");
    let held = crl::outdir::lock(&d).unwrap();
    refused(
        run("scaling", &d, &["--dyads", "2"]).output().unwrap(),
        &["another crl command", "lock"],
    );
    refused(
        run("scaling", &d, &["--dyads", "2", "--force", "--resume"])
            .output()
            .unwrap(),
        &["another crl command"],
    );
    drop(held);
    // The lock file of a writer that is gone blocks nothing.
    assert!(d.join(".crl.lock").exists());
    ok(run("scaling", &d, &["--dyads", "2"]).output().unwrap());
    ok(verify(&d));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sizes_and_files_are_checked_before_anything_is_created() {
    let d = tmp("before");
    refused(
        run("scaling", &d, &["--batch", "4294967296"])
            .output()
            .unwrap(),
        &["--batch 4294967296", "4294967295"],
    );
    assert!(!d.exists());
    // A human table that is missing or a directory fails `check` as it fails `run`.
    let dir = tmp("before-cfg");
    std::fs::create_dir_all(dir.join("tables")).unwrap();
    let body = std::fs::read_to_string(cfg("scaling")).unwrap();
    for (table, what) in [("missing.csv", "missing.csv"), ("tables", "directory")] {
        let c = dir.join("exp.toml");
        std::fs::write(&c, format!("{body}\n[humans]\ntable = \"{table}\"\n")).unwrap();
        refused(
            crl().args(["check", c.to_str().unwrap()]).output().unwrap(),
            &[what],
        );
        refused(
            crl()
                .args(["run", c.to_str().unwrap(), "--out", d.to_str().unwrap()])
                .output()
                .unwrap(),
            &[what],
        );
        assert!(
            !d.exists(),
            "run created --out before the configuration was valid"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn resume_refuses_to_record_other_dyads_than_the_interrupted_run() {
    let d = tmp("resume-record");
    refused(
        run(
            "scaling",
            &d,
            &["--dyads", "3", "--record", "high-dynamic:0"],
        )
        .env("CRL_FAULT", "fail:summary.json.part")
        .output()
        .unwrap(),
        &["no space left"],
    );
    for other in [&["--record", "high-dynamic:1"][..], &[]] {
        let mut a = vec!["--dyads", "3", "--resume"];
        a.extend_from_slice(other);
        refused(run("scaling", &d, &a).output().unwrap(), &["--record"]);
    }
    ok(run(
        "scaling",
        &d,
        &["--dyads", "3", "--record", "high-dynamic:0", "--resume"],
    )
    .output()
    .unwrap());
    assert!(d.join("trajectories/high-dynamic-dyad0.csv").exists());
    ok(verify(&d));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn an_array_with_extra_elements_is_refused_not_truncated() {
    let dir = tmp("arrays");
    std::fs::create_dir_all(&dir).unwrap();
    let body = std::fs::read_to_string(cfg("scaling")).unwrap();
    for (extra, line) in [
        ("[arena]\ntop = [0.0, 5.2, 1.0]\n", "top = [0.0, 5.2, 1.0]"),
        ("[arena]\nstart_1 = [1.0]\n", "start_1 = [1.0]"),
        (
            "[adaptive]\nlearners = [\"actor-critic\", \"actor-critic\", \"random\"]\n",
            "learners = [",
        ),
    ] {
        let c = dir.join("exp.toml");
        std::fs::write(&c, format!("{extra}\n{body}")).unwrap();
        refused(
            crl().args(["check", c.to_str().unwrap()]).output().unwrap(),
            &["exp.toml", "line", line, "expected an array of 2 elements"],
        );
    }
    let c = dir.join("exp.toml");
    std::fs::write(
        &c,
        body.replace("dyads = 50", "dyads = 50\nlearners = [\"fixed\"]"),
    )
    .unwrap();
    refused(
        crl().args(["check", c.to_str().unwrap()]).output().unwrap(),
        &["expected an array of 2 elements"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}
