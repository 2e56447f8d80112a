//! The chaos test: a run killed again and again (SIGINT, SIGTERM, kill -9) at seeded random
//! moments across its whole life, the finish included, each time resumed with the same command,
//! must end byte-identical to an uninterrupted run. Bounded in time for CI on two cores.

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
    let deadline = Instant::now() + Duration::from_secs(25);
    let (mut kills, mut in_finish, mut scenarios) = (0u32, 0u32, 0u32);
    // Scenario after scenario, each a fresh directory killed until it completes.
    while scenarios < 6 && (Instant::now() < deadline || scenarios == 0) {
        scenarios += 1;
        let out = tmp(&format!("out{scenarios}"));
        loop {
            let mut child = run(&out).spawn().unwrap();
            // A third of the kills aim at the end of the run, where the finish is.
            let frac = if rng.random_bool(1.0 / 3.0) {
                rng.random_range(0.8..1.05)
            } else {
                rng.random_range(0.0..1.0)
            };
            let at = whole.mul_f64(frac);
            let sig = ["INT", "TERM", "KILL"][rng.random_range(0..3)];
            let start = Instant::now();
            let status = loop {
                if let Some(s) = child.try_wait().unwrap() {
                    break Some(s);
                }
                if start.elapsed() >= at {
                    break None;
                }
                std::thread::sleep(Duration::from_micros(200));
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
            if Instant::now() > deadline + Duration::from_secs(10) {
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
    eprintln!(
        "chaos: {scenarios} runs, {kills} kills ({in_finish} in the finish), an uninterrupted run {whole:?}"
    );
    let _ = std::fs::remove_dir_all(&reference);
}
