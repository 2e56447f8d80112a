//! `cargo xtask <task>`: the study driver. A thin shell over `crl-studies`; `cargo xtask` alone
//! lists the tasks.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use crl_studies::StudyOptions;

mod calibrate;
mod sensitivity;

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "Studies of the CRL toolkit",
    arg_required_else_help = true
)]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Subcommand)]
enum Task {
    /// The paper study: the 2 x 2 design beside the humans, with figures (experiments/paper.toml).
    Paper(Common),
    /// The ablation: CRL vs reactive-only vs adaptive-only (experiments/ablation.toml).
    Ablate(Common),
    /// The payoff sweep 1-1 .. 32-1 (experiments/sweep.toml), or a parameter grid with --set K=V1,V2.
    Sweep(Common),
    /// Conventions of chosen dyads: outcome per round and surprisal (experiments/paper.toml).
    Conventions {
        #[command(flatten)]
        common: Common,
        /// The condition of paper.toml to look at.
        #[arg(long, default_value = "high-dynamic")]
        condition: String,
        /// A dyad to show (repeatable). Default: 0, 1, 2.
        #[arg(long = "dyad", id = "dyad")]
        chosen: Vec<u32>,
    },
    /// Global sensitivity analysis: Morris or Sobol indices of every output over a design space
    /// (experiments/sensitivity.toml), or --function ishigami|gfunction to check the estimators.
    Sensitivity(Box<sensitivity::SensitivityCli>),
    /// Pattern-oriented calibration: the settings meeting the patterns of experiments/patterns.toml
    /// over the search space of experiments/calibrate.toml, and the recommended preset.
    Calibrate(Box<calibrate::CalibrateCli>),
    /// The benchmark: step and round speed, paper study wall time, speed-up, scaling over dyads.
    Bench {
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Dyad counts of the scaling series (comma-separated).
        #[arg(long, default_value = "1000,10000,100000", value_delimiter = ',')]
        scaling: Vec<u64>,
        /// Threads for the parallel figures (0: all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
}

#[derive(Args)]
struct Common {
    /// Results folder (default: target/studies/<task>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Dyads per condition.
    #[arg(long)]
    dyads: Option<u32>,
    /// Experiment seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Override a parameter, KEY=VALUE (repeatable). For `sweep`, KEY=V1,V2,... sweeps it.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Run exactly the model of a preset: ref-2017, paper-linear, or a preset file (.toml).
    #[arg(long, value_name = "NAME|FILE")]
    preset: Option<String>,
    /// Overwrite existing results.
    #[arg(long)]
    force: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Write SLURM scripts into DIR instead of running here (a job array of shards and a merge).
    #[arg(long, value_name = "DIR")]
    slurm: Option<PathBuf>,
    /// SLURM: number of shards (array tasks).
    #[arg(long, default_value_t = 4)]
    shards: u32,
    /// SLURM: partition.
    #[arg(long)]
    partition: Option<String>,
    /// SLURM: time limit per task, HH:MM:SS.
    #[arg(long, default_value = "01:00:00")]
    time: String,
    /// SLURM: CPUs per task.
    #[arg(long, default_value_t = 1)]
    cpus: u32,
    /// SLURM: submit the scripts with sbatch and print the job ids.
    #[arg(long, requires = "slurm")]
    submit: bool,
}

fn root() -> PathBuf {
    let r = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::canonicalize(&r).unwrap_or(r)
}

fn options(task: &str, c: &Common, grid: bool) -> StudyOptions {
    let mut o = StudyOptions::new(
        c.out
            .clone()
            .unwrap_or_else(|| root().join("target/studies").join(task)),
    );
    o.dyads = c.dyads;
    o.seed = c.seed;
    o.threads = c.threads;
    o.force = c.force;
    o.preset = c.preset.clone();
    if !grid {
        o.set = c.set.clone();
    }
    if !c.quiet {
        o.progress = Some(crl::run::terminal_progress(task));
    }
    o
}

/// Build the release `crl` binary (the one cluster tasks and the scaling series run).
fn build_crl(root: &Path) -> Result<PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let st = std::process::Command::new(cargo)
        .args(["build", "--release", "--quiet", "-p", "crl", "--bin", "crl"])
        .current_dir(root)
        .status()
        .map_err(|e| e.to_string())?;
    if !st.success() {
        return Err("cargo build -p crl failed".into());
    }
    Ok(root.join("target/release/crl"))
}

fn bench(json: bool, scaling: &[u64], threads: usize) -> Result<(), String> {
    use crl_studies::bench::*;
    let root = root();
    // Build the binary the scaling series runs, outside the timings.
    let crl_bin = build_crl(&root)?;
    let registry = crl::Registry::builtin();
    let paper = root.join("experiments/paper.toml");
    let exp = crl::Experiment::load(&paper, &[]).map_err(|e| e.to_string())?;
    let min = std::time::Duration::from_secs(2);
    let (agent_steps_per_sec, dynamic_rounds_per_sec) =
        condition_speed(&exp, "high-dynamic", &registry, min).map_err(|e| e.to_string())?;
    let (_, ballistic_rounds_per_sec) =
        condition_speed(&exp, "high-ballistic", &registry, min).map_err(|e| e.to_string())?;
    let n = if threads == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    } else {
        threads
    };
    let paper_study_seconds = paper_seconds(&paper, &registry, n, 5).map_err(|e| e.to_string())?;
    let one = paper_seconds(&paper, &registry, 1, 5).map_err(|e| e.to_string())?;
    let mut points = Vec::new();
    for &d in scaling {
        if !json {
            eprintln!("scaling: {d} dyads ...");
        }
        points.push(
            scaling_point(&crl_bin, &root.join("experiments/scaling.toml"), d, n)
                .map_err(|e| e.to_string())?,
        );
    }
    let r = BenchReport {
        agent_steps_per_sec,
        dynamic_rounds_per_sec,
        ballistic_rounds_per_sec,
        paper_study_seconds,
        paper_study_seconds_one_thread: one,
        speedup: one / paper_study_seconds,
        threads: n,
        lane_build: crl::lanes::Isa::best().as_str().to_owned(),
        scaling: points,
    };
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?
        );
    } else {
        println!(
            "dynamic agent-steps/s, one thread : {:.3e}",
            r.agent_steps_per_sec
        );
        println!(
            "dynamic rounds/s, one thread      : {:.0}",
            r.dynamic_rounds_per_sec
        );
        println!(
            "ballistic rounds/s, one thread    : {:.0}",
            r.ballistic_rounds_per_sec
        );
        println!(
            "paper study, {} threads            : {:.3} s",
            r.threads, r.paper_study_seconds
        );
        println!(
            "paper study, 1 thread             : {:.3} s (speed-up {:.2})",
            one, r.speedup
        );
        println!("side-by-side loop build           : {}", r.lane_build);
        for p in &r.scaling {
            println!(
                "{:>8} dyads: {:>8.2} s, peak RSS {:>6.1} MB",
                p.dyads, p.seconds, p.peak_rss_mb
            );
        }
    }
    Ok(())
}

/// Write (and with --submit, submit) the SLURM scripts of a study.
fn slurm(task: &str, file: &str, c: &Common, extra: &[String]) -> Result<(), String> {
    let dir = c.slurm.clone().expect("called with --slurm");
    if task == "sweep" && c.set.iter().any(|s| s.contains(',')) {
        return Err(
            "--slurm with a --set grid: run one grid point per study, or the payoff sweep".into(),
        );
    }
    let root = root();
    let crl_bin = build_crl(&root)?;
    let mut args: Vec<String> = Vec::new();
    if let Some(d) = c.dyads {
        args.extend(["--dyads".into(), d.to_string()]);
    }
    if let Some(s) = c.seed {
        args.extend(["--seed".into(), s.to_string()]);
    }
    if let Some(p) = &c.preset {
        // A preset file by its absolute path: the tasks run from their own folder.
        let p = std::fs::canonicalize(p)
            .ok()
            .filter(|_| p.ends_with(".toml") || p.contains('/'))
            .map(|a| a.display().to_string())
            .unwrap_or_else(|| p.clone());
        args.extend(["--preset".into(), p]);
    }
    for s in &c.set {
        args.extend(["--set".into(), s.clone()]);
    }
    args.extend_from_slice(extra);
    let opts = crl_studies::slurm::SlurmOptions {
        dir,
        shards: c.shards,
        partition: c.partition.clone(),
        time: c.time.clone(),
        cpus: c.cpus,
    };
    let s = crl_studies::slurm::write_scripts(
        &crl_bin,
        &root.join("experiments").join(file),
        &args,
        &opts,
    )
    .map_err(|e| e.to_string())?;
    println!(
        "wrote {}, {} and {}",
        s.array.display(),
        s.merge.display(),
        s.submit.display()
    );
    if c.submit {
        let (a, m) = crl_studies::slurm::submit(&s).map_err(|e| e.to_string())?;
        println!("submitted: array job {a}, merge job {m} (afterok:{a})");
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Task::Sensitivity(c) = &cli.task {
        return sensitivity::run(c);
    }
    if let Task::Calibrate(c) = &cli.task {
        return calibrate::run(c);
    }
    let slurm_job = match &cli.task {
        Task::Paper(c) if c.slurm.is_some() => Some(slurm("paper", "paper.toml", c, &[])),
        Task::Ablate(c) if c.slurm.is_some() => Some(slurm("ablate", "ablation.toml", c, &[])),
        Task::Sweep(c) if c.slurm.is_some() => Some(slurm("sweep", "sweep.toml", c, &[])),
        Task::Conventions {
            common,
            condition,
            chosen,
        } if common.slurm.is_some() => {
            let d = if chosen.is_empty() {
                vec![0, 1, 2]
            } else {
                chosen.clone()
            };
            let extra: Vec<String> = d
                .iter()
                .flat_map(|k| ["--record".to_string(), format!("{condition}:{k}")])
                .collect();
            Some(slurm("conventions", "paper.toml", common, &extra))
        }
        _ => None,
    };
    if let Some(r) = slurm_job {
        return match r {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    if let Task::Bench {
        json,
        scaling,
        threads,
    } = &cli.task
    {
        return match bench(*json, scaling, *threads) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let registry = crl::Registry::builtin();
    let experiments = root().join("experiments");
    let result = match &cli.task {
        Task::Paper(c) => {
            let o = options("paper", c, false);
            crl_studies::paper(&experiments, &o, &registry)
                .map(|s| (s, o.out, "paper.svg, topview.svg, their PNGs"))
        }
        Task::Ablate(c) => {
            let o = options("ablate", c, false);
            crl_studies::ablate(&experiments, &o, &registry)
                .map(|s| (s, o.out, "ablation.svg, ablation.png"))
        }
        Task::Sweep(c) => {
            let grid = c.set.iter().any(|s| s.contains(','));
            let o = options("sweep", c, grid);
            let g: Vec<String> = if grid { c.set.clone() } else { Vec::new() };
            crl_studies::sweep(&experiments, &o, &g, &registry).map(|s| {
                (
                    s,
                    o.out,
                    "sweep.svg, learning.svg, their PNGs, reliance_by_round.csv",
                )
            })
        }
        Task::Conventions {
            common,
            condition,
            chosen,
        } => {
            let o = options("conventions", common, false);
            let d = if chosen.is_empty() {
                vec![0, 1, 2]
            } else {
                chosen.clone()
            };
            crl_studies::conventions(&experiments, &o, condition, &d, &registry)
                .map(|s| (s, o.out, "conventions.svg, conventions.png, replay-*.html"))
        }
        Task::Bench { .. } | Task::Sensitivity(_) | Task::Calibrate(_) => {
            Err(crl_studies::StudyError::Other(
                "bench, sensitivity and calibrate run before this".into(),
            ))
        }
    };
    match result {
        Ok((summary, out, figures)) => {
            print!("{}", summary.table());
            println!(
                "results in {} (report.md, summary.json, {figures})",
                out.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
