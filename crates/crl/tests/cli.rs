//! The `crl` binary end to end: outputs, determinism across thread counts, bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn crl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crl"))
        .args(args)
        .output()
        .expect("run crl")
}

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crl-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn run_writes_every_output_and_the_same_bytes_at_any_thread_count() {
    let p = paper();
    let a = tmp("t1");
    let b = tmp("t2");
    let oa = crl(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
        "--threads",
        "1",
        "--dyads",
        "6",
    ]);
    assert!(oa.status.success(), "{}", text(&oa));
    let ob = crl(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
        "--threads",
        "2",
        "--dyads",
        "6",
    ]);
    assert!(ob.status.success(), "{}", text(&ob));
    for f in ["rounds.csv", "dyads.csv", "policies.csv", "summary.json"] {
        let x = std::fs::read(a.join(f)).unwrap();
        let y = std::fs::read(b.join(f)).unwrap();
        assert!(!x.is_empty());
        assert!(x == y, "{f} differs between 1 and 2 threads");
    }
    // rounds.csv: one row per counted round: 6 dyads x (50 + 50 + 60 + 60) rounds.
    let rounds = std::fs::read_to_string(a.join("rounds.csv")).unwrap();
    assert_eq!(rounds.lines().count(), 1 + 6 * 220);
    assert!(rounds.starts_with(
        "condition,dyad,round,high_at,action_1,action_2,state_1,state_2,payoff_1,payoff_2,outcome,direction,steps,replays,timeout,timeout_kind\n"
    ));
    // timeout_kind is `escape` or `standoff` exactly on the rows that timed out, and the
    // summary's counts are those of the file.
    let s = std::fs::read_to_string(a.join("summary.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&s).unwrap();
    let mut escapes_seen = 0;
    for c in json["conditions"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let (mut t, mut e, mut st) = (0, 0, 0);
        for line in rounds
            .lines()
            .skip(1)
            .filter(|l| l.starts_with(&format!("{name},")))
        {
            let f: Vec<&str> = line.split(',').collect();
            match (f[14], f[15]) {
                ("true", "escape") => (t, e) = (t + 1, e + 1),
                ("true", "standoff") => (t, st) = (t + 1, st + 1),
                ("false", "") => {}
                other => panic!("{name}: timeout and kind {other:?}"),
            }
        }
        assert_eq!(c["timeouts"], t, "{name}");
        assert_eq!(c["escapes"], e, "{name}");
        assert_eq!(c["standoffs"], st, "{name}");
        escapes_seen += e;
    }
    assert!(escapes_seen > 0);
    let report = std::fs::read_to_string(a.join("report.md")).unwrap();
    assert!(report.contains("| condition | timeouts | escapes | standoffs | replays |"));
    let dyads = std::fs::read_to_string(a.join("dyads.csv")).unwrap();
    assert_eq!(dyads.lines().count(), 1 + 4 * 6);
    // The summary has the schema's keys.
    let s = std::fs::read_to_string(a.join("summary.json")).unwrap();
    for key in [
        "\"experiment\": \"paper\"",
        "\"seed\": 1",
        "\"conditions\"",
        "\"tests\"",
        "\"efficiency\"",
        "\"adaptive_reliance\"",
        "\"replays\"",
        "\"mode\": \"ballistic\"",
        "\"model\": \"td-learning\"",
    ] {
        assert!(s.contains(key), "{key} missing from summary.json");
    }
    // The printed table names the conditions.
    assert!(text(&oa).contains("high-dynamic"));
    // A different seed gives different rounds.
    let c = tmp("seed2");
    let oc = crl(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        c.to_str().unwrap(),
        "--dyads",
        "6",
        "--seed",
        "2",
    ]);
    assert!(oc.status.success());
    assert_ne!(
        std::fs::read(c.join("rounds.csv")).unwrap(),
        rounds.as_bytes()
    );
    // Existing results are not overwritten without --force.
    let again = crl(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
        "--dyads",
        "6",
    ]);
    assert!(!again.status.success());
    assert!(text(&again).contains("--force"));
    for d in [a, b, c] {
        let _ = std::fs::remove_dir_all(d);
    }
}

fn bad_config(name: &str, body: &str, expect: &[&str]) {
    let dir = tmp(name);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, body).unwrap();
    let out = dir.join("out");
    let o = crl(&["run", cfg.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!o.status.success(), "{name} should fail");
    let t = text(&o);
    assert!(t.contains("bad.toml"), "{name}: message names no file: {t}");
    for e in expect {
        assert!(t.contains(e), "{name}: `{e}` missing from: {t}");
    }
    assert!(!t.contains("panicked"), "{t}");
    assert!(!out.join("summary.json").exists(), "{name} left results");
    let _ = std::fs::remove_dir_all(dir);
}

const COND: &str = "[[condition]]\nname = \"c\"\nmodel = \"crl\"\npayoff = { high = 4, low = 1 }\nrounds = 5\ndyads = 2\n";

#[test]
fn bad_input_is_refused_with_file_key_and_allowed_values() {
    bad_config(
        "unknown",
        &format!("[body]\nspeed = 1\n{COND}"),
        &["speed", "line 2", "dt"],
    );
    bad_config(
        "radius",
        &format!("[arena]\ntie_radius = -1.0\n{COND}"),
        &["arena.tie_radius", ">= 0"],
    );
    bad_config(
        "dt",
        &format!("[body]\ndt = 0\n{COND}"),
        &["body.dt", "> 0"],
    );
    bad_config(
        "prob",
        &format!("[adaptive.actor-critic]\ngamma = 2.0\n{COND}"),
        &["gamma", "[0, 1]"],
    );
    bad_config(
        "dyads",
        &COND.replace("dyads = 2", "dyads = 0"),
        &["dyads", "at least 1"],
    );
    bad_config(
        "model",
        &COND.replace("\"crl\"", "\"deep-q\""),
        &["deep-q", "crl", "td-learning"],
    );
    bad_config(
        "learner",
        &format!("[adaptive]\nlearners = [\"actor-critic\", \"nope\"]\n{COND}"),
        &["nope", "actor-critic"],
    );
    let o = crl(&["run", "/no/such/file.toml", "--out", "/tmp/none"]);
    assert!(!o.status.success());
    assert!(text(&o).contains("/no/such/file.toml"));
    let p = paper();
    let o = crl(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        "/tmp/none",
        "--dyads",
        "0",
    ]);
    assert!(!o.status.success());
    let o = crl(&["check", p.to_str().unwrap(), "--set", "body.nope=1"]);
    assert!(!o.status.success());
    assert!(text(&o).contains("nope") && text(&o).contains("dt"));
    let o = crl(&["check", p.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
}
