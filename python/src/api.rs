//! Runs from Python: the same library calls as `crl run`, with the GIL released while the model
//! runs.

use std::path::PathBuf;
use std::sync::Mutex;

use crl_cli::args::RunArgs;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

pyo3::create_exception!(
    _crl,
    CrlError,
    PyException,
    "An error of crl, with the message `crl` prints."
);

/// Run an experiment file into `out`, as `crl run CONFIG --out OUT` does.
#[pyfunction]
#[pyo3(signature = (config, out, *, set=Vec::new(), dyads=None, seed=None, threads=0, preset=None, force=false))]
#[allow(clippy::too_many_arguments)]
fn run_file(
    py: Python<'_>,
    config: PathBuf,
    out: PathBuf,
    set: Vec<String>,
    dyads: Option<u32>,
    seed: Option<u64>,
    threads: usize,
    preset: Option<String>,
    force: bool,
) -> PyResult<()> {
    let mut args = RunArgs {
        config,
        out,
        seed,
        threads,
        dyads,
        set,
        preset,
        force,
        quiet: true,
        resume: false,
        shard: None,
        batch: 1024,
        record: Vec::new(),
    };
    drop(take_python_error());
    crate::learners::prepare_run(&mut args);
    let registry = crate::learners::registry();
    let r = py.detach(|| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            crl_cli::commands::run_summary(&args, &registry).map(drop)
        }))
    });
    if let Some(e) = take_python_error() {
        return Err(e);
    }
    match r {
        Ok(r) => r.map_err(|e| CrlError::new_err(e.to_string())),
        Err(p) => std::panic::resume_unwind(p),
    }
}

static PENDING: Mutex<Option<PyErr>> = Mutex::new(None);

/// Keep `err`, raised by Python code called during a run, to be raised when the run returns
/// (the first one of a run is kept).
pub fn stash_python_error(err: PyErr) {
    let mut p = PENDING.lock().unwrap_or_else(|e| e.into_inner());
    if p.is_none() {
        *p = Some(err);
    }
}

fn take_python_error() -> Option<PyErr> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner()).take()
}

/// Register this module's functions and classes.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CrlError", m.py().get_type::<CrlError>())?;
    m.add_function(wrap_pyfunction!(run_file, m)?)?;
    Ok(())
}
