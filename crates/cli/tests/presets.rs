//! Presets from the command line: `--preset` and `--set reactive.preset` give exactly the preset's
//! model or name the conflicting keys, `crl check --print` shows what is in force, and the
//! manifest records the preset.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn crl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_crl"))
        .args(args)
        .output()
        .expect("run crl")
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn paper() -> String {
    root()
        .join("experiments/paper.toml")
        .to_str()
        .unwrap()
        .to_owned()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crl-presets-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn check_print_shows_the_model_in_force() {
    let p = paper();
    // No preset: the defaults, which are ref-2017's values, and no preset key.
    let o = crl(&["check", &p, "--print"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let plain: toml::Table = stdout(&o).parse().unwrap();
    assert!(plain["reactive"].get("preset").is_none());
    assert_eq!(plain["reactive"]["combine"].as_str(), Some("mean"));
    assert_eq!(plain["reactive"]["avoid"]["k"].as_float(), Some(4.0));
    assert_eq!(plain["condition"].as_array().unwrap().len(), 4);
    // The printed configuration is complete: checked and printed again, it is the same text.
    let dir = tmp("print");
    std::fs::create_dir_all(&dir).unwrap();
    // Its human table is relative to the file, and `check` reads it as `run` would.
    let table = "human/hawkins-goldstone-2016-rounds.csv";
    std::fs::create_dir_all(dir.join("human")).unwrap();
    std::fs::copy(root().join("experiments").join(table), dir.join(table)).unwrap();
    let resolved = dir.join("resolved.toml");
    std::fs::write(&resolved, stdout(&o)).unwrap();
    let again = crl(&["check", resolved.to_str().unwrap(), "--print"]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(stdout(&again), stdout(&o));
    // A preset: its values, and its name.
    for args in [
        vec!["check", &p, "--print", "--preset", "paper-linear"],
        vec![
            "check",
            &p,
            "--print",
            "--set",
            "reactive.preset=paper-linear",
        ],
    ] {
        let o = crl(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let t: toml::Table = stdout(&o).parse().unwrap();
        let r = &t["reactive"];
        assert_eq!(r["preset"].as_str(), Some("paper-linear"));
        assert_eq!(r["combine"].as_str(), Some("sum"));
        for b in ["seek_high", "seek_low", "avoid"] {
            assert_eq!(r[b]["transfer"].as_str(), Some("linear"), "{b}");
            assert_eq!(r[b]["c"].as_float(), Some(1.0), "{b}");
        }
        // Everything outside the reactive section is what the file says.
        assert_eq!(t["body"], plain["body"]);
        assert_eq!(t["condition"], plain["condition"]);
    }
    // Without --print, check says ok.
    let o = crl(&["check", &p, "--preset", "ref-2017"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("ok (4 conditions)"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_conflicting_key_is_refused_by_name_with_both_values() {
    let p = paper();
    // --set against the preset.
    let o = crl(&[
        "run",
        &p,
        "--out",
        tmp("conflict").to_str().unwrap(),
        "--preset",
        "paper-linear",
        "--set",
        "reactive.avoid.k=2",
        "--set",
        "rounds.timeout_s=3",
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("preset `paper-linear` conflicts with 1 explicit key(s): `reactive.avoid.k` = 2.0 (--set) but the preset has 0.0"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    assert!(!tmp("conflict").join("summary.json").exists());
    // A key of the file against the preset: located in the file.
    let dir = tmp("file");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("mine.toml");
    std::fs::write(
        &cfg,
        "[reactive]\npreset = \"paper-linear\"\nforward = 0.5\n\n[[condition]]\nname = \"c\"\nmodel = \"crl\"\npayoff = { high = 4, low = 1 }\nrounds = 5\ndyads = 2\n",
    )
    .unwrap();
    let o = crl(&["check", cfg.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("mine.toml: preset `paper-linear` conflicts with 1 explicit key(s): `reactive.forward` = 0.5 (")
            && e.contains("mine.toml:3:1) but the preset has 0.3"),
        "{e}"
    );
    // Two different presets at once.
    let o = crl(&[
        "check",
        &p,
        "--preset",
        "paper-linear",
        "--set",
        "reactive.preset=ref-2017",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("a second preset"), "{}", stderr(&o));
    // An unknown name lists the shipped ones.
    let o = crl(&["check", &p, "--preset", "paper"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("ref-2017, paper-linear"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_preset_by_name_by_file_and_by_set_runs_the_same_model_and_the_manifest_records_it() {
    let p = paper();
    let dir = tmp("runs");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("linear.toml");
    std::fs::copy(root().join("experiments/presets/paper-linear.toml"), &file).unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec![
            "run",
            &p,
            "--out",
            out.to_str().unwrap(),
            "--dyads",
            "3",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        let o = crl(&args);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        out
    };
    let by_name = run("name", &["--preset", "paper-linear"]);
    let by_set = run("set", &["--set", "reactive.preset=paper-linear"]);
    let by_file = run("file", &["--preset", file.to_str().unwrap()]);
    let plain = run("plain", &[]);
    let read = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
    for f in ["rounds.csv", "dyads.csv", "policies.csv"] {
        assert!(read(&by_name, f) == read(&by_set, f), "{f}");
        assert!(read(&by_name, f) == read(&by_file, f), "{f}");
    }
    // It takes effect: the linear reactive layer plays other dynamic rounds.
    assert!(read(&by_name, "rounds.csv") != read(&plain, "rounds.csv"));
    // The manifest's resolved configuration names the preset in force and holds its values.
    let manifest = |d: &Path| -> serde_json::Value {
        serde_json::from_slice(&read(d, "manifest.json")).unwrap()
    };
    let resolved = |d: &Path| -> toml::Table {
        manifest(d)["resolved_config"][0]
            .as_str()
            .unwrap()
            .parse()
            .unwrap()
    };
    let r = resolved(&by_name);
    assert_eq!(r["reactive"]["preset"].as_str(), Some("paper-linear"));
    assert_eq!(r["reactive"]["combine"].as_str(), Some("sum"));
    let abs = std::fs::canonicalize(&file).unwrap();
    assert_eq!(
        resolved(&by_file)["reactive"]["preset"].as_str(),
        abs.to_str()
    );
    assert!(resolved(&plain)["reactive"].get("preset").is_none());
    // Shards of a preset run merge (the merge re-reads the resolved configuration).
    let s1 = run("s1", &["--preset", "paper-linear", "--shard", "1/2"]);
    let s2 = run("s2", &["--preset", "paper-linear", "--shard", "2/2"]);
    let merged = dir.join("merged");
    let o = crl(&[
        "merge",
        merged.to_str().unwrap(),
        s1.to_str().unwrap(),
        s2.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(read(&merged, "rounds.csv") == read(&by_name, "rounds.csv"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_calibrated_preset_is_found_by_name_in_experiments_presets() {
    let p = paper();
    let o = crl(&["check", &p, "--print", "--preset", "calibrated"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t: toml::Table = stdout(&o).parse().unwrap();
    // The file is the committed one: its values are in force, and it is recorded by its path.
    let file: toml::Table =
        std::fs::read_to_string(root().join("experiments/presets/calibrated.toml"))
            .unwrap()
            .parse()
            .unwrap();
    for (section, key) in [("reactive", "forward"), ("reactive", "combine")] {
        assert_eq!(t[section][key], file[section][key], "{section}.{key}");
    }
    assert_eq!(
        t["adaptive"]["actor-critic"]["eta"],
        file["adaptive"]["actor-critic"]["eta"]
    );
    assert!(
        t["reactive"]["preset"]
            .as_str()
            .unwrap()
            .ends_with("experiments/presets/calibrated.toml")
    );
    // An unknown name lists the shipped names and the folder's, calibrated among them.
    let o = crl(&["check", &p, "--preset", "calibrate"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("preset `calibrate`")
            && e.contains("ref-2017, paper-linear, calibrated")
            && e.contains("calibrate.toml"),
        "{e}"
    );
}
