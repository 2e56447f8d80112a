//! The contextual layer's keys at the command line: `crl check` and `crl run` refuse a memory
//! size of 0 or beyond its bound, a threshold outside [0, 1] and a `[contextual]` table in a file
//! whose models have no layer, naming the key and what is allowed, before any work; `crl check
//! --print` shows the keys; the contextual experiment and the partners run.

mod support;

use support::{crl, experiment, text, tmp};

fn file(dir: &std::path::Path, contextual: &str, model: &str) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("c.toml");
    std::fs::write(
        &p,
        format!(
            "[experiment]\nseed = 1\n\n[contextual]\n{contextual}\n\n[[condition]]\nname = \"c\"\nmodel = \"{model}\"\npayoff = {{ high = 4, low = 1 }}\nrounds = 5\ndyads = 2\n"
        ),
    )
    .unwrap();
    p
}

#[test]
fn bad_contextual_values_are_refused_by_check_and_run_naming_key_and_bounds() {
    let dir = tmp("contextual", "bad");
    for (line, model, message) in [
        (
            "ltm_height = 0",
            "crl-contextual",
            "c.toml:5:1: `contextual.ltm_height` = 0: an integer in [1, 1024]",
        ),
        (
            "sequence_width = 100000",
            "crl-contextual",
            "c.toml:5:1: `contextual.sequence_width` = 100000: an integer in [1, 256]",
        ),
        (
            "selection_threshold = 1.5",
            "td-learning-contextual",
            "c.toml:5:1: `contextual.selection_threshold` = 1.5: a number in [0, 1]",
        ),
        (
            "discrepancy_threshold = -0.1",
            "contextual-only",
            "c.toml:5:1: `contextual.discrepancy_threshold` = -0.1: a number in [0, 1]",
        ),
        (
            "ltm_height = 4",
            "crl",
            "c.toml:4:1: `contextual`: no condition's model has a contextual layer (the conditions run crl); allowed only with a model that has one: contextual-only, crl-contextual, td-learning-contextual",
        ),
        (
            "ltm_heigth = 4",
            "crl-contextual",
            "unknown field `ltm_heigth`, expected one of `ltm_height`, `sequence_width`",
        ),
    ] {
        let p = file(&dir, line, model);
        let out = dir.join("out");
        for args in [
            vec!["check", p.to_str().unwrap()],
            vec!["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()],
        ] {
            let o = crl().args(&args).output().unwrap();
            assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
            assert!(text(&o).contains(message), "{args:?}: {}", text(&o));
            assert!(!out.exists(), "{args:?} started a run");
        }
    }
}

#[test]
fn check_print_shows_the_contextual_keys_and_set_reaches_them() {
    let o = crl()
        .args([
            "check",
            experiment("contextual").to_str().unwrap(),
            "--print",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let printed = String::from_utf8_lossy(&o.stdout);
    for key in [
        "ltm_height = 20",
        "sequence_width = 5",
        "discrepancy_threshold = 0.5",
        "selection_threshold = 0.5",
        "wta = 0.9",
        "trigger_reset = 2.0",
        "trigger_decay = 0.5",
    ] {
        assert!(printed.contains(key), "{key} not printed");
    }
    // `--set` reaches a key of a file without the table, and its bound holds there too.
    let o = crl()
        .args([
            "check",
            experiment("paper").to_str().unwrap(),
            "--set",
            "contextual.wta=2",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o).contains("`contextual.wta` = 2: a number in [0, 1]"),
        "{}",
        text(&o)
    );
}

#[test]
fn the_contextual_experiment_and_the_partners_check() {
    for name in ["contextual", "partners"] {
        let o = crl()
            .args(["check", experiment(name).to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", text(&o));
    }
}
