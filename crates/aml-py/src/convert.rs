//! AML values to Python objects and back, in one place.
//!
//! AML to Python: integers to `int`, reals to `float`, strings to `str`, aggregates to
//! (nested) `tuple`s, anything else (subroutines, monitors, host functions) to an opaque
//! [`AmlObject`] that goes back into AML as itself. Python to AML: `bool` and integers
//! (anything with `__index__`, numpy's too) to integers, `float` (anything with `__float__`)
//! to reals, `str` to strings, `tuple`s, `list`s and numpy arrays to aggregates, objects with
//! an `__aml__()` method (an `aml.Frame`) to what that returns, an [`AmlObject`] to its value.

use aml_core::robot::Frame;
use aml_core::value::{MAX_AGG_DEPTH, Value};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyString, PyTuple};

/// An AML value Python has no type for (a subroutine, a monitor): it can be passed back to
/// AML functions and compared, and shows what it is.
#[pyclass(module = "aml", name = "AmlObject", frozen)]
pub struct AmlObject {
    pub value: Value,
}

#[pymethods]
impl AmlObject {
    fn __repr__(&self) -> String {
        format!("<aml {}>", self.value.describe())
    }

    /// The AML type's name (`subroutine`, `monitor`, ...).
    #[getter]
    fn kind(&self) -> &'static str {
        self.value.type_name()
    }
}

/// An AML value as a Python object.
pub fn to_py(py: Python<'_>, value: &Value) -> PyResult<Py<PyAny>> {
    Ok(match value {
        Value::Int(n) => n.into_pyobject(py)?.into_any().unbind(),
        Value::Real(x) => PyFloat::new(py, *x).into_any().unbind(),
        Value::Str(s) => PyString::new(py, s).into_any().unbind(),
        Value::Agg(agg) => {
            let items = agg.items().iter().map(|v| to_py(py, v)).collect::<PyResult<Vec<_>>>()?;
            PyTuple::new(py, items)?.into_any().unbind()
        }
        other => Py::new(py, AmlObject { value: other.clone() })?.into_any(),
    })
}

/// A tool or object frame as an `aml.Frame`.
pub fn frame_to_py(py: Python<'_>, frame: &Frame) -> PyResult<Py<PyAny>> {
    let p = frame.position;
    let r = frame.rotation;
    let rows =
        [(r[(0, 0)], r[(0, 1)], r[(0, 2)]), (r[(1, 0)], r[(1, 1)], r[(1, 2)]), (r[(2, 0)], r[(2, 1)], r[(2, 2)])];
    let class = py.import("aml.frame")?.getattr("Frame")?;
    Ok(class.call1(((p.x, p.y, p.z), rows))?.unbind())
}

/// A Python object as an AML value, or a sentence saying why it cannot be one ("a dict
/// (element 2) is not an AML value").
pub fn from_py(obj: &Bound<'_, PyAny>) -> Result<Value, String> {
    from_py_at(obj, 0).map_err(|(what, path)| {
        if path.is_empty() {
            what
        } else {
            // Innermost first: "element 2 of element 1".
            let path: Vec<String> = path.iter().map(|i| (i + 1).to_string()).collect();
            format!("{what} (at element {})", path.join(" of element "))
        }
    })
}

type Failure = (String, Vec<usize>);

fn from_py_at(obj: &Bound<'_, PyAny>, depth: u16) -> Result<Value, Failure> {
    let fail = |what: String| (what, Vec::new());
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::bool(obj.is_truthy().unwrap_or(false)));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj
            .extract::<i64>()
            .map(Value::Int)
            .map_err(|_| fail(format!("the integer {} does not fit AML's 64-bit integers", short_repr(obj))));
    }
    if let Ok(x) = obj.cast::<PyFloat>() {
        return Ok(Value::Real(x.value()));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return s.to_str().map(Value::str).map_err(|_| fail("a string that is not valid UTF-8".to_string()));
    }
    if let Ok(object) = obj.cast::<AmlObject>() {
        return Ok(object.get().value.clone());
    }
    if obj.is_instance_of::<PyTuple>() || obj.is_instance_of::<PyList>() {
        return sequence(obj, depth);
    }
    // An aml.Frame (or anything else that says what it is in AML).
    if let Ok(method) = obj.getattr("__aml__") {
        let value = method.call0().map_err(|e| fail(format!("{}.__aml__() failed: {e}", type_name(obj))))?;
        return from_py_at(&value, depth);
    }
    // numpy arrays and scalars.
    if obj.hasattr("__array_interface__").unwrap_or(false)
        && let Ok(method) = obj.getattr("tolist")
    {
        let value = method.call0().map_err(|e| fail(format!("{}.tolist() failed: {e}", type_name(obj))))?;
        if value.is_instance_of::<PyTuple>() || value.is_instance_of::<PyList>() {
            return sequence(&value, depth);
        }
        return from_py_at(&value, depth);
    }
    if obj.hasattr("__index__").unwrap_or(false)
        && let Ok(n) = obj.extract::<i64>()
    {
        return Ok(Value::Int(n));
    }
    if obj.hasattr("__float__").unwrap_or(false)
        && let Ok(x) = obj.extract::<f64>()
    {
        return Ok(Value::Real(x));
    }
    Err(fail(format!("a {} ({}) is not an AML value", type_name(obj), short_repr(obj))))
}

fn sequence(obj: &Bound<'_, PyAny>, depth: u16) -> Result<Value, Failure> {
    if depth >= MAX_AGG_DEPTH {
        return Err((format!("a list nested more than {MAX_AGG_DEPTH} deep (does it contain itself?)"), Vec::new()));
    }
    let items: Vec<Bound<'_, PyAny>> = match obj.cast::<PyTuple>() {
        Ok(tuple) => tuple.iter().collect(),
        Err(_) => match obj.cast::<PyList>() {
            Ok(list) => list.iter().collect(),
            Err(_) => return Err((format!("a {} is not a sequence", type_name(obj)), Vec::new())),
        },
    };
    let mut values = Vec::with_capacity(items.len());
    for (index, item) in items.iter().enumerate() {
        match from_py_at(item, depth + 1) {
            Ok(value) => values.push(value),
            Err((what, mut path)) => {
                path.push(index);
                return Err((what, path));
            }
        }
    }
    Value::agg(values).map_err(|e| (e.message, Vec::new()))
}

/// A Python object's type name (`dict`, `numpy.ndarray`).
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".to_string())
}

/// `repr(obj)`, shortened for a message.
fn short_repr(obj: &Bound<'_, PyAny>) -> String {
    let text = obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".to_string());
    if text.chars().count() > 60 { format!("{}...", text.chars().take(57).collect::<String>()) } else { text }
}
