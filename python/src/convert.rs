//! Conversions between Python values and the library's: JSON and TOML values, arrays,
//! matrices, the root joint's name.

use deorbit::kinematics::RootJoint;
use faer::Mat;
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArrayLike1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString};

/// A JSON value as a Python object (dicts keep their order).
pub(crate) fn json_to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        serde_json::Value::Null => py.None(),
        serde_json::Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        serde_json::Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) if n.is_i64() || n.is_u64() => i.into_pyobject(py)?.into_any().unbind(),
            (_, Some(f)) => PyFloat::new(py, f).into_any().unbind(),
            _ => py.None(),
        },
        serde_json::Value::String(s) => PyString::new(py, s).into_any().unbind(),
        serde_json::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any().unbind()
        }
        serde_json::Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A Python value as a TOML value (for `Scenario.set`).
pub(crate) fn py_to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract().map_err(|_| {
            PyValueError::new_err(format!("{key}: the integer does not fit in 64 bits"))
        })?));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k.extract()?;
            let sub = py_to_toml(&x, &format!("{key}.{k}"))?;
            t.insert(k, sub);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(items) = v.try_iter() {
        let mut a = Vec::new();
        for (i, x) in items.enumerate() {
            a.push(py_to_toml(&x?, &format!("{key}[{i}]"))?);
        }
        return Ok(toml::Value::Array(a));
    }
    Err(PyTypeError::new_err(format!(
        "{key}: a scenario value is a number, a bool, a string, a list or a dict, not {}",
        v.get_type().name()?
    )))
}

/// A TOML value as a Python object (for `Scenario.get`).
pub(crate) fn toml_to_py(py: Python<'_>, v: &toml::Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any().unbind(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any().unbind(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any().unbind(),
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any().unbind()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A 1-D array of `len` numbers from any array-like (lists, numpy arrays of any numeric dtype).
pub(crate) fn vec1(v: &Bound<'_, PyAny>, name: &str, len: usize) -> PyResult<Vec<f64>> {
    let a: PyArrayLike1<'_, f64, AllowTypeChange> = v.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} must be a 1-D array of {len} numbers, got {}",
            describe(v)
        ))
    })?;
    let a = a.as_array();
    if a.len() != len {
        return Err(PyValueError::new_err(format!(
            "{name} must have {len} entries, got {}",
            a.len()
        )));
    }
    Ok(a.iter().copied().collect())
}

pub(crate) fn describe(v: &Bound<'_, PyAny>) -> String {
    match v.getattr("shape") {
        Ok(shape) => format!(
            "an array of shape {}",
            shape.str().map(|s| s.to_string()).unwrap_or_default()
        ),
        Err(_) => v
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "an object".into()),
    }
}

pub(crate) fn matrix<'py>(py: Python<'py>, m: &Mat<f64>) -> Bound<'py, PyAny> {
    let a = Array2::from_shape_fn((m.nrows(), m.ncols()), |(r, c)| m[(r, c)]);
    a.into_pyarray(py).into_any()
}

pub(crate) fn array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

pub(crate) fn parse_root(root: &str) -> PyResult<RootJoint> {
    root.parse::<RootJoint>()
        .map_err(|m| PyValueError::new_err(format!("root: {m}")))
}
