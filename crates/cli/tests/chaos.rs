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
