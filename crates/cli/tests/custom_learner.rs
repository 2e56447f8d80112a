//! A binary of one's own (`examples/custom_learner.rs`, the `src/main.rs` of docs/extending.md)
//! gets the whole command line with its learner: `run`, `check`, the studies and their SLURM
//! scripts take the learner the plain `crl` refuses. The example's own `registry()` is used, in
//! this process, through the same entry point its `main` calls.

use std::path::{Path, PathBuf};

use clap::Parser;
use crl_cli::{Cli, CliError, dispatch};

#[allow(dead_code)]
#[path = "../examples/custom_learner.rs"]
mod example;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn wsls_file() -> PathBuf {
    root().join("experiments/win-stay-lose-shift.toml")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crl-custom-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn cli(args: &[&str]) -> Cli {
    Cli::parse_from(std::iter::once("crl").chain(args.iter().copied()))
}

#[test]
fn the_examples_learner_runs_where_the_builtin_registry_refuses_it() {
    let file = wsls_file();
    let f = file.to_str().unwrap();
    let out = tmp("run");
    let o = out.to_str().unwrap();
    let args = [
        "run",
        f,
        "--out",
        o,
        "--dyads",
        "3",
        "--quiet",
        "--threads",
        "1",
    ];
    // The plain `crl`: an unknown learner, named with the file and the condition.
    let e = dispatch(cli(&args).command, &crl::Registry::builtin()).unwrap_err();
    assert!(matches!(e, CliError::Params { .. }), "{e:?}");
    assert!(
        e.to_string().contains("no learner `win-stay-lose-shift`"),
        "{e}"
    );
    assert!(!out.exists(), "refused before anything was written");
    // The example's binary runs it.
    let registry = example::registry().unwrap();
    dispatch(cli(&["check", f]).command, &registry).unwrap();
    dispatch(cli(&args).command, &registry).unwrap();
    assert!(out.join("manifest.json").exists());
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("wsls-vs-wsls"), "{summary}");
    let rounds = std::fs::read_to_string(out.join("rounds.csv")).unwrap();
    // A header and 3 dyads x 50 rounds of each of the 2 conditions.
    assert_eq!(rounds.lines().count(), 1 + 2 * 3 * 50);
    crl::results::verify(&out).unwrap();
    // The learner's own parameter check reaches the user with the file and the key.
    let e = dispatch(
        cli(&[
            "check",
            f,
            "--set",
            "adaptive.params.win-stay-lose-shift.epsilon=2",
        ])
        .command,
        &registry,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("`epsilon` = 2: a number in [0, 1]"),
        "{e}"
    );
    let e = dispatch(
        cli(&[
            "check",
            f,
            "--set",
            "adaptive.params.win-stay-lose-shift.rate=2",
        ])
        .command,
        &registry,
    )
    .unwrap_err();
    assert!(e.to_string().contains("allowed here: epsilon"), "{e}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_study_takes_the_learner_and_its_slurm_tasks_run_this_binary() {
    let registry = example::registry().unwrap();
    let dir = tmp("slurm");
    let d = dir.to_str().unwrap();
    let exps = root().join("experiments");
    let set = "adaptive.learners=[\"win-stay-lose-shift\", \"actor-critic\"]";
    dispatch(
        cli(&[
            "ablate",
            "--experiments",
            exps.to_str().unwrap(),
            "--slurm",
            d,
            "--shards",
            "2",
            "--set",
            set,
        ])
        .command,
        &registry,
    )
    .unwrap();
    let array = std::fs::read_to_string(dir.join("array.sbatch")).unwrap();
    let me = std::env::current_exe().unwrap();
    assert!(
        array.contains(&format!("exec '{}' run ", me.display())),
        "{array}"
    );
    assert!(array.contains("win-stay-lose-shift"), "{array}");
    let merge = std::fs::read_to_string(dir.join("merge.sbatch")).unwrap();
    assert!(
        merge.contains(&format!("'{}' merge", me.display())),
        "{merge}"
    );
    // And the study itself runs with the learner (the built-ins refuse it).
    let out = tmp("ablate");
    let o = out.to_str().unwrap();
    let args = [
        "ablate",
        "--experiments",
        exps.to_str().unwrap(),
        "--out",
        o,
        "--dyads",
        "2",
        "--quiet",
        "--set",
        set,
    ];
    assert!(dispatch(cli(&args).command, &crl::Registry::builtin()).is_err());
    dispatch(cli(&args).command, &registry).unwrap();
    assert!(out.join("ablation.svg").exists());
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_guide_shows_the_example_binary_whole() {
    let guide = std::fs::read_to_string(root().join("docs/extending.md")).unwrap();
    let example = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/custom_learner.rs"),
    )
    .unwrap();
    // From its first `use` on, the example is the guide's src/main.rs, byte for byte.
    let body = &example[example.find("use std::process::ExitCode;").unwrap()..];
    assert!(
        guide.contains(body),
        "docs/extending.md must hold examples/custom_learner.rs from its first `use` on"
    );
}

/// An experiment file of one condition: `model` and the part keys as given.
fn model_file(dir: &Path, name: &str, keys: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let f = dir.join(name);
    std::fs::write(
        &f,
        format!(
            "[experiment]\nname = \"variant\"\nseed = 3\n\n[[condition]]\nname = \"c\"\n{keys}\npayoff = {{ high = 4, low = 1 }}\nrounds = 20\ndyads = 4\n"
        ),
    )
    .unwrap();
    f
}

#[test]
fn a_registered_model_is_named_by_the_file_and_is_its_parts() {
    let dir = tmp("models");
    let named = model_file(&dir, "named.toml", "model = \"crl-unbridged\"");
    let parts = model_file(&dir, "parts.toml", "model = \"crl\"\nbridge = \"none\"");
    let n = named.to_str().unwrap();
    // The plain `crl` does not know the model: located at the key, the registered names listed.
    let e = dispatch(cli(&["check", n]).command, &crl::Registry::builtin()).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{n}:7:1: condition `c`: unknown model `crl-unbridged`; registered: adaptive-only, contextual-only, crl, crl-contextual, reactive-only, td-learning, td-learning-contextual"
        )
    );
    // An unknown part named by the condition is located at its own key.
    let bad = model_file(&dir, "bad.toml", "model = \"crl\"\nlaunch = \"catapult\"");
    let e = dispatch(
        cli(&["check", bad.to_str().unwrap()]).command,
        &crl::Registry::builtin(),
    )
    .unwrap_err();
    assert!(
        e.to_string().ends_with(
            ":8:1: condition `c`: unknown launch rule `catapult`; registered: aim-at-choice, from-start"
        ),
        "{e}"
    );
    // The example's binary runs it, and it plays as CRL with its bridge named off in the file:
    // the same rounds, bit for bit.
    let registry = example::registry().unwrap();
    let run = |file: &Path, out: &Path| {
        let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
        let args = ["run", f, "--out", o, "--quiet", "--threads", "1"];
        dispatch(cli(&args).command, &registry).unwrap();
        std::fs::read(out.join("rounds.csv")).unwrap()
    };
    let by_name = run(&named, &dir.join("out-named"));
    let by_parts = run(&parts, &dir.join("out-parts"));
    let crl = run(
        &model_file(&dir, "crl.toml", "model = \"crl\""),
        &dir.join("out-crl"),
    );
    assert_eq!(by_name, by_parts);
    assert_ne!(by_name, crl, "the bridge changes the play");
    let _ = std::fs::remove_dir_all(&dir);
}
