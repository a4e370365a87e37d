//! Python bindings for aml, built with maturin into the `aml` package.
//!
//! This crate will hold (issue "Python bindings"): `aml.Shell` over the interpreter and the
//! simulator, conversions between AML values and Python objects in one place, the exception
//! hierarchy rooted at `aml.AmlError`, and trace reading. It contains no logic of its own
//! that the CLI cannot reach. Today it exports only the version, so the module builds and
//! imports.

use pyo3::prelude::*;

/// The native module behind the `aml` Python package.
#[pymodule]
fn _aml(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
