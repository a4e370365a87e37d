//! Where a shell's `DISPLAY` writes: a Python file object.

use aml_core::eval::Output;
use pyo3::prelude::*;

/// `DISPLAY` output to a Python file object (`sys.stdout` at the time of writing, unless
/// the shell was given one). Errors writing are ignored, as for a closed pipe.
pub(crate) struct PyOutput {
    pub(crate) target: Option<Py<PyAny>>,
}

impl Output for PyOutput {
    fn write(&mut self, text: &str) {
        Python::attach(|py| {
            let target = match &self.target {
                Some(target) => Ok(target.bind(py).clone()),
                None => py.import("sys").and_then(|sys| sys.getattr("stdout")),
            };
            if let Ok(target) = target
                && !target.is_none()
            {
                let _ = target.call_method1("write", (text,));
            }
        });
    }
}
