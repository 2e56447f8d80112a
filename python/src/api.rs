//! Runs from Python: the same library calls as `crl run`, with the GIL released while the model
//! runs.

use std::path::PathBuf;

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
    let args = RunArgs {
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
        format: Default::default(),
    };
    let registry = crate::learners::registry();
    py.detach(|| crl_cli::commands::run_summary(&args, &registry).map(drop))
        .map_err(|e| CrlError::new_err(e.to_string()))
}

/// Register this module's functions and classes.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CrlError", m.py().get_type::<CrlError>())?;
    m.add_function(wrap_pyfunction!(run_file, m)?)?;
    Ok(())
}
