//! Running an experiment: every condition's dyads in parallel, results streamed to disk in dyad
//! order, so the bytes written do not depend on the thread count and memory does not grow with
//! the number of rounds.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crl_adaptive::{Action, State};
use crl_metrics::Code;
use rayon::prelude::*;
use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::compose::{build_agents, world};
use crate::config::{ConditionSection, Experiment};
use crate::registry::Registry;
use crate::score::{ConditionAccumulator, score_dyad};
use crate::simulate::adaptive_counts;
pub use crate::simulate::{
    ROUNDS_PER_BATCH, batch_dyads, condition_metrics, outcomes, simulate_chunked, simulate_one,
};
use crate::summary::{ConditionSummary, PayoffJson, Summary};
use crl_sim::{DyadRecord, TrajectoryRecorder, World, seed, simulate_dyad};

/// What can go wrong in a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Writing results failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The output directory already holds results.
    #[error(
        "{0}: already holds results; pass --force to overwrite (or --resume to finish an interrupted run)"
    )]
    Exists(PathBuf),
    /// A run cannot be resumed.
    #[error("cannot resume: {0}")]
    Resume(String),
    /// A learner could not be built.
    #[error("condition `{condition}`: {message}")]
    Learner {
        /// The condition.
        condition: String,
        /// The registry's message.
        message: String,
    },
    /// The human table could not be read.
    #[error("human data: {0}")]
    Humans(String),
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    Threads(String),
    /// An `[adaptive.params]` table is wrong.
    #[error(transparent)]
    Params(#[from] crate::registry::ParamsError),
    /// Another process holds the lock of the output directory.
    #[error(
        "{0}: another crl command is writing into this directory (it holds the lock); wait for it or choose another --out"
    )]
    Busy(PathBuf),
    /// The output directory holds files that are not crl results.
    #[error(
        "{dir}: holds files that are not crl results ({files}); choose another directory, or pass --force to write among them (files of the same names are replaced)"
    )]
    Foreign {
        /// The directory.
        dir: PathBuf,
        /// The user's files, comma-separated.
        files: String,
    },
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
        }
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_owned(),
        source,
    }
}

/// One row of `rounds.csv`.
#[derive(Serialize)]
struct RoundRow<'a> {
    condition: &'a str,
    dyad: u32,
    round: u32,
    high_at: &'static str,
    action_1: &'static str,
    action_2: &'static str,
    state_1: &'static str,
    state_2: &'static str,
    payoff_1: f64,
    payoff_2: f64,
    outcome: &'static str,
    direction: &'static str,
    steps: u32,
    replays: u32,
    timeout: bool,
    /// `escape` or `standoff` for a round that timed out, empty otherwise.
    timeout_kind: &'static str,
}

/// One row of `dyads.csv`.
#[derive(Serialize)]
struct DyadRow<'a> {
    condition: &'a str,
    dyad: u32,
    seed: u64,
    learner_1: &'a str,
    learner_2: &'a str,
    rounds: usize,
    efficiency: f64,
    fairness: f64,
    stability: f64,
    stability_encoding: &'static str,
    reliance_1: f64,
    reliance_2: f64,
    high_1: usize,
    high_2: usize,
    ties: usize,
    timeouts: usize,
    replays: u32,
    convergence: f64,
}

/// One row of `policies.csv`: a player's final `P(a|s)` and `V(s)` for one state.
#[derive(Serialize)]
struct PolicyRow<'a> {
    condition: &'a str,
    dyad: u32,
    player: u8,
    learner: &'a str,
    state: &'static str,
    p_go_high: f64,
    p_go_low: f64,
    p_none: f64,
    value: f64,
}

struct Writers {
    rounds: csv::Writer<BufWriter<Hashing>>,
    dyads: csv::Writer<BufWriter<Hashing>>,
    policies: csv::Writer<BufWriter<Hashing>>,
    /// Bytes of each file that are on disk and valid, after the last flush.
    lengths: [u64; 3],
    /// SHA-256 of those bytes.
    hashes: [String; 3],
}

impl Writers {
    /// Flush all three files to the OS and record their lengths.
    fn flush(&mut self, out: &Path) -> Result<(), RunError> {
        for (i, (name, wr)) in [
            ("rounds.csv", &mut self.rounds),
            ("dyads.csv", &mut self.dyads),
            ("policies.csv", &mut self.policies),
        ]
        .into_iter()
        .enumerate()
        {
            let p = part(out, name);
            wr.flush().map_err(io(&p))?;
            let h = wr.get_ref().get_ref();
            h.f.sync_data().map_err(io(&p))?;
            self.lengths[i] = h.f.metadata().map_err(io(&p))?.len();
            self.hashes[i] = crate::results::hex(&h.h.clone().finalize());
        }
        Ok(())
    }
}

/// Result files of a run, in the order they are written.
pub const OUTPUT_FILES: [&str; 5] = [
    "rounds.csv",
    "dyads.csv",
    "policies.csv",
    "report.md",
    "summary.json",
];

fn part(dir: &Path, name: &str) -> PathBuf {
    crate::outdir::part(dir, name)
}

/// One condition to run, with the experiment whose parameters it uses. A study that sweeps a
/// parameter runs several jobs whose experiments differ in that parameter.
#[derive(Clone, Debug)]
pub struct Job {
    /// Parameters in force.
    pub exp: Experiment,
    /// The condition.
    pub cond: ConditionSection,
}

/// The jobs of one experiment file: its conditions in order. A job's experiment holds no
/// conditions (the job's own is `cond`): with one copy of the whole list per job, memory would
/// grow with the square of the number of conditions.
pub fn jobs_of(exp: &Experiment) -> Vec<Job> {
    let mut shared = exp.clone();
    shared.conditions = Vec::new();
    exp.conditions
        .iter()
        .map(|c| Job {
            exp: shared.clone(),
            cond: c.clone(),
        })
        .collect()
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
    use crate::results::{CSV_FILES, Checkpoint, Manifest, config_hash, resolved_configs};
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
            {
                // Nothing to resume: the run finished. Leave it as it is.
                return crate::results::summarize_dir(out, name, seed, jobs, humans);
            }
            if !opts.force {
                return Err(RunError::Resume(format!(
                    "{}: is complete, made with another configuration, seed, dyad count, shard or human table (its manifest: seed {}, shard {}); nothing to resume: pass --force instead of --resume to replace it",
                    out.display(),
                    m.seed,
                    m.shard
                )));
            }
        }
        State::Interrupted if opts.resume => {
            let cp = Checkpoint::read(out)?.ok_or_else(|| {
                RunError::Resume(format!("{}: the checkpoint vanished", out.display()))
            })?;
            if cp.config_hash != cp_hash || cp.seed != seed || cp.shard != opts.shard {
                return Err(RunError::Resume(format!(
                    "{}: the interrupted run used another configuration, seed, shard or --record; rerun without --resume (and with --force)",
                    out.display()
                )));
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
    let headers = csv_headers();
    let open = |i: usize| -> Result<csv::Writer<BufWriter<Hashing>>, RunError> {
        let p = part(out, CSV_FILES[i]);
        let (h, valid) = match &checkpoint {
            Some(cp) => {
                let mut f = std::fs::OpenOptions::new()
                    .read(true)
                    .write(true)
                    .create(true)
                    .truncate(false)
                    .open(&p)
                    .map_err(io(&p))?;
                f.set_len(cp.lengths[i]).map_err(io(&p))?;
                // The valid prefix must be the bytes the checkpoint hashed; reading it leaves
                // the file at its end, where the run carries on.
                let mut h = Sha256::new();
                std::io::copy(&mut f, &mut h).map_err(io(&p))?;
                if crate::results::hex(&h.clone().finalize()) != cp.hashes[i] {
                    return Err(RunError::Resume(format!(
                        "{}: its first {} bytes are not the ones the checkpoint recorded (the file was changed); rerun with --force to start over",
                        p.display(),
                        cp.lengths[i]
                    )));
                }
                (Hashing { f, h }, cp.lengths[i])
            }
            None => (Hashing::new(File::create(&p).map_err(io(&p))?), 0),
        };
        let mut bw = BufWriter::with_capacity(1 << 20, h);
        if valid == 0 {
            bw.write_all(&headers[i]).map_err(io(&p))?;
        }
        Ok(csv::WriterBuilder::new().has_headers(false).from_writer(bw))
    };
    let mut w = Writers {
        rounds: open(0)?,
        dyads: open(1)?,
        policies: open(2)?,
        lengths: [0; 3],
        hashes: empty_hashes(),
    };
    w.flush(out)?;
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
    crate::results::finish(
        out,
        name,
        seed,
        jobs,
        humans,
        opts.threads,
        opts.shard,
        start_unix,
    )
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
            return Err(RunError::Humans(format!(
                "{}: humans.table is a directory; it must name the per-round table file written by `crl humans --table`",
                t.display()
            )));
        }
        crate::humans::read_table(t).map_err(|e| RunError::Humans(e.to_string()))?;
    }
    Ok(())
}

/// The SHA-256 of no bytes, for each CSV file.
fn empty_hashes() -> [String; 3] {
    std::array::from_fn(|_| crate::results::hex(&Sha256::new().finalize()))
}

/// The header line of each CSV file, exactly as the csv writer makes it from the row types.
pub(crate) fn csv_headers() -> [Vec<u8>; 3] {
    fn header<T: Serialize>(row: T) -> Vec<u8> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(row).expect("a row serializes");
        let bytes = w.into_inner().expect("in memory");
        let end = bytes
            .iter()
            .position(|&b| b == b'\n')
            .expect("a header line");
        bytes[..=end].to_vec()
    }
    [
        header(RoundRow {
            condition: "",
            dyad: 0,
            round: 0,
            high_at: "",
            action_1: "",
            action_2: "",
            state_1: "",
            state_2: "",
            payoff_1: 0.0,
            payoff_2: 0.0,
            outcome: "",
            direction: "",
            steps: 0,
            replays: 0,
            timeout: false,
            timeout_kind: "",
        }),
        header(DyadRow {
            condition: "",
            dyad: 0,
            seed: 0,
            learner_1: "",
            learner_2: "",
            rounds: 0,
            efficiency: 0.0,
            fairness: 0.0,
            stability: 0.0,
            stability_encoding: "",
            reliance_1: 0.0,
            reliance_2: 0.0,
            high_1: 0,
            high_2: 0,
            ties: 0,
            timeouts: 0,
            replays: 0,
            convergence: 0.0,
        }),
        header(PolicyRow {
            condition: "",
            dyad: 0,
            player: 0,
            learner: "",
            state: "",
            p_go_high: 0.0,
            p_go_low: 0.0,
            p_none: 0.0,
            value: 0.0,
        }),
    ]
}

/// A file that hashes every byte written to it, so a checkpoint can record the SHA-256 of the
/// valid prefix of each `.part` file without reading it back.
pub(crate) struct Hashing {
    f: File,
    h: Sha256,
}

impl Hashing {
    fn new(f: File) -> Self {
        Self {
            f,
            h: Sha256::new(),
        }
    }
}

impl Write for Hashing {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        let n = self.f.write(b)?;
        self.h.update(&b[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.f.flush()
    }
}

struct CheckpointCtx {
    hash: String,
    seed: u64,
    shard: crate::results::Shard,
}

/// A progress hook: called with (dyads done, dyads in all) after every batch.
pub type ProgressHook = dyn Fn(u64, u64) + Send + Sync;

/// A progress bar on stderr for the command-line tools (indicatif hides it by itself when stderr
/// is not a terminal).
pub fn terminal_progress(prefix: &str) -> std::sync::Arc<ProgressHook> {
    let bar = indicatif::ProgressBar::new(0);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} dyads ({elapsed})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(prefix.to_string());
    std::sync::Arc::new(move |done, total| {
        bar.set_length(total);
        bar.set_position(done);
        if done == total {
            bar.finish_and_clear();
        }
    })
}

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
        for (d, rec) in &results {
            write_dyad(cond, d, w, &opts.out)?;
            if let Some(rec) = rec {
                write_trajectory(&opts.out, cond, &world, d, rec)?;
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

/// Where the recorded trajectory of a dyad is written.
pub fn trajectory_path(out: &Path, condition: &str, dyad: u32) -> PathBuf {
    out.join("trajectories")
        .join(format!("{condition}-dyad{dyad}.csv"))
}

fn write_trajectory(
    out: &Path,
    cond: &ConditionSection,
    world: &World,
    d: &DyadRecord,
    rec: &TrajectoryRecorder,
) -> Result<(), RunError> {
    let path = trajectory_path(out, &cond.name, d.dyad);
    let dir = path.parent().expect("has a parent");
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut s = String::with_capacity(rec.rows.len() * 96);
    // The arena geometry first, as comments, so a trajectory file can be drawn on its own.
    let a = &world.arena;
    s += &format!(
        "# top={},{} bottom={},{} reach_radius={} tie_radius={} body_radius={} dt={}\n",
        a.top.x,
        a.top.y,
        a.bottom.x,
        a.bottom.y,
        a.reach_radius,
        a.tie_radius,
        world.contact_distance / 2.0,
        world.dt
    );
    s += "round,step,x1,y1,hx1,hy1,x2,y2,hx2,hy2\n";
    for (round, step, p) in &rec.rows {
        s += &format!(
            "{round},{step},{},{},{},{},{},{},{},{}\n",
            p[0].position.x,
            p[0].position.y,
            p[0].heading.x,
            p[0].heading.y,
            p[1].position.x,
            p[1].position.y,
            p[1].heading.x,
            p[1].heading.y
        );
    }
    write_all(&path, s.as_bytes()).map_err(io(&path))
}

fn write_dyad(
    cond: &ConditionSection,
    d: &DyadRecord,
    w: &mut Writers,
    out: &Path,
) -> Result<(), RunError> {
    let csv_err = |name: &str| {
        let p = part(out, name);
        move |e: csv::Error| RunError::Io {
            path: p,
            source: std::io::Error::other(e),
        }
    };
    for r in &d.rounds {
        w.rounds
            .serialize(RoundRow {
                condition: &cond.name,
                dyad: d.dyad,
                round: r.round,
                high_at: r.high_at.as_str(),
                action_1: r.actions[0].as_str(),
                action_2: r.actions[1].as_str(),
                state_1: r.states[0].as_str(),
                state_2: r.states[1].as_str(),
                payoff_1: r.payoffs[0],
                payoff_2: r.payoffs[1],
                outcome: Code::of_player(r.high_winner).as_str(),
                direction: Code::of_player(r.top_taker).as_str(),
                steps: r.steps,
                replays: r.replays,
                timeout: r.timeout,
                timeout_kind: r.timeout_kind.map_or("", |k| k.as_str()),
            })
            .map_err(csv_err("rounds.csv"))?;
    }
    let score = score_dyad(&outcomes(d), cond.payoff.high, cond.payoff.low);
    let n = d.rounds.len();
    let adaptive = adaptive_counts(d);
    let timeouts = d.rounds.iter().filter(|r| r.timeout).count();
    let replays: u32 = d.rounds.iter().map(|r| r.replays).sum();
    w.dyads
        .serialize(DyadRow {
            condition: &cond.name,
            dyad: d.dyad,
            seed: d.seed,
            learner_1: &d.learners[0],
            learner_2: &d.learners[1],
            rounds: n,
            efficiency: score.efficiency,
            fairness: score.fairness,
            stability: score.stability.mean(),
            stability_encoding: score.stability.encoding.as_str(),
            reliance_1: crl_metrics::adaptive_reliance(adaptive[0], n),
            reliance_2: crl_metrics::adaptive_reliance(adaptive[1], n),
            high_1: score.highs[0],
            high_2: score.highs[1],
            ties: score.ties,
            timeouts,
            replays,
            convergence: d.convergence,
        })
        .map_err(csv_err("dyads.csv"))?;
    for (p, snap) in d.snapshots.iter().enumerate() {
        for s in State::ALL {
            let pr = snap.policy[s.index()];
            w.policies
                .serialize(PolicyRow {
                    condition: &cond.name,
                    dyad: d.dyad,
                    player: p as u8 + 1,
                    learner: &d.learners[p],
                    state: s.as_str(),
                    p_go_high: pr[Action::GoHigh.index()],
                    p_go_low: pr[Action::GoLow.index()],
                    p_none: pr[Action::None.index()],
                    value: snap.values[s.index()],
                })
                .map_err(csv_err("policies.csv"))?;
        }
    }
    Ok(())
}

impl ConditionSummary {
    /// The summary entry of a model condition.
    pub fn new(c: &ConditionSection, learners: &[String; 2], acc: &ConditionAccumulator) -> Self {
        let learners = match c.model {
            crate::config::Model::ReactiveOnly => vec!["none".to_string(), "none".to_string()],
            _ => learners.to_vec(),
        };
        let payoff = PayoffJson {
            high: c.payoff.high,
            low: c.payoff.low,
        };
        Self::from_acc(
            c.name.clone(),
            c.model.as_str().to_owned(),
            c.model.mode().as_str().to_owned(),
            learners,
            payoff,
            c.rounds,
            c.dyads,
            acc,
        )
    }
}

/// Flush helper for writers that are not csv.
pub fn write_all(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("part");
    let mut f = File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    std::fs::rename(tmp, path)
}

/// A recorded trajectory file read back: the arena it was recorded in and every row.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Top spot centre.
    pub top: [f64; 2],
    /// Bottom spot centre.
    pub bottom: [f64; 2],
    /// Reach radius.
    pub reach_radius: f64,
    /// Tie radius.
    pub tie_radius: f64,
    /// Body radius.
    pub body_radius: f64,
    /// Time step, s.
    pub dt: f64,
    /// Rows: round, step, x1, y1, hx1, hy1, x2, y2, hx2, hy2.
    pub rows: Vec<[f64; 10]>,
}

/// Read a trajectory file written by a run with `--record`; errors name the file and line.
pub fn read_trajectory(path: &Path) -> Result<Trajectory, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    let get = |k: &str| -> Vec<f64> {
        header
            .split_whitespace()
            .find_map(|kv| kv.strip_prefix(&format!("{k}=")))
            .map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
            .unwrap_or_default()
    };
    let pair = |k: &str| -> Result<[f64; 2], String> {
        let v = get(k);
        (v.len() == 2)
            .then(|| [v[0], v[1]])
            .ok_or_else(|| format!("{}:1: the header lacks `{k}=x,y`", path.display()))
    };
    let one = |k: &str| {
        get(k)
            .first()
            .copied()
            .ok_or_else(|| format!("{}:1: the header lacks `{k}=`", path.display()))
    };
    let mut rows = Vec::new();
    for (i, line) in lines.skip(1).enumerate() {
        let f: Vec<f64> = line
            .split(',')
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{}:{}: {e}", path.display(), i + 3))?;
        let row: [f64; 10] = f
            .try_into()
            .map_err(|_| format!("{}:{}: expected 10 fields", path.display(), i + 3))?;
        rows.push(row);
    }
    Ok(Trajectory {
        top: pair("top")?,
        bottom: pair("bottom")?,
        reach_radius: one("reach_radius")?,
        tie_radius: one("tie_radius")?,
        body_radius: one("body_radius")?,
        dt: one("dt")?,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_share_no_condition_list_and_resolve_as_before() {
        let mut text = String::new();
        for i in 0..50 {
            text += &format!(
                "[[condition]]\nname = \"c{i}\"\nmodel = \"crl\"\npayoff = {{ high = 4, low = 1 }}\nrounds = 5\ndyads = 2\n"
            );
        }
        let exp = Experiment::from_str_at(&text, Path::new("t.toml"), &[]).unwrap();
        let jobs = jobs_of(&exp);
        assert_eq!(jobs.len(), 50);
        assert!(jobs.iter().all(|j| j.exp.conditions.is_empty()));
        // The resolved configuration (and so the config hash) is that of full copies.
        let full: Vec<Job> = exp
            .conditions
            .iter()
            .map(|c| Job {
                exp: exp.clone(),
                cond: c.clone(),
            })
            .collect();
        assert_eq!(
            crate::results::resolved_configs(&jobs),
            crate::results::resolved_configs(&full)
        );
    }
}
