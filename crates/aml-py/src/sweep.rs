//! One run of `aml.sweep`, in whatever process runs it (the caller's, a pool's worker, a Ray
//! worker): plain values in (a dict), plain values out (a dict), the GIL released while it
//! runs. The engine is `aml_sim::sweep`, which `aml test` shares.

use crate::convert::to_py;
use aml_core::robot::StopFlag;
use aml_sim::sweep::{RunSpec, Shift};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::OnceLock;

/// Raised by `_interrupt_runs` (Ctrl-C of a sweep): every run of this process stops.
fn interrupt() -> &'static StopFlag {
    static FLAG: OnceLock<StopFlag> = OnceLock::new();
    FLAG.get_or_init(StopFlag::default)
}

fn item<'py, T: FromPyObjectOwned<'py>>(spec: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<T>> {
    match spec.get_item(key)? {
        None => Ok(None),
        Some(value) if value.is_none() => Ok(None),
        Some(value) => value.extract::<T>().map(Some).map_err(|e| {
            let e: PyErr = e.into();
            PyTypeError::new_err(format!("a run's '{key}' has the wrong type: {e}"))
        }),
    }
}

/// Runs one sweep run: ``spec`` has ``sources`` (a list of ``(name, text)``) and, optionally,
/// ``robot``, ``world`` (paths), ``seed``, ``shift`` (``(objects, dx, dy)`` in inches),
/// ``timeout`` (s), ``metrics`` (a list of ``(name, AML expression)``) and ``trace`` (where to
/// keep the trace of a run that does not end ``ok``). Returns the row: ``outcome``, ``kind``,
/// ``message``, ``sim_time``, ``wall_time``, ``results`` (a dict) and ``trace``.
#[pyfunction]
pub fn _run_sweep_case(py: Python<'_>, spec: &Bound<'_, PyDict>) -> PyResult<Py<PyAny>> {
    let sources: Vec<(String, String)> =
        item(spec, "sources")?.ok_or_else(|| PyValueError::new_err("a run needs its 'sources'"))?;
    let shift: Option<(Vec<String>, f64, f64)> = item(spec, "shift")?;
    let timeout_s: Option<f64> = item(spec, "timeout")?;
    if let Some(t) = timeout_s
        && !(t.is_finite() && t > 0.0)
    {
        return Err(PyValueError::new_err(format!("timeout is a number of seconds above 0, found {t}")));
    }
    let run = RunSpec {
        sources,
        robot: item::<PathBuf>(spec, "robot")?,
        world: item::<PathBuf>(spec, "world")?,
        seed: item(spec, "seed")?.unwrap_or(0),
        shift: shift.map(|(objects, dx, dy)| Shift { objects, offset_in: [dx, dy] }),
        timeout_s,
        metrics: item(spec, "metrics")?.unwrap_or_default(),
        trace_failure: item::<PathBuf>(spec, "trace")?,
    };
    let row = py.detach(|| aml_sim::sweep::run(&run, Some(interrupt())));
    let out = PyDict::new(py);
    out.set_item("outcome", row.outcome.name())?;
    out.set_item("kind", row.kind)?;
    out.set_item("message", row.message)?;
    out.set_item("sim_time", row.sim_time_s)?;
    out.set_item("wall_time", row.wall_s)?;
    let results = PyDict::new(py);
    for (name, value) in &row.results {
        results.set_item(name, to_py(py, value)?)?;
    }
    out.set_item("results", results)?;
    out.set_item("trace", row.trace.map(|p| p.display().to_string()))?;
    Ok(out.into_any().unbind())
}

/// The `n`th jitter offset for `key` (in), as `aml test` draws them: uniform over the disc
/// of `radius`, the same on every machine.
#[pyfunction]
pub fn _jitter_offset(key: &str, n: usize, radius: f64) -> (f64, f64) {
    let [dx, dy] = aml_sim::sweep::jitter_offset(key, n, radius);
    (dx, dy)
}

/// Stops every run of this process now (`clear` again: lets runs run).
#[pyfunction]
#[pyo3(signature = (clear = false))]
pub fn _interrupt_runs(clear: bool) {
    if clear {
        interrupt().clear();
    } else {
        interrupt().request(aml_core::robot::StopReason::Interrupt);
    }
}
