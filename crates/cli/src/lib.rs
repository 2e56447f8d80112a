//! The `crl` command line as a library: the clap arguments ([`args`], shared with `cargo xtask`),
//! one function per subcommand ([`commands`], [`study`]), the progress bar ([`progress`]) and
//! the entry point [`main_with`], which gives a binary of your own the whole command line (run,
//! check, merge, verify, replay, humans, every study, their figures and SLURM scripts) with your
//! learners registered:
//!
//! ```no_run
//! fn main() -> std::process::ExitCode {
//!     let mut registry = crl::Registry::builtin();
//!     registry.register("always-high-too", |_| {
//!         Ok(Box::new(crl_adaptive::Fixed::new(crl_adaptive::Action::GoHigh)))
//!     });
//!     crl_cli::main_with(registry)
//! }
//! ```
//!
//! The `crl` binary itself is `main_with(Registry::builtin())`. Exit codes: 0 on success (also
//! when the reader of standard output went away), 1 for an error the user can act on (a bad file,
//! flag or directory, named in one message), [`EXIT_USAGE`] for a command line clap cannot parse,
//! and 2 only for an internal error (a panic, turned into one line by the panic hook).
//!
//! This crate holds what a library should not: argument parsing, progress bars on a terminal and
//! the `tracing-subscriber` set-up. It knows nothing of the model beyond `crl`'s public API.

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use crl::Registry;

pub mod args;
pub mod commands;
pub mod progress;
pub mod study;

#[doc = include_str!("../../../docs/extending.md")]
pub mod extending {}

pub use args::{Cli, Command, StudyArgs};
pub use study::StudyEnv;

/// The exit code of a command line that clap cannot parse (`EX_USAGE` of BSD's sysexits), kept
/// apart from 2, which means an internal error.
pub const EXIT_USAGE: u8 = 64;

/// Why a command stopped.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A flag's value is out of its range or malformed.
    #[error("{0}")]
    Flag(String),
    /// The experiment file.
    #[error(transparent)]
    Config(Box<crl::ConfigError>),
    /// The experiment file with the values of `--seed` and `--dyads`.
    #[error("{0} (with --seed and --dyads)")]
    CommandLine(Box<crl::ConfigError>),
    /// A learner or its parameters, located in the experiment file.
    #[error("{}{at}: {source}", file.display())]
    Params {
        /// The experiment file.
        file: std::path::PathBuf,
        /// `:LINE:COLUMN` of the key, if found.
        at: String,
        /// What is wrong.
        source: Box<crl::registry::ParamsError>,
    },
    /// The agents of a condition could not be built (an unknown learner, say).
    #[error("{}{at}: condition `{condition}`: {message}", file.display())]
    Agents {
        /// The experiment file.
        file: std::path::PathBuf,
        /// `:LINE:COLUMN` of the key naming an unregistered model or part, if found.
        at: String,
        /// The condition.
        condition: String,
        /// The registry's message.
        message: String,
    },
    /// A `[contextual]` table no condition's model uses.
    #[error("{}{at}: {source}", file.display())]
    Contextual {
        /// The experiment file.
        file: std::path::PathBuf,
        /// `:LINE:COLUMN` of the table's header, if found.
        at: String,
        /// What compose refused.
        source: Box<crl::compose::ComposeError>,
    },
    /// The run refused or failed.
    #[error(transparent)]
    Run(Box<crl::RunError>),
    /// What `run` would refuse, found by `check` in an experiment file.
    #[error("{}: {source}", file.display())]
    Check {
        /// The experiment file.
        file: std::path::PathBuf,
        /// What the run would refuse.
        source: Box<crl::RunError>,
    },
    /// The human data.
    #[error(transparent)]
    Humans(#[from] crl::humans::HumanDataError),
    /// A file the command writes.
    #[error("{}: {source}", path.display())]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The results directory refused or failed (a write, a verify, a merge).
    #[error(transparent)]
    Results(#[from] Box<crl::results::ResultsError>),
    /// The replay page.
    #[error(transparent)]
    Replay(#[from] crl::replay::ReplayError),
    /// A study.
    #[error(transparent)]
    Study(Box<crl_studies::StudyError>),
    /// A write to standard output failed for another reason than a closed pipe (`> /dev/full`).
    #[error("cannot write to standard output: {0}")]
    Stdout(std::io::Error),
    /// Standard output was closed by its reader (a broken pipe): not an error of ours.
    #[error("standard output was closed by its reader")]
    Closed,
}

impl From<crl::ConfigError> for CliError {
    fn from(e: crl::ConfigError) -> Self {
        CliError::Config(Box::new(e))
    }
}

impl From<crl::results::ResultsError> for CliError {
    fn from(e: crl::results::ResultsError) -> Self {
        CliError::Results(Box::new(e))
    }
}

impl From<crl::RunError> for CliError {
    fn from(e: crl::RunError) -> Self {
        CliError::Run(Box::new(e))
    }
}

impl From<crl_studies::StudyError> for CliError {
    fn from(e: crl_studies::StudyError) -> Self {
        CliError::Study(Box::new(e))
    }
}

/// Write `text` to standard output. A closed pipe is [`CliError::Closed`]; any other failure (a
/// full disk behind `> FILE`) is a real error, named.
pub fn say(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(CliError::Closed),
        Err(e) => Err(CliError::Stdout(e)),
    }
}

/// Install what a binary of the toolkit installs once: `tracing-subscriber` on standard error
/// (filtered by `RUST_LOG`, default `warn`) and a panic hook that turns an internal error into one
/// line (written without `eprintln!`, which would panic again on a closed stderr).
pub fn install() {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()),
        )
        .with_writer(std::io::stderr)
        .try_init();
    std::panic::set_hook(Box::new(|info| {
        let what = info
            .payload_as_str()
            .unwrap_or("a panic")
            .replace('\n', " ");
        let at = info
            .location()
            .map(|l| format!(" (at {}:{})", l.file(), l.line()))
            .unwrap_or_default();
        let _ = writeln!(
            std::io::stderr(),
            "error: internal error (a bug in crl; please report it): {what}{at}"
        );
    }));
}

/// The exit code of a command's result, its error (if any) printed as one message on standard
/// error; no line of it echoes a huge argument or file line whole.
pub fn finish(result: Result<(), CliError>) -> ExitCode {
    match result {
        Ok(()) | Err(CliError::Closed) => ExitCode::SUCCESS,
        Err(e) => {
            let e: Vec<String> = e
                .to_string()
                .lines()
                .map(|l| crl::config::clip_to(l, 1000))
                .collect();
            let _ = writeln!(std::io::stderr(), "error: {}", e.join("\n"));
            ExitCode::FAILURE
        }
    }
}

/// Parse `args` (the program name first) as clap does, printing help, version or a usage error
/// itself: `Err` holds the exit code to end with.
pub fn parse<P: Parser, I, T>(args: I) -> Result<P, ExitCode>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    match P::try_parse_from(args) {
        Ok(p) => Ok(p),
        Err(e) => {
            let code = if e.use_stderr() { EXIT_USAGE } else { 0 };
            let stream = if e.use_stderr() {
                "standard error"
            } else {
                "standard output"
            };
            // clap's own output (help, version, usage errors), with a failed write reported as
            // ours are.
            Err(match e.print() {
                Err(io) if io.kind() != std::io::ErrorKind::BrokenPipe => {
                    let _ = writeln!(std::io::stderr(), "error: cannot write to {stream}: {io}");
                    ExitCode::FAILURE
                }
                _ => ExitCode::from(code),
            })
        }
    }
}

/// The whole `crl` command line with `registry`'s learners: what the `crl` binary runs with the
/// built-ins, and what a binary of your own runs with yours. Reads the process's arguments,
/// installs the tracing subscriber and the panic hook, and returns the exit code.
pub fn main_with(registry: Registry) -> ExitCode {
    install();
    main_from(std::env::args_os(), &registry)
}

/// [`main_with`] on the arguments given (the program name first), without installing anything:
/// for tests and for binaries that install their own subscriber.
pub fn main_from<I, T>(args: I, registry: &Registry) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli: Cli = match parse(args) {
        Ok(c) => c,
        Err(code) => return code,
    };
    guarded(|| dispatch(cli.command, registry))
}

/// Run `command` and [`finish`] with its result; a panic (its one line already written by the
/// hook of [`install`]) ends with exit code 2, the only code an internal error has.
pub fn guarded(command: impl FnOnce() -> Result<(), CliError>) -> ExitCode {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(command)) {
        Ok(r) => finish(r),
        Err(_) => ExitCode::from(2),
    }
}

/// Run one parsed subcommand with `registry`'s learners (the studies with the current folder's
/// `experiments/` and `target/studies/`, SLURM tasks running this very binary).
pub fn dispatch(command: Command, registry: &Registry) -> Result<(), CliError> {
    use commands as c;
    let env = || StudyEnv::current();
    match command {
        Command::Run(a) => c::run(&a, registry),
        Command::Merge(a) => c::merge(&a),
        Command::Replay(a) => c::replay(&a),
        Command::Verify(a) => c::verify(&a),
        Command::Humans(a) => c::humans(&a),
        Command::Check(a) => c::check(&a, registry),
        Command::Paper(a) => study::paper(&a, &env()?, registry),
        Command::Ablate(a) => study::ablate(&a, &env()?, registry),
        Command::Sweep(a) => study::sweep(&a, &env()?, registry),
        Command::Conventions(a) => study::conventions(&a, &env()?, registry),
        Command::Sensitivity(a) => study::sensitivity(&a, &env()?, registry),
    }
}
