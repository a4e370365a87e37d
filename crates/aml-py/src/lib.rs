//! Python bindings for aml, built with maturin into the `aml` package (`aml._aml`).
//!
//! `shell.rs` is `aml.Shell` (an interpreter on a simulated cell, run with the GIL released);
//! `convert.rs` converts AML values and Python objects both ways, in one place; `host_fn.rs`
//! makes a Python function an AML subroutine (`Shell.define`); `errors.rs`
//! fills in the exceptions of `aml.errors` (defined in Python, rooted at `aml.AmlError`);
//! `trace.rs` reads traces for `aml.read_trace`; `plan.rs` is `aml.plan`; `sweep.rs` is one run of `aml.sweep`. There is no logic here that the CLI cannot
//! reach: everything is the interpreter's, the simulator's or the trace reader's.

use pyo3::prelude::*;

mod convert;
mod errors;
mod free;
mod host_fn;
mod output;
mod plan;
mod shell;
mod sweep;
mod trace;

/// The native module behind the `aml` Python package.
#[pymodule]
fn _aml(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // A trace's channels as (topic, schema name), from the one table the recorder writes by.
    let channels: Vec<(&str, &str)> =
        aml_sim::trace::Channel::ALL.iter().map(|c| (c.topic(), c.schema().name())).collect();
    module.add("CHANNELS", pyo3::types::PyTuple::new(module.py(), channels)?)?;
    module.add_class::<shell::Shell>()?;
    module.add_class::<free::FreeSpace>()?;
    module.add_class::<convert::AmlObject>()?;
    module.add_function(wrap_pyfunction!(trace::read_trace_data, module)?)?;
    module.add_function(wrap_pyfunction!(plan::plan, module)?)?;
    module.add_function(wrap_pyfunction!(shell::_finish_traces, module)?)?;
    module.add_function(wrap_pyfunction!(sweep::_run_sweep_case, module)?)?;
    module.add_function(wrap_pyfunction!(sweep::_jitter_offset, module)?)?;
    module.add_function(wrap_pyfunction!(sweep::_interrupt_runs, module)?)?;
    Ok(())
}
