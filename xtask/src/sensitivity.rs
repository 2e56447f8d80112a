//! `cargo xtask sensitivity`: the global sensitivity study (logic in
//! `crl_studies::sensitivity`, where it is tested).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use crl_studies::sensitivity::{SensitivityArgs, check_function, method_of, ranking_table};

use crate::{Common, options, root};

#[derive(Args)]
pub(crate) struct SensitivityCli {
    #[command(flatten)]
    common: Common,
    /// The design space (factors, experiments, derived outputs).
    #[arg(long, default_value = "experiments/sensitivity.toml")]
    spec: PathBuf,
    /// Check the estimators on a test function instead: ishigami or gfunction.
    #[arg(long)]
    function: Option<String>,
    /// morris, sobol, lhs or file (default: the design file's).
    #[arg(long)]
    method: Option<String>,
    /// Sobol: base sample N (N (k + 2) runs); lhs: points.
    #[arg(long)]
    samples: Option<usize>,
    /// Morris: trajectories.
    #[arg(long)]
    trajectories: Option<usize>,
    /// Morris: grid levels (even).
    #[arg(long)]
    levels: Option<u32>,
    /// Replicate experiment seeds: A..B, A,B,... or A.
    #[arg(long)]
    seeds: Option<String>,
    /// Seed of the design and the bootstrap.
    #[arg(long)]
    design_seed: Option<u64>,
    /// Sobol: bootstrap resamples.
    #[arg(long)]
    bootstrap: Option<usize>,
    /// Method file: the sample file (one column per factor).
    #[arg(long)]
    sample_file: Option<PathBuf>,
}

fn fail(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::FAILURE
}

pub(crate) fn run(c: &SensitivityCli) -> ExitCode {
    if c.common.slurm.is_some() {
        return fail(
            "sensitivity: --slurm is not supported yet; run it here (it resumes after an interruption)",
        );
    }
    if let Some(f) = &c.function {
        let m = match method_of(
            c.method.as_deref().unwrap_or("sobol"),
            c.samples.unwrap_or(4096),
            c.trajectories.unwrap_or(20),
            c.levels.unwrap_or(4),
        ) {
            Ok(m) => m,
            Err(e) => return fail(e),
        };
        return match check_function(
            f,
            m,
            c.bootstrap.unwrap_or(1000),
            c.design_seed.unwrap_or(1),
            c.common.out.as_deref(),
        ) {
            Ok(t) => {
                print!("{t}");
                ExitCode::SUCCESS
            }
            Err(e) => fail(e),
        };
    }
    let spec = if c.spec.is_absolute() {
        c.spec.clone()
    } else {
        root().join(&c.spec)
    };
    let args = SensitivityArgs {
        spec,
        method: c.method.clone(),
        samples: c.samples,
        trajectories: c.trajectories,
        levels: c.levels,
        seeds: c.seeds.clone(),
        design_seed: c.design_seed,
        bootstrap: c.bootstrap,
        sample_file: c.sample_file.clone(),
    };
    let o = options("sensitivity", &c.common, false);
    let registry = crl::Registry::builtin();
    match crl_studies::sensitivity::sensitivity(&args, &o, &registry) {
        Ok(r) => {
            let derived: Vec<String> = r
                .outputs
                .iter()
                .filter(|o| o.split('/').count() != 3)
                .cloned()
                .collect();
            if !derived.is_empty() {
                print!("{}", ranking_table(&r, &derived));
            }
            println!(
                "{} design points x {} seeds: {} runs ({} now), {} dyad-runs, {:.1} s",
                r.cost.points,
                r.cost.seeds,
                r.cost.runs,
                r.cost.runs_done_now,
                r.cost.dyad_runs,
                r.cost.seconds
            );
            println!(
                "results in {} (design.csv, replicates.csv{}, sensitivity.json)",
                r.out.display(),
                if r.ranking.is_empty() {
                    ""
                } else {
                    ", indices.csv, figures/"
                }
            );
            ExitCode::SUCCESS
        }
        Err(e) => fail(e),
    }
}
