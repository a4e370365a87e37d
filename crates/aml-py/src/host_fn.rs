//! Python functions as AML subroutines (`Shell.define`): how many arguments a callable takes,
//! and the host function that calls it with the GIL held, converting the arguments and the
//! result and turning an exception into an AML error (kept for the error's `__cause__`).

use crate::convert::{from_py, to_py};
use crate::shell::{Functions, lock};
use aml_core::diagnostics::ErrorKind;
use aml_core::value::{HostBody, HostError, Value};
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::{Arc, Mutex};

/// How many positional arguments a Python callable takes: (fewest, most or `None`).
pub(crate) fn arity(py: Python<'_>, func: &Bound<'_, PyAny>, name: &str) -> PyResult<(usize, Option<usize>)> {
    let Ok(signature) = py.import("inspect")?.call_method1("signature", (func,)) else {
        return Ok((0, None)); // a builtin without a signature: let Python check the call
    };
    let parameter = py.import("inspect")?.getattr("Parameter")?;
    let kind_of = |attr: &str| parameter.getattr(attr);
    let (positional_only, positional, var_positional, keyword_only) = (
        kind_of("POSITIONAL_ONLY")?,
        kind_of("POSITIONAL_OR_KEYWORD")?,
        kind_of("VAR_POSITIONAL")?,
        kind_of("KEYWORD_ONLY")?,
    );
    let empty = parameter.getattr("empty")?;
    let (mut min, mut max) = (0usize, Some(0usize));
    for param in signature.getattr("parameters")?.call_method0("values")?.try_iter()? {
        let param = param?;
        let kind = param.getattr("kind")?;
        let required = param.getattr("default")?.is(&empty);
        if kind.eq(&positional_only)? || kind.eq(&positional)? {
            max = max.map(|m| m + 1);
            if required {
                min += 1;
            }
        } else if kind.eq(&var_positional)? {
            max = None;
        } else if kind.eq(&keyword_only)? && required {
            let param_name: String = param.getattr("name")?.extract()?;
            return Err(PyValueError::new_err(format!(
                "{name}: the Python function needs the keyword argument '{param_name}', which AML cannot pass"
            )));
        }
    }
    Ok((min, max))
}

/// The body of the AML subroutine `who` that calls the `index`th of `functions`; the Python
/// exception behind a failure goes to `slot`.
pub(crate) fn calling(
    functions: Functions,
    index: usize,
    slot: Arc<Mutex<Option<(String, PyErr)>>>,
    who: String,
) -> Arc<HostBody> {
    Arc::new(move |args: Vec<Value>| -> Result<Option<Value>, HostError> {
        Python::attach(|py| {
            let func = lock(&functions)[index].1.as_ref().map(|f| f.clone_ref(py)).ok_or_else(|| HostError {
                kind: ErrorKind::Value,
                message: format!("{who}: its Python function is gone (the shell was collected)"),
            })?;
            let items = args
                .iter()
                .map(|v| to_py(py, v))
                .collect::<PyResult<Vec<_>>>()
                .and_then(|items| PyTuple::new(py, items))
                .map_err(|e| HostError {
                    kind: ErrorKind::Type,
                    message: format!("{who}: cannot pass the arguments to Python: {e}"),
                })?;
            match func.bind(py).call1(items) {
                Ok(result) if result.is_none() => Ok(None),
                Ok(result) => from_py(&result).map(Some).map_err(|what| HostError {
                    kind: ErrorKind::Type,
                    message: format!("{who} returned something AML cannot hold: {what}"),
                }),
                Err(err) => {
                    let interrupted = err.is_instance_of::<PyKeyboardInterrupt>(py);
                    let class =
                        err.get_type(py).name().map(|n| n.to_string()).unwrap_or_else(|_| "Exception".to_string());
                    let message = if interrupted {
                        format!("interrupted in {who}")
                    } else {
                        format!("{who} raised {class}: {}", err.value(py))
                    };
                    *lock(&slot) = Some((message.clone(), err));
                    let kind = if interrupted { ErrorKind::Interrupt } else { ErrorKind::User };
                    Err(HostError { kind, message })
                }
            }
        })
    })
}
