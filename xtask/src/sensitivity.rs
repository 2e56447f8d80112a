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
    /// Run only shard I/N of the design's replicates (what a SLURM array task does); the same
    /// command without --shard then writes the results.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
}

fn abs(p: &std::path::Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| {
        std::env::current_dir()
            .map(|d| d.join(p))
            .unwrap_or_else(|_| p.to_owned())
    })
}

/// `--slurm DIR`: write the plan into DIR/study, then the scripts: array task I runs this
/// binary with `--shard I/N`, the merge job the same command without it.
fn slurm(c: &SensitivityCli, mut args: SensitivityArgs) -> Result<(), String> {
    use crl_studies::slurm::{SlurmOptions, shell_quote as q, submit, write_command_scripts};
    let dir = c.common.slurm.clone().expect("called with --slurm");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let dir = abs(&dir);
    let out = c
        .common
        .out
        .clone()
        .map(|o| abs(&o))
        .unwrap_or(dir.join("study"));
    let mut o = options("sensitivity", &c.common, false);
    o.out = out.clone();
    o.progress = None;
    args.plan_only = true;
    let registry = crl::Registry::builtin();
    let r =
        crl_studies::sensitivity::sensitivity(&args, &o, &registry).map_err(|e| e.to_string())?;
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut flags = vec!["sensitivity".to_string(), "--quiet".into(), "--spec".into()];
    flags.push(args.spec.display().to_string());
    flags.extend(["--out".into(), out.display().to_string()]);
    flags.extend(["--threads".into(), c.common.cpus.to_string()]);
    let mut opt = |k: &str, v: Option<String>| {
        if let Some(v) = v {
            flags.extend([k.to_string(), v]);
        }
    };
    opt("--dyads", c.common.dyads.map(|x| x.to_string()));
    opt("--seed", c.common.seed.map(|x| x.to_string()));
    opt("--method", c.method.clone());
    opt("--samples", c.samples.map(|x| x.to_string()));
    opt("--trajectories", c.trajectories.map(|x| x.to_string()));
    opt("--levels", c.levels.map(|x| x.to_string()));
    opt("--seeds", c.seeds.clone());
    opt("--design-seed", c.design_seed.map(|x| x.to_string()));
    opt("--bootstrap", c.bootstrap.map(|x| x.to_string()));
    opt(
        "--sample-file",
        c.sample_file.as_ref().map(|p| abs(p).display().to_string()),
    );
    for s in &c.common.set {
        flags.extend(["--set".into(), s.clone()]);
    }
    let line: String = std::iter::once(q(&exe.display().to_string()))
        .chain(flags.iter().map(|f| q(f)))
        .collect::<Vec<_>>()
        .join(" ");
    let n = c.common.shards;
    let so = SlurmOptions {
        dir: dir.clone(),
        shards: n,
        partition: c.common.partition.clone(),
        time: c.common.time.clone(),
        cpus: c.common.cpus,
    };
    let s = write_command_scripts(
        "crl-sensitivity",
        &format!("{line} --shard \"$I/{n}\""),
        &line,
        &so,
    )
    .map_err(|e| e.to_string())?;
    println!(
        "plan of {} design points x {} seeds in {}; wrote {}, {} and {}",
        r.cost.points,
        r.cost.seeds,
        out.display(),
        s.array.display(),
        s.merge.display(),
        s.submit.display()
    );
    if c.common.submit {
        let (a, m) = submit(&s).map_err(|e| e.to_string())?;
        println!("submitted: array job {a}, merge job {m} (afterok:{a})");
    }
    Ok(())
}

fn fail(e: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::FAILURE
}

pub(crate) fn run(c: &SensitivityCli) -> ExitCode {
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
        shard: match c
            .shard
            .as_deref()
            .map(crl_studies::sensitivity::parse_shard)
        {
            None => None,
            Some(Ok(s)) => Some(s),
            Some(Err(e)) => return fail(e),
        },
        plan_only: false,
    };
    if c.common.slurm.is_some() {
        return match slurm(c, args) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(e),
        };
    }
    let o = options("sensitivity", &c.common, false);
    let registry = crl::Registry::builtin();
    match crl_studies::sensitivity::sensitivity(&args, &o, &registry) {
        Ok(r) if args.shard.is_some() => {
            println!(
                "shard {}: {} of {} runs done now, {:.1} s; the same command without --shard writes the results",
                c.shard.as_deref().unwrap_or_default(),
                r.cost.runs_done_now,
                r.cost.runs,
                r.cost.seconds
            );
            ExitCode::SUCCESS
        }
        Ok(r) => {
            if !r.derived.is_empty() {
                print!("{}", ranking_table(&r, &r.derived));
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
