//! Python values and TOML values, both ways: a dict experiment becomes a TOML document value by
//! value (no text format in between, so an integer stays an integer and `inf` stays a float)
//! and is loaded like a file, named `<dict>` in messages ([`Source`]); a resolved
//! configuration or a learner's parameters become dicts ([`to_py_value`]).

use std::path::{Path, PathBuf};

use crl::Experiment;
use crl_cli::CliError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::{Kind, raise};

/// The name a dict experiment has in messages.
pub const DICT_NAME: &str = "<dict>";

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
    pub fn name(&self) -> PathBuf {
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
