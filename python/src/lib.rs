//! The native half of the `cdpr_wfw` Python package: each function calls the Rust
//! library (the single implementation) and hands back text or plain values, which
//! `cdpr_wfw/__init__.py` turns into numpy arrays and dicts. Every library error becomes
//! a `ValueError` with the message the command line prints.

use cdpr_wfw::commands::{self, AnalyzeOptions, ConfigSource, Extent, PoseOptions};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// The library's error as the Python exception.
fn value_error(e: cdpr_wfw::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A config source: the file, its `KEY=VALUE` overrides and an acceleration replacing
/// its load cases.
fn source(path: &str, sets: Vec<String>, accel: Option<[f64; 3]>) -> ConfigSource {
    ConfigSource {
        path: PathBuf::from(path),
        sets,
        solver: None,
        accel,
        strict: false,
    }
}

/// Runs `analyze` on the config at `path`; returns the voxel map's CSV text, the summary
/// as JSON and the warnings.
#[pyfunction]
#[pyo3(signature = (path, sets, accel, columns, threads))]
fn analyze(
    py: Python<'_>,
    path: &str,
    sets: Vec<String>,
    accel: Option<[f64; 3]>,
    columns: Vec<String>,
    threads: Option<usize>,
) -> PyResult<(String, String, Vec<String>)> {
    let mut known = ["cable", "margin", "interference"].map(|c| (c, false));
    for c in &columns {
        match known.iter_mut().find(|(name, _)| name == c) {
            Some((_, on)) => *on = true,
            None => {
                return Err(PyValueError::new_err(format!(
                "columns: unknown group {c:?}: expected \"cable\", \"margin\" or \"interference\""
            )))
            }
        }
    }
    let dir = tempfile::tempdir().map_err(|e| PyValueError::new_err(e.to_string()))?;
    let output = dir.path().join("map.csv");
    let opts = AnalyzeOptions {
        source: source(path, sets, accel),
        output: output.clone(),
        summary: None,
        threads,
        cable_columns: known[0].1,
        margin_columns: known[1].1,
        geometric_stiffness: false,
        largest_tilt: None,
        interference_columns: known[2].1,
        extent: Extent::Grid,
        plot: None,
        uncertainty: None,
    };
    // NB: the work runs without the interpreter lock, so other Python threads go on.
    let outcome = py
        .detach(|| commands::analyze(&opts, &|_, _| {}))
        .map_err(value_error)?;
    let csv = std::fs::read_to_string(&output).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let summary = serde_json::to_string(&outcome.summary)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((csv, summary, outcome.warnings))
}

/// Runs `pose` at `at`; returns the report as JSON (the command's `--json`).
#[pyfunction]
#[pyo3(signature = (path, sets, accel, at))]
fn pose(path: &str, sets: Vec<String>, accel: Option<[f64; 3]>, at: [f64; 3]) -> PyResult<String> {
    let opts = PoseOptions {
        source: source(path, sets, accel),
        at,
        geometric_stiffness: false,
        compare_models: false,
        distribution: (cdpr_wfw::distribution::Distribution::MinNorm, None),
    };
    let report = commands::pose(&opts).map_err(value_error)?;
    serde_json::to_string(&report).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Runs `trajectory` along the path CSV at `samples`; returns the samples' CSV text, the
/// summary as JSON and the warnings.
#[pyfunction]
#[pyo3(signature = (path, sets, samples, distribution, reference_tension, between))]
fn trajectory(
    py: Python<'_>,
    path: &str,
    sets: Vec<String>,
    samples: &str,
    distribution: &str,
    reference_tension: Option<f64>,
    between: Option<f64>,
) -> PyResult<(String, String, Vec<String>)> {
    use cdpr_wfw::distribution::Distribution;
    let method = Distribution::from_name(distribution).ok_or_else(|| {
        let names: Vec<&str> = Distribution::ALL.iter().map(|d| d.name()).collect();
        PyValueError::new_err(format!(
            "distribution: unknown method {distribution:?}: expected one of {}",
            names.join(", ")
        ))
    })?;
    let dir = tempfile::tempdir().map_err(|e| PyValueError::new_err(e.to_string()))?;
    let output = dir.path().join("trajectory.csv");
    let opts = commands::TrajectoryOptions {
        source: source(path, sets, None),
        path: PathBuf::from(samples),
        output: output.clone(),
        summary: None,
        plot: None,
        settings: cdpr_wfw::trajectory::Settings {
            distribution: method,
            reference_tension,
            between,
            ..Default::default()
        },
    };
    let outcome = py
        .detach(|| commands::trajectory(&opts))
        .map_err(value_error)?;
    let csv = std::fs::read_to_string(&output).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let summary = serde_json::to_string(&outcome.summary)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((csv, summary, outcome.warnings))
}

/// Runs `fit` with its default settings (those of the config's `[fit]` table); returns
/// the report as JSON, the table and the fitted config's text.
#[pyfunction]
fn fit(py: Python<'_>, config: &str, measurements: &str) -> PyResult<(String, String, String)> {
    let opts = commands::FitOptions {
        config: PathBuf::from(config),
        measurements: PathBuf::from(measurements),
        output: None,
        report: None,
        settings: Default::default(),
    };
    let outcome = py.detach(|| commands::fit(&opts)).map_err(value_error)?;
    let report =
        serde_json::to_string(&outcome.report).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((report, outcome.table, outcome.fitted_toml))
}

/// Checks the config text `text`, named `name` in messages; returns its warnings.
#[pyfunction]
fn check_config(text: &str, name: &str) -> PyResult<Vec<String>> {
    let config = cdpr_wfw::Config::from_str_with_sets(text, name, &[]).map_err(value_error)?;
    Ok(config.warnings.clone())
}

/// A Python value as a TOML value: dicts, lists and tuples, strings, booleans, integers
/// and floats.
fn to_toml(value: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(value.extract()?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(value.extract()?));
    }
    if let Ok(d) = value.cast::<PyDict>() {
        let mut table = toml::map::Map::new();
        for (k, v) in d.iter() {
            let k: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("{key}: every key of a config dict is a string"))
            })?;
            let path = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            table.insert(k, to_toml(&v, &path)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<toml::Value>> = value
            .try_iter()?
            .enumerate()
            .map(|(i, v)| to_toml(&v?, &format!("{key}[{i}]")))
            .collect();
        return Ok(toml::Value::Array(items?));
    }
    // numpy scalars and arrays convert through their Python equivalents.
    if value.hasattr("tolist")? {
        return to_toml(&value.call_method0("tolist")?, key);
    }
    Err(PyTypeError::new_err(format!(
        "{key}: a {} cannot be a config value: expected a dict, list, str, bool, int or float",
        value.get_type().name()?
    )))
}

/// The TOML text of the config dict `d`.
#[pyfunction]
fn dict_to_toml(d: &Bound<'_, PyDict>) -> PyResult<String> {
    let value = to_toml(d.as_any(), "")?;
    toml::to_string(&value).map_err(|e| PyValueError::new_err(format!("config dict: {e}")))
}

/// The library's version.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(pose, m)?)?;
    m.add_function(wrap_pyfunction!(fit, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(check_config, m)?)?;
    m.add_function(wrap_pyfunction!(dict_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
