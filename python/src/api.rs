//! Runs, checks and studies from Python: the same library calls as `crl run`, `crl check` and
//! `crl paper` etc., with the GIL released while the model runs, and the CLI's errors raised as
//! a small hierarchy of Python exceptions carrying the message `crl` prints.
//!
//! An experiment comes from a file or from a Python dict of the same shape: the dict is turned
//! into a TOML document value by value (no text format in between, so an integer stays an
//! integer and `inf` stays a float) and loaded through [`crl::Experiment::from_str_at`] like a
//! file, named `<dict>` in messages. Its relative paths (`humans.table`, a preset file) resolve
//! against the working directory, as a file's resolve against its folder.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crl::Experiment;
use crl_cli::CliError;
use crl_cli::args::RunArgs;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple, PyType};

/// The name a dict experiment has in messages.
pub const DICT_NAME: &str = "<dict>";

/// The exception classes, made once per interpreter: `CrlError` (the base), `ConfigError` (also
/// a `ValueError`), `ResultsError` and `LearnerError`.
struct Classes {
    crl: Py<PyType>,
    config: Py<PyType>,
    results: Py<PyType>,
    learner: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

/// Which class an error is raised as.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Crl,
    Config,
    Results,
    Learner,
}

fn classes(py: Python<'_>) -> PyResult<&Classes> {
    CLASSES.get_or_try_init(py, || {
        let make = |name: &str, bases: Bound<'_, PyTuple>, doc: &str| -> PyResult<Py<PyType>> {
            let ns = PyDict::new(py);
            ns.set_item("__module__", "crl")?;
            ns.set_item("__doc__", doc)?;
            let ty = py.get_type::<PyType>().call1((name, bases, ns))?;
            Ok(ty.cast_into::<PyType>()?.unbind())
        };
        let crl = make(
            "CrlError",
            PyTuple::new(py, [py.get_type::<PyException>()])?,
            "An error of crl, with the message `crl` prints (after `error: `).",
        )?;
        let sub = |name: &str, extra: Option<Bound<'_, PyType>>, doc: &str| {
            let mut bases = vec![crl.bind(py).clone()];
            bases.extend(extra);
            make(name, PyTuple::new(py, bases)?, doc)
        };
        Ok::<_, PyErr>(Classes {
            config: sub(
                "ConfigError",
                Some(py.get_type::<PyValueError>()),
                "A bad experiment (file or dict), key, value, --set override, preset or flag.",
            )?,
            results: sub(
                "ResultsError",
                None,
                "The results directory refused or failed: it exists without force, is \
                 incomplete, another run holds it, a write failed.",
            )?,
            learner: sub(
                "LearnerError",
                None,
                "A learner could not be built: an unknown name, or parameters it refuses.",
            )?,
            crl,
        })
    })
}

/// `message` raised as `crl.ConfigError`, for a bad experiment met outside a run (`crate::env`).
pub fn config_error(message: String) -> PyErr {
    Python::attach(|py| raise(py, Kind::Config, message))
}

/// `message` raised as `crl.LearnerError`, for a learner that cannot be built outside a run
/// (`crate::env`).
pub fn learner_error(message: String) -> PyErr {
    Python::attach(|py| raise(py, Kind::Learner, message))
}

fn raise(py: Python<'_>, kind: Kind, message: String) -> PyErr {
    match classes(py) {
        Ok(c) => {
            let ty = match kind {
                Kind::Crl => &c.crl,
                Kind::Config => &c.config,
                Kind::Results => &c.results,
                Kind::Learner => &c.learner,
            };
            PyErr::from_type(ty.bind(py).clone(), message)
        }
        Err(e) => e,
    }
}

/// The message `crl` prints for `e` after `error: `: every line clipped as `crl_cli::finish`
/// clips it.
fn message(e: &CliError) -> String {
    e.to_string()
        .lines()
        .map(|l| crl::config::clip_to(l, 1000))
        .collect::<Vec<_>>()
        .join("\n")
}

fn kind_of_run(e: &crl::RunError) -> Kind {
    match e {
        crl::RunError::Results(_) => Kind::Results,
        crl::RunError::Learner { .. } | crl::RunError::Params(_) => Kind::Learner,
        crl::RunError::Threads(_) => Kind::Crl,
    }
}

fn kind_of_study(e: &crl_studies::StudyError) -> Kind {
    use crl_studies::StudyError as S;
    match e {
        S::Config(_) | S::Metric { .. } | S::Factor { .. } => Kind::Config,
        S::Run(r) => kind_of_run(r),
        S::Results(_) | S::Trajectory(_) | S::Replay(_) | S::Humans(_) | S::Write { .. } => {
            Kind::Results
        }
        S::Definition(_) => Kind::Config,
        _ => Kind::Crl,
    }
}

fn kind_of(e: &CliError) -> Kind {
    match e {
        CliError::Config(_)
        | CliError::CommandLine(_)
        | CliError::Flag(_)
        | CliError::Contextual { .. } => Kind::Config,
        CliError::Check { source, .. } => match kind_of_run(source) {
            Kind::Results | Kind::Crl => Kind::Config,
            k => k,
        },
        CliError::Params { .. } | CliError::Agents { .. } => Kind::Learner,
        CliError::Run(r) => kind_of_run(r),
        CliError::Results(_) | CliError::Write { .. } | CliError::Replay(_) => Kind::Results,
        CliError::Study(s) => kind_of_study(s),
        _ => Kind::Crl,
    }
}

/// `e` as the Python exception of its kind, with the CLI's message.
pub fn to_py(py: Python<'_>, e: &CliError) -> PyErr {
    raise(py, kind_of(e), message(e))
}

// ---------------------------------------------------------------------------------------------
// The hook for exceptions raised by Python learners during a run.
//
// A learner's methods cannot fail in Rust (`crl_adaptive::Learner`), so a Python learner whose
// method raises hands the exception to `stash_python_error` and then stops the run (by
// panicking). When the run returns, its pending exception, if any, is raised as itself instead
// of the run's error or the panic: `crl.run` raises the learner's own `ZeroDivisionError`.
// ---------------------------------------------------------------------------------------------

static PENDING: Mutex<Option<PyErr>> = Mutex::new(None);

/// Keep `err`, raised by Python code called during a run, to be raised when the run returns
/// (the first one of a run is kept).
/// Called by the Python learners (`crate::learners`).
pub fn stash_python_error(err: PyErr) {
    let mut p = PENDING.lock().unwrap_or_else(|e| e.into_inner());
    if p.is_none() {
        *p = Some(err);
    }
}

fn take_python_error() -> Option<PyErr> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner()).take()
}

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
// Experiments from dicts, resolved configurations to dicts.
// ---------------------------------------------------------------------------------------------

fn dict_error(py: Python<'_>, key: &str, what: String) -> PyErr {
    let at = if key.is_empty() {
        String::new()
    } else {
        format!(": `{key}`")
    };
    raise(py, Kind::Config, format!("{DICT_NAME}{at}: {what}"))
}

/// A Python value of a dict experiment as a TOML value; `key` is its dotted key, for messages.
fn to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    let py = v.py();
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            dict_error(
                py,
                key,
                format!("{v}: an integer TOML can hold (-2^63..2^63)"),
            )
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k.extract().map_err(|_| {
                dict_error(py, key, format!("key {k}: the keys of a table are strings"))
            })?;
            let sub = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            if x.is_none() {
                return Err(dict_error(
                    py,
                    &sub,
                    "None: TOML has no null; leave the key out for its default".into(),
                ));
            }
            t.insert(k, to_toml(&x, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .enumerate()
            .map(|(i, x)| to_toml(&x?, &format!("{key}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    // A path (`pathlib.Path`, any `os.PathLike`) as its string.
    if let Ok(p) = v.extract::<PathBuf>() {
        return Ok(toml::Value::String(p.display().to_string()));
    }
    // numpy's integers and floats.
    if let Ok(i) = v.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(dict_error(
        py,
        key,
        format!(
            "{}: not a TOML value (a bool, int, float, str, list or dict)",
            v.get_type().name()?
        ),
    ))
}

/// A TOML value as Python: tables as dicts, arrays as lists, datetimes as their text.
pub fn to_py_value<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_py_value(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, to_py_value(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Where an experiment comes from: a file or a dict (`crl.run`, `crl.check` and `crl.env` alike).
pub enum Source {
    /// An experiment file.
    File(PathBuf),
    /// A dict, as the TOML text of its values.
    Dict(String),
}

impl Source {
    /// The experiment `config` names: a path, or a dict of an experiment file's shape.
    pub fn of(config: &Bound<'_, PyAny>) -> PyResult<Self> {
        let py = config.py();
        if config.cast::<PyDict>().is_ok() {
            let doc = to_toml(config, "")?;
            let text = toml::to_string(&doc).map_err(|e| dict_error(py, "", e.to_string()))?;
            return Ok(Source::Dict(text));
        }
        config.extract::<PathBuf>().map(Source::File).map_err(|_| {
            raise(
                py,
                Kind::Config,
                "config: an experiment file's path or a dict of the same shape".into(),
            )
        })
    }

    /// The name of the experiment in messages.
    fn name(&self) -> PathBuf {
        match self {
            Source::File(p) => p.clone(),
            Source::Dict(_) => PathBuf::from(DICT_NAME),
        }
    }

    /// Load the experiment with `set` (`--preset` first, as the CLI passes it), as
    /// `crl run`/`crl check` load a file.
    pub fn load(&self, preset: Option<&str>, set: &[String]) -> Result<Experiment, CliError> {
        let set = crl_cli::commands::preset_first(preset, set);
        Ok(match self {
            Source::File(p) => Experiment::load(p, &set)?,
            // The base folder stays empty: relative paths resolve against the working directory.
            Source::Dict(text) => Experiment::from_str_at(text, Path::new(DICT_NAME), &set)
                .map_err(|mut e| {
                    // A line and column of the dict's TOML rendering would mean nothing to its
                    // author: the dotted key says where.
                    if let crl::ConfigError::Invalid { at, .. } = &mut e {
                        at.clear();
                    }
                    e
                })?,
        })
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
    let mut args = RunArgs {
        config: source.name(),
        out,
        seed,
        threads,
        dyads,
        set,
        preset,
        force,
        quiet: true,
        resume,
        shard: None,
        batch: 1024,
        record: Vec::new(),
        format,
    };
    let registry = crate::learners::registry();
    detached(py, || {
        let exp = source.load(args.preset.as_deref(), &args.set)?;
        args.threads = crate::learners::threads_for(&exp, args.threads);
        crl_cli::commands::run_loaded(&args, exp, &registry).map(drop)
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
