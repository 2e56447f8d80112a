//! The `crl` command line.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use crl::{Experiment, Registry, RunOptions, run_experiment};

#[derive(Parser)]
#[command(
    name = "crl",
    version,
    about = "Control-based Reinforcement Learning: embodied Battle of the Exes"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run an experiment file and write its results.
    Run {
        /// The experiment TOML, for example experiments/paper.toml.
        config: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "results")]
        out: PathBuf,
        /// Experiment seed (overrides [experiment].seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (default: all cores). Results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Dyads in every condition (overrides each condition's count).
        #[arg(long)]
        dyads: Option<u32>,
        /// Override any parameter by its dotted path, for example body.dt=0.001. Repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Run exactly the model of a preset: a shipped name (ref-2017, paper-linear) or a preset
        /// file (.toml). Explicit keys that give its values otherwise are refused by name.
        #[arg(long, value_name = "NAME|FILE")]
        preset: Option<String>,
        /// Overwrite existing results in --out.
        #[arg(long)]
        force: bool,
        /// No progress bar (it is also hidden when stderr is not a terminal).
        #[arg(long)]
        quiet: bool,
        /// Finish an interrupted run in --out from its checkpoint (same command otherwise).
        #[arg(long)]
        resume: bool,
        /// Run only the I-th of N disjoint slices of every condition's dyads (merge with `crl merge`).
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Dyads per batch: rows are written and a checkpoint taken after every batch.
        #[arg(long, default_value_t = 1024)]
        batch: usize,
        /// Record the trajectories of dyad K of condition C (C:K, repeatable) into trajectories/.
        #[arg(long, value_name = "CONDITION:DYAD")]
        record: Vec<String>,
    },
    /// Merge shard directories into one, byte-identical to a single run.
    Merge {
        /// Output directory.
        out: PathBuf,
        /// The shard directories (all N of them, any order).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Overwrite existing results in OUT.
        #[arg(long)]
        force: bool,
    },
    /// Write a self-contained HTML replay of a recorded dyad (see `crl run --record`).
    Replay {
        /// The results directory.
        results: PathBuf,
        /// The condition.
        #[arg(long)]
        condition: String,
        /// The dyad.
        #[arg(long)]
        dyad: u32,
        /// The HTML file to write.
        #[arg(long)]
        out: PathBuf,
        /// Overwrite an existing file (never a file of a results directory).
        #[arg(long)]
        force: bool,
    },
    /// Re-check the SHA-256 of every output of a results directory against its manifest.
    Verify {
        /// The results directory.
        dir: PathBuf,
    },
    /// Score the human data of Hawkins & Goldstone (2016) with the model's metrics.
    Humans {
        /// The raw data folder ({high,low}_conflict_{ballistic,dynamic}/completed/*.csv), or the
        /// compact per-round table written by --table.
        #[arg(long)]
        data: PathBuf,
        /// Output directory (summary.json and report.md).
        #[arg(long, default_value = "results/humans")]
        out: PathBuf,
        /// Also write the compact per-round table to this file.
        #[arg(long)]
        table: Option<PathBuf>,
        /// Overwrite existing results in --out.
        #[arg(long)]
        force: bool,
    },
    /// Validate an experiment file without running it.
    Check {
        /// The experiment TOML.
        config: PathBuf,
        /// Overrides, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// A preset, as for `run`.
        #[arg(long, value_name = "NAME|FILE")]
        preset: Option<String>,
        /// Print the resolved configuration (TOML, every value in force) instead of a summary line.
        #[arg(long)]
        print: bool,
    },
}

/// The overrides with `--preset P` first, as `reactive.preset=P` (a different preset in
/// `--set reactive.preset=...` is then refused as a second one).
fn preset_first(preset: Option<String>, set: Vec<String>) -> Vec<String> {
    preset
        .map(|p| format!("reactive.preset={p}"))
        .into_iter()
        .chain(set)
        .collect()
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    // No panic reaches a user as a backtrace: an internal error is one line and exit code 2.
    // (Written without `eprintln!`, which would panic again on a closed stderr.)
    std::panic::set_hook(Box::new(|info| {
        let _ = writeln!(
            std::io::stderr(),
            "error: internal error (a bug in crl; please report it): {info}"
        );
    }));
    // clap's own output (help, version, usage errors), with a failed write reported as ours are.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = e.exit_code();
            let stream = if e.use_stderr() {
                "standard error"
            } else {
                "standard output"
            };
            return match e.print() {
                Err(io) if io.kind() != std::io::ErrorKind::BrokenPipe => {
                    let _ = writeln!(std::io::stderr(), "error: cannot write to {stream}: {io}");
                    ExitCode::FAILURE
                }
                _ => ExitCode::from(u8::try_from(code).unwrap_or(2)),
            };
        }
    };
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        // The reader of our output went away (`crl verify DIR | head -0`): not an error of ours;
        // stop quietly, as command-line tools do.
        Ok(Err(CliError::Closed)) => ExitCode::SUCCESS,
        Ok(Err(CliError::Message(e))) => {
            // No line of a message echoes a huge argument or file line whole.
            let e: Vec<String> = e.lines().map(|l| crl::config::clip_to(l, 1000)).collect();
            let _ = writeln!(std::io::stderr(), "error: {}", e.join("\n"));
            ExitCode::FAILURE
        }
        Err(_) => ExitCode::from(2),
    }
}

/// Why a command stopped.
enum CliError {
    /// A message for the user (exit code 1).
    Message(String),
    /// Standard output was closed by its reader (a broken pipe).
    Closed,
}

impl From<String> for CliError {
    fn from(e: String) -> Self {
        CliError::Message(e)
    }
}

impl From<&str> for CliError {
    fn from(e: &str) -> Self {
        CliError::Message(e.to_owned())
    }
}

/// Write `text` to standard output. A closed pipe is [`CliError::Closed`]; any other failure (a
/// full disk behind `> FILE`) is a real error, named.
fn say(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(CliError::Closed),
        Err(e) => Err(CliError::Message(format!(
            "cannot write to standard output: {e}"
        ))),
    }
}

fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Run {
            config,
            out,
            seed,
            threads,
            dyads,
            set,
            preset,
            force,
            quiet,
            resume,
            shard,
            record,
            batch,
        } => {
            let set = preset_first(preset, set);
            let mut exp = Experiment::load(&config, &set).map_err(|e| e.to_string())?;
            if let Some(s) = seed {
                exp.experiment.seed = s;
            }
            if let Some(d) = dyads {
                if d == 0 {
                    return Err("--dyads 0: at least 1 dyad".into());
                }
                exp.set_dyads(d);
            }
            // The command-line values keep the file's bounds too.
            exp.validate(&config)
                .map_err(|e| format!("{e} (with --seed and --dyads)"))?;
            let registry = Registry::builtin();
            check_learners(&exp, &registry, &config)?;
            let mut opts = RunOptions::new(out.clone());
            opts.threads = threads;
            opts.force = force;
            opts.resume = resume;
            if batch == 0 {
                return Err("--batch 0: at least 1 dyad per batch".into());
            }
            if u32::try_from(batch).is_err() {
                return Err(
                    format!("--batch {batch}: at most {} dyads per batch", u32::MAX).into(),
                );
            }
            opts.batch = batch;
            if let Some(sh) = shard {
                opts.shard = crl::results::Shard::parse(&sh).map_err(|e| e.to_string())?;
            }
            for r in record {
                let (c, k) = r
                    .rsplit_once(':')
                    .and_then(|(c, k)| Some((c.to_string(), k.parse::<u32>().ok()?)))
                    .ok_or_else(|| {
                        format!("--record {r}: expected CONDITION:DYAD, for example high-dynamic:0")
                    })?;
                let cond = exp.conditions.iter().find(|x| x.name == c).ok_or_else(|| {
                    format!("--record {r}: no condition `{c}` in {}", config.display())
                })?;
                if k >= cond.dyads {
                    return Err(format!("--record {r}: `{c}` has dyads 0..{}", cond.dyads).into());
                }
                opts.record.push((c, k));
            }
            if !quiet {
                opts.progress = Some(crl::run::terminal_progress("crl run"));
            }
            if threads > crl::config::bounds::MAX_THREADS {
                return Err(format!(
                    "--threads {threads}: at most {} (0: one per core)",
                    crl::config::bounds::MAX_THREADS
                )
                .into());
            }
            let was_complete =
                resume && matches!(crl::outdir::state(&out), Ok(crl::outdir::State::Complete));
            let summary = run_experiment(&exp, &registry, &opts).map_err(|e| e.to_string())?;
            if was_complete {
                let _ = writeln!(
                    std::io::stderr(),
                    "{}: already complete, with this configuration and seed; nothing to resume (its stored results follow)",
                    out.display()
                );
            }
            say(&format!(
                "{}results in {}\n",
                summary.table(),
                out.display()
            ))
        }
        Command::Humans {
            data,
            out,
            table,
            force,
        } => {
            let d = if data.is_dir() {
                crl::humans::import_dir(&data)
            } else {
                crl::humans::read_table(&data)
            }
            .map_err(|e| e.to_string())?;
            // Refuse before writing anything: the table is written only if the results are.
            let table_text = crl::humans::write_table(&d);
            if let Some(t) = &table {
                // The same table again is no overwrite; another one needs --force.
                let same = std::fs::read(t).is_ok_and(|old| old == table_text.as_bytes());
                crl::outdir::may_write_file(t, force || same).map_err(|e| e.to_string())?;
            }
            let (sums, accs) = crl::humans::summarise(&d);
            let mut summary = crl::summary::Summary::new("humans", 0, Vec::new());
            summary.add_human_tests(&[], &[], &sums, &accs);
            summary.conditions = sums;
            // Refuses the user's files or existing results without --force, before the table.
            crl::results::write_humans(&out, &d, &summary, &data, force)
                .map_err(|e| e.to_string())?;
            if let Some(t) = table {
                crl::run::write_all(&t, table_text.as_bytes())
                    .map_err(|e| format!("{}: {e}", t.display()))?;
            }
            say(&format!(
                "{}results in {}\n",
                summary.table(),
                out.display()
            ))
        }
        Command::Merge { out, shards, force } => {
            let summary = crl::results::merge(&out, &shards, force).map_err(|e| e.to_string())?;
            say(&format!(
                "{}merged {} shards into {}\n",
                summary.table(),
                shards.len(),
                out.display()
            ))
        }
        Command::Replay {
            results,
            condition,
            dyad,
            out,
            force,
        } => {
            crl::outdir::may_write_file(&out, force).map_err(|e| e.to_string())?;
            crl::replay::write_replay(&results, &condition, dyad, &out)
                .map_err(|e| e.to_string())?;
            say(&format!(
                "replay of {condition} dyad {dyad} in {}\n",
                out.display()
            ))
        }
        Command::Verify { dir } => {
            let files = crl::results::verify(&dir).map_err(|e| e.to_string())?;
            say(&format!(
                "{}: ok ({} files match the manifest: {})\n",
                dir.display(),
                files.len(),
                files.join(", ")
            ))
        }
        Command::Check {
            config,
            set,
            preset,
            print,
        } => {
            let set = preset_first(preset, set);
            let exp = Experiment::load(&config, &set).map_err(|e| e.to_string())?;
            check_learners(&exp, &Registry::builtin(), &config)?;
            // What `run` checks before it starts, `check` checks too.
            crl::run::validate_jobs(
                &crl::run::jobs_of(&exp),
                exp.human_table().as_deref(),
                &Registry::builtin(),
            )
            .map_err(|e| format!("{}: {e}", config.display()))?;
            if print {
                return say(&exp.to_toml());
            }
            say(&format!(
                "{}: ok ({} conditions)\n",
                config.display(),
                exp.conditions.len()
            ))
        }
    }
}

/// Build one pair of agents per condition so that an unknown learner or a bad learner parameter
/// is reported against the file before any work starts; every `[adaptive.params.NAME]` table is
/// checked against the learner's declared keys, used by a condition or not.
fn check_learners(
    exp: &Experiment,
    registry: &Registry,
    config: &std::path::Path,
) -> Result<(), String> {
    let payoffs = exp
        .conditions
        .first()
        .map(|c| c.payoff)
        .unwrap_or(crl_game::Payoffs {
            high: 4.0,
            low: 1.0,
        });
    if let Err(e) = registry.check_params(&exp.adaptive.params, exp.adaptive.actor_critic, payoffs)
    {
        let text = std::fs::read(config).unwrap_or_default();
        let at = crl::config::locate_key(&String::from_utf8_lossy(&text), &e.key())
            .map(|(l, c)| format!(":{l}:{c}"))
            .unwrap_or_default();
        return Err(format!("{}{at}: {e}", config.display()));
    }
    for c in &exp.conditions {
        crl::sim::build_agents(exp, c, registry)
            .map_err(|e| format!("{}: condition `{}`: {e}", config.display(), c.name))?;
    }
    Ok(())
}
