//! Python values to TOML values (a world given as a dict, override values).

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A Python value as TOML: bool, int, float, str, list/tuple, dict, and
/// anything with `tolist()` (NumPy arrays and scalars). `at` names the value
/// in the error.
pub(crate) fn to_toml(value: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    // bool first: Python's bool is an int.
    if let Ok(b) = value.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(value.extract::<i64>()?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract::<f64>()?));
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = value.cast::<PyDict>() {
        return Ok(toml::Value::Table(to_table(d, at)?));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items = value
            .try_iter()?
            .enumerate()
            .map(|(i, item)| to_toml(&item?, &format!("{at}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    if value.hasattr("tolist")? {
        return to_toml(&value.call_method0("tolist")?, at);
    }
    Err(PyTypeError::new_err(format!(
        "`{at}`: a {} cannot be a world value; expected a bool, int, float, str, list or dict",
        value.get_type().name()?
    )))
}

/// A dict with string keys as a TOML table (`at` is its dotted key, or empty).
pub(crate) fn to_table(d: &Bound<'_, PyDict>, at: &str) -> PyResult<toml::Table> {
    let mut table = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!("`{at}`: world keys are strings, not {k}"))
        })?;
        let here = if at.is_empty() {
            key.clone()
        } else {
            format!("{at}.{key}")
        };
        table.insert(key, to_toml(&v, &here)?);
    }
    Ok(table)
}
