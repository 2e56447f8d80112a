//! One function per subcommand of `crl` (the studies are in [`crate::study`]): each turns its
//! arguments into the library's options, calls the library, and says what it did on standard
//! output.

use std::io::Write;
use std::path::{Path, PathBuf};

use crl::{Experiment, Registry, RunOptions, run_experiment};

use crate::args::{CheckArgs, HumansArgs, MergeArgs, ReplayArgs, RunArgs, VerifyArgs};
use crate::{CliError, say};

/// The overrides with `--preset P` first, as `reactive.preset=P` (a different preset in
/// `--set reactive.preset=...` is then refused as a second one).
pub fn preset_first(preset: Option<&str>, set: &[String]) -> Vec<String> {
    preset
        .map(|p| format!("reactive.preset={p}"))
        .into_iter()
        .chain(set.iter().cloned())
        .collect()
}

/// `crl run`: run an experiment file into `--out`.
pub fn run(a: &RunArgs, registry: &Registry) -> Result<(), CliError> {
    let summary = run_summary(a, registry)?;
    say(&format!(
        "{}results in {}\n",
        summary.table(),
        a.out.display()
    ))
}

/// What `crl run` does, returning the summary instead of printing it (the Python package's
/// `crl.run` calls this).
pub fn run_summary(a: &RunArgs, registry: &Registry) -> Result<crl::summary::Summary, CliError> {
    let set = preset_first(a.preset.as_deref(), &a.set);
    let exp = Experiment::load(&a.config, &set)?;
    run_loaded(a, exp, registry)
}

/// [`run_summary`] of an experiment already loaded with `a`'s `--preset` and `--set` (the Python
/// package loads a dict this way); `a.config` names it in messages.
pub fn run_loaded(
    a: &RunArgs,
    mut exp: Experiment,
    registry: &Registry,
) -> Result<crl::summary::Summary, CliError> {
    let config = &a.config;
    if let Some(s) = a.seed {
        exp.experiment.seed = s;
    }
    if let Some(d) = a.dyads {
        if d == 0 {
            return Err(CliError::Flag("--dyads 0: at least 1 dyad".into()));
        }
        exp.set_dyads(d);
    }
    // The command-line values keep the file's bounds too.
    exp.validate(config)
        .map_err(|e| CliError::CommandLine(Box::new(e)))?;
    check_learners(&exp, registry, config)?;
    let mut opts = RunOptions::new(a.out.clone());
    opts.threads = a.threads;
    opts.force = a.force;
    opts.resume = a.resume;
    opts.format = a.format;
    if a.batch == 0 {
        return Err(CliError::Flag(
            "--batch 0: at least 1 dyad per batch".into(),
        ));
    }
    if u32::try_from(a.batch).is_err() {
        return Err(CliError::Flag(format!(
            "--batch {}: at most {} dyads per batch",
            a.batch,
            u32::MAX
        )));
    }
    opts.batch = a.batch;
    if let Some(sh) = &a.shard {
        opts.shard = crl::results::Shard::parse(sh).map_err(|e| CliError::Flag(e.to_string()))?;
    }
    for r in &a.record {
        opts.record.push(record(r, &exp, config)?);
    }
    if !a.quiet {
        opts.progress = Some(crate::progress::terminal_progress("crl run", "dyads"));
    }
    if a.threads > crl::config::bounds::MAX_THREADS {
        return Err(CliError::Flag(format!(
            "--threads {}: at most {} (0: one per core)",
            a.threads,
            crl::config::bounds::MAX_THREADS
        )));
    }
    let out = &a.out;
    let was_complete =
        a.resume && matches!(crl::outdir::state(out), Ok(crl::outdir::State::Complete));
    let summary = run_experiment(&exp, registry, &opts)?;
    if was_complete {
        let _ = writeln!(
            std::io::stderr(),
            "{}: already complete, with this configuration and seed; nothing to resume (its stored results follow)",
            out.display()
        );
    }
    Ok(summary)
}

/// One `--record CONDITION:DYAD`, checked against the experiment.
fn record(r: &str, exp: &Experiment, config: &Path) -> Result<(String, u32), CliError> {
    let (c, k) = r
        .rsplit_once(':')
        .and_then(|(c, k)| Some((c.to_string(), k.parse::<u32>().ok()?)))
        .ok_or_else(|| {
            CliError::Flag(format!(
                "--record {r}: expected CONDITION:DYAD, for example high-dynamic:0"
            ))
        })?;
    let cond = exp.conditions.iter().find(|x| x.name == c).ok_or_else(|| {
        CliError::Flag(format!(
            "--record {r}: no condition `{c}` in {}",
            config.display()
        ))
    })?;
    if k >= cond.dyads {
        return Err(CliError::Flag(format!(
            "--record {r}: `{c}` has dyads 0..{}",
            cond.dyads
        )));
    }
    Ok((c, k))
}

/// `crl humans`: score the human data, optionally writing its compact table.
pub fn humans(a: &HumansArgs) -> Result<(), CliError> {
    let (data, out) = (&a.data, &a.out);
    let d = if data.is_dir() {
        crl::humans::import_dir(data)
    } else {
        crl::humans::read_table(data)
    }?;
    // Refuse before writing anything: the table is written only if the results are.
    let table_text = crl::humans::write_table(&d);
    if let Some(t) = &a.table {
        // The same table again is no overwrite; another one needs --force.
        let same = std::fs::read(t).is_ok_and(|old| old == table_text.as_bytes());
        crl::outdir::may_write_file(t, a.force || same)?;
    }
    let (sums, accs) = crl::humans::summarise(&d);
    let mut summary = crl::summary::Summary::new("humans", 0, Vec::new());
    summary.add_human_tests(&[], &[], &sums, &accs);
    summary.conditions = sums;
    // Refuses the user's files or existing results without --force, before the table.
    crl::results::write_humans(out, &d, &summary, data, a.force)?;
    if let Some(t) = &a.table {
        crl::write_all(t, table_text.as_bytes()).map_err(|source| CliError::Write {
            path: t.clone(),
            source,
        })?;
    }
    say(&format!(
        "{}results in {}\n",
        summary.table(),
        out.display()
    ))
}

/// `crl merge`: merge shard directories into one.
pub fn merge(a: &MergeArgs) -> Result<(), CliError> {
    let summary = crl::results::merge_as(&a.out, &a.shards, a.force, a.format)?;
    say(&format!(
        "{}merged {} shards into {}\n",
        summary.table(),
        a.shards.len(),
        a.out.display()
    ))
}

/// Where `crl replay` writes without `--out`: beside the results, never into the current folder.
pub fn default_replay_path(results: &Path, condition: &str, dyad: u32) -> PathBuf {
    results.join(format!("replay-{condition}-{dyad}.html"))
}

/// `crl replay`: the HTML replay of a recorded dyad.
pub fn replay(a: &ReplayArgs) -> Result<(), CliError> {
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| default_replay_path(&a.results, &a.condition, a.dyad));
    crl::outdir::may_write_file(&out, a.force)?;
    crl::replay::write_replay(&a.results, &a.condition, a.dyad, &out)?;
    say(&format!(
        "replay of {} dyad {} in {}\n",
        a.condition,
        a.dyad,
        out.display()
    ))
}

/// `crl verify`: re-check a results directory against its manifest.
pub fn verify(a: &VerifyArgs) -> Result<(), CliError> {
    let files = crl::results::verify(&a.dir)?;
    say(&format!(
        "{}: ok ({} files match the manifest: {})\n",
        a.dir.display(),
        files.len(),
        files.join(", ")
    ))
}

/// `crl check`: what `run` checks before it starts, without running.
pub fn check(a: &CheckArgs, registry: &Registry) -> Result<(), CliError> {
    let config = &a.config;
    let set = preset_first(a.preset.as_deref(), &a.set);
    let exp = Experiment::load(config, &set)?;
    check_loaded(&exp, config, registry)?;
    if a.print {
        return say(&exp.to_toml());
    }
    say(&format!(
        "{}: ok ({} conditions)\n",
        config.display(),
        exp.conditions.len()
    ))
}

/// What `crl check` checks in an experiment already loaded (the Python package's `crl.check`);
/// `config` names it in messages.
pub fn check_loaded(exp: &Experiment, config: &Path, registry: &Registry) -> Result<(), CliError> {
    check_learners(exp, registry, config)?;
    crl::run::validate_jobs(
        &crl::plan::jobs_of(exp),
        exp.human_table().as_deref(),
        registry,
    )
    .map_err(|source| CliError::Check {
        file: config.to_owned(),
        source: Box::new(source),
    })
}

/// Build one pair of agents per condition with `registry`, so that an unknown learner or a bad
/// learner parameter is reported against the file (with the key's line and column) before any
/// work starts; every `[adaptive.params.NAME]` table is checked against the learner's declared
/// keys, used by a condition or not.
pub fn check_learners(
    exp: &Experiment,
    registry: &Registry,
    config: &Path,
) -> Result<(), CliError> {
    let payoffs = exp
        .conditions
        .first()
        .map(|c| c.payoff)
        .unwrap_or(crl_game::Payoffs {
            high: 4.0,
            low: 1.0,
        });
    if let Err(source) =
        registry.check_params(&exp.adaptive.params, exp.adaptive.actor_critic, payoffs)
    {
        let text = std::fs::read(config).unwrap_or_default();
        let at = crl::config::locate_key(&String::from_utf8_lossy(&text), &source.key())
            .map(|(l, c)| format!(":{l}:{c}"))
            .unwrap_or_default();
        return Err(CliError::Params {
            file: config.to_owned(),
            at,
            source: Box::new(source),
        });
    }
    for (i, c) in exp.conditions.iter().enumerate() {
        crl::compose::build_agents(exp, c, registry).map_err(|e| {
            // An unregistered model or part is located at the key that names it: the
            // condition's own `reactive`, `bridge` or `launch`, else its `model`.
            let key = match &e {
                crl::compose::ComposeError::Part(crl::registry::RegistryError::UnknownPart {
                    kind,
                    ..
                }) => match *kind {
                    "controller" if c.reactive.is_some() => Some("reactive"),
                    "bridge" if c.bridge.is_some() => Some("bridge"),
                    "launch rule" if c.launch.is_some() => Some("launch"),
                    _ => Some("model"),
                },
                _ => None,
            };
            let at = key
                .and_then(|k| {
                    let text = std::fs::read(config).ok()?;
                    crl::config::locate(
                        &String::from_utf8_lossy(&text),
                        &format!("condition[{i}] ({}).{k}", c.name),
                    )
                })
                .map(|(l, col)| format!(":{l}:{col}"))
                .unwrap_or_default();
            CliError::Agents {
                file: config.to_owned(),
                at,
                condition: c.name.clone(),
                message: e.to_string(),
            }
        })?;
    }
    Ok(())
}

/// A study's command line, `crl TASK FLAGS...` (`task`: paper, ablate, sweep, conventions or
/// sensitivity), parsed as the binary parses it, with the folder the study will write (its
/// `--out`, else the default of [`crate::study::options`]; a `--set` grid sweep has its own):
/// the Python package's `crl.studies` runs the command with [`crate::dispatch`].
pub fn parse_study(
    task: &str,
    flags: &[String],
    env: &crate::StudyEnv,
) -> Result<(crate::Command, PathBuf), CliError> {
    use clap::Parser;
    let argv = ["crl", task].into_iter().map(String::from);
    let cli = crate::Cli::try_parse_from(argv.chain(flags.iter().cloned())).map_err(|e| {
        let text = e.to_string();
        let text = text.trim_end();
        CliError::Flag(text.strip_prefix("error: ").unwrap_or(text).to_string())
    })?;
    let common = match &cli.command {
        crate::Command::Paper(a) | crate::Command::Ablate(a) | crate::Command::Sweep(a) => a,
        crate::Command::Conventions(a) => &a.common,
        crate::Command::Sensitivity(a) => &a.common,
        _ => {
            return Err(CliError::Flag(format!(
                "`{task}` is not a study (paper, ablate, sweep, conventions, sensitivity)"
            )));
        }
    };
    let grid = task == "sweep" && common.set.iter().any(|s| s.contains(','));
    let folder = if grid { "sweep-grid" } else { task };
    let out = crate::study::options(folder, common, env, grid).out;
    Ok((cli.command, out))
}
