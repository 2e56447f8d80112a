//! The benchmark behind `cargo xtask bench`: simulation speed per step and per round on one
//! thread, the wall time of the whole paper study, the thread speed-up, and a scaling series over
//! dyads with wall time and peak resident memory (each point a separate `crl run` process).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use crl::{Experiment, Job, Registry, RunOptions, build_agents, jobs_of, run_jobs, world};
use crl_sim::lanes::simulate_dyads;
use crl_sim::{StepObserver, seed, simulate_dyad};
use serde::Serialize;

use crate::StudyError;

/// One point of the scaling series.
#[derive(Clone, Debug, Serialize)]
pub struct ScalingPoint {
    /// Dyads run.
    pub dyads: u64,
    /// Wall time, s (process start to exit, build excluded).
    pub seconds: f64,
    /// Peak resident set size of the process, MB (VmHWM).
    pub peak_rss_mb: f64,
}

/// The benchmark's report (`cargo xtask bench --json`).
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Dynamic agent-steps per second on one thread (sensing, control, drive, contact, rules).
    pub agent_steps_per_sec: f64,
    /// Counted dynamic rounds per second on one thread.
    pub dynamic_rounds_per_sec: f64,
    /// Counted ballistic rounds per second on one thread.
    pub ballistic_rounds_per_sec: f64,
    /// Wall time of the whole paper study (four model conditions, the human comparison, all
    /// outputs) on all threads, s; the best of several runs.
    pub paper_study_seconds: f64,
    /// The same on one thread, s.
    pub paper_study_seconds_one_thread: f64,
    /// `paper_study_seconds_one_thread / paper_study_seconds`.
    pub speedup: f64,
    /// Threads used for the parallel figures.
    pub threads: usize,
    /// The build of the side-by-side loop this processor runs (`baseline`, `avx2`, `avx512f`).
    pub lane_build: String,
    /// The scaling series.
    pub scaling: Vec<ScalingPoint>,
}

/// Counts steps.
struct Steps(u64);
impl StepObserver for Steps {
    fn step(&mut self, _: u32, _: &[crl_body::Pose; 2]) {
        self.0 += 1;
    }
}

/// Single-thread speed of one condition: (agent-steps/s, counted rounds/s), over at least
/// `min_time` of simulation. The dyads run as `crl run` runs them: side by side in chunks of 64
/// ([`simulate_dyads`]) where the condition allows it.
pub fn condition_speed(
    exp: &Experiment,
    name: &str,
    registry: &Registry,
    min_time: Duration,
) -> Result<(f64, f64), StudyError> {
    const CHUNK: u32 = 64;
    let cond = exp
        .conditions
        .iter()
        .find(|c| c.name == name)
        .ok_or_else(|| StudyError::Other(format!("no condition {name}")))?;
    let world = world(exp, cond);
    build_agents(exp, cond, registry).map_err(|e| StudyError::Other(e.to_string()))?;
    let mut make = |_: u32| build_agents(exp, cond, registry).expect("built once above");
    // Time each chunk with the no-op observer, then count its steps (untimed) one dyad at a
    // time with a counting observer.
    let mut next = 0u32;
    let mut steps = 0u64;
    let mut rounds = 0u64;
    let start = Instant::now();
    let mut timed = Duration::ZERO;
    while timed < min_time {
        let dyads: Vec<(u32, u64)> = (next..next + CHUNK)
            .map(|d| {
                (
                    d,
                    seed::dyad_seed(exp.experiment.seed, &cond.name, d as u64),
                )
            })
            .collect();
        next += CHUNK;
        let t = Instant::now();
        let recs = simulate_dyads(&world, &dyads, cond.rounds, &mut make);
        timed += t.elapsed();
        for &(d, seed) in &dyads {
            let mut count = Steps(0);
            simulate_dyad(&world, make(d), cond.rounds, d, seed, &mut count);
            steps += count.0;
        }
        rounds += recs.iter().map(|r| r.rounds.len() as u64).sum::<u64>();
        if start.elapsed() > min_time * 10 {
            break;
        }
    }
    let s = timed.as_secs_f64();
    Ok((2.0 * steps as f64 / s, rounds as f64 / s))
}

/// Wall time of the paper study into a scratch folder, best of `repeats`.
pub fn paper_seconds(
    paper: &Path,
    registry: &Registry,
    threads: usize,
    repeats: usize,
) -> Result<f64, StudyError> {
    let exp = Experiment::load(paper, &[])?;
    let jobs: Vec<Job> = jobs_of(&exp);
    let out = std::env::temp_dir().join(format!("crl-bench-paper-{}", std::process::id()));
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let mut o = RunOptions::new(&out);
        o.threads = threads;
        o.force = true;
        let t = Instant::now();
        run_jobs(
            &exp.experiment.name,
            exp.experiment.seed,
            &jobs,
            exp.human_table().as_deref(),
            registry,
            &o,
        )?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    let _ = std::fs::remove_dir_all(&out);
    Ok(best)
}

/// Run `crl run CONFIG --dyads N` as a child process and measure its wall time and peak RSS.
///
/// The peak is read from `/proc/PID/status` (`VmHWM`, the high-water mark, which only grows)
/// every few milliseconds until the process exits; the last reading is the peak up to a few
/// milliseconds before exit.
pub fn scaling_point(
    crl_bin: &Path,
    config: &Path,
    dyads: u64,
    threads: usize,
) -> Result<ScalingPoint, StudyError> {
    let out = std::env::temp_dir().join(format!("crl-bench-scale-{}-{dyads}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let t = Instant::now();
    let mut child = Command::new(crl_bin)
        .args([
            "run",
            &config.to_string_lossy(),
            "--out",
            &out.to_string_lossy(),
            "--dyads",
            &dyads.to_string(),
            "--threads",
            &threads.to_string(),
            "--quiet",
        ])
        .stdout(std::process::Stdio::null())
        .spawn()
        .map_err(|e| StudyError::Other(format!("{}: {e}", crl_bin.display())))?;
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak_kb = 0u64;
    let status = loop {
        if let Ok(s) = std::fs::read_to_string(&status_file)
            && let Some(kb) = s
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        {
            peak_kb = peak_kb.max(kb);
        }
        if let Some(st) = child
            .try_wait()
            .map_err(|e| StudyError::Other(e.to_string()))?
        {
            break st;
        }
        std::thread::sleep(Duration::from_millis(3));
    };
    let seconds = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&out);
    if !status.success() {
        return Err(StudyError::Other(format!(
            "crl run --dyads {dyads} failed: {status}"
        )));
    }
    Ok(ScalingPoint {
        dyads,
        seconds,
        peak_rss_mb: peak_kb as f64 / 1024.0,
    })
}

/// The build of the lane loop this processor runs (`avx512f`, `avx2` or `baseline`), as the
/// benchmark report names it.
pub fn lane_build() -> &'static str {
    crl_sim::lanes::Isa::best().as_str()
}
