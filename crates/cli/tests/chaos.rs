//! The chaos test: a run killed again and again (SIGINT, SIGTERM, kill -9) at seeded random
//! points across its whole life (after a random dyad, a random fraction of a dyad later, or in
//! the finish), each time resumed with the same command, must end byte-identical to an
//! uninterrupted run. Bounded in time for CI on two cores.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crl-chaos-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run(out: &Path) -> Command {
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/scaling.toml");
    let mut c = Command::new(env!("CARGO_BIN_EXE_crl"));
    c.args([
        "run",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--dyads",
        "24",
        "--batch",
        "1",
        "--threads",
        "1",
        "--record",
        "high-dynamic:5",
        "--resume",
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    c
}

/// The next dyad of the checkpoint in `out` (0 when there is none).
fn next_dyad(out: &Path) -> u32 {
    match crl::results::Checkpoint::read(out) {
        Ok(Some(c)) if c.job == 0 => c.next_dyad,
        Ok(Some(_)) => 24,
        _ => 0,
    }
}

const FILES: [&str; 7] = [
    "rounds.csv",
    "dyads.csv",
    "policies.csv",
    "summary.json",
    "report.md",
    "trajectories/high-dynamic-dyad5.csv",
    "manifest.json",
];

#[test]
fn killed_at_random_moments_and_resumed_a_run_ends_with_the_same_bytes() {
    let reference = tmp("ref");
    let t = Instant::now();
    let o = run(&reference).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole = t.elapsed();

    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(19);
    // A guard against a hang only: past it, runs finish without kills.
    let deadline = Instant::now() + Duration::from_secs(45);
    let (mut kills, mut in_finish, mut scenarios) = (0u32, 0u32, 0u32);
    let mut signals = [0u32; 3];
    // Scenario after scenario, each a fresh directory killed until it completes.
    while scenarios < 5 {
        scenarios += 1;
        let out = tmp(&format!("out{scenarios}"));
        loop {
            // The kill point, by progress so that it does not depend on the machine's speed:
            // after dyad `target` of 24 is checkpointed (plus up to about one dyad's time),
            // or, for targets 24 to 26, during the finish (its files appearing).
            let done = next_dyad(&out);
            // Seven times in ten a dyad still to come; else, half the time, 24 to 26: the
            // finish; or 27: no kill, the run may complete.
            // The first kill is always mid-run, and no run completes before one kill has hit
            // the finish.
            let target = if done < 24 && (kills == 0 || rng.random_bool(0.7)) {
                rng.random_range(done..24)
            } else if in_finish == 0 || rng.random_bool(0.5) {
                rng.random_range(24..=26)
            } else {
                27
            };
            let jitter = whole.mul_f64(rng.random_range(0.0..1.0) / 24.0);
            let s = rng.random_range(0..3);
            let sig = ["INT", "TERM", "KILL"][s];
            let mut child = run(&out).spawn().unwrap();
            let mut reached: Option<Instant> = None;
            let status = loop {
                if let Some(s) = child.try_wait().unwrap() {
                    break Some(s);
                }
                let now_at = if target == 27 {
                    false
                } else if target >= 24 {
                    out.join("report.md.part").exists() || out.join("manifest.json.part").exists()
                } else {
                    next_dyad(&out) >= target
                };
                if now_at && reached.is_none() {
                    reached = Some(Instant::now());
                }
                // The finish is short: kill it at once; elsewhere after the jitter.
                let wait = if target >= 24 { Duration::ZERO } else { jitter };
                if reached.is_some_and(|t| t.elapsed() >= wait) {
                    break None;
                }
                std::thread::sleep(Duration::from_micros(100));
            };
            let status = match status {
                Some(s) => s,
                None => {
                    let finishing = out.join("manifest.json.part").exists()
                        || out.join("report.md.part").exists();
                    Command::new("kill")
                        .args(["-s", sig, &child.id().to_string()])
                        .status()
                        .unwrap();
                    kills += 1;
                    signals[s] += 1;
                    in_finish += finishing as u32;
                    child.wait().unwrap()
                }
            };
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            if status.success() {
                break;
            }
            // Killed by a signal (no exit code), never a refusal or an internal error.
            assert!(
                status.code().is_none(),
                "after {kills} kills the resumed run failed: {status}: {err}"
            );
            if Instant::now() > deadline {
                // Out of time: finish without a kill.
                let o = run(&out).output().unwrap();
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                break;
            }
        }
        for f in FILES.iter().take(6) {
            let a = std::fs::read(reference.join(f)).unwrap();
            let b = std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
            assert!(
                a == b,
                "{f} differs after {kills} kills ({in_finish} in the finish)"
            );
        }
        assert!(out.join(FILES[6]).exists());
        let v = Command::new(env!("CARGO_BIN_EXE_crl"))
            .args(["verify", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stderr));
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(kills >= 3, "only {kills} kills landed in the runs' lives");
    assert!(
        kills > in_finish && in_finish > 0,
        "{kills} kills, {in_finish} in the finish: both windows must be hit"
    );
    eprintln!(
        "chaos: {scenarios} runs, {kills} kills ({in_finish} in the finish; SIGINT, SIGTERM, SIGKILL: {signals:?}), an uninterrupted run {whole:?}"
    );
    let _ = std::fs::remove_dir_all(&reference);
}

/// The peak resident memory of `c` in KB (VmHWM, read from /proc while it runs: the last value
/// before it exits is its peak), and whether it succeeded.
fn peak_rss_kb(c: &mut Command) -> (u64, std::process::ExitStatus) {
    let mut child = c
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    loop {
        if let Ok(s) = std::fs::read_to_string(&status_file)
            && let Some(kb) = s
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        {
            peak = peak.max(kb);
        }
        if let Some(st) = child.try_wait().unwrap() {
            return (peak, st);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_merge_of_ten_shards_of_a_thousand_dyads_stays_in_bounded_memory() {
    let d = tmp("merge-memory");
    std::fs::create_dir_all(&d).unwrap();
    let cfg = d.join("ballistic.toml");
    std::fs::write(
        &cfg,
        "[[condition]]\nname = \"b\"\nmodel = \"td-learning\"\npayoff = { high = 4, low = 1 }\nrounds = 50\ndyads = 10000\n",
    )
    .unwrap();
    let crl = || Command::new(env!("CARGO_BIN_EXE_crl"));
    let mut shards = Vec::new();
    let mut run_peak = 0;
    for i in 1..=10 {
        let s = d.join(format!("s{i}"));
        let (kb, st) = peak_rss_kb(crl().args([
            "run",
            cfg.to_str().unwrap(),
            "--out",
            s.to_str().unwrap(),
            "--quiet",
            "--shard",
            &format!("{i}/10"),
        ]));
        assert!(st.success());
        run_peak = run_peak.max(kb);
        shards.push(s);
    }
    let rounds: u64 = shards
        .iter()
        .map(|s| std::fs::metadata(s.join("rounds.csv")).unwrap().len())
        .sum();
    let m = d.join("merged");
    let (merge_peak, st) = peak_rss_kb(
        crl()
            .args(["merge", m.to_str().unwrap()])
            .args(shards.iter().map(|s| s.to_str().unwrap())),
    );
    assert!(st.success());
    eprintln!(
        "merge of 10 x 1000 dyads ({} MB of rounds.csv): peak {merge_peak} KB; a shard's run: peak {run_peak} KB",
        rounds / 1_000_000
    );
    // Generous: within twice a shard's run (and 64 MB), far below the merged rows' size (the
    // merge that held the shards took about 7 times rounds.csv).
    let ceiling = (2 * run_peak).max(64 * 1024);
    assert!(
        merge_peak < ceiling,
        "merge peak {merge_peak} KB over {ceiling} KB ({} MB of rounds.csv)",
        rounds / 1_000_000
    );
    assert!(
        (merge_peak * 1024) < rounds,
        "the merge held the rows in memory"
    );
    let v = crl()
        .args(["verify", m.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stderr));
    let _ = std::fs::remove_dir_all(&d);
}

/// Where a study stands, from its files: 0 running (a checkpoint), 1 finishing its run (the
/// commit record or a summary under way), 2 making its figures (the run complete, no
/// `study.json` yet), 3 done; `None` before its run has a marker.
fn study_phase(out: &Path, done: &str) -> Option<u32> {
    if out.join(done).exists() {
        Some(3)
    } else if out.join("manifest.json").exists() {
        Some(2)
    } else if out.join("manifest.json.part").exists() || out.join("report.md.part").exists() {
        Some(1)
    } else if out.join("checkpoint.json").exists() {
        Some(0)
    } else {
        None
    }
}

/// Kill `cmd` (with `--resume` where the study takes it) by SIGKILL as soon as it reaches
/// each phase in turn, then let it finish; returns the kills that landed.
fn kill_at_every_phase(cmd: &dyn Fn() -> Command, out: &Path, done: &str, phases: &[u32]) -> u32 {
    let mut kills = 0;
    for &phase in phases {
        let mut child = cmd()
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(60);
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break Some(s);
            }
            if study_phase(out, done).is_some_and(|p| p >= phase) || Instant::now() > deadline {
                break None;
            }
            std::thread::sleep(Duration::from_micros(200));
        };
        match status {
            None => {
                child.kill().unwrap();
                child.wait().unwrap();
                kills += 1;
            }
            Some(s) => {
                let mut err = String::new();
                std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
                assert!(s.success(), "a resumed study failed: {err}");
            }
        }
    }
    let o = cmd().output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    kills
}

fn experiments() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments")
}

#[test]
fn studies_killed_at_every_phase_resume_to_the_same_bytes() {
    let crl = || Command::new(env!("CARGO_BIN_EXE_crl"));
    let study = |task: &str, out: &Path, resume: bool| {
        let mut c = crl();
        c.args([
            task,
            "--experiments",
            experiments().to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--dyads",
            "3",
            "--threads",
            "1",
        ]);
        if resume {
            c.arg("--resume");
        }
        c
    };
    let mut total = 0;
    for (task, files) in [
        (
            "sweep",
            &[
                "rounds.csv",
                "summary.json",
                "report.md",
                "reliance_by_round.csv",
                "sweep.svg",
                "sweep.png",
                "learning.svg",
                "learning.png",
            ][..],
        ),
        (
            "paper",
            &[
                "rounds.csv",
                "summary.json",
                "report.md",
                "paper.svg",
                "paper.png",
                "topview.svg",
                "topview.png",
            ][..],
        ),
    ] {
        let reference = tmp(&format!("study-ref-{task}"));
        let o = study(task, &reference, false).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = tmp(&format!("study-{task}"));
        let cmd = || study(task, &out, true);
        // In its run, in its run's finish, in its figures: each kill resumed by the next start.
        total += kill_at_every_phase(&cmd, &out, "study.json", &[0, 1, 2]);
        for f in files {
            let a = std::fs::read(reference.join(f)).unwrap();
            let b = std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("{task}: {f}: {e}"));
            assert!(a == b, "{task}: {f} differs after the kills");
        }
        let v = crl()
            .args(["verify", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stderr));
        let _ = std::fs::remove_dir_all(&out);
        let _ = std::fs::remove_dir_all(&reference);
    }
    // The sensitivity study carries on by itself: killed while its points run and while it
    // writes its end files, the same command ends with the bytes of an uninterrupted study.
    let d = tmp("study-sens");
    std::fs::create_dir_all(&d).unwrap();
    let spec = d.join("s.toml");
    std::fs::write(
        &spec,
        format!(
            "[study]\nexperiments = [{:?}]\nmethod = \"morris\"\ntrajectories = 2\nlevels = 4\n\n[[factor]]\nkey = \"reactive.avoid.k\"\nrange = [2.0, 8.0]\nscale = \"log\"\n",
            experiments().join("ablation.toml").display().to_string()
        ),
    )
    .unwrap();
    let sens = |out: &Path| {
        let mut c = crl();
        c.args([
            "sensitivity",
            "--spec",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--dyads",
            "2",
            "--threads",
            "1",
        ]);
        c
    };
    let reference = d.join("ref");
    let o = sens(&reference).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = d.join("out");
    let journals = |out: &Path| {
        std::fs::read_dir(out.join("runs"))
            .map(|r| {
                r.filter(|e| e.as_ref().unwrap().path().join("outputs.json").exists())
                    .count()
            })
            .unwrap_or(0)
    };
    for stop in [1, 3] {
        let mut child = sens(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        while journals(&out) < stop && child.try_wait().unwrap().is_none() {
            std::thread::sleep(Duration::from_micros(200));
        }
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            total += 1;
        }
        child.wait().unwrap();
    }
    let o = sens(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["design.csv", "replicates.csv", "indices.csv", "plan.json"] {
        let a = std::fs::read(reference.join(f)).unwrap();
        let b = std::fs::read(out.join(f)).unwrap_or_else(|e| panic!("sensitivity: {f}: {e}"));
        assert!(a == b, "sensitivity: {f} differs after the kills");
    }
    assert!(total >= 4, "only {total} kills landed");
    eprintln!("studies: {total} kills, every study resumed to the same bytes");
    let _ = std::fs::remove_dir_all(&d);
}
