//! `aml.plan`: STRIPS planning from Python, through the same function as AML's `PLAN`.

use crate::convert::{from_py, to_py};
use crate::errors::Failure;
use aml_core::value::Value;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyList;

/// A plan for a task, as a list of steps (tuples such as ``('UNSTACK', 'C', 'A')``).
///
/// ``domain`` is PDDL text or a list of operators ``(name, params, pre, delete, add)``;
/// ``problem`` is PDDL text or ``(state, goal)``; facts are ``'ON(C,A)'`` or tuples
/// ``('ON', 'C', 'A')``. ``search`` is as AML's ``PLAN`` takes it (``'ASTAR LMCUT'``, the
/// default; ``'GBFS HFF'``, ``'BFS'``, ``'UCS'``, ``'GPS'``, ...). The search runs with the
/// GIL released and stops at ``time_limit`` seconds. A task with no plan, or a search that
/// gave up, raises ``AmlRuntimeError`` of kind ``'PLAN'``; a malformed task of kind
/// ``'VALUE'`` or ``'TYPE'``.
#[pyfunction]
#[pyo3(signature = (domain, problem, search=None, time_limit=None))]
pub fn plan(
    py: Python<'_>,
    domain: &Bound<'_, PyAny>,
    problem: &Bound<'_, PyAny>,
    search: Option<&str>,
    time_limit: Option<f64>,
) -> PyResult<Py<PyAny>> {
    let convert =
        |what: &str, obj: &Bound<'_, PyAny>| from_py(obj).map_err(|why| PyTypeError::new_err(format!("{what}: {why}")));
    let domain = convert("domain", domain)?;
    let problem = convert("problem", problem)?;
    let search = search.map(Value::str);
    let time_limit = time_limit.map(Value::Real);
    let planned = py.detach(|| aml_core::builtins::plan::plan(&domain, &problem, search.as_ref(), time_limit.as_ref()));
    match planned {
        Ok(steps) => {
            let items =
                steps.as_agg().unwrap_or_default().iter().map(|s| to_py(py, s)).collect::<PyResult<Vec<_>>>()?;
            Ok(PyList::new(py, items)?.into_any().unbind())
        }
        Err(error) => Err(Failure::Runtime {
            text: format!("{}: {}", error.kind.describe(), error.message),
            kind: error.kind,
            message: error.message,
            file: String::new(),
            line: 0,
            column: 0,
            stack: Vec::new(),
        }
        .into_py_err(py)),
    }
}
