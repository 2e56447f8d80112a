//! The defects of "nothing lost, round three", each reproduced end to end: readers that
//! verify what they read, single files and the clear path, injection and absurd values, scale
//! and long studies. Each test failed before its fix.

use std::path::{Path, PathBuf};
use std::process::Output;

mod support;

use support::{crl, ok, text};

fn tmp(name: &str) -> PathBuf {
    support::tmp("crl-integrity", name)
}

/// Fails with exit code 1 (a clear refusal, not a panic) and says every one of `what`.
fn refused(o: Output, what: &[&str]) -> String {
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    for w in what {
        assert!(t.contains(w), "`{w}` not in: {t}");
    }
    assert!(!t.contains("internal error"), "{t}");
    t
}

/// A small experiment file of one condition `name` (td-learning, 4 rounds, 2 dyads) in `dir`.
fn small(dir: &Path, name: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("small.toml");
    std::fs::write(
        &p,
        format!(
            "[[condition]]\nname = \"{name}\"\nmodel = \"crl\"\npayoff = {{ high = 4, low = 1 }}\nrounds = 4\ndyads = 2\n"
        ),
    )
    .unwrap();
    p
}

fn run(config: &Path, out: &Path, extra: &[&str]) -> Output {
    support::run(config, out, extra).output().unwrap()
}

fn replay(results: &Path, condition: &str, out: &Path, extra: &[&str]) -> Output {
    crl()
        .args([
            "replay",
            results.to_str().unwrap(),
            "--condition",
            condition,
            "--dyad",
            "0",
            "--out",
            out.to_str().unwrap(),
        ])
        .args(extra)
        .output()
        .unwrap()
}

// ---- 3. Injection and absurd values ----

#[test]
fn a_condition_named_like_a_placeholder_stays_a_name_in_the_replay_page() {
    let d = tmp("placeholder");
    let cfg = small(&d, "__DATA__");
    let r = d.join("r");
    ok(run(&cfg, &r, &["--record", "__DATA__:0"]));
    let page = d.join("page.html");
    ok(replay(&r, "__DATA__", &page, &[]));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("<title>crl replay — __DATA__, dyad 0</title>"),
        "{}",
        &html[..600]
    );
    assert!(html.contains("<h1>__DATA__, dyad 0</h1>"));
    // The data is in the page once, in its script element.
    assert_eq!(html.matches("\"rounds\":").count(), 1);
    assert!(!html.contains("unsafe-inline"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn absurd_physical_values_are_refused_before_any_run() {
    let d = tmp("absurd");
    let cfg = small(&d, "c");
    for set in ["body.k_w=1e308", "arena.body_radius=1e308"] {
        let key = set.split('=').next().unwrap();
        let o = crl()
            .args(["check", cfg.to_str().unwrap(), "--set", set])
            .output()
            .unwrap();
        refused(o, &[key, "infinite or NaN"]);
        let r = d.join("r");
        refused(run(&cfg, &r, &["--set", set]), &[key]);
        assert!(!r.exists(), "a refused run creates nothing");
    }
    let _ = std::fs::remove_dir_all(&d);
}

// ---- 2. Single files and the clear path ----

/// Every file under `dir` with its bytes, links as their targets' names (not followed).
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd {
            let p = e.unwrap().path();
            let m = std::fs::symlink_metadata(&p).unwrap();
            if m.file_type().is_symlink() {
                let t = std::fs::read_link(&p).unwrap();
                out.push((p, t.to_string_lossy().into_owned().into_bytes()));
            } else if m.is_dir() {
                stack.push(p);
            } else {
                let bytes = std::fs::read(&p).unwrap();
                out.push((p, bytes));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn a_single_files_temporary_is_never_a_users_file_or_another_writers() {
    let d = tmp("temporaries");
    let cfg = small(&d, "c");
    let r = d.join("r");
    ok(run(&cfg, &r, &["--record", "c:0"]));
    // The user's `page.part` beside the page stays as it is.
    let pages = d.join("pages");
    std::fs::create_dir_all(&pages).unwrap();
    std::fs::write(pages.join("page.part"), "mine\n").unwrap();
    ok(replay(&r, "c", &pages.join("page.html"), &[]));
    assert_eq!(
        std::fs::read_to_string(pages.join("page.part")).unwrap(),
        "mine\n"
    );
    // An interrupted run's journal `rounds.csv.part` is not a replay's temporary: the run
    // still resumes to a directory that verifies.
    let r2 = d.join("r2");
    let o = support::run(&cfg, &r2, &[])
        .env("CRL_FAULT", "fail:report.md.part")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let journal = std::fs::read(r2.join("rounds.csv.part")).unwrap();
    ok(replay(&r, "c", &r2.join("rounds.csv.html"), &[]));
    assert_eq!(std::fs::read(r2.join("rounds.csv.part")).unwrap(), journal);
    ok(run(&cfg, &r2, &["--resume"]));
    ok(crl()
        .args(["verify", r2.to_str().unwrap()])
        .output()
        .unwrap());
    // The page and the user's file, and no temporary left beside them.
    let left: Vec<String> = std::fs::read_dir(&pages)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");
    let _ = std::fs::remove_dir_all(&d);
}

fn humans_data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../experiments/human/hawkins-goldstone-2016-rounds.csv")
}

#[test]
fn a_humans_table_is_never_one_of_the_files_its_results_will_have() {
    let d = tmp("humans-table");
    let data = humans_data();
    let hx = d.join("hx");
    for name in [
        "dyads.csv",
        "summary.json",
        "manifest.json",
        "trajectories/a-dyad0.csv",
    ] {
        let o = crl()
            .args([
                "humans",
                "--data",
                data.to_str().unwrap(),
                "--out",
                hx.to_str().unwrap(),
                "--table",
                hx.join(name).to_str().unwrap(),
            ])
            .output()
            .unwrap();
        refused(o, &["results", "write elsewhere"]);
        assert!(!hx.exists(), "refused before anything is written");
    }
    // Beside them under a name of its own, it is written, and the results verify.
    ok(crl()
        .args([
            "humans",
            "--data",
            data.to_str().unwrap(),
            "--out",
            hx.to_str().unwrap(),
            "--table",
            hx.join("table.csv").to_str().unwrap(),
        ])
        .output()
        .unwrap());
    ok(crl()
        .args(["verify", hx.to_str().unwrap()])
        .output()
        .unwrap());
    let _ = std::fs::remove_dir_all(&d);
}

#[cfg(unix)]
#[test]
fn the_clear_path_never_follows_a_link() {
    use std::os::unix::fs::symlink;
    let d = tmp("links");
    let cfg = small(&d, "c");
    let r = d.join("r");
    ok(run(&cfg, &r, &["--record", "c:0"]));
    // Another folder of the user's, with a file of a trajectory's name, linked in as
    // `trajectories`; and an output replaced by a link to a file of the user's.
    let other = d.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("c-dyad0.csv"), "the user's\n").unwrap();
    std::fs::write(other.join("notes.txt"), "mine\n").unwrap();
    std::fs::remove_dir_all(r.join("trajectories")).unwrap();
    symlink(&other, r.join("trajectories")).unwrap();
    let outside = d.join("outside.csv");
    std::fs::write(&outside, "outside\n").unwrap();
    std::fs::remove_file(r.join("policies.csv")).unwrap();
    symlink(&outside, r.join("policies.csv")).unwrap();
    let before = snapshot(&other);
    // Without --force the links are named and nothing is touched.
    refused(
        run(&cfg, &r, &["--resume"]),
        &["symbolic link", "trajectories", "policies.csv"],
    );
    // With --force the links go as links: their targets are as they were.
    ok(run(&cfg, &r, &["--record", "c:0", "--force"]));
    assert_eq!(snapshot(&other), before);
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "outside\n");
    let m = std::fs::symlink_metadata(r.join("trajectories")).unwrap();
    assert!(m.is_dir() && !m.file_type().is_symlink());
    ok(crl()
        .args(["verify", r.to_str().unwrap()])
        .output()
        .unwrap());
    let _ = std::fs::remove_dir_all(&d);
}

// ---- 1. Readers verify what they read ----

/// Replace `from` by `to` once in `dir/name`.
fn edit(dir: &Path, name: &str, from: &str, to: &str) {
    let p = dir.join(name);
    let t = std::fs::read_to_string(&p).unwrap();
    assert!(t.contains(from), "{from} not in {}", p.display());
    std::fs::write(&p, t.replacen(from, to, 1)).unwrap();
}

#[test]
fn resume_of_a_complete_directory_prints_only_what_verifies() {
    let d = tmp("resume-complete");
    let cfg = small(&d, "c");
    let r = d.join("r");
    ok(run(&cfg, &r, &[]));
    let o = ok(run(&cfg, &r, &["--resume"]));
    assert!(text(&o).contains("nothing to resume"), "{}", text(&o));
    // An edited efficiency is refused with verify's message, not printed.
    let dyads = std::fs::read_to_string(r.join("dyads.csv")).unwrap();
    let line = dyads.lines().nth(1).unwrap().to_string();
    let mut cells: Vec<String> = line.split(',').map(String::from).collect();
    let at = dyads
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "efficiency")
        .unwrap();
    cells[at] = "0.999".into();
    edit(&r, "dyads.csv", &line, &cells.join(","));
    refused(run(&cfg, &r, &["--resume"]), &["dyads.csv", "SHA-256"]);
    // A manifest whose digest is broken is refused too.
    let r2 = d.join("r2");
    ok(run(&cfg, &r2, &[]));
    edit(&r2, "manifest.json", "\"digest\": \"", "\"digest\": \"0");
    refused(run(&cfg, &r2, &["--resume"]), &["digest does not match"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn resume_force_with_another_seed_says_it_replaced_the_results() {
    let d = tmp("resume-force");
    let cfg = small(&d, "c");
    let r = d.join("r");
    ok(run(&cfg, &r, &["--seed", "1"]));
    let o = ok(run(&cfg, &r, &["--resume", "--force", "--seed", "2"]));
    let t = text(&o);
    assert!(t.contains("--force replaced it"), "{t}");
    assert!(!t.contains("nothing to resume"), "{t}");
    assert_eq!(crl::Manifest::read(&r).unwrap().seed, 2);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn replay_refuses_edited_rounds_and_summary() {
    let d = tmp("replay-edits");
    let cfg = small(&d, "c");
    let r = d.join("r");
    ok(run(&cfg, &r, &["--record", "c:0"]));
    let page = d.join("page.html");
    ok(replay(&r, "c", &page, &[]));
    let rounds = std::fs::read_to_string(r.join("rounds.csv")).unwrap();
    let line = rounds.lines().nth(1).unwrap().to_string();
    let mut cells: Vec<&str> = line.split(',').collect();
    cells[8] = "99";
    edit(&r, "rounds.csv", &line, &cells.join(","));
    refused(
        replay(&r, "c", &page, &["--force"]),
        &["rounds.csv", "SHA-256"],
    );
    edit(&r, "rounds.csv", &cells.join(","), &line);
    ok(replay(&r, "c", &page, &["--force"]));
    edit(
        &r,
        "summary.json",
        "\"model\": \"",
        "\"model\": \"<img src=x onerror=alert(1)>",
    );
    refused(
        replay(&r, "c", &page, &["--force"]),
        &["summary.json", "SHA-256"],
    );
    let _ = std::fs::remove_dir_all(&d);
}

// ---- 4. Scale and long studies ----

#[test]
fn a_report_of_one_dyad_says_n_too_small_not_nan() {
    let d = tmp("one-dyad");
    let p = d.join("two.toml");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        &p,
        "[[condition]]\nname = \"a\"\nmodel = \"crl\"\npayoff = { high = 4, low = 1 }\nrounds = 6\ndyads = 1\n\n[[condition]]\nname = \"b\"\nmodel = \"td-learning\"\npayoff = { high = 4, low = 1 }\nrounds = 6\ndyads = 1\n",
    )
    .unwrap();
    let r = d.join("r");
    ok(run(&p, &r, &[]));
    let report = std::fs::read_to_string(r.join("report.md")).unwrap();
    assert!(!report.contains("NaN"), "{report}");
    assert!(report.contains("n too small"), "{report}");
    let _ = std::fs::remove_dir_all(&d);
}

fn experiments() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments")
}

fn study(task: &str, out: &Path, extra: &[&str]) -> Output {
    crl()
        .args([
            task,
            "--experiments",
            experiments().to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn a_studys_side_files_and_figures_are_sealed_and_a_study_resumes_to_the_same_bytes() {
    let d = tmp("study-seal");
    let s = d.join("grid");
    let grid = ["--dyads", "1", "--set", "reactive.forward=0.3,0.35,0.4"];
    let o = ok(study("sweep", &s, &grid));
    // One dyad: no error bar, and no renderer warning about an empty stroke.
    assert!(!text(&o).contains("stroking failed"), "{}", text(&o));
    let o = ok(crl()
        .args(["verify", s.to_str().unwrap()])
        .output()
        .unwrap());
    for f in [
        "grid.csv",
        "reliance_by_round.csv",
        "sweep.svg",
        "sweep.png",
        "study.json",
    ] {
        assert!(text(&o).contains(f), "{f} not verified: {}", text(&o));
    }
    let sealed: Vec<(String, Vec<u8>)> = [
        "grid.csv",
        "sweep.svg",
        "sweep.png",
        "learning.svg",
        "study.json",
    ]
    .iter()
    .map(|f| (f.to_string(), std::fs::read(s.join(f)).unwrap()))
    .collect();
    // Two rows of grid.csv swapped (which grid-NN is which setting): refused.
    let g = String::from_utf8(sealed[0].1.clone()).unwrap();
    let lines: Vec<&str> = g.lines().collect();
    let swapped = [lines[0], lines[2], lines[1], lines[3]].join("\n") + "\n";
    std::fs::write(s.join("grid.csv"), swapped).unwrap();
    refused(
        crl()
            .args(["verify", s.to_str().unwrap()])
            .output()
            .unwrap(),
        &["grid.csv", "SHA-256"],
    );
    std::fs::write(s.join("grid.csv"), &sealed[0].1).unwrap();
    edit(&s, "reliance_by_round.csv", "condition", "kondition");
    refused(
        crl()
            .args(["verify", s.to_str().unwrap()])
            .output()
            .unwrap(),
        &["reliance_by_round.csv"],
    );
    // Killed after its run committed and before its figures: the study resumes, and makes the
    // same bytes (the edited side file too).
    for f in [
        "sweep.svg",
        "sweep.png",
        "learning.svg",
        "learning.png",
        "study.json",
    ] {
        std::fs::remove_file(s.join(f)).unwrap();
    }
    let o = study("sweep", &s, &grid);
    assert!(text(&o).contains("--resume"), "{}", text(&o));
    ok(study("sweep", &s, &[&grid[..], &["--resume"]].concat()));
    for (f, bytes) in &sealed {
        assert!(
            &std::fs::read(s.join(f)).unwrap() == bytes,
            "{f} differs after the resume"
        );
    }
    ok(crl()
        .args(["verify", s.to_str().unwrap()])
        .output()
        .unwrap());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn an_interrupted_study_resumes_with_the_flag_its_hint_names() {
    let d = tmp("study-resume");
    let s = d.join("ablate");
    let reference = d.join("reference");
    ok(study("ablate", &reference, &["--dyads", "2"]));
    // Interrupted in its run's finish (out of disk as report.md is written).
    let o = crl()
        .args([
            "ablate",
            "--experiments",
            experiments().to_str().unwrap(),
            "--out",
            s.to_str().unwrap(),
            "--quiet",
            "--dyads",
            "2",
        ])
        .env("CRL_FAULT", "fail:report.md.part")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let hint = refused(study("ablate", &s, &["--dyads", "2"]), &["--resume"]);
    assert!(
        hint.contains("crl ablate") || hint.contains("the study"),
        "{hint}"
    );
    ok(study("ablate", &s, &["--dyads", "2", "--resume"]));
    for f in [
        "rounds.csv",
        "dyads.csv",
        "summary.json",
        "report.md",
        "ablation.svg",
        "ablation.png",
        "study.json",
    ] {
        let (a, b) = (
            std::fs::read(s.join(f)).unwrap(),
            std::fs::read(reference.join(f)).unwrap(),
        );
        if f == "study.json" {
            // The run manifests differ in their times; the files it lists do not.
            let ja: serde_json::Value = serde_json::from_slice(&a).unwrap();
            let jb: serde_json::Value = serde_json::from_slice(&b).unwrap();
            assert_eq!(ja["files"], jb["files"]);
        } else {
            assert!(a == b, "{f} differs from an uninterrupted study");
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_merge_streams_and_holds_each_shards_lock() {
    let d = tmp("merge-lock");
    let cfg = small(&d, "c");
    let (s1, s2) = (d.join("s1"), d.join("s2"));
    ok(run(&cfg, &s1, &["--shard", "1/2", "--dyads", "6"]));
    ok(run(&cfg, &s2, &["--shard", "2/2", "--dyads", "6"]));
    let single = d.join("single");
    ok(run(&cfg, &single, &["--dyads", "6"]));
    // A writer holding a shard's lock: the merge is refused.
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(s2.join(".crl.lock"))
        .unwrap();
    lock.try_lock().unwrap();
    let m = d.join("m");
    let merge = || {
        crl()
            .args([
                "merge",
                m.to_str().unwrap(),
                s1.to_str().unwrap(),
                s2.to_str().unwrap(),
            ])
            .output()
            .unwrap()
    };
    refused(merge(), &["another crl command is writing"]);
    drop(lock);
    ok(merge());
    support::same_outputs(&m, &single);
    let _ = std::fs::remove_dir_all(&d);
}

// ---- No command writes or deletes outside its output directory ----

/// Copy a folder (files and one level of subfolders: a results directory).
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap();
        if p.is_dir() {
            copy_tree(&p, &to.join(name));
        } else {
            std::fs::copy(&p, to.join(name)).unwrap();
        }
    }
}

/// A complete run with a recorded trajectory and its two shards, made once.
fn templates() -> &'static (PathBuf, PathBuf) {
    static T: std::sync::OnceLock<(PathBuf, PathBuf)> = std::sync::OnceLock::new();
    T.get_or_init(|| {
        let d = tmp("confined-templates");
        let cfg = small(&d, "c");
        ok(run(&cfg, &d.join("complete"), &["--record", "c:0"]));
        ok(run(&cfg, &d.join("s1"), &["--shard", "1/2"]));
        ok(run(&cfg, &d.join("s2"), &["--shard", "2/2"]));
        (d, cfg)
    })
}

/// The names a layout may turn into links out of the directory.
const LINKABLE: [&str; 10] = [
    "rounds.csv",
    "dyads.csv",
    "summary.json",
    "manifest.json",
    "checkpoint.json",
    ".crl.lock",
    "rounds.csv.part",
    "study.json",
    "trajectories",
    "trajectories/c-dyad0.csv",
];

#[cfg(unix)]
mod confined {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
        #[test]
        fn no_command_writes_or_deletes_outside_its_output_directory(
            complete in any::<bool>(),
            links in proptest::collection::vec(any::<bool>(), LINKABLE.len()),
            command in 0usize..7,
            force in any::<bool>(),
        ) {
            use std::os::unix::fs::symlink;
            let (t, cfg) = templates();
            let case = tmp("confined-case");
            let outside = case.join("outside");
            std::fs::create_dir_all(outside.join("folder")).unwrap();
            std::fs::write(outside.join("file.csv"), "the user's\n").unwrap();
            std::fs::write(outside.join("folder/c-dyad0.csv"), "the user's\n").unwrap();
            let out = case.join("out");
            if complete {
                copy_tree(&t.join("complete"), &out);
            } else {
                std::fs::create_dir_all(&out).unwrap();
            }
            for (name, link) in LINKABLE.iter().zip(&links) {
                if !link {
                    continue;
                }
                let p = out.join(name);
                if name.starts_with("trajectories/") && std::fs::symlink_metadata(out.join("trajectories")).is_ok_and(|m| m.file_type().is_symlink()) {
                    continue;
                }
                if let Some(parent) = p.parent() {
                    std::fs::create_dir_all(parent).unwrap();
                }
                let _ = std::fs::remove_dir_all(&p);
                let _ = std::fs::remove_file(&p);
                let target = if *name == "trajectories" { outside.join("folder") } else { outside.join("file.csv") };
                symlink(&target, &p).unwrap();
            }
            let before = snapshot(&outside);
            let templates_before = snapshot(t);
            let f: &[&str] = if force { &["--force"] } else { &[] };
            let o = match command {
                0 => run(cfg, &out, f),
                1 => run(cfg, &out, &[&["--resume"][..], f].concat()),
                2 => run(cfg, &out, &[&["--record", "c:0"][..], f].concat()),
                3 => crl().args(["merge", out.to_str().unwrap(), t.join("s1").to_str().unwrap(), t.join("s2").to_str().unwrap()]).args(f).output().unwrap(),
                4 => crl().args(["humans", "--data", humans_data().to_str().unwrap(), "--out", out.to_str().unwrap()]).args(f).output().unwrap(),
                5 => replay(&t.join("complete"), "c", &out.join("page.html"), f),
                _ => crl().args(["verify", out.to_str().unwrap()]).output().unwrap(),
            };
            // Whatever the command made of the layout (done, or refused with a message), the
            // files outside the directory are as they were, and so are the inputs it read.
            let t_out = text(&o);
            prop_assert!(!t_out.contains("internal error"), "{}", t_out);
            prop_assert!(o.status.code().is_some_and(|c| c <= 1), "{}", t_out);
            prop_assert_eq!(snapshot(&outside), before);
            prop_assert_eq!(snapshot(t), templates_before);
            let _ = std::fs::remove_dir_all(&case);
        }
    }
}

#[test]
fn a_run_killed_between_its_first_checkpoint_and_its_journals_resumes() {
    // Found by the studies' chaos test: the first checkpoint is written before the journals
    // are created, and a kill in between left a checkpoint that --resume could not read.
    let d = tmp("first-checkpoint");
    let cfg = small(&d, "c");
    let r = d.join("r");
    let reference = d.join("reference");
    ok(run(&cfg, &reference, &[]));
    let o = support::run(&cfg, &r, &[])
        .env("CRL_FAULT", "fail:report.md.part")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let cp = crl::Checkpoint::read(&r).unwrap().unwrap();
    crl::Checkpoint::new(
        &cp.config_hash,
        cp.seed,
        cp.shard,
        0,
        0,
        [0; 3],
        crl::results::writer::empty_hashes(),
    )
    .write(&r)
    .unwrap();
    for f in ["rounds.csv.part", "dyads.csv.part", "policies.csv.part"] {
        std::fs::remove_file(r.join(f)).unwrap();
    }
    ok(run(&cfg, &r, &["--resume"]));
    support::same_outputs(&r, &reference);
    let _ = std::fs::remove_dir_all(&d);
}
