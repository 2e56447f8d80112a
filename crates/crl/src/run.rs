//! Running an experiment: every condition's dyads in parallel, results streamed to disk in dyad
//! order, so the bytes written do not depend on the thread count and memory does not grow with
//! the number of rounds.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::compose::{build_agents, world};
use crate::config::Experiment;
use crate::plan::{Job, jobs_of};
use crate::registry::Registry;
use crate::results::ResultsError;
use crate::results::writer::Writers;
use crate::simulate::{batch_dyads, simulate_chunked};
use crate::summary::Summary;
use crl_sim::{DyadRecord, TrajectoryRecorder, seed, simulate_dyad};

/// What can go wrong in a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Reading or writing the results directory failed, or it refused the run.
    #[error(transparent)]
    Results(#[from] ResultsError),
    /// A learner could not be built.
    #[error("condition `{condition}`: {message}")]
    Learner {
        /// The condition.
        condition: String,
        /// The registry's message.
        message: String,
    },
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    Threads(String),
    /// An `[adaptive.params]` table is wrong.
    #[error(transparent)]
    Params(#[from] crate::registry::ParamsError),
    /// A body's position stopped being a finite number: the run stops rather than record
    /// rounds of NaN as timeouts.
    #[error(
        "condition `{condition}`, dyad {dyad}, round {round}: a body's position became NaN or infinite, so the round cannot be judged; nothing of this dyad was written. The configuration's bounds (`crl check`) keep the built-in parts finite: a custom controller or learner produced a non-finite value"
    )]
    NonFinite {
        /// The condition.
        condition: String,
        /// The dyad.
        dyad: u32,
        /// The first round whose state was not finite.
        round: u32,
    },
}

/// Refuse a dyad one of whose rounds ended with a body at NaN or infinity: a cheap check per
/// round, on the round's record (its end was judged from the bodies' positions).
pub fn check_finite(condition: &str, d: &DyadRecord) -> Result<(), RunError> {
    match d
        .rounds
        .iter()
        .find(|r| r.timeout_kind == Some(crl_game::TimeoutKind::NonFinite))
    {
        Some(r) => Err(RunError::NonFinite {
            condition: condition.to_string(),
            dyad: d.dyad,
            round: r.round,
        }),
        None => Ok(()),
    }
}

/// Options of a run beyond the experiment file.
#[derive(Clone)]
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Overwrite existing results.
    pub force: bool,
    /// Dyads per parallel batch: bounds memory (rows are written after every batch).
    pub batch: usize,
    /// `(condition, dyad)` pairs whose trajectories are recorded to `trajectories/`.
    pub record: Vec<(String, u32)>,
    /// Called after every batch with (dyads done, dyads in all).
    pub progress: Option<std::sync::Arc<ProgressHook>>,
    /// Carry on from the checkpoint of an interrupted run in `out`.
    pub resume: bool,
    /// The slice of every condition's dyads to run.
    pub shard: crate::results::Shard,
    /// The format of the tables the finish writes (the run journals CSV either way).
    pub format: crate::results::Format,
}

impl RunOptions {
    /// Defaults for `out`.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            threads: 0,
            force: false,
            batch: 1024,
            record: Vec::new(),
            progress: None,
            resume: false,
            shard: crate::results::Shard::ALL,
            format: crate::results::Format::Csv,
        }
    }
}

/// Run every condition of `exp` and write `rounds.csv`, `dyads.csv`, `policies.csv`,
/// `report.md` and `summary.json` into `opts.out`. Files are written under a `.part` name and
/// renamed when the finish commits, `manifest.json` last, so a directory with a `manifest.json`
/// is complete (see [`crate::outdir`]).
pub fn run_experiment(
    exp: &Experiment,
    registry: &Registry,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    run_jobs(
        &exp.experiment.name,
        exp.experiment.seed,
        &jobs_of(exp),
        exp.human_table().as_deref(),
        registry,
        opts,
    )
}

/// Run a list of jobs into one results directory (see [`run_experiment`]). `humans` is the
/// compact human table to compare with, if any.
///
/// The CSV files are written as `NAME.part`; after every batch of dyads they are flushed and
/// `checkpoint.json` records their valid lengths and the next dyad, so `opts.resume` can carry on
/// after any interruption. At the end the summary is computed from them
/// ([`crate::results::summarize`]) and the finish commits atomically
/// ([`crate::results::finish`]). The directory is opened with [`crate::outdir::open`] (its
/// lock held to the end) only after the configuration is fully checked ([`validate_jobs`]).
pub fn run_jobs(
    name: &str,
    seed: u64,
    jobs: &[Job],
    humans: Option<&Path>,
    registry: &Registry,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    use crate::outdir::{self, Intent, State};
    use crate::results::writer::empty_hashes;
    use crate::results::{Checkpoint, Manifest, config_hash, resolved_configs};
    let out = &opts.out;
    if opts.threads > crate::config::bounds::MAX_THREADS {
        return Err(RunError::Threads(format!(
            "{} threads: at most {}",
            opts.threads,
            crate::config::bounds::MAX_THREADS
        )));
    }
    // Everything that can be wrong with the configuration fails before anything is created.
    validate_jobs(jobs, humans, registry)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| RunError::Threads(e.to_string()))?;
    let start_unix = crate::results::now_unix();
    let hash = config_hash(&resolved_configs(jobs));
    // The checkpoint belongs to the configuration and to the dyads recorded: a resume that
    // records others would silently lack the trajectories of the dyads already run.
    let cp_hash = if opts.record.is_empty() {
        hash.clone()
    } else {
        let mut r = opts.record.clone();
        r.sort();
        config_hash(&[hash.clone(), format!("record {r:?}")])
    };
    let (_lock, state) = outdir::open(
        out,
        Intent {
            force: opts.force,
            resume: opts.resume,
        },
    )?;
    let mut checkpoint = None;
    match state {
        State::Complete if opts.resume => {
            let m = Manifest::read(out)?;
            if m.config_hash == hash
                && m.seed == seed
                && m.shard == opts.shard
                && m.humans_table == crate::results::absolute(humans)
                && crate::results::Format::of_listed(m.files.keys()) == opts.format
            {
                // Nothing to resume: the run finished. Leave it as it is, but print only what
                // verifies: the stored files are checked as `crl verify` checks them.
                crate::results::verify(out)?;
                return Ok(crate::results::summarize_dir(
                    out, name, seed, jobs, humans,
                )?);
            }
            if !opts.force {
                return Err(RunError::from(ResultsError::Resume(format!(
                    "{}: is complete, made with another configuration, seed, dyad count, shard, human table or --format (its manifest: seed {}, shard {}, format {}); nothing to resume: pass --force instead of --resume to replace it",
                    out.display(),
                    m.seed,
                    m.shard,
                    crate::results::Format::of_listed(m.files.keys())
                ))));
            }
        }
        State::Interrupted if opts.resume => {
            let cp = Checkpoint::read(out)?.ok_or_else(|| {
                ResultsError::Resume(format!("{}: the checkpoint vanished", out.display()))
            })?;
            if cp.config_hash != cp_hash || cp.seed != seed || cp.shard != opts.shard {
                return Err(RunError::from(ResultsError::Resume(format!(
                    "{}: the interrupted run used another configuration, seed, shard or --record; rerun without --resume (and with --force)",
                    out.display()
                ))));
            }
            cp.validate(out, jobs, opts.shard)?;
            checkpoint = Some(cp);
        }
        _ => {}
    }
    let first_start = |j: usize| {
        jobs.get(j)
            .map(|j| opts.shard.range(j.cond.dyads).start)
            .unwrap_or(0)
    };
    if checkpoint.is_none() {
        // A fresh run starts from nothing of ours: old outputs, temporaries and trajectories go;
        // the checkpoint is the first file, so the directory is never without a marker.
        outdir::clear(out)?;
        Checkpoint::new(
            &cp_hash,
            seed,
            opts.shard,
            0,
            first_start(0),
            [0; 3],
            empty_hashes(),
        )
        .write(out)?;
    }
    let mut w = Writers::open(out, checkpoint.as_ref())?;
    let total: u64 = jobs
        .iter()
        .map(|j| opts.shard.range(j.cond.dyads).len() as u64)
        .sum();
    let (first_job, first_dyad) = checkpoint
        .as_ref()
        .map(|c| (c.job, c.next_dyad))
        .unwrap_or((0, 0));
    let done_before: u64 = jobs
        .iter()
        .take(first_job)
        .map(|j| opts.shard.range(j.cond.dyads).len() as u64)
        .sum::<u64>()
        + jobs
            .get(first_job)
            .map(|j| (first_dyad.saturating_sub(opts.shard.range(j.cond.dyads).start)) as u64)
            .unwrap_or(0);
    let mut progress = Progress {
        done: done_before,
        total,
        hook: opts.progress.as_deref(),
    };
    // The first report, before the first batch: the bar shows the dyads to do at once.
    progress.advance(0);
    let cp = CheckpointCtx {
        hash: cp_hash.clone(),
        seed,
        shard: opts.shard,
    };
    for (ji, j) in jobs.iter().enumerate().skip(first_job) {
        let _span = tracing::info_span!("condition", name = %j.cond.name).entered();
        let range = opts.shard.range(j.cond.dyads);
        let start = if ji == first_job {
            first_dyad.max(range.start)
        } else {
            range.start
        };
        run_condition(
            j,
            ji,
            start..range.end,
            registry,
            &pool,
            opts,
            &mut w,
            &mut progress,
            &cp,
        )?;
        tracing::info!(condition = %j.cond.name, "done");
    }
    w.flush(out)?;
    // Every dyad is written: a resume from here goes straight to the finish.
    Checkpoint::new(
        &cp_hash,
        seed,
        opts.shard,
        jobs.len(),
        0,
        w.lengths,
        w.hashes.clone(),
    )
    .write(out)?;
    drop(w);
    Ok(crate::results::finish(
        out,
        name,
        seed,
        jobs,
        humans,
        opts.threads,
        opts.shard,
        start_unix,
        opts.format,
    )?)
}

/// Check everything about a run that can be checked before it starts: every condition's
/// learners build, and the human table (if any) reads. `crl check` and every run call it, so a
/// configuration `check` passes is one `run` accepts, and `run` creates nothing before.
pub fn validate_jobs(
    jobs: &[Job],
    humans: Option<&Path>,
    registry: &Registry,
) -> Result<(), RunError> {
    for j in jobs {
        registry.check_params(
            &j.exp.adaptive.params,
            j.exp.adaptive.actor_critic,
            j.cond.payoff,
        )?;
        build_agents(&j.exp, &j.cond, registry).map_err(|e| RunError::Learner {
            condition: j.cond.name.clone(),
            message: e.to_string(),
        })?;
    }
    if let Some(t) = humans {
        if t.is_dir() {
            return Err(ResultsError::Invalid {
                path: t.to_owned(),
                message: "humans.table is a directory; it must name the per-round table file written by `crl humans --table`".into(),
            }
            .into());
        }
        crate::humans::read_table(t).map_err(ResultsError::from)?;
    }
    Ok(())
}

struct CheckpointCtx {
    hash: String,
    seed: u64,
    shard: crate::results::Shard,
}

/// A progress hook: called with (dyads done, dyads in all) after every batch.
pub type ProgressHook = dyn Fn(u64, u64) + Send + Sync;

struct Progress<'a> {
    done: u64,
    total: u64,
    hook: Option<&'a ProgressHook>,
}

impl Progress<'_> {
    fn advance(&mut self, n: u64) {
        self.done += n;
        if let Some(h) = self.hook {
            h(self.done, self.total);
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run_condition(
    job: &Job,
    job_index: usize,
    dyads: std::ops::Range<u32>,
    registry: &Registry,
    pool: &rayon::ThreadPool,
    opts: &RunOptions,
    w: &mut Writers,
    progress: &mut Progress<'_>,
    cp: &CheckpointCtx,
) -> Result<(), RunError> {
    let (exp, cond) = (&job.exp, &job.cond);
    let world = world(exp, cond);
    let batch = batch_dyads(opts.batch, cond.rounds);
    let recorded = |d: u32| opts.record.iter().any(|(c, k)| *c == cond.name && *k == d);
    let mut start = dyads.start;
    while start < dyads.end {
        let end = dyads.end.min(start.saturating_add(batch));
        let seed_of = |d: u32| seed::dyad_seed(exp.experiment.seed, &cond.name, d as u64);
        let make = |_: u32| build_agents(exp, cond, registry).expect("checked before the run");
        // Recorded dyads one by one with their recorder; the others side by side in chunks.
        let plain: Vec<(u32, u64)> = (start..end)
            .filter(|d| !recorded(*d))
            .map(|d| (d, seed_of(d)))
            .collect();
        let (side_by_side, one_by_one) = pool.install(|| {
            rayon::join(
                || simulate_chunked(&world, &plain, cond.rounds, &make),
                || {
                    (start..end)
                        .into_par_iter()
                        .filter(|d| recorded(*d))
                        .map(|d| {
                            let mut rec = TrajectoryRecorder::default();
                            let s = seed_of(d);
                            let r = simulate_dyad(&world, make(d), cond.rounds, d, s, &mut rec);
                            (r, Some(rec))
                        })
                        .collect::<Vec<_>>()
                },
            )
        });
        let mut results: Vec<(DyadRecord, Option<TrajectoryRecorder>)> = side_by_side
            .into_iter()
            .map(|r| (r, None))
            .chain(one_by_one)
            .collect();
        results.sort_by_key(|(r, _)| r.dyad);
        for (d, _) in &results {
            check_finite(&cond.name, d)?;
        }
        for (d, rec) in &results {
            w.write_dyad(cond, d, &opts.out)?;
            if let Some(rec) = rec {
                crate::results::trajectory::write_trajectory(
                    &opts.out, &cond.name, d.dyad, &world, rec,
                )?;
            }
        }
        w.flush(&opts.out)?;
        crate::results::Checkpoint::new(
            &cp.hash,
            cp.seed,
            cp.shard,
            job_index,
            end,
            w.lengths,
            w.hashes.clone(),
        )
        .write(&opts.out)?;
        progress.advance((end - start) as u64);
        start = end;
    }
    Ok(())
}
