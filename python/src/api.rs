//! Runs, checks and studies from Python: the same library calls as `crl run`, `crl check` and
//! `crl paper` etc., with the GIL released while the model runs, and the CLI's errors raised as
//! a small hierarchy of Python exceptions carrying the message `crl` prints.
//!
//! An experiment comes from a file or from a Python dict of the same shape: the dict is turned
//! into a TOML document value by value (no text format in between, so an integer stays an
//! integer and `inf` stays a float) and loaded through [`crl::Experiment::from_str_at`] like a
//! file, named `<dict>` in messages. Its relative paths (`humans.table`, a preset file) resolve
//! against the working directory, as a file's resolve against its folder.

use std::path::PathBuf;

use crl::PlanOptions;
use crl_cli::CliError;
use crl_cli::commands::Output;
use pyo3::prelude::*;

use crate::convert::{Source, to_py_value};
use crate::errors::{Kind, classes, raise, take_python_error, to_py};

/// Run `f` with the GIL released; a Python exception stashed meanwhile wins over `f`'s error or
/// panic, and a panic without one is raised as `CrlError` (an internal error).
fn detached<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, CliError> + Send,
) -> PyResult<T> {
    drop(take_python_error());
    let r = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    if let Some(e) = take_python_error() {
        return Err(e);
    }
    match r {
        Ok(Ok(t)) => Ok(t),
        Ok(Err(e)) => Err(to_py(py, &e)),
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".into());
            Err(raise(
                py,
                Kind::Crl,
                format!("internal error (a bug in crl; please report it): {what}"),
            ))
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The functions.
// ---------------------------------------------------------------------------------------------

/// Run an experiment (file or dict) into `out`, as `crl run CONFIG --out OUT` does (`resume`:
/// `--resume`, finish the interrupted run in `out` from its checkpoint).
#[pyfunction]
#[pyo3(signature = (config, out, *, set=Vec::new(), dyads=None, seed=None, threads=0, preset=None, force=false, resume=false, format="csv"))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    out: PathBuf,
    set: Vec<String>,
    dyads: Option<u32>,
    seed: Option<u64>,
    threads: usize,
    preset: Option<String>,
    force: bool,
    resume: bool,
    format: &str,
) -> PyResult<()> {
    let source = Source::of(config)?;
    let format: crl::results::Format =
        format.parse().map_err(|e: crl::results::UnknownFormat| {
            raise(py, Kind::Config, format!("format: {e}"))
        })?;
    let output = Output {
        out,
        force,
        resume,
        format,
        shard: None,
        record: Vec::new(),
        quiet: true,
    };
    let registry = crate::learners::registry();
    detached(py, || {
        let exp = source.load(preset.as_deref(), &set)?;
        let options = PlanOptions {
            seed,
            dyads,
            threads: crate::learners::threads_for(&exp, threads),
            ..PlanOptions::default()
        };
        crl_cli::commands::run_planned(&source.name(), exp, options, &output, &registry).map(drop)
    })
}

/// Check an experiment (file or dict) as `crl check` does; with `resolved`, return the
/// resolved configuration (every value in force, as `crl check --print` shows it) as a dict.
#[pyfunction]
#[pyo3(signature = (config, *, set=Vec::new(), preset=None, resolved=false))]
fn check<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    set: Vec<String>,
    preset: Option<String>,
    resolved: bool,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    let source = Source::of(config)?;
    let registry = crate::learners::registry();
    let text = detached(py, || {
        let exp = source.load(preset.as_deref(), &set)?;
        crl_cli::commands::check_loaded(&exp, &source.name(), &registry)?;
        Ok(exp.to_toml())
    })?;
    if !resolved {
        return Ok(None);
    }
    let doc: toml::Table = toml::from_str(&text).map_err(|e| {
        raise(
            py,
            Kind::Crl,
            format!("the resolved configuration does not read back: {e}"),
        )
    })?;
    to_py_value(py, &toml::Value::Table(doc)).map(Some)
}

/// Run a study as `crl TASK FLAGS...` does (`task`: paper, ablate, sweep, conventions or
/// sensitivity; `flags` the command line's flags after it), from the working directory, and
/// return its results folder.
#[pyfunction]
fn study(py: Python<'_>, task: &str, mut flags: Vec<String>) -> PyResult<PathBuf> {
    flags.push("--quiet".into());
    let env = crl_cli::StudyEnv::current().map_err(|e| to_py(py, &e))?;
    let (command, out) =
        crl_cli::commands::parse_study(task, &flags, &env).map_err(|e| to_py(py, &e))?;
    let registry = crate::learners::registry();
    detached(py, || crl_cli::dispatch(command, &registry))?;
    Ok(out)
}

/// Register this module's functions and classes.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let c = classes(py)?;
    m.add("CrlError", c.crl.bind(py))?;
    m.add("ConfigError", c.config.bind(py))?;
    m.add("ResultsError", c.results.bind(py))?;
    m.add("LearnerError", c.learner.bind(py))?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(study, m)?)?;
    Ok(())
}
