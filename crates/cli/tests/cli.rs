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

/// `crl ARGS` with its standard output closed before it writes (the reader of a pipe gone).
fn with_closed_stdout(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_crl"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run crl");
    drop(child.stdout.take());
    child.wait_with_output().expect("wait for crl")
}

/// `crl ARGS` writing its standard output to a full device.
fn with_full_stdout(args: &[&str]) -> Output {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    Command::new(env!("CARGO_BIN_EXE_crl"))
        .args(args)
        .stdout(full)
        .output()
        .expect("run crl")
}

#[test]
fn a_closed_stdout_ends_quietly_and_a_full_one_is_an_error_for_every_command() {
    let dir = tmp("pipes");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("c.toml");
    std::fs::write(&cfg, COND).unwrap();
    let c = cfg.to_str().unwrap();
    let d = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let (res, s1, s2, merged) = (d("res"), d("s1"), d("s2"), d("merged"));
    let (html, hum) = (d("r.html"), d("hum"));
    let table = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../experiments/human/hawkins-goldstone-2016-rounds.csv");
    let table = table.to_str().unwrap();
    let q = ["--quiet", "--force"];
    let commands: Vec<Vec<&str>> = vec![
        vec!["check", c],
        [&["run", c, "--out", &res, "--record", "c:0"][..], &q].concat(),
        [&["run", c, "--out", &s1, "--shard", "1/2"][..], &q].concat(),
        [&["run", c, "--out", &s2, "--shard", "2/2"][..], &q].concat(),
        vec!["merge", &merged, &s1, &s2, "--force"],
        vec!["verify", &res],
        vec![
            "replay",
            &res,
            "--condition",
            "c",
            "--dyad",
            "0",
            "--out",
            &html,
            "--force",
        ],
        vec!["humans", "--data", table, "--out", &hum, "--force"],
        vec!["--help"],
        vec!["--version"],
    ];
    for args in &commands {
        let o = with_closed_stdout(args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o));
        assert!(o.stderr.is_empty(), "{args:?}: {}", text(&o));
        let o = with_full_stdout(args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        let t = text(&o);
        assert!(
            t.starts_with("error: cannot write to standard output: No space left on device"),
            "{args:?}: {t}"
        );
        assert!(!t.contains("internal error"), "{t}");
    }
    // The work itself was done and is whole.
    let o = crl(&["verify", &res]);
    assert!(o.status.success(), "{}", text(&o));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn absurd_options_and_learner_params_are_refused_with_the_bound() {
    let dir = tmp("bounds");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("c.toml");
    std::fs::write(&cfg, COND).unwrap();
    let c = cfg.to_str().unwrap();
    let out = dir.join("out");
    let o = crl(&[
        "run",
        c,
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "100000",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o).contains("--threads 100000: at most 1024"),
        "{}",
        text(&o)
    );
    assert!(!out.exists(), "a refused run left {}", out.display());
    // Unknown learner sections and keys, in the file and through --set, for check and run.
    bad_config(
        "params-key",
        &format!("[adaptive.params.q-softmax]\ntau = 2.0\nalphax = 1\n{COND}"),
        &[
            "bad.toml:3:1",
            "adaptive.params.q-softmax.alphax",
            "alpha, gamma, tau",
        ],
    );
    bad_config(
        "params-learner",
        &format!("[adaptive.params.nope]\nz = 1\n{COND}"),
        &["bad.toml:1:1", "no learner `nope`", "q-softmax"],
    );
    bad_config(
        "params-none",
        &format!("[adaptive.params.random]\nz = 1\n{COND}"),
        &["`random` takes no parameters"],
    );
    bad_config(
        "extra-element",
        &format!("[arena]\ntop = [0.0, 5.2, 1.0]\n{COND}"),
        &["line 2", "2 elements, found 3"],
    );
    bad_config(
        "delta",
        &format!("[adaptive.actor-critic]\ndelta = 1e308\n{COND}"),
        &["bad.toml:2:1", "adaptive.actor-critic.delta", "[0, 1]"],
    );
    bad_config(
        "huge-rounds",
        &COND.replace("rounds = 5", "rounds = 4294967295"),
        &["bad.toml:5:1", "at most 1000000 rounds per dyad"],
    );
    for set in [
        "adaptive.params.q-softmax.tax=1",
        "adaptive.params.x.y=1",
        "body.k_v=1e300",
    ] {
        let o = crl(&["check", c, "--set", set]);
        assert_eq!(o.status.code(), Some(1), "{set}");
        assert!(!text(&o).contains("allowed here: \n"), "{}", text(&o));
    }
    let o = crl(&["check", c, "--set", "adaptive.params.q-softmax.tau=2"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = crl(&["check", c, "--set", "experiment.seed=18446744073709551616"]);
    assert!(
        text(&o).contains("0..=18446744073709551615"),
        "{}",
        text(&o)
    );
    std::fs::write(&cfg, b"[experiment]\nname = \"\xff\"\n").unwrap();
    let o = crl(&["check", c]);
    assert!(
        text(&o).contains("c.toml: line 2, column 9: not UTF-8"),
        "{}",
        text(&o)
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn command_line_sizes_keep_the_file_bounds() {
    let dir = tmp("cli-sizes");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("c.toml");
    std::fs::write(&cfg, COND).unwrap();
    let out = dir.join("out");
    let o = crl(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--dyads",
        "4294967295",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("at most 10000000 dyads"), "{}", text(&o));
    assert!(!out.exists());
    // A huge argument is not echoed whole.
    let huge = format!("c:{}", "9".repeat(100_000));
    let o = crl(&[
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--record",
        &huge,
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("--record c:999"), "{}", text(&o));
    assert!(o.stderr.len() < 2000, "{} bytes", o.stderr.len());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn usage_errors_exit_64_and_user_errors_1_leaving_2_to_internal_errors() {
    // clap cannot parse it: its usage message, and EX_USAGE.
    let o = crl(&["run"]);
    assert_eq!(o.status.code(), Some(64), "{}", text(&o));
    assert!(text(&o).contains("Usage:"), "{}", text(&o));
    let o = crl(&["frobnicate"]);
    assert_eq!(o.status.code(), Some(64), "{}", text(&o));
    // Help and version are no errors.
    assert_eq!(crl(&["--help"]).status.code(), Some(0));
    assert_eq!(crl(&["--version"]).status.code(), Some(0));
    // An internal error (a panic injected in the finish): one line, exit code 2.
    let d = tmp("panic");
    let o = Command::new(env!("CARGO_BIN_EXE_crl"))
        .args([
            "run",
            paper().to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
        ])
        .args(["--dyads", "1", "--quiet"])
        .env("CRL_FAULT", "panic:committed")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.starts_with("error: internal error (a bug in crl; please report it): ")
            && err.contains("injected at committed")
            && err.trim_end().lines().count() == 1,
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
    // A file that does not exist: one message, exit code 1.
    let o = crl(&["check", "/nonexistent/experiment.toml"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).starts_with("error: "), "{}", text(&o));
}

#[test]
fn replay_writes_beside_the_results_by_default_and_the_directory_still_verifies() {
    let p = paper();
    let d = tmp("replay-default");
    let ds = d.to_str().unwrap();
    let o = crl(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        ds,
        "--dyads",
        "1",
        "--quiet",
        "--record",
        "high-dynamic:0",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let o = crl(&["replay", ds, "--condition", "high-dynamic", "--dyad", "0"]);
    assert!(o.status.success(), "{}", text(&o));
    let page = d.join("replay-high-dynamic-0.html");
    assert!(
        text(&o).contains(&page.display().to_string()),
        "{}",
        text(&o)
    );
    assert!(std::fs::read_to_string(&page).unwrap().contains("<html"));
    // The page beside the results is no file of theirs: they still verify, and a second replay
    // asks for --force.
    let o = crl(&["verify", ds]);
    assert!(o.status.success(), "{}", text(&o));
    let o = crl(&["replay", ds, "--condition", "high-dynamic", "--dyad", "0"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("--force"), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&d);
}
